"""The gymnasium ids of imitgym's tasks, registered when ``imitgym`` is imported."""

from __future__ import annotations

from typing import Any, Dict

import gymnasium

from . import _core

def gym_id(task: str) -> str:
    """The gymnasium id of a built-in task: ``box-goal`` is ``imitgym/BoxGoal-v0``."""
    return "imitgym/" + "".join(word.capitalize() for word in task.split("-")) + "-v0"


#: gymnasium id -> built-in task id, for every built-in task (``_core.task_ids()``).
TASKS: Dict[str, str] = {gym_id(task): task for task in _core.task_ids()}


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
