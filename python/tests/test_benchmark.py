"""The benchmark from Python: a Python agent scored by the Rust harness, the report of
``imitgym table1``, chunked and Ray runs equal to one run, and agents' mistakes recorded."""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import imitgym


class PushNearest:
    """A small Python agent: reports s11 with the box the demonstrations hit most, and holds
    still (it is scored, not good)."""

    name = "push-nearest"

    def observe(self, observed):
        hits = np.concatenate([d["events"]["box"] for d in observed["demonstrations"]])
        self.box = int(np.bincount(hits, minlength=3).argmax()) if len(hits) else 0

    def act(self, observation):
        return np.zeros(30)

    def report(self):
        return imitgym.discovery("s11", box=self.box)


def strip(report):
    """A report without its wall times and worker counts."""
    if isinstance(report, dict):
        return {k: strip(v) for k, v in report.items() if k not in ("wall_time_s", "workers")}
    if isinstance(report, list):
        return [strip(v) for v in report]
    return report


@pytest.fixture(scope="module")
def local_report():
    return imitgym.benchmark([PushNearest(), imitgym.agent("oracle")], tasks=["box-goal"],
                             trials=3, seed=0, progress=False)


def test_a_python_agent_is_scored_like_a_rust_one(local_report):
    r = local_report
    assert set(r) >= {"seed", "trials", "tasks", "levels", "confusion", "paper"}
    mine = r["tasks"]["box-goal"]["agents"]["push-nearest"]
    oracle = r["tasks"]["box-goal"]["agents"]["oracle"]
    assert not mine["privileged"] and oracle["privileged"]
    assert mine["scored_episodes"] == 3 and mine["agent_failures"] == 0
    # The modal box of the demonstrations is the invariant: retrieved every time.
    assert mine["retrieval_error_percent"] == 0.0
    assert mine["reproduction_error_percent"] == pytest.approx(100.0)
    assert oracle["reproduction_error_percent"] < 10
    seeds = [e["seed"] for e in mine["episodes"]]
    assert seeds == [imitgym.episode_seed(0, k) for k in range(3)]
    assert "push-nearest" in r.markdown
    df = r.to_dataframe()
    assert len(df) == 6 and set(df["agent"]) == {"push-nearest", "oracle"}


# Ray's start-up has deadlines of its own (`ray._private.node`): 30 s for the GCS server's
# port, which this variable sets, and 30 s for the raylet to register, fixed in its code. A
# machine pinned to one core beside a CPU hog can miss the fixed one: such a start is tried
# again, at most RAY_START_ATTEMPTS times; any other error is raised at once.
RAY_PORT_WAIT_S = "600"
RAY_START_ATTEMPTS = 3


def start_ray(ray, monkeypatch) -> None:
    monkeypatch.setenv("RAY_gcs_server_port_wait_time_s", RAY_PORT_WAIT_S)
    for attempt in range(RAY_START_ATTEMPTS):
        try:
            ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
            return
        except Exception as e:
            ray.shutdown()
            if "timed out during startup" not in str(e) or attempt + 1 == RAY_START_ATTEMPTS:
                raise


@pytest.mark.concurrency
def test_chunked_and_ray_runs_give_the_same_report(local_report, monkeypatch):
    chunked = imitgym.benchmark([PushNearest(), imitgym.agent("oracle")], tasks=["box-goal"],
                                trials=3, seed=0, progress=False, chunk=1)
    assert strip(chunked) == strip(local_report)
    ray = pytest.importorskip("ray")
    import sys

    # This test module is not importable in Ray's workers: ship the agent's class by value
    # (as cloudpickle does by itself for a class defined in a script's __main__).
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    start_ray(ray, monkeypatch)
    try:
        distributed = imitgym.benchmark([PushNearest(), imitgym.agent("oracle")],
                                        tasks=["box-goal"], trials=3, seed=0,
                                        backend="ray", progress=False)
    finally:
        ray.shutdown()
    assert strip(distributed) == strip(local_report)


class Broken:
    name = "broken"

    def __init__(self, fault):
        self.fault = fault

    def observe(self, observed):
        if self.fault == "observe":
            raise RuntimeError("cannot watch")

    def act(self, observation):
        return np.zeros(29) if self.fault == "act" else np.zeros(30)

    def report(self):
        return {"strategy": "s99"} if self.fault == "report" else None


