"""Python shapes of what the Rust core returns: the events' structured array, the spaces.

The env and the benchmark's Python agents get the same shapes: ``observed`` and
``reproduction`` are also what ``_core.benchmark`` hands a Python agent."""

from __future__ import annotations

from typing import Any, Dict, List

import numpy as np
from gymnasium import spaces

#: The dtype of a demonstration's (or reproduction's) events: one row per hit, the columns of
#: the ``.npz`` export. ``hand`` is 0 for the right hand and 1 for the left; ``direction`` is
#: the paper's compass number 1..8 (d1 = +x, counter-clockwise by 45 degrees); ``closer`` is
#: c1, the hand whose shoulder was the closer one to the box.
EVENT_DTYPE = np.dtype(
    [
        ("start", "<f8"),
        ("end", "<f8"),
        ("box", "<i8"),
        ("direction", "<i8"),
        ("hand", "<i8"),
        ("closer", "?"),
        ("displacement", "<f8", (2,)),
    ],
    align=True,
)


def events(columns: Dict[str, np.ndarray]) -> np.ndarray:
    """The events' columns as one structured array of :data:`EVENT_DTYPE`."""
    # zeros, not empty: the aligned dtype has padding, which must not hold stale bytes.
    out = np.zeros(len(columns["start"]), dtype=EVENT_DTYPE)
    for name in EVENT_DTYPE.names or ():
        out[name] = columns[name]
    return out


def observed(view: Dict[str, Any]) -> Dict[str, Any]:
    """The observed view with every ``events`` made a structured array (in place)."""
    for demo in view["demonstrations"]:
        if "events" in demo:
            demo["events"] = events(demo["events"])
    return view


def columns(events_array: np.ndarray) -> Dict[str, np.ndarray]:
    """A structured events array back as the columns the Rust core reads."""
    return {name: np.ascontiguousarray(events_array[name]) for name in EVENT_DTYPE.names or ()}


def observed_columns(view: Dict[str, Any]) -> Dict[str, Any]:
    """A copy of the observed view with every ``events`` as columns (for a Rust agent)."""
    out = dict(view)
    out["demonstrations"] = [
        dict(d, events=columns(d["events"])) if "events" in d and isinstance(d["events"], np.ndarray) else d
        for d in view["demonstrations"]
    ]
    return out


def reproduction_columns(reproduction: Dict[str, Any]) -> Dict[str, Any]:
    """A copy of the reproduction with its events as columns (for a Rust agent)."""
    return dict(reproduction, events=columns(reproduction["events"]))


def reproduction(rep: Dict[str, Any]) -> Dict[str, Any]:
    """The reproduction with its events made a structured array (in place)."""
    rep["events"] = events(rep["events"])
    return rep


def step_info(info: Dict[str, Any]) -> Dict[str, Any]:
    """A step's info with the reproduction's events made a structured array (in place)."""
    rep = info.get("reproduction")
    if rep is not None:
        reproduction(rep)
    return info


def box(shape: Any, low: np.ndarray, high: np.ndarray) -> spaces.Box:
    """A float64 gymnasium Box."""
    return spaces.Box(low=low, high=high, shape=tuple(shape), dtype=np.float64)


def dict_space(entries: List[Any]) -> spaces.Dict:
    """The observation space: a Dict of Boxes, one per named entry."""
    return spaces.Dict({name: box(*desc) for name, desc in entries})
