"""The benchmark from Python: a Python agent scored by the Rust harness, the report of
``imitgym table1``, chunked and Ray runs equal to one run, and agents' mistakes recorded."""

from __future__ import annotations

import pickle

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


def test_chunked_and_ray_runs_give_the_same_report(local_report):
    chunked = imitgym.benchmark([PushNearest(), imitgym.agent("oracle")], tasks=["box-goal"],
                                trials=3, seed=0, progress=False, chunk=1)
    assert strip(chunked) == strip(local_report)
    ray = pytest.importorskip("ray")
    import sys

    # This test module is not importable in Ray's workers: ship the agent's class by value
    # (as cloudpickle does by itself for a class defined in a script's __main__).
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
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


def test_the_paper_agent_stepped_from_python_is_the_one_the_harness_runs():
    assert imitgym.PaperAgent(aligned=True, intervals=20, symbols=13).name == imitgym.BEST_PAPER_AGENT
    r = imitgym.benchmark(imitgym.PaperAgent(), tasks=["box-goal"], trials=1, progress=False)
    s = r["tasks"]["box-goal"]["agents"]["paper"]
    assert s["agent_failures"] == 0 and s["retrieval_error_percent"] == 0.0
    # The same agent, seed and env, stepped by hand: the same score and the same report.
    agent, env = imitgym.PaperAgent(), imitgym.ImitgymEnv("box-goal")
    obs, info = env.reset(seed=imitgym.episode_seed(0, 0))
    agent.observe(info)
    while True:
        obs, reward, terminated, truncated, step_info = env.step(agent.act(obs))
        if terminated or truncated:
            break
    agent.finish(step_info["reproduction"])
    episode = s["episodes"][0]
    assert step_info["score"]["error_percent"] == episode["error_percent"]
    assert agent.report() == episode["discovery"]
    # A copy is a fresh agent of the same name.
    assert pickle.loads(pickle.dumps(agent)).name == "paper"


def test_a_rust_agent_refuses_malformed_data():
    agent = imitgym.PaperAgent()
    env = imitgym.ImitgymEnv("box-goal")
    _, info = env.reset(seed=3)
    broken = dict(info, shoulders=np.zeros((3, 3)))
    with pytest.raises(imitgym.DataError, match="shoulders"):
        agent.observe(broken)
    del info["demonstrations"][0]["box_pos"]
    with pytest.raises(imitgym.DataError, match="box_pos"):
        agent.observe(info)
    with pytest.raises(imitgym.OptionError, match="ground truth"):
        imitgym.agent("oracle").observe(info)