@pytest.mark.parametrize(
    "fault, says",
    [("observe", "cannot watch"), ("act", "30 values, got 29"), ("report", "s99")],
)
def test_an_agents_mistakes_are_recorded_not_raised(fault, says, short_task):
    r = imitgym.benchmark({"broken": Broken(fault)}, tasks=[short_task], trials=1,
                          progress=False)
    s = r["tasks"][short_task]["agents"]["broken"]
    assert s["agent_failures"] == 1
    assert says in s["episodes"][0]["failure"]["message"]


def test_bad_benchmark_options_raise():
    with pytest.raises(imitgym.OptionError, match="observe"):
        imitgym.benchmark(object(), tasks=["box-goal"], trials=1)
    with pytest.raises(imitgym.OptionError, match="trials"):
        imitgym.benchmark(imitgym.agent("oracle"), tasks=["box-goal"], trials=0)
    with pytest.raises(imitgym.UnknownAgentError):
        imitgym.benchmark(imitgym.agent("no-such-agent"), tasks=["box-goal"], trials=1,
                          progress=False)
    with pytest.raises(imitgym.OptionError, match="backend"):
        imitgym.benchmark(imitgym.agent("oracle"), tasks=["box-goal"], backend="slurm")
    with pytest.raises(imitgym.OptionError, match="twice|two agents"):
        imitgym.benchmark([imitgym.agent("oracle"), imitgym.agent("oracle")])


def step_by_hand(agent, env, seed):
    """One episode of ``agent`` in ``env`` from ``seed``: the last step's info and the report."""
    obs, info = env.reset(seed=seed)
    agent.observe(info)
    while True:
        obs, reward, terminated, truncated, step_info = env.step(agent.act(obs))
        if terminated or truncated:
            break
    if hasattr(agent, "finish"):
        agent.finish(step_info["reproduction"])
    return step_info, agent.report()


@pytest.mark.concurrency
def test_the_paper_agent_stepped_from_python_is_the_one_the_harness_runs():
    assert imitgym.PaperAgent(aligned=True, intervals=20, symbols=13).name == imitgym.BEST_PAPER_AGENT
    r = imitgym.benchmark(imitgym.PaperAgent(), tasks=["box-goal"], trials=2, progress=False)
    s = r["tasks"]["box-goal"]["agents"]["paper"]
    assert s["agent_failures"] == 0 and s["episodes"][0]["retrieved"]
    # The same agent, seed and env, stepped by hand: the agent of trial k on trial k's seed
    # gives trial k's score and report (the harness seeds the agent's own choices by trial).
    # Its second episode is a fresh agent's, as the harness's are.
    env = imitgym.ImitgymEnv("box-goal")
    for k, episode in enumerate(s["episodes"]):
        assert episode["seed"] == imitgym.episode_seed(0, k)
        agent = imitgym.PaperAgent(trial=k)
        for _ in range(2 if k else 1):
            step_info, report = step_by_hand(agent, env, episode["seed"])
            assert step_info["score"]["error_percent"] == episode["error_percent"], k
            assert report == episode["discovery"], k
    # A copy is a fresh agent of the same name and trial.
    copy = pickle.loads(pickle.dumps(agent))
    assert (copy.name, copy.trial) == ("paper", 1) and copy == agent
    assert copy != imitgym.PaperAgent()


@pytest.mark.parametrize("trial", [-1, 1.5, True, "1"])
def test_a_bad_trial_is_an_option_error(trial):
    with pytest.raises(imitgym.OptionError, match="trial"):
        imitgym.PaperAgent(trial=trial)
    with pytest.raises(imitgym.OptionError, match="trial"):
        imitgym.RustAgent("replay", trial)


def form(d):
    """What a dict of arrays looks like: each key's dtype and shape past the first axis."""
    return {k: (v.dtype, v.shape[1:]) if isinstance(v, np.ndarray) else type(v)
            for k, v in d.items()}


