"""imitgym's exceptions. Every error of the Rust core is raised as one of these.

``ImitgymError`` is the base of all of them; each class also derives from the built-in or
gymnasium exception a Python user would catch for that mistake (``ValueError`` for a bad
action or option, ``OSError`` for a file, ``gymnasium.error.ResetNeeded`` for a step before
``reset``, ...). A Rust panic is an ``InternalError``, never pyo3's ``PanicException``.
"""

from __future__ import annotations

import gymnasium.error


class ImitgymError(Exception):
    """The base of every imitgym error."""


class UnknownTaskError(ImitgymError, gymnasium.error.Error, ValueError):
    """No built-in task has this id, and it is not a readable task file."""


class TaskSpecError(ImitgymError, gymnasium.error.Error, ValueError):
    """A task file is not valid TOML or does not describe a task (file, line and key named)."""


class ActionError(ImitgymError, ValueError):
    """An action of the wrong shape, dtype or mode, or with a NaN or infinite value."""


class DataError(ImitgymError, ValueError):
    """Data handed to a Rust agent (an observed view, an observation, a reproduction) is
    malformed: a missing key, an array of the wrong shape or dtype, an event out of range."""


class OptionError(ImitgymError, ValueError):
    """An unknown or out-of-range option (action mode, layout, camera, seed, ...)."""


class ResetNeeded(ImitgymError, gymnasium.error.ResetNeeded):
    """``step`` before ``reset``, or after the episode ended."""


class DemonstratorError(ImitgymError):
    """The scripted demonstrator could not perform the task for this seed."""


class SimulationError(ImitgymError):
    """MuJoCo, the motion planner or the IK failed (not a divergence: that ends the episode)."""


class RenderError(ImitgymError, gymnasium.error.Error):
    """The OpenGL (OSMesa) renderer could not be set up or used."""


class FileError(ImitgymError, OSError):
    """A file could not be read or written (nothing half-written is left)."""


class ModelError(ImitgymError, ValueError):
    """An MJCF scene MuJoCo cannot compile, or one without imitgym's named robot, table,
    boxes or cameras (the file and the missing name said)."""


class RobotError(ImitgymError, ValueError):
    """A URDF that is not a robot imitgym can use (the element at fault named)."""


class UnknownAgentError(ImitgymError, ValueError):
    """No Rust agent has this name."""


class ReportError(ImitgymError, ValueError):
    """A report (a benchmark's, or an agent's ``report()``) is malformed."""


class BenchmarkError(ImitgymError):
    """The benchmark could not run."""


class InternalError(ImitgymError, RuntimeError):
    """A bug in imitgym (a Rust panic caught at the boundary): please report it."""


__all__ = [
    "ImitgymError",
    "UnknownTaskError",
    "TaskSpecError",
    "ActionError",
    "DataError",
    "OptionError",
    "ResetNeeded",
    "DemonstratorError",
    "SimulationError",
    "RenderError",
    "FileError",
    "ModelError",
    "RobotError",
    "UnknownAgentError",
    "ReportError",
    "BenchmarkError",
    "InternalError",
]
