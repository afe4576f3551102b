"""``ImitgymEnv``: one imitation trial of the paper per episode, as a ``gymnasium.Env``."""

from __future__ import annotations

import os
from typing import Any, Dict, Optional, Sequence, Tuple

import gymnasium
import numpy as np

from . import _convert, _core
from .errors import ActionError, OptionError, ResetNeeded

#: Reproduction layouts a reset may ask for (``options={"layout": ...}`` or ``layout=``).
LAYOUTS = ("relocated", "shuffled", "jittered", "same")
#: The scene's cameras ``render`` can use.
CAMERAS = ("overview", "top", "r_eye", "l_eye")
#: How much of the lighting ``render`` draws: ``"full"`` (the scene as modelled) or
#: ``"rollout"`` (no shadows, no reflections: several times the frame rate, for videos).
RENDER_PROFILES = ("full", "rollout")
#: Seeds are unsigned 64-bit integers (the Rust core's ``u64``).
MAX_SEED = 2**64 - 1


def check_layout(layout: Optional[str]) -> Optional[str]:
    """``layout`` if it is ``None`` or one of :data:`LAYOUTS`, else an ``OptionError``."""
    if layout is not None and layout not in LAYOUTS:
        raise OptionError(f"bad option `layout` = {layout!r}: one of {', '.join(LAYOUTS)}")
    return layout


def check_seed(seed: Any, hint: str = "") -> None:
    """An ``OptionError`` unless ``seed`` is ``None`` or an integer in 0..2**64."""
    if seed is not None and (
        isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED
    ):
        raise OptionError(f"bad option `seed` = {seed!r}: an integer in 0..2**64{hint}")


def reset_layout(options: Optional[Dict[str, Any]], default: Optional[str]) -> Optional[str]:
    """The reproduction layout a reset's ``options`` ask for (``default`` without one); any
    other option is an ``OptionError``."""
    if not options:
        return default
    unknown = set(options) - {"layout"}
    if unknown:
        raise OptionError(f"bad reset options {sorted(unknown)}: the only option is `layout`")
    return check_layout(options.get("layout", default))


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise OptionError(f"bad option `{name}` = {value!r}: a positive integer")
    return int(value)


def check_frame_size(width: int, height: int, most: Tuple[int, int]) -> None:
    """An ``OptionError`` unless a ``width`` x ``height`` frame fits in the model's offscreen
    buffer, ``most`` (``<visual><global offwidth offheight>``)."""
    for name, value, limit in (("width", width, most[0]), ("height", height, most[1])):
        if value > limit:
            raise OptionError(
                f"bad option `{name}` = {value}: at most {limit}, the {most[0]}x{most[1]} "
                "offscreen buffer of the model (<visual><global offwidth offheight>)"
            )