class SeesWhatTheEnvGives:
    """A Python agent that fails unless the harness hands it what the env gives: every
    demonstration's events as a structured array of EVENT_DTYPE, and the reproduction of the
    form of ``env.step``'s last info."""

    name = "sees-what-the-env-gives"

    def __init__(self, reproduction_form):
        self.reproduction_form = reproduction_form

    def observe(self, observed):
        for d in observed["demonstrations"]:
            assert isinstance(d["events"], np.ndarray), type(d["events"])
            assert d["events"].dtype == imitgym.EVENT_DTYPE, d["events"].dtype
        hits = np.concatenate([d["events"]["box"] for d in observed["demonstrations"]])
        self.box = int(np.bincount(hits, minlength=3).argmax()) if len(hits) else 0
        self.finished = False

    def act(self, observation):
        return np.zeros(30)

    def finish(self, reproduction):
        assert reproduction["events"].dtype == imitgym.EVENT_DTYPE
        assert form(reproduction) == self.reproduction_form, form(reproduction)
        self.finished = True

    def report(self):
        if not self.finished:
            return {"strategy": "finish-not-called"}
        return imitgym.discovery("s11", box=self.box)


@pytest.mark.concurrency
def test_a_python_agent_in_the_benchmark_sees_what_the_env_gives(short_task):
    env = imitgym.make_from_file(short_task)
    seed = imitgym.episode_seed(0, 0)
    step_info, _ = step_by_hand(PushNearest(), env, seed)
    expected = form(step_info["reproduction"])
    assert expected["events"] == (imitgym.EVENT_DTYPE, ())
    by_hand, report = step_by_hand(SeesWhatTheEnvGives(expected), env, seed)
    r = imitgym.benchmark({"sees": SeesWhatTheEnvGives(expected)}, tasks=[short_task],
                          trials=1, seed=0, progress=False)
    s = r["tasks"][short_task]["agents"]["sees"]
    episode = s["episodes"][0]
    assert s["agent_failures"] == 0, episode.get("failure")
    assert episode["seed"] == seed
    assert episode["error_percent"] == by_hand["score"]["error_percent"]
    assert episode["discovery"]["strategy"] == report["strategy"] == "s11"


@pytest.mark.concurrency
def test_a_rust_agent_stepped_and_reported_from_two_threads_finishes(short_task):
    # `act` in one thread and `report` in another, released together by a barrier at every
    # step of the episode, so that both are called in every round of the episode, each
    # while the other may be under way (neither can run the whole episode before the other
    # starts, whatever the scheduler does); each thread counts its calls. In a child process: a
    # deadlock would hold the GIL, and no timeout in this process could then run. The
    # barrier's timeout is a deadlock guard only (a stuck thread breaks it for the other),
    # the child's own one more.
    code = textwrap.dedent(f"""
        import threading
        import imitgym

        env = imitgym.make_from_file({short_task!r})
        agent = imitgym.PaperAgent()
        obs, info = env.reset(seed=0)
        agent.observe(info)
        rounds = env.horizon
        barrier = threading.Barrier(2, timeout=120)
        calls = {{"act": 0, "report": 0}}
        errors = []

        def act():
            global obs
            try:
                for _ in range(rounds):
                    barrier.wait()
                    obs, *_ = env.step(agent.act(obs))
                    calls["act"] += 1
            except BaseException as e:
                errors.append(repr(e))
                barrier.abort()

        def report():
            try:
                for _ in range(rounds):
                    barrier.wait()
                    agent.report()
                    calls["report"] += 1
            except BaseException as e:
                errors.append(repr(e))
                barrier.abort()

        threads = [threading.Thread(target=act, daemon=True),
                   threading.Thread(target=report, daemon=True)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=240)
        assert not any(t.is_alive() for t in threads), "a thread is stuck"
        assert not errors, errors
        assert calls == {{"act": rounds, "report": rounds}} and rounds > 0, calls
        print("finished", rounds)
    """)
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=300)
    except subprocess.TimeoutExpired:
        pytest.fail("act in one thread and report in another deadlocked")
    assert out.returncode == 0 and "finished" in out.stdout, out.stderr


