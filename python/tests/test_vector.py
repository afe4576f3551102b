"""The vector env: trajectories equal to single envs with the same seeds, NEXT_STEP autoreset,
make_vec, the GIL released while it steps, and its errors."""

from __future__ import annotations

import sys
import threading
import time

import gymnasium
import numpy as np
import pytest

import imitgym

if int(gymnasium.__version__.split(".")[0]) < 1:
    pytest.skip("the vector env needs gymnasium >= 1.0", allow_module_level=True)

from imitgym.vector import ImitgymVectorEnv  # noqa: E402

# Every test here steps sub-envs on the vector env's threads.
pytestmark = pytest.mark.concurrency


def test_make_vec_returns_the_rust_vector_env():
    venv = gymnasium.make_vec("imitgym/BoxGoal-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(venv, ImitgymVectorEnv) and venv.num_envs == 2
    assert venv.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    assert venv.observation_space["joint_pos"].shape == (2, 30)
    venv.close()


def test_trajectories_equal_single_envs_with_the_same_seeds_across_autoresets(short_task):
    n, base, steps = 3, 11, 25  # 10-step episodes: two autoresets per sub-env
    venv = ImitgymVectorEnv(short_task, num_envs=n, threads=2)
    singles = [imitgym.make_from_file(short_task) for _ in range(n)]
    obs, infos = venv.reset(seed=base)
    episode = [0] * n
    expect = [s.reset(seed=imitgym.sub_seed(base, i, 0))[0] for i, s in enumerate(singles)]
    for i in range(n):
        assert all(np.array_equal(obs[k][i], expect[i][k]) for k in obs)
    assert infos["_demonstrations"].all() and len(infos["demonstrations"][0]) == 5
    rng = np.random.default_rng(1)
    pending = [False] * n
    for _ in range(steps):
        actions = rng.uniform(-1, 1, size=(n, 30))
        obs, rewards, term, trunc, infos = venv.step(actions)
        for i, s in enumerate(singles):
            if pending[i]:
                episode[i] += 1
                o, _ = s.reset(seed=imitgym.sub_seed(base, i, episode[i]))
                r, te, tr = 0.0, False, False
                assert infos["_demonstrations"][i]
                pending[i] = False
            else:
                o, r, te, tr, info = s.step(actions[i])
                if te or tr:
                    pending[i] = True
                    assert infos["_score"][i]
                    assert infos["score"][i] == info["score"]
            assert all(np.array_equal(obs[k][i], o[k]) for k in obs), (i, episode[i])
            assert (rewards[i], term[i], trunc[i]) == (r, te, tr)
    assert min(episode) == 2


def test_a_seed_whose_reset_fails_is_skipped_and_reported(short_task):
    # The extension of the tests has the Rust side's fault injection: sub-env 1's first
    # autoreset (episode 1) fails as a seed whose demonstrations cannot be made; it plays
    # episode 2's seed instead, the skipped seed in infos, and sub-env 0 goes on as always.
    from imitgym import _core

    if not hasattr(_core, "_inject_reset_failure"):
        pytest.skip("the extension was built without test-build")
    n, base = 2, 5
    venv = ImitgymVectorEnv(short_task, num_envs=n, threads=2)
    venv.reset(seed=base)
    _core._inject_reset_failure(venv._vec(), 1, imitgym.sub_seed(base, 1, 1))
    hold = np.zeros((n, 30))
    for _ in range(10):
        *_, infos = venv.step(hold)
    obs, _, _, _, infos = venv.step(hold)  # the reset step
    assert infos["_demonstrations"].all()
    assert list(infos["_skipped_seeds"]) == [False, True]
    [(seed, error)] = infos["skipped_seeds"][1]
    assert seed == imitgym.sub_seed(base, 1, 1) and "injected" in error
    for i, episode in ((0, 1), (1, 2)):
        o, _ = imitgym.make_from_file(short_task).reset(seed=imitgym.sub_seed(base, i, episode))
        assert all(np.array_equal(obs[k][i], o[k]) for k in obs), i


def _calls_until_another_thread_ran_inside(call, attempts: int) -> int:
    """How many calls of ``call`` it took until another Python thread ran while one was under
    way (0: it never did in ``attempts`` calls).

    The interpreter's switch interval is an hour meanwhile, so a thread waiting for the GIL
    gets it only where its holder gives it up: the other thread can see ``inside`` (set just
    before each call and cleared just after, with nothing between that gives up the GIL) only
    if the call itself released the GIL. ``attempts`` bounds the calls, it is not a timing:
    the other thread is runnable the whole time the GIL is free, so a call that releases it
    is caught within a few calls, pinned to one core or beside a CPU hog too (`make
    test-stress`)."""
    state = {"inside": False, "seen": False, "stop": False}
    started = threading.Event()

    def watch() -> None:
        started.set()
        while not state["stop"]:
            if state["inside"]:
                state["seen"] = True
            time.sleep(0)  # gives the GIL back to the calling thread

    switch = sys.getswitchinterval()
    sys.setswitchinterval(3600.0)
    t = threading.Thread(target=watch)
    t.start()
    try:
        started.wait()
        for k in range(attempts):
            state["inside"] = True
            call()
            state["inside"] = False
            if state["seen"]:
                return k + 1
        return 0
    finally:
        state["stop"] = True
        sys.setswitchinterval(switch)
        t.join()


def test_the_probe_of_a_released_gil_tells_a_held_one():
    # The probe above, on calls whose behaviour is known: pure Python holds the GIL, a
    # sleep releases it.
    assert _calls_until_another_thread_ran_inside(lambda: sum(range(20_000)), 50) == 0
    assert _calls_until_another_thread_ran_inside(lambda: time.sleep(1e-4), 50) > 0


def test_the_gil_is_released_while_the_vector_env_resets_and_steps():
    venv = ImitgymVectorEnv("box-goal", num_envs=2, threads=2, cache="off")
    core = venv._vec()  # the Rust calls themselves, not the Python around them
    # A reset (the demonstrator performs both sub-envs' episodes) and the steps.
    assert _calls_until_another_thread_ran_inside(lambda: core.reset(3, None), 3) > 0
    actions = np.zeros(venv._flat_shape)
    assert _calls_until_another_thread_ran_inside(lambda: core.step(actions), 200) > 0


def test_a_numpy_integer_seed_is_the_same_seed(short_task):
    a, b = (ImitgymVectorEnv(short_task, num_envs=2) for _ in range(2))
    obs_a, _ = a.reset(seed=11)
    obs_b, _ = b.reset(seed=np.int64(11))
    assert all(np.array_equal(obs_a[k], obs_b[k]) for k in obs_a)
    assert a.np_random.bit_generator.state == b.np_random.bit_generator.state


def test_bad_vector_input_raises_clear_errors():
    venv = ImitgymVectorEnv("box-goal", num_envs=2)
    venv.reset(seed=3)
    with pytest.raises(imitgym.ActionError, match=r"\(2, 30\)"):
        venv.step(np.zeros((3, 30)))
    with pytest.raises(imitgym.ActionError, match="NaN"):
        venv.step(np.full((2, 30), np.nan))
    with pytest.raises(imitgym.OptionError, match="num_envs"):
        ImitgymVectorEnv("box-goal", num_envs=0)
    with pytest.raises(imitgym.OptionError, match="seed"):
        venv.reset(seed=[1, 2])
    with pytest.raises(imitgym.OptionError, match="max_episode_steps"):
        ImitgymVectorEnv("box-goal", num_envs=1, max_episode_steps=5)
    with pytest.raises(imitgym.UnknownTaskError):
        ImitgymVectorEnv("no-such-task", num_envs=1)
