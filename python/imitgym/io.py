"""Reading your own files with imitgym's readers (the ones the ``imitgym`` command uses): the
demonstrations of ``imitgym demonstrate``, gesture recordings, a scene, a robot. Every problem
is an :class:`~imitgym.ImitgymError` naming the file and the place in it."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Sequence, Union

import numpy as np

from . import _convert, _core

PathLike = Union[str, "os.PathLike[str]"]


def read_demonstration_events(path: PathLike) -> List[np.ndarray]:
    """The events of every demonstration in a ``.npz`` written by ``imitgym demonstrate`` (or
    in its format: ``demo0_events``, ``demo1_events``, ... of 8 float64 columns), one
    structured array of :data:`~imitgym.EVENT_DTYPE` per demonstration.

    Raises :class:`~imitgym.FileError` naming the file and the array at fault."""
    return [_convert.events(cols) for cols in _core.read_events(os.fspath(path))]


def read_gesture_examples(path: PathLike) -> List[Dict[str, Any]]:
    """The labelled examples of a gesture ``.npz`` (``<label>/<index>`` arrays of shape (T, C)
    with their time stamps in ``<label>/<index>/t``), resampled to 100 Hz: dicts of ``label``,
    ``key``, ``time`` (T,) and ``channels`` (T, C).

    Raises :class:`~imitgym.FileError` naming the file and the array at fault."""
    return list(_core.read_gestures(os.fspath(path)))


def load_scene(path: PathLike) -> Dict[str, Any]:
    """Loads an MJCF scene as the env would (compiled by MuJoCo, with imitgym's named robot,
    table and boxes): its ``joints``, ``cameras`` and ``timestep``.

    Raises :class:`~imitgym.FileError` (unreadable) or :class:`~imitgym.ModelError` (not a
    scene imitgym can use), naming the file."""
    return dict(_core.load_scene(os.fspath(path)))


def load_robot(
    path: PathLike, hands: Sequence[str], package_paths: Sequence[PathLike] = ()
) -> Dict[str, Any]:
    """Reads a URDF as an imitator whose hands are the links ``hands`` and checks that it
    compiles in the imitgym world: its actuated ``joints`` (name, type, range), ``hands``
    (site, link, joint chain), conversion ``warnings`` and generated ``mjcf``.

    Raises :class:`~imitgym.RobotError` naming the element at fault."""
    if isinstance(hands, str):
        hands = [hands]
    return dict(
        _core.load_robot(
            os.fspath(path), [str(h) for h in hands], [os.fspath(p) for p in package_paths]
        )
    )


__all__ = ["load_robot", "load_scene", "read_demonstration_events", "read_gesture_examples"]
