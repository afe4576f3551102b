"""``python -m imitgym.bench [--json]``: the Python front's cost, measured in one run on one
scene.

1. ``env.step`` of ``imitgym/BoxGoal-v0`` from Python (a constant joint_position action, the
   middle of every joint range: the computed-torque controller, the Dict observation and the
   info included), on the episodes of the N = 2 vector env's two sub-envs in turn.
2. A pure-Python ``gymnasium.envs.mujoco.MujocoEnv`` over the same scene (the built-in MJCF,
   written out), the same frame skip, applying torques only, with the time inside
   ``mujoco.mj_step`` measured. imitgym's physics time is measured on the same states: each
   recorded state of (1) is loaded into that model and stepped ``frame_skip`` times. Each env's
   overhead per step is its step time minus its physics time.
3. The vector env at N = 1, 2, 4 against ``gymnasium.vector.AsyncVectorEnv`` over the
   pure-Python env.

4. Two Python threads, each stepping its own single env on one of those episodes: what this
   machine's cores give two envs, the ceiling of any vector env at N = 2.

Every configuration runs one window per round, in turn, ``--reps`` rounds. Figures are medians
of the windows (``best_*`` the fastest). The vector env's ratio to the single env is also taken
round by round (``*_paired``: each vector window against the single env's window of the same
round, then the median), which cancels the drift of a shared machine between rounds; the N = 2
goal is read on it.

Goals (issue "Python"): imitgym's overhead per step no larger than the pure-Python env's; the
vector env at least 1.8x the single env at N = 2 and at least 1.5x AsyncVectorEnv at the same N.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from typing import Any, Dict, List

import gymnasium
import numpy as np

from . import _core
from .envs import ImitgymEnv

FRAME_SKIP = 5
BOXES = ["box_green", "box_pink", "box_blue"]


def scene_path(directory: str) -> str:
    """The built-in scene's MJCF files written into ``directory``; the path of scene.xml."""
    for name, text in _core.scene_files():
        with open(os.path.join(directory, name), "w") as f:
            f.write(text)
    return os.path.join(directory, "scene.xml")


def make_mujoco_env_class() -> Any:
    """A minimal ``MujocoEnv``: torques in [-1, 1] of each motor's range, qpos and qvel
    observed, and the time inside ``mj_step`` summed in ``physics_s``."""
    import mujoco
    from gymnasium.envs.mujoco import MujocoEnv
    from gymnasium.spaces import Box

    class TorqueEnv(MujocoEnv):
        metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

        def __init__(self, xml: str, **kwargs: Any) -> None:
            self.physics_s = 0.0
            obs = Box(-np.inf, np.inf, shape=(0,), dtype=np.float64)
            super().__init__(xml, FRAME_SKIP, observation_space=obs, **kwargs)
            n = self.model.nq + self.model.nv
            self.observation_space = Box(-np.inf, np.inf, shape=(n,), dtype=np.float64)
            self.action_space = Box(-1.0, 1.0, shape=(self.model.nu,), dtype=np.float32)
            self._scale = self.model.actuator_ctrlrange[:, 1].copy()

        def _step_mujoco_simulation(self, ctrl: Any, n_frames: int) -> None:
            self.data.ctrl[:] = ctrl
            t = time.perf_counter()
            mujoco.mj_step(self.model, self.data, nstep=n_frames)
            self.physics_s += time.perf_counter() - t
            mujoco.mj_rnePostConstraint(self.model, self.data)

        def step(self, action: Any) -> Any:
            self.do_simulation(np.asarray(action) * self._scale, self.frame_skip)
            return self._get_obs(), 0.0, False, False, {}

        def _get_obs(self) -> np.ndarray:
            return np.concatenate([self.data.qpos, self.data.qvel])

        def reset_model(self) -> np.ndarray:
            self.set_state(self.init_qpos, self.init_qvel)
            return self._get_obs()

    return TorqueEnv


#: The single env's episodes: those of the vector env's sub-envs 0 and 1 after
#: ``reset(seed=0)``, in turn, so that the single env steps the states the N = 2 vector env
#: steps (episodes differ in cost by their layouts).
SEEDS = (_core.sub_seed(0, 0, 0), _core.sub_seed(0, 1, 0))
SEED = SEEDS[0]


class _Imitgym:
    """imitgym's single env: one window of steps from a reset of (cached) SEEDS in turn."""

    def __init__(self) -> None:
        self.env = ImitgymEnv("box-goal")
        _, self.info = self.env.reset(seed=SEED)
        self.window = self.env.horizon - 1
        self.hold = np.zeros(30)
        self.windows = 0

    def window_s(self) -> float:
        self.env.reset(seed=SEEDS[self.windows % len(SEEDS)])  # from the cache; not timed
        self.windows += 1
        t0 = time.perf_counter()
        for _ in range(self.window):
            self.env.step(self.hold)
        return time.perf_counter() - t0



