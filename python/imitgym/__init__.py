"""imitgym: *Discovering optimal imitation strategies* (Billard et al., 2004) as a MuJoCo
benchmark with a gymnasium interface.

``import imitgym`` registers ``imitgym/BoxGoal-v0``, ``BoxSequence-v0``, ``BoxDirection-v0``,
``HandChoice-v0``, ``HandClosest-v0``, ``GestureLetters-v0`` and ``Discover-v0``::

    import gymnasium, imitgym
    env = gymnasium.make("imitgym/BoxGoal-v0")
    obs, info = env.reset(seed=7)          # info["demonstrations"]: the five, as perceived
    report = imitgym.benchmark(MyAgent(), tasks=["box-goal"], trials=10)
"""

from __future__ import annotations

from typing import Any

from . import _core
from ._convert import EVENT_DTYPE
from .benchmark import ALL_TASKS, PaperAgent, Report, RustAgent, agent, benchmark, discovery
from .envs import ImitgymEnv
from .errors import (
    ActionError,
    BenchmarkError,
    DataError,
    DemonstratorError,
    FileError,
    ImitgymError,
    InternalError,
    ModelError,
    OptionError,
    RenderError,
    ReportError,
    ResetNeeded,
    RobotError,
    SimulationError,
    TaskSpecError,
    UnknownAgentError,
    UnknownTaskError,
)
from .io import load_robot, load_scene, read_demonstration_events, read_gesture_examples
from .registration import TASKS, register_all

__version__: str = _core.__version__
#: The paper's agent with the best level-4 reproduction found (a name for :func:`agent`).
BEST_PAPER_AGENT: str = _core.BEST_PAPER_AGENT
#: The reference agents' names.
REFERENCE_AGENTS = tuple(_core.REFERENCE_AGENTS)

sub_seed = _core.sub_seed
episode_seed = _core.episode_seed


def make_from_file(path: str, **kwargs: Any) -> ImitgymEnv:
    """An env of the task described by the TOML file at ``path`` (the format of ``envs/*.toml``)
    with ``ImitgymEnv``'s keyword options."""
    return ImitgymEnv(task=str(path), **kwargs)


register_all()

__all__ = [
    "ALL_TASKS",
    "BEST_PAPER_AGENT",
    "EVENT_DTYPE",
    "REFERENCE_AGENTS",
    "TASKS",
    "ActionError",
    "BenchmarkError",
    "DataError",
    "DemonstratorError",
    "FileError",
    "ImitgymEnv",
    "ImitgymError",
    "InternalError",
    "ModelError",
    "OptionError",
    "PaperAgent",
    "RenderError",
    "Report",
    "ReportError",
    "ResetNeeded",
    "RobotError",
    "RustAgent",
    "SimulationError",
    "TaskSpecError",
    "UnknownAgentError",
    "UnknownTaskError",
    "agent",
    "benchmark",
    "discovery",
    "episode_seed",
    "load_robot",
    "load_scene",
    "make_from_file",
    "read_demonstration_events",
    "read_gesture_examples",
    "sub_seed",
]