class ImitgymEnv(gymnasium.Env):
    """An imitgym task as a gymnasium env.

    At ``reset`` the scripted demonstrator performs the task five times (or they come from the
    demonstration cache); ``info["demonstrations"]`` holds the five as the paper's robot
    perceived them (boxes at 60 Hz; joints and hands at 100 Hz, with derivatives; the events as
    a structured array of :data:`imitgym.EVENT_DTYPE`), and the rest of ``info`` the bodies
    (the demonstrator's ``shoulders``; the imitator's ``joint_ranges``, ``joint_names``,
    ``imitator`` name and ``imitator_shoulders``), ``dt``, ``horizon`` and ``kind``:
    nothing of the ground truth (task, seed, invariant). The agent then acts in a new layout
    and is scored at the horizon: the last step's reward is ``1 - error/100`` and its info has
    the ``score`` and the ``reproduction`` (its recording and events).

    Arguments: ``task`` (a built-in id such as ``"box-goal"`` or a task TOML file),
    ``action_mode`` (``joint_position``, ``joint_torque`` or ``hand_targets``), ``layout`` (the
    reproduction layout, the task's by default), ``render_mode`` (``None`` or ``"rgb_array"``),
    ``width``, ``height`` (at most the model's offscreen buffer, 1920 x 1080 for the built-in
    scene), ``camera`` and ``render_profile`` (``"full"`` or ``"rollout"``: no shadows and no
    reflections, for videos) of the rendered frames, ``cache`` (the demonstration
    cache directory, ``"off"``, or ``None`` for ``IMITGYM_CACHE`` or the platform's).

    Another robot than the DB humanoid reproduces (the humanoid still demonstrates) with
    ``imitator`` (a URDF file), ``hands`` (its one or two hand links), ``hand_offsets`` (an
    ``[x, y, z]`` per hand, m, in the link's frame), ``package_paths`` (the directories of its
    ``package://`` meshes), ``base`` (its root's ``[x, y, z]`` or ``[x, y, z, roll, pitch,
    yaw]``) and ``counterbalanced`` (its weight carried outside its motors, as a counterbalance
    its URDF does not describe carries it: Baxter's springs, the PR2's counterweights): the
    spaces follow its joints and hands (see ``crates/env/README.md``).
    """

    metadata: Dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(
        self,
        task: str = "box-goal",
        action_mode: str = "joint_position",
        layout: Optional[str] = None,
        render_mode: Optional[str] = None,
        width: int = 480,
        height: int = 360,
        camera: str = "overview",
        render_profile: str = "full",
        cache: Optional[str] = None,
        imitator: Optional[str] = None,
        hands: Optional[Sequence[str]] = None,
        hand_offsets: Optional[Sequence[Sequence[float]]] = None,
        package_paths: Optional[Sequence[str]] = None,
        base: Optional[Sequence[float]] = None,
        counterbalanced: bool = False,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise OptionError(
                f"bad option `render_mode` = {render_mode!r}: None or 'rgb_array'"
            )
        check_layout(layout)
        if camera not in CAMERAS:
            raise OptionError(f"bad option `camera` = {camera!r}: one of {', '.join(CAMERAS)}")
        if render_profile not in RENDER_PROFILES:
            raise OptionError(
                f"bad option `render_profile` = {render_profile!r}: "
                f"one of {', '.join(RENDER_PROFILES)}"
            )
        self._args: Dict[str, Any] = dict(
            task=task,
            action_mode=action_mode,
            layout=layout,
            render_mode=render_mode,
            width=_positive_int("width", width),
            height=_positive_int("height", height),
            camera=camera,
            render_profile=render_profile,
            cache=cache,
            imitator=imitator,
            hands=None if hands is None else [hands] if isinstance(hands, str) else list(hands),
            hand_offsets=None if hand_offsets is None else [list(o) for o in hand_offsets],
            package_paths=None if package_paths is None else list(package_paths),
            base=None if base is None else list(base),
            counterbalanced=bool(counterbalanced),
        )
        a = self._args
        self._core: Optional[_core.Env] = _core.Env(
            task,
            action_mode,
            cache,
            None if imitator is None else os.fspath(imitator),
            a["hands"],
            a["hand_offsets"],
            a["package_paths"],
            a["base"],
            a["counterbalanced"],
        )
        check_frame_size(a["width"], a["height"], self._core.max_frame_size)
        self.render_mode = render_mode
        self.task = self._core.task()
        self.metadata = dict(type(self).metadata, render_fps=int(round(1.0 / self._core.dt)))
        self.observation_space = _convert.dict_space(self._core.observation_space())
        self.action_space = _convert.box(*self._core.action_space())
        self._action_shape = self.action_space.shape
        self._action_size = int(np.prod(self._action_shape))

    # Pickling: the constructor's arguments; the Rust env (and any GL context) is made anew in
    # the process that unpickles.
    def __getstate__(self) -> Dict[str, Any]:
        return dict(self._args)

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self.__init__(**state)  # type: ignore[misc]

    def _env(self) -> _core.Env:
        if self._core is None:
            raise ResetNeeded("the env is closed")
        return self._core

    @property
    def dt(self) -> float:
        """The control period (s)."""
        return self._env().dt

    @property
    def horizon(self) -> int:
        """Control steps per episode."""
        return self._env().horizon

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
        """Starts an episode. ``seed`` is the episode's seed (the same seed gives the same
        demonstrations and, for the same actions, bit-identical observations); without one,
        the next seed of the env's generator (seeded by the last ``seed``). ``options`` may
        hold ``layout``."""
        check_seed(seed)
        # gymnasium seeds its generator from a Python int only (not a NumPy integer).
        super().reset(seed=None if seed is None else int(seed))
        layout = reset_layout(options, self._args["layout"])
        episode = int(seed) if seed is not None else int(self.np_random.integers(0, 2**63))
        obs, observed = self._env().reset(episode, layout)
        info = _convert.observed(observed)
        return obs, info

    def step(
        self, action: Any
    ) -> Tuple[Dict[str, np.ndarray], float, bool, bool, Dict[str, Any]]:
        """One control step (10 ms). The action must have the action space's shape and a real
        dtype; values outside the space are clipped, NaN and infinities are an error."""
        a = np.asarray(action)
        if a.dtype != np.float64 or not a.flags.c_contiguous:
            if a.dtype.kind not in "fiu":
                raise ActionError(f"an action of dtype {a.dtype}: a real (float or integer) array")
            a = np.ascontiguousarray(a, dtype=np.float64)
        if a.shape != self._action_shape:
            raise ActionError(
                f"an action of shape {a.shape}: the {self._args['action_mode']} action space "
                f"has shape {self._action_shape}"
            )
        obs, reward, terminated, truncated, info = self._env().step(a.reshape(self._action_size))
        if "reproduction" in info:
            _convert.step_info(info)
        return obs, reward, terminated, truncated, info

    def render(self) -> Optional[np.ndarray]:  # type: ignore[override]
        """The current state as an ``(height, width, 3)`` uint8 frame (``render_mode=
        "rgb_array"``), rendered headless with OSMesa; ``None`` without a render mode."""
        if self.render_mode is None:
            gymnasium.logger.warn(
                "render() called without a render_mode: make the env with render_mode='rgb_array'"
            )
            return None
        a = self._args
        return self._env().render(a["camera"], a["width"], a["height"], a["render_profile"])

    def close(self) -> None:
        """Frees the Rust env. Idempotent."""
        self._core = None
        super().close()