class _ImitgymPhysics:
    """``mj_step`` alone on the states of imitgym's windows: each recorded state loaded into
    the scene's model (the `mujoco` package, the same libmujoco) and stepped ``FRAME_SKIP``
    times; only the stepping is timed (a window of each episode of SEEDS in turn)."""

    def __init__(self, ours: _Imitgym, xml: str) -> None:
        import mujoco

        self.mujoco = mujoco
        env, names = ours.env, ours.info["joint_names"]
        self.episodes = []
        for seed in SEEDS:
            env.reset(seed=seed)
            self.episodes.append(
                [{k: v.copy() for k, v in env.step(ours.hold)[0].items()} for _ in range(ours.window)]
            )
        self.windows = 0
        self.model = mujoco.MjModel.from_xml_path(xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.qadr = [m.joint(n).qposadr[0] for n in names]
        self.vadr = [m.joint(n).dofadr[0] for n in names]
        self.boxes = [(m.joint(b).qposadr[0], m.joint(b).dofadr[0]) for b in BOXES]

    def window_s(self) -> float:
        data, physics = self.data, 0.0
        states = self.episodes[self.windows % len(self.episodes)]
        self.windows += 1
        for s in states:
            data.qpos[self.qadr] = s["joint_pos"]
            data.qvel[self.vadr] = s["joint_vel"]
            for k, (a, v) in enumerate(self.boxes):
                data.qpos[a : a + 7] = s["box_pose"][k]
                data.qvel[v : v + 6] = s["box_vel"][k]
            t = time.perf_counter()
            self.mujoco.mj_step(self.model, data, nstep=FRAME_SKIP)
            physics += time.perf_counter() - t
        return physics


class _PurePython:
    """The pure-Python MujocoEnv: the same window of steps from its reset."""

    def __init__(self, xml: str, window: int) -> None:
        self.env = make_mujoco_env_class()(xml)
        self.window = window
        self.action = np.zeros(self.env.action_space.shape, dtype=np.float32)
        self.physics = 0.0

    def window_s(self) -> float:
        self.env.reset(seed=0)
        self.env.physics_s = 0.0
        t0 = time.perf_counter()
        for _ in range(self.window):
            self.env.step(self.action)
        elapsed = time.perf_counter() - t0
        self.physics = self.env.physics_s
        return elapsed


class _TwoThreads:
    """The machine's own ceiling for two sub-envs: two Python threads, each stepping its own
    single env (the GIL released while Rust steps) through one window of the same episodes
    the N = 2 vector env steps; the total wall time."""

    def __init__(self, window: int) -> None:
        self.envs = [ImitgymEnv("box-goal") for _ in SEEDS]
        self.window = window
        self.hold = np.zeros(30)

    def window_s(self) -> float:
        import threading

        for env, seed in zip(self.envs, SEEDS):
            env.reset(seed=seed)
        start = threading.Barrier(len(self.envs) + 1)

        def run(env: ImitgymEnv) -> None:
            start.wait()
            for _ in range(self.window):
                env.step(self.hold)

        threads = [threading.Thread(target=run, args=(e,)) for e in self.envs]
        for t in threads:
            t.start()
        start.wait()
        t0 = time.perf_counter()
        for t in threads:
            t.join()
        return time.perf_counter() - t0


class _Vector:
    """A vector env (imitgym's or AsyncVectorEnv over the pure-Python env): total steps of
    one window."""

    def __init__(self, venv: Any, n: int, window: int, actions: np.ndarray) -> None:
        self.venv, self.n, self.window, self.actions = venv, n, window, actions

    def window_s(self) -> float:
        self.venv.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(self.window):
            self.venv.step(self.actions)
        return time.perf_counter() - t0


def measure(reps: int, xml: str, sizes: List[int]) -> Dict[str, Any]:
    """Every configuration, one window each in turn, ``reps`` times, so that the machine's
    drift falls on all alike. Each figure is the median of its windows (a shared 2-vCPU
    machine swings by 2x between windows: the fastest window of a single thread is a lucky
    one, so ratios are taken between medians); the fastest is beside it (``best_*``)."""
    from .vector import ImitgymVectorEnv

    ours = _Imitgym()
    window = ours.window
    theirs = _PurePython(xml, window)
    TorqueEnv = make_mujoco_env_class()
    runs: Dict[str, Any] = {
        "imitgym": ours,
        "imitgym_physics": _ImitgymPhysics(ours, xml),
        "pure_python_mujoco_env": theirs,
    }
    runs["two_threads"] = _TwoThreads(window)
    for n in sizes:
        runs[f"imitgym_vector_{n}"] = _Vector(ImitgymVectorEnv("box-goal", num_envs=n), n, window,
                                              np.zeros((n, 30)))
        av = gymnasium.vector.AsyncVectorEnv([lambda: TorqueEnv(xml) for _ in range(n)])
        runs[f"async_vector_{n}"] = _Vector(
            av, n, window, np.zeros((n,) + tuple(av.single_action_space.shape or ()), dtype=np.float32))
    times: Dict[str, List[float]] = {k: [] for k in runs}
    py_physics: List[float] = []
    for _ in range(reps):
        for key, run in runs.items():
            times[key].append(run.window_s())
            if key == "pure_python_mujoco_env":
                py_physics.append(theirs.physics)
    best = {k: min(v) for k, v in times.items()}
    med = {k: float(np.median(v)) for k, v in times.items()}
    # The pure-Python env's own physics: its share of each window, the median window's.
    py_share = float(np.median([p / t for p, t in zip(py_physics, times["pure_python_mujoco_env"])]))
    us = 1e6 / window
    single = {
        "imitgym": {
            "step_us": med["imitgym"] * us,
            "best_step_us": best["imitgym"] * us,
            "physics_us": med["imitgym_physics"] * us,
            "overhead_us": (med["imitgym"] - med["imitgym_physics"]) * us,
        },
        "pure_python_mujoco_env": {
            "step_us": med["pure_python_mujoco_env"] * us,
            "best_step_us": best["pure_python_mujoco_env"] * us,
            "physics_us": py_share * med["pure_python_mujoco_env"] * us,
            "overhead_us": (1 - py_share) * med["pure_python_mujoco_env"] * us,
        },
    }
    vector = {}
    for n in sizes:
        o, a = f"imitgym_vector_{n}", f"async_vector_{n}"
        vector[str(n)] = {
            "imitgym_steps_per_s": n * window / med[o],
            "best_imitgym_steps_per_s": n * window / best[o],
            "async_vector_env_steps_per_s": n * window / med[a],
            "best_async_vector_env_steps_per_s": n * window / best[a],
            "ratio_to_async": med[a] / med[o],
            "ratio_to_single": n * med["imitgym"] / med[o],
            # The same ratio window by window (each vector window against the single env's
            # window of the same round, a second earlier), then the median: the machine's
            # drift between rounds cancels.
            "ratio_to_single_paired": float(np.median(
                [n * t / v for t, v in zip(times["imitgym"], times[o])])),
        }
    for run in runs.values():
        if isinstance(run, _Vector):
            run.venv.close()
    # What the machine gives two threads stepping two envs, paired as above: the vector env
    # cannot do better than its own cores.
    ceiling = float(np.median([2 * t / v for t, v in zip(times["imitgym"], times["two_threads"])]))
    return {"window_steps": window, "reps": reps, "single": single, "vector": vector,
            "two_threads_over_single_paired": ceiling}


def main(argv: List[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m imitgym.bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--reps", type=int, default=10,
                        help="windows (a reset, then horizon - 1 steps) per configuration")
    parser.add_argument("--sizes", default="1,2,4", help="vector env sizes")
    args = parser.parse_args(argv)
    sizes = [int(x) for x in args.sizes.split(",")]
    with tempfile.TemporaryDirectory() as d:
        m = measure(args.reps, scene_path(d), sizes)
    single, vector = m["single"], m["vector"]
    goals: Dict[str, Any] = {
        "overhead_at_most_pure_python": single["imitgym"]["overhead_us"]
        <= single["pure_python_mujoco_env"]["overhead_us"],
    }
    if "2" in vector:
        goals["vector_n2_over_single"] = vector["2"]["ratio_to_single_paired"]
        goals["vector_n2_over_single_at_least_1.8"] = goals["vector_n2_over_single"] >= 1.8
        goals["two_threads_over_single"] = m["two_threads_over_single_paired"]
        goals["vector_n2_over_async_at_least_1.5"] = vector["2"]["ratio_to_async"] >= 1.5
    result = {
        "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0],
                    "platform": platform.platform(), "gymnasium": gymnasium.__version__},
        "window_steps": m["window_steps"],
        "reps": m["reps"],
        "single": single,
        "vector": vector,
        "two_threads_over_single_paired": m["two_threads_over_single_paired"],
        "goals": goals,
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        s, p = single["imitgym"], single["pure_python_mujoco_env"]
        print(f"imitgym step {s['step_us']:.1f} us (physics {s['physics_us']:.1f}, overhead {s['overhead_us']:.1f})")
        print(f"MujocoEnv step {p['step_us']:.1f} us (physics {p['physics_us']:.1f}, overhead {p['overhead_us']:.1f})")
        for n, v in vector.items():
            print(f"N={n}: imitgym {v['imitgym_steps_per_s']:.0f} steps/s, AsyncVectorEnv "
                  f"{v['async_vector_env_steps_per_s']:.0f} ({v['ratio_to_async']:.2f}x)")
        print("goals:", goals)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
