"""The bad-input corpus (``tests/bad_inputs/``, its cases in ``cases.toml``) through Python:
every file, given to the function of its kind, raises the ``imitgym`` exception its case names
(by kind: a scene ``ModelError``, a task ``TaskSpecError``, a robot ``RobotError``, a ``.npz``
``FileError``) with a message naming the place; never ``PanicException``, never imitgym's
``InternalError`` (a caught panic), never a dead interpreter. The Rust API and the CLI run the
same corpus (``tests/tests/bad_inputs.rs``, ``crates/cli/tests/bad_inputs.rs``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Dict, List

import pytest

import imitgym

tomllib = pytest.importorskip("tomllib")

CORPUS = Path(__file__).resolve().parents[2] / "tests" / "bad_inputs"


def _cases() -> List[Dict[str, Any]]:
    if not CORPUS.is_dir():
        return []
    with open(CORPUS / "cases.toml", "rb") as f:
        return list(tomllib.load(f)["case"])


def _make_and_reset(path: str) -> None:
    env = imitgym.make_from_file(path)
    try:
        env.reset(seed=0)
    finally:
        env.close()


READERS: Dict[str, Callable[[str, Dict[str, Any]], Any]] = {
    "mjcf": lambda p, c: imitgym.load_scene(p),
    "task": lambda p, c: _make_and_reset(p),
    "urdf": lambda p, c: imitgym.load_robot(p, hands=[c.get("hands", "base")]),
    "npz_discover": lambda p, c: imitgym.read_demonstration_events(p),
    "npz_gestures": lambda p, c: imitgym.read_gesture_examples(p),
}
ERRORS = {
    "mjcf": "ModelError",
    "task": "TaskSpecError",
    "urdf": "RobotError",
    "npz_discover": "FileError",
    "npz_gestures": "FileError",
}


@pytest.mark.parametrize("case", _cases(), ids=lambda c: c["file"])
def test_bad_input_file_raises_the_imitgym_error_naming_the_place(case: Dict[str, Any]) -> None:
    kind = case["file"].split("/")[0]
    expected = getattr(imitgym, case.get("python", ERRORS[kind]))
    with pytest.raises(imitgym.ImitgymError) as caught:
        READERS[kind](str(CORPUS / case["file"]), case)
    assert isinstance(caught.value, expected), repr(caught.value)
    assert not isinstance(caught.value, imitgym.InternalError), repr(caught.value)
    message = str(caught.value)
    for name in case["names"]:
        assert name in message, (name, message)


def test_the_corpus_is_there() -> None:
    assert len(_cases()) > 50, CORPUS


@pytest.mark.parametrize(
    "kwargs, error, name",
    [
        ({"width": 0}, imitgym.OptionError, "width"),
        ({"height": 0}, imitgym.OptionError, "height"),
        ({"width": -5}, imitgym.OptionError, "width"),
        ({"width": 100000}, imitgym.OptionError, "100000"),
        ({"width": 1920, "height": 1200}, imitgym.OptionError, "height"),
        ({"camera": "nosuchcamera"}, imitgym.OptionError, "overview"),
    ],
)
def test_bad_input_options_are_clear_errors(
    kwargs: Dict[str, Any], error: type, name: str, short_task: str
) -> None:
    with pytest.raises(error) as caught:
        env = imitgym.make_from_file(short_task, render_mode="rgb_array", **kwargs)
        try:
            env.reset(seed=0)
            env.render()
        finally:
            env.close()
    assert name in str(caught.value)


def test_bad_input_frame_beyond_the_offscreen_buffer_is_refused_at_construction(
    short_task: str,
) -> None:
    with pytest.raises(imitgym.OptionError, match="height` = 1200: at most 1080"):
        imitgym.make_from_file(short_task, width=1920, height=1200)
    # The largest frame the buffer allows renders.
    env = imitgym.make_from_file(short_task, render_mode="rgb_array", width=1920, height=1080,
                                 render_profile="rollout")
    assert env._core.max_frame_size == (1920, 1080)
    env.reset(seed=0)
    assert env.render().shape == (1080, 1920, 3)
    # What the Rust core refuses itself is an OptionError too, not a SimulationError.
    with pytest.raises(imitgym.OptionError, match="frame size"):
        env._core.render("overview", 1921, 100)
    with pytest.raises(imitgym.OptionError, match="ceiling"):
        env._core.render("ceiling", 64, 48)
    env.close()


@pytest.mark.parametrize("seed", [2**64, -1, 2**70])
def test_bad_input_seeds_beyond_u64_are_clear_errors(seed: int, short_task: str) -> None:
    env = imitgym.make_from_file(short_task)
    with pytest.raises((imitgym.ImitgymError, ValueError)) as caught:
        env.reset(seed=seed)
    assert "seed" in str(caught.value)
    env.close()


def test_bad_input_unknown_task_names_the_known_ones() -> None:
    with pytest.raises(imitgym.UnknownTaskError) as caught:
        imitgym.ImitgymEnv(task="no-such-task").reset(seed=0)
    assert "no-such-task" in str(caught.value) and "box-goal" in str(caught.value)
