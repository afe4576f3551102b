"""The gymnasium ids of imitgym's tasks, registered when ``imitgym`` is imported."""

from __future__ import annotations

from typing import Any, Dict

import gymnasium

from . import _core

#: gymnasium id -> built-in task id.
TASKS: Dict[str, str] = {
    "imitgym/BoxGoal-v0": "box-goal",
    "imitgym/BoxSequence-v0": "box-sequence",
    "imitgym/BoxDirection-v0": "box-direction",
    "imitgym/HandChoice-v0": "hand-choice",
    "imitgym/HandClosest-v0": "hand-closest",
    "imitgym/GestureLetters-v0": "gesture-letters",
    "imitgym/Discover-v0": "discover",
}


def max_episode_steps(task: str, dt: float) -> int:
    """Control steps of an episode of ``task`` (its horizon over the control period)."""
    return int(round(_core.task_info(task)["horizon_s"] / dt))


def register_all() -> None:
    """Registers every id of :data:`TASKS` (again harmlessly: gymnasium would warn)."""
    dt = _core.control_dt()
    registered = gymnasium.envs.registration.registry
    has_vector = "vector_entry_point" in gymnasium.envs.registration.EnvSpec.__dataclass_fields__
    for env_id, task in TASKS.items():
        if env_id in registered:
            continue
        extra: Dict[str, Any] = (
            {"vector_entry_point": "imitgym.vector:ImitgymVectorEnv"} if has_vector else {}
        )
        gymnasium.register(
            id=env_id,
            entry_point="imitgym.envs:ImitgymEnv",
            max_episode_steps=max_episode_steps(task, dt),
            kwargs={"task": task},
            **extra,
        )