@pytest.mark.concurrency
def test_ctrl_c_stops_a_running_benchmark(short_task):
    # A child runs 20 000 episodes (an hour) without a progress bar, in one call into the
    # harness; a SIGINT must end it with KeyboardInterrupt after the episodes under way, not
    # after the last one (the harness ran on the main thread, where Python's signal handler
    # never got to run). The signal is sent once the harness has begun an episode (a Python
    # agent beside the Rust one says so from the harness's thread), never after a guessed
    # delay.
    import os
    import select
    import signal

    code = textwrap.dedent(f"""
        import signal
        import sys
        import threading
        import numpy as np
        import imitgym

        # Python keeps SIGINT ignored when it starts so (as every child of a test run started
        # in the background by a non-interactive shell does): Ctrl-C's handler, whatever the
        # suite was started from.
        signal.signal(signal.SIGINT, signal.default_int_handler)

        class Announce:
            # Once, though the harness's threads observe at once (two prints could mix).
            name = "announce"
            lock = threading.Lock()
            said = False

            def observe(self, observed):
                with Announce.lock:
                    if not Announce.said:
                        print("episode", flush=True)
                        Announce.said = True

            def act(self, observation):
                return np.zeros(30)

            def report(self):
                return imitgym.discovery("s11", box=0)

        try:
            imitgym.benchmark(["do-nothing", Announce()], tasks=[{short_task!r}], trials=20000,
                              seed=424242, progress=False)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
        print("ran to the end", flush=True)
    """)
    env = dict(os.environ, IMITGYM_CACHE="off")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env)
    try:
        # A deadlock guard only: the first episode begins within seconds.
        ready, _, _ = select.select([child.stdout], [], [], 240)
        first = child.stdout.readline().strip() if ready else "nothing in 240 s"
        if first != "episode":
            child.kill()
            pytest.fail(f"no episode began: {first!r}; {child.communicate()[1]}")
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=240)
    finally:
        child.kill()
    assert child.returncode == 3 and "interrupted" in out, (child.returncode, out, err)


def with_demo(info, **arrays):
    """A copy of the observed view whose first demonstration has ``arrays`` instead."""
    demos = list(info["demonstrations"])
    demos[0] = dict(demos[0], **arrays)
    return dict(info, demonstrations=demos)


def test_a_rust_agent_refuses_malformed_data():
    agent = imitgym.PaperAgent()
    env = imitgym.ImitgymEnv("box-goal")
    _, info = env.reset(seed=3)
    broken = dict(info, shoulders=np.zeros((3, 3)))
    with pytest.raises(imitgym.DataError, match="shoulders"):
        agent.observe(broken)
    # Arrays of one clock with different row counts, events of an empty recording, an event
    # at a time that is not a number: DataErrors naming the array, not a panic's
    # InternalError in the agent.
    d = info["demonstrations"][0]
    assert len(d["events"]) > 0
    for key in ("box_vel", "joint_acc", "hand_pos", "contacts"):
        with pytest.raises(imitgym.DataError, match=f"`{key}` has"):
            agent.observe(with_demo(info, **{key: d[key][:-1]}))
    box_keys = ("box_time", "box_pos", "box_vel", "box_acc")
    with pytest.raises(imitgym.DataError, match="`box_time`: no samples"):
        agent.observe(with_demo(info, **{k: d[k][:0] for k in box_keys}))
    for key in ("start", "end"):
        events = d["events"].copy()
        events[key][0] = np.nan
        with pytest.raises(imitgym.DataError, match=f"`{key}` = NaN is not finite"):
            agent.observe(with_demo(info, events=events))
    agent.observe(info)  # the view itself is fine
    del info["demonstrations"][0]["box_pos"]
    with pytest.raises(imitgym.DataError, match="box_pos"):
        agent.observe(info)
    with pytest.raises(imitgym.OptionError, match="ground truth"):
        imitgym.agent("oracle").observe(info)


def test_a_rust_agent_refuses_a_malformed_reproduction(short_task):
    env = imitgym.make_from_file(short_task)
    step_info, _ = step_by_hand(PushNearest(), env, 0)
    rep = step_info["reproduction"]
    agent = imitgym.agent("do-nothing")
    for key in ("box_pos", "joint_vel", "hand_acc"):
        with pytest.raises(imitgym.DataError, match=f"`{key}` has"):
            agent.finish(dict(rep, **{key: rep[key][:-1]}))
    event = np.zeros(1, dtype=imitgym.EVENT_DTYPE)
    event["direction"] = 1
    empty = {k: (rep[k][:0] if isinstance(rep[k], np.ndarray) else rep[k]) for k in rep}
    with pytest.raises(imitgym.DataError, match="`box_time`: no samples"):
        agent.finish(dict(empty, events=event))
    event["end"] = np.inf
    with pytest.raises(imitgym.DataError, match="`end` = inf is not finite"):
        agent.finish(dict(rep, events=event))
