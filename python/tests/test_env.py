"""The single env: gymnasium's checker on every id, determinism, wrappers, rendering, the
observed view, pickling, and clear errors for bad input."""

from __future__ import annotations

import multiprocessing
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import imitgym

IDS = sorted(imitgym.TASKS)
OBSERVED_KEYS = {"kind", "demonstrations", "shoulders", "joint_ranges", "joint_names", "dt",
                 "horizon", "action_mode", "imitator", "imitator_shoulders"}


def same(a, b) -> bool:
    """Deep equality of nested dicts/lists of arrays (bit for bit)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return a == b


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes_with_and_without_rendering(env_id):
    for render_mode in (None, "rgb_array"):
        env = gymnasium.make(env_id, render_mode=render_mode, width=64, height=48)
        check_env(env.unwrapped, skip_render_check=False)
        env.close()
        env.close()  # idempotent


def test_every_id_is_registered_with_its_horizon_and_makes_without_importing_first():
    for env_id, task in imitgym.TASKS.items():
        spec = gymnasium.spec(env_id)
        env = gymnasium.make(env_id)
        assert spec.max_episode_steps == env.unwrapped.horizon, env_id
        assert env.unwrapped.task["id"] == task
        assert env.metadata["render_fps"] == round(1 / env.unwrapped.dt)
    code = "import gymnasium; e = gymnasium.make('imitgym:imitgym/HandChoice-v0'); print(type(e.unwrapped).__name__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "ImitgymEnv"


def test_the_same_seed_gives_the_same_demonstrations_and_observations():
    a, b = imitgym.ImitgymEnv("box-goal"), imitgym.ImitgymEnv("box-goal")
    obs_a, info_a = a.reset(seed=5)
    obs_b, info_b = b.reset(seed=5)
    assert same(obs_a, obs_b) and same(info_a, info_b)
    rng = np.random.default_rng(0)
    for _ in range(50):
        act = rng.uniform(-1, 1, size=30)
        sa, sb = a.step(act), b.step(act)
        assert same(sa[0], sb[0]) and sa[1:4] == sb[1:4]
    # Unseeded resets continue the generator the last seed set: the same sequence.
    assert same(a.reset()[1], b.reset()[1])
    assert not same(a.reset(seed=6)[1]["demonstrations"][0]["box_pos"],
                    info_a["demonstrations"][0]["box_pos"])


@pytest.mark.parametrize("seed", [np.int64(3), np.uint64(3), np.int32(3)])
def test_a_numpy_integer_seed_is_the_same_seed(seed):
    a, b = imitgym.ImitgymEnv("box-goal"), imitgym.ImitgymEnv("box-goal")
    obs_a, info_a = a.reset(seed=3)
    obs_b, info_b = b.reset(seed=seed)
    assert same(obs_a, obs_b) and same(info_a, info_b)
    # gymnasium's generator is seeded the same way too.
    assert a.np_random.bit_generator.state == b.np_random.bit_generator.state


def test_the_observed_view_is_the_fair_one():
    env = imitgym.ImitgymEnv("discover")
    _, info = env.reset(seed=1)
    assert set(info) == OBSERVED_KEYS
    assert info["kind"] == "manipulation" and len(info["demonstrations"]) == 5
    d = info["demonstrations"][0]
    assert d["box_time"][1] - d["box_time"][0] == pytest.approx(1 / 60)
    assert d["joint_time"][1] - d["joint_time"][0] == pytest.approx(1 / 100)
    assert d["box_pos"].shape == (len(d["box_time"]), 3, 3)
    assert d["joint_pos"].shape == d["joint_vel"].shape == d["joint_acc"].shape
    assert d["hand_pos"].shape == (len(d["joint_time"]), 2, 3)
    assert d["events"].dtype == imitgym.EVENT_DTYPE and len(d["events"]) in (1, 3)
    assert set(d["events"]["direction"]) <= set(range(1, 9))
    text = repr(info).lower()
    for secret in ("seed", "invariant", "strategy", "push", "discover", "truth"):
        assert secret not in text, secret
    g = imitgym.ImitgymEnv("gesture-letters")
    _, ginfo = g.reset(seed=2)
    assert ginfo["kind"] == "gesture"
    assert set(ginfo["demonstrations"][0]) == {"kind", "time", "joints", "joint_names"}
    assert ginfo["demonstrations"][0]["joints"].shape[1] == 4


def test_the_last_step_has_the_score_and_the_reproduction():
    env = imitgym.ImitgymEnv("box-goal")
    env.reset(seed=3)
    hold = np.zeros(30)
    for t in range(env.horizon):
        obs, reward, terminated, truncated, info = env.step(hold)
        assert obs["time"][0] == pytest.approx((t + 1) * env.dt, abs=1e-9) or t + 1 == env.horizon
        if t + 1 < env.horizon:
            assert reward == 0.0 and not terminated and "score" not in info
    # Scored at the horizon, a terminal state of the task (its time is observed): terminated,
    # so that a learner does not bootstrap past it; nothing outside the task truncates it.
    assert terminated and not truncated
    assert info["score"]["error_percent"] == pytest.approx(100.0)
    assert reward == pytest.approx(1 - info["score"]["error_percent"] / 100)
    rep = info["reproduction"]
    assert rep["events"].dtype == imitgym.EVENT_DTYPE and len(rep["events"]) == 0
    assert rep["joint_pos"].shape[1] == 30


def test_wrappers_work():
    env = gymnasium.wrappers.FlattenObservation(gymnasium.make("imitgym/BoxGoal-v0"))
    obs, _ = env.reset(seed=3)
    assert obs.shape == (106,) and env.observation_space.contains(obs)
    env = gymnasium.wrappers.RecordEpisodeStatistics(
        gymnasium.wrappers.TimeLimit(imitgym.ImitgymEnv("box-goal"), max_episode_steps=20)
    )
    env.reset(seed=3)
    for _ in range(20):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
    assert truncated and info["episode"]["l"] == 20


def test_rendered_frames_are_images_of_the_scene():
    env = imitgym.ImitgymEnv("box-goal", render_mode="rgb_array", width=160, height=120)
    env.reset(seed=3)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 10, "a frame of one colour"
    top = imitgym.ImitgymEnv("box-goal", render_mode="rgb_array", width=160, height=120,
                             camera="top")
    top.reset(seed=3)
    assert not np.array_equal(top.render(), frame), "two cameras, one picture"
    # The robot moves: the picture changes.
    raise_arms = np.zeros(30)
    raise_arms[[0, 7]] = 1.0
    for _ in range(60):
        env.step(raise_arms)
    assert np.abs(env.render().astype(int) - frame.astype(int)).mean() > 0.5
    assert imitgym.ImitgymEnv("box-goal").render() is None
    # The rollout profile: the same scene and size without shadows and reflections.
    flat = imitgym.ImitgymEnv("box-goal", render_mode="rgb_array", width=160, height=120,
                              render_profile="rollout")
    flat.reset(seed=3)
    rollout = flat.render()
    assert rollout.shape == frame.shape and rollout.std() > 10
    assert np.abs(rollout.astype(int) - frame.astype(int)).mean() > 0.5
    with pytest.raises(imitgym.OptionError, match="render_profile"):
        imitgym.ImitgymEnv("box-goal", render_profile="fast")


def _reset_in_child(payload: bytes, queue) -> None:
    env = pickle.loads(payload)
    obs, _ = env.reset(seed=3)
    queue.put(obs["box_pose"].tobytes())


@pytest.mark.concurrency
def test_an_env_pickles_and_remakes_itself_in_another_process():
    env = gymnasium.make("imitgym/BoxGoal-v0", layout="shuffled")
    payload = pickle.dumps(env.unwrapped)
    obs, _ = env.reset(seed=3)
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    p = ctx.Process(target=_reset_in_child, args=(payload, queue))
    p.start()
    got = queue.get(timeout=300)
    p.join(timeout=60)
    assert p.exitcode == 0 and got == obs["box_pose"].tobytes()


def test_bad_input_raises_clear_typed_errors():
    env = imitgym.ImitgymEnv("box-goal")
    with pytest.raises(gymnasium.error.ResetNeeded, match="before reset"):
        env.step(np.zeros(30))
    env.reset(seed=3)
    with pytest.raises(ValueError, match=r"shape \(29,\)"):
        env.step(np.zeros(29))
    with pytest.raises(imitgym.ActionError, match="dtype"):
        env.step(np.array(["a"] * 30))
    with pytest.raises(imitgym.ActionError, match=r"action\[4\] is NaN"):
        a = np.zeros(30)
        a[4] = np.nan
        env.step(a)
    with pytest.raises(imitgym.ActionError, match="inf"):
        env.step(np.full(30, np.inf))
    env.step(np.zeros(30, dtype=np.float32))  # any real dtype is converted
    with pytest.raises(gymnasium.error.Error):
        gymnasium.make("imitgym/NoSuchTask-v0")
    with pytest.raises(imitgym.UnknownTaskError, match="unknown task"):
        imitgym.ImitgymEnv("no-such-task")
    with pytest.raises(imitgym.OptionError, match="action_mode"):
        imitgym.ImitgymEnv("box-goal", action_mode="teleport")
    with pytest.raises(imitgym.OptionError, match="render_mode"):
        imitgym.ImitgymEnv("box-goal", render_mode="human")
    with pytest.raises(imitgym.OptionError, match="camera"):
        imitgym.ImitgymEnv("box-goal", camera="ceiling")
    with pytest.raises(imitgym.OptionError, match="width"):
        imitgym.ImitgymEnv("box-goal", width=0)
    with pytest.raises(imitgym.OptionError, match="layout"):
        env.reset(seed=3, options={"layout": "upside-down"})
    with pytest.raises(imitgym.OptionError, match="colour"):
        env.reset(seed=3, options={"colour": "red"})
    with pytest.raises(imitgym.OptionError, match="seed"):
        env.reset(seed=2**64)
    hand = imitgym.ImitgymEnv("box-goal", action_mode="hand_targets")
    assert hand.action_space.shape == (2, 3)
    hand.reset(seed=3)
    with pytest.raises(imitgym.ActionError):
        hand.step(np.zeros(30))
    env.close()
    with pytest.raises(imitgym.ImitgymError, match="closed"):
        env.step(np.zeros(30))


def test_task_files_and_their_errors(tmp_path, short_task):
    env = imitgym.make_from_file(short_task)
    assert env.horizon == 10
    bad = tmp_path / "bad.toml"
    bad.write_text('id = "bad"\nstrategy = "s11"\nlevel = 1\ndescription = "x"\nhorizon_s = -1\n')
    with pytest.raises(imitgym.TaskSpecError, match="bad.toml"):
        imitgym.make_from_file(str(bad))
    bad.write_text("id = ")
    with pytest.raises(imitgym.TaskSpecError, match="line 1"):
        imitgym.make_from_file(str(bad))


def test_importing_imitgym_leaves_the_mujoco_package_as_it_was(tmp_path):
    """MuJoCo's warnings from the mujoco package still go to its own handler (stderr and
    MUJOCO_LOG.TXT) after imitgym is imported and has loaded its scene."""
    code = textwrap.dedent(
        """
        import os, sys, mujoco
        if sys.argv[1] == "with":
            import imitgym
            imitgym.ImitgymEnv("box-goal")
        m = mujoco.MjModel.from_xml_string(
            "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>")
        d = mujoco.MjData(m)
        d.qpos[0] = float("nan")
        mujoco.mj_step(m, d)
        print(d.warning[mujoco.mjtWarning.mjWARN_BADQPOS].number, os.path.exists("MUJOCO_LOG.TXT"))
        """
    )
    results = []
    for mode in ("without", "with"):
        cwd = tmp_path / mode
        cwd.mkdir()
        out = subprocess.run([sys.executable, "-c", code, mode], cwd=cwd, capture_output=True,
                             text=True, check=True)
        log = (cwd / "MUJOCO_LOG.TXT").read_text()
        results.append((out.stdout.strip(), "WARNING" in out.stderr + out.stdout, "QPOS" in log))
    assert results[0] == results[1] == ("1 True", True, True), results


ARM7 = Path(__file__).resolve().parents[2] / "tests" / "fixtures" / "robots" / "arm7.urdf"


def test_an_imitator_from_urdf_has_spaces_of_its_own_and_passes_the_checker():
    kwargs = dict(imitator=str(ARM7), hands=["tool"], hand_offsets=[[0, 0, 0.08]], cache="off")
    env = imitgym.ImitgymEnv("box-goal", action_mode="hand_targets", **kwargs)
    assert env.action_space.shape == (1, 3)
    assert env.observation_space["joint_pos"].shape == (7,)
    assert env.observation_space["hand_pos"].shape == (1, 3)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=5)
    assert info["imitator"] == "arm7"
    assert info["joint_names"] == [f"joint{k}" for k in range(1, 8)]
    assert info["imitator_shoulders"].shape == (1, 3)
    assert info["demonstrations"][0]["joint_pos"].shape[1] == 30  # the DB humanoid's
    target = np.array([[0.35, 0.0, 1.1]])
    for _ in range(300):
        obs, *_ = env.step(target)
    assert np.linalg.norm(obs["hand_pos"][0] - target[0]) < 0.02
    # By id too, and pickled with its imitator.
    made = gymnasium.make("imitgym/BoxGoal-v0", **kwargs)
    assert made.observation_space["joint_pos"].shape == (7,)
    again = pickle.loads(pickle.dumps(env))
    assert again.observation_space["joint_pos"].shape == (7,)
    # Bad options: a hand the robot lacks, an imitator's option without the imitator.
    with pytest.raises(imitgym.RobotError, match="gripper"):
        imitgym.ImitgymEnv("box-goal", imitator=str(ARM7), hands=["gripper"])
    with pytest.raises(imitgym.OptionError, match="imitator"):
        imitgym.ImitgymEnv("box-goal", hands=["tool"])
    with pytest.raises(imitgym.OptionError, match="one hand"):
        imitgym.ImitgymEnv("hand-choice", **kwargs)


def test_a_counterbalanced_imitator_carries_its_weight_outside_its_motors(tmp_path):
    # The test arm with a tenth of its motors' torque cannot hold its arm leaning forward 1 rad
    # at the shoulder; counterbalanced (a keyword of every front), it holds it.
    weak = (ARM7.read_text().replace('effort="80"', 'effort="8"')
            .replace('effort="60"', 'effort="6"').replace('effort="20"', 'effort="2"'))
    path = tmp_path / "arm7.urdf"
    path.write_text(weak)
    kwargs = dict(imitator=str(path), hands=["tool"], hand_offsets=[[0, 0, 0.08]], cache="off")

    def lean_error(counterbalanced):
        env = imitgym.ImitgymEnv("gesture-letters", counterbalanced=counterbalanced, **kwargs)
        obs, info = env.reset(seed=1)
        lo, hi = info["joint_ranges"][:, 0], info["joint_ranges"][:, 1]
        q = obs["joint_pos"].copy()
        q[1] = 1.0  # joint2, the shoulder's pitch
        action = 2.0 * (q - lo) / (hi - lo) - 1.0
        for _ in range(400):
            obs, *_ = env.step(action)
        again = pickle.loads(pickle.dumps(env))  # the keyword survives a pickle
        assert again._args["counterbalanced"] is counterbalanced
        return abs(obs["joint_pos"][1] - 1.0)

    assert lean_error(False) > 0.3
    assert lean_error(True) < 1e-2
    venv = gymnasium.make_vec("imitgym/GestureLetters-v0", num_envs=1,
                              vectorization_mode="vector_entry_point", counterbalanced=True,
                              **kwargs)
    assert venv.single_observation_space["joint_pos"].shape == (7,)
    venv.close()
    report = imitgym.benchmark(imitgym.agent("paper"), tasks=["gesture-letters"], trials=1,
                               progress=False, counterbalanced=True,
                               **{k: v for k, v in kwargs.items() if k != "cache"})
    assert report["tasks"]["gesture-letters"]["agents"]["paper"]["scored_episodes"] == 1
    with pytest.raises(imitgym.OptionError, match="imitator"):
        imitgym.ImitgymEnv("box-goal", counterbalanced=True)


def test_make_vec_and_the_benchmark_take_an_imitator():
    kwargs = dict(imitator=str(ARM7), hands=["tool"], hand_offsets=[[0, 0, 0.08]])
    venv = gymnasium.make_vec("imitgym/BoxGoal-v0", num_envs=2, vectorization_mode="vector_entry_point",
                              action_mode="hand_targets", cache="off", **kwargs)
    assert venv.single_observation_space["joint_pos"].shape == (7,)
    assert venv.single_action_space.shape == (1, 3)
    obs, infos = venv.reset(seed=3)
    assert obs["joint_pos"].shape == (2, 7)
    target = np.array([[[0.35, 0.0, 1.1]]] * 2)
    for _ in range(5):
        obs, reward, terminated, truncated, infos = venv.step(target)
    assert obs["hand_pos"].shape == (2, 1, 3)
    venv.close()
    # The paper's agent on the arm, by its hands: the same report twice (seeded), and a task
    # the arm cannot be scored on is refused by name.
    report = imitgym.benchmark(imitgym.agent("paper"), tasks=["box-goal"], trials=1, seed=0,
                               progress=False, **kwargs)
    row = report["tasks"]["box-goal"]["agents"]["paper"]
    assert row["scored_episodes"] == 1 and row["env_failures"] == 0, row
    assert row["reproduction_error_percent"] <= 5.0, row
    again = imitgym.benchmark(imitgym.agent("paper"), tasks=["box-goal"], trials=1, seed=0,
                              progress=False, **kwargs)
    def untimed(x):
        if isinstance(x, dict):
            return {k: untimed(v) for k, v in x.items() if k != "wall_time_s"}
        return [untimed(v) for v in x] if isinstance(x, list) else x

    assert untimed(again["tasks"]) == untimed(report["tasks"])
    with pytest.raises(Exception, match="one hand"):
        imitgym.benchmark(imitgym.agent("paper"), tasks=["hand-choice"], trials=1,
                          progress=False, **kwargs)
