"""``ImitgymVectorEnv``: N envs of one task stepped on Rust threads (gymnasium >= 1.0)."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

import gymnasium
import numpy as np
from gymnasium.vector.utils import batch_space

from . import _convert, _core
from .envs import check_layout, check_seed, reset_layout
from .errors import ActionError, OptionError, ResetNeeded

try:  # gymnasium >= 1.0
    from gymnasium.vector import AutoresetMode

    _NEXT_STEP: Any = AutoresetMode.NEXT_STEP
except ImportError:  # pragma: no cover - gymnasium 1.0 had no enum yet
    _NEXT_STEP = "NextStep"


def _object_array(values: List[Any]) -> np.ndarray:
    out = np.empty(len(values), dtype=object)
    for i, v in enumerate(values):
        out[i] = v
    return out


class ImitgymVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` envs of ``task`` stepped in parallel by the Rust core's threads, with the
    GIL released while they step.

    Sub-env ``i``'s episode ``k`` after ``reset(seed=s)`` has the seed
    ``imitgym.sub_seed(s, i, k)``, so results do not depend on threads or timing. Autoreset is
    gymnasium's ``NEXT_STEP``: the step that ends an episode returns its final observation,
    and the next step ignores that sub-env's action and returns the new episode's first
    observation (reward 0); its ``infos["demonstrations"]`` then holds the new episode's
    demonstrations. ``threads=0`` uses one thread per core (at most ``num_envs``).

    Another robot than the DB humanoid reproduces with ``imitator`` (a URDF file) and its
    ``hands``, ``hand_offsets``, ``package_paths``, ``base`` and ``counterbalanced``, as for
    ``ImitgymEnv``.
    """

    metadata: Dict[str, Any] = {"autoreset_mode": _NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        task: str = "box-goal",
        num_envs: int = 1,
        action_mode: str = "joint_position",
        layout: Optional[str] = None,
        threads: int = 0,
        cache: Optional[str] = None,
        max_episode_steps: Optional[int] = None,
        render_mode: Optional[str] = None,
        imitator: Optional[str] = None,
        hands: Optional[Sequence[str]] = None,
        hand_offsets: Optional[Sequence[Sequence[float]]] = None,
        package_paths: Optional[Sequence[str]] = None,
        base: Optional[Sequence[float]] = None,
        counterbalanced: bool = False,
    ) -> None:
        if render_mode is not None:
            raise OptionError(
                f"bad option `render_mode` = {render_mode!r}: the vector env does not render "
                "(render a single ImitgymEnv)"
            )
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise OptionError(f"bad option `num_envs` = {num_envs!r}: at least 1")
        check_layout(layout)
        robot = dict(
            imitator=None if imitator is None else os.fspath(imitator),
            hands=None if hands is None else [hands] if isinstance(hands, str) else list(hands),
            hand_offsets=None if hand_offsets is None else [list(o) for o in hand_offsets],
            package_paths=None if package_paths is None else [os.fspath(p) for p in package_paths],
            base=None if base is None else list(base),
            counterbalanced=bool(counterbalanced),
        )
        self._args = dict(
            task=task, num_envs=int(num_envs), action_mode=action_mode, layout=layout,
            threads=threads, cache=cache, max_episode_steps=max_episode_steps, **robot,
        )
        self._core = _core.VecEnv(task, int(num_envs), action_mode, threads, cache, **robot)
        one = _core.Env(task, action_mode, cache, **robot)
        if max_episode_steps is not None and max_episode_steps != one.horizon:
            raise OptionError(
                f"bad option `max_episode_steps` = {max_episode_steps}: episodes of {task} "
                f"last {one.horizon} steps"
            )
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.single_observation_space = _convert.dict_space(one.observation_space())
        self.single_action_space = _convert.box(*one.action_space())
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = dict(type(self).metadata, render_fps=int(round(1.0 / one.dt)))
        self._layout = layout
        self._action_size = int(np.prod(self.single_action_space.shape))
        self._batch_shape = (self.num_envs,) + tuple(self.single_action_space.shape or ())
        self._flat_shape = (self.num_envs, self._action_size)
        self._all_true = np.ones(self.num_envs, dtype=bool)
        self._np_random_seed: Optional[int] = None

    def __getstate__(self) -> Dict[str, Any]:
        return dict(self._args)

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self.__init__(**state)  # type: ignore[misc]

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
        """Resets every sub-env: sub-env ``i`` gets ``sub_seed(seed, i, 0)``; without a seed, a
        base seed from the vector env's generator. ``options`` may hold ``layout``."""
        check_seed(seed, " (one integer: sub-env i's seed is imitgym.sub_seed(seed, i, 0))")
        # gymnasium seeds its generator from a Python int only (not a NumPy integer).
        super().reset(seed=None if seed is None else int(seed))
        layout = reset_layout(options, self._layout)
        base = int(seed) if seed is not None else int(self.np_random.integers(0, 2**63))
        obs, observed = self._vec().reset(base, layout)
        infos = {
            "demonstrations": _object_array([_convert.observed(o)["demonstrations"] for o in observed]),
            "_demonstrations": np.ones(self.num_envs, dtype=bool),
        }
        return obs, infos

    def step(
        self, actions: Any
    ) -> Tuple[Dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        """Steps every sub-env; ``actions`` has shape ``(num_envs, *single_action_space.shape)``."""
        a = np.asarray(actions)
        if a.shape != self._batch_shape:
            raise ActionError(f"actions of shape {a.shape}: expected {self._batch_shape}")
        if a.dtype != np.float64 or not a.flags.c_contiguous:
            if a.dtype.kind not in "fiu":
                raise ActionError(f"actions of dtype {a.dtype}: a real (float or integer) array")
            a = np.ascontiguousarray(a, dtype=np.float64)
        obs, rewards, terminated, truncated, diverged, events = self._vec().step(
            a.reshape(self._flat_shape)
        )
        # Every sub-env reports `diverged`. A copy of a prepared mask, because `np.ones` (Python
        # code) cost about 2 µs of the step's ~10 µs of Python; a copy, because wrappers write
        # into the masks.
        infos: Dict[str, Any] = {"diverged": diverged, "_diverged": self._all_true.copy()}
        if events:
            n = self.num_envs
            columns: Dict[str, List[Any]] = {}
            for i, info in events:
                if "observed" in info:
                    columns.setdefault("demonstrations", [None] * n)[i] = _convert.observed(
                        info["observed"]
                    )["demonstrations"]
                    if "skipped_seeds" in info:
                        # Seeds before this episode's whose demonstrations could not be made:
                        # [(seed, error)], skipped for the next (nearly never).
                        columns.setdefault("skipped_seeds", [None] * n)[i] = info["skipped_seeds"]
                elif "panicked" in info:
                    # The sub-env's step panicked (a bug in imitgym: please report it): its
                    # episode is terminated there, and it resets in the next step.
                    columns.setdefault("panicked", [None] * n)[i] = info["panicked"]
                else:
                    columns.setdefault("score", [None] * n)[i] = info["score"]
                    columns.setdefault("reproduction", [None] * n)[i] = _convert.step_info(info)[
                        "reproduction"
                    ]
            for key, values in columns.items():
                infos[key] = _object_array(values)
                infos["_" + key] = np.array([v is not None for v in values], dtype=bool)
        return obs, rewards, terminated, truncated, infos

    def _vec(self) -> _core.VecEnv:
        if self._core is None:
            raise ResetNeeded("the vector env is closed")
        return self._core

    def close_extras(self, **kwargs: Any) -> None:
        """Stops the Rust threads."""
        self._core = None  # type: ignore[assignment]
