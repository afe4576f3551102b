"""``imitgym.benchmark``: any agent (Rust or Python) x tasks x seeded trials -> the report of
``imitgym table1``, on this machine's cores or on Ray.

The Rust harness runs every episode (``imitgym_agents::benchmark``): the same seeds, the same
scoring and retrieval error as the command line. A Python agent is any object with
``observe(observed) -> None`` (``observed``: the episode's observed view, the dict that
``ImitgymEnv.reset`` returns as info), ``act(observation) -> action`` and ``report() -> dict``
(what it discovered: ``{"strategy": "s21", "invariant": {"strategy": "s21", "direction": 3}}``,
every key optional; see :func:`discovery`), and optionally ``finish(reproduction)`` (the
``reproduction`` of the last step's info). ``observed`` and ``reproduction`` are what the env
gives, the events as a structured array of :data:`EVENT_DTYPE`. Each episode gets a fresh
``copy.deepcopy`` of it, as each gets a fresh Rust agent.
"""

from __future__ import annotations

import json
import os
import time
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _convert, _core
from .errors import OptionError

#: Every built-in task, in Table 1's order (``_core.task_ids()``).
ALL_TASKS: Tuple[str, ...] = tuple(_core.task_ids())


def _trial(trial: Any) -> int:
    if isinstance(trial, bool) or not isinstance(trial, (int, np.integer)) or trial < 0:
        raise OptionError(f"bad option `trial` = {trial!r}: a non-negative integer")
    return int(trial)


class RustAgent:
    """An agent of the Rust core, by name (``"paper"``, ``"replay"``, ``"modal-copy"``, ...).

    In :func:`benchmark` the Rust harness makes a fresh one for each episode (for trial ``k``,
    whatever ``trial`` says here). It can also be stepped from Python like any agent:
    ``observe(info)`` with the info of ``ImitgymEnv.reset`` (or the same shapes from your own
    data), ``act(observation)``, ``finish(info["reproduction"])`` at the end and ``report()``;
    each ``observe`` starts a fresh Rust agent, as the harness does. ``trial`` seeds the
    agent's own random choices as the harness's trial of that number does, so the agent made
    with ``trial=k`` and stepped from ``env.reset(seed=imitgym.episode_seed(seed, k))`` gives
    the result of trial ``k`` of ``benchmark(..., seed=seed)``. Privileged agents (the oracle)
    read the ground truth and run only in :func:`benchmark`. Pickles by name and trial.
    """

    def __init__(self, name: str, trial: int = 0) -> None:
        self.name = name
        self.trial = _trial(trial)
        self._core: Optional[_core.Agent] = None

    def __getstate__(self) -> Dict[str, Any]:
        return {"name": self.name, "trial": self.trial}

    def __setstate__(self, state: Dict[str, Any]) -> None:
        RustAgent.__init__(self, state["name"], state.get("trial", 0))

    def _agent(self) -> _core.Agent:
        if self._core is None:
            self._core = _core.Agent(self.name, self.trial)
        return self._core

    def observe(self, observed: Dict[str, Any]) -> None:
        """Watches the demonstrations of a new episode (a fresh Rust agent each time, made by
        the same spec: the paper's agent trains its letter models once, not per episode)."""
        self._agent().observe(_convert.observed_columns(observed))

    def act(self, observation: Dict[str, Any]) -> Any:
        """The action for this observation."""
        return self._agent().act(observation)

    def finish(self, reproduction: Dict[str, Any]) -> None:
        """Sees the reproduction at the end of the episode (the paper's agent computes J)."""
        self._agent().finish(_convert.reproduction_columns(reproduction))

    def report(self) -> Optional[Dict[str, Any]]:
        """What the agent discovered (``None`` before an episode)."""
        return json.loads(self._agent().report_json())

    def __repr__(self) -> str:
        trial = f", trial={self.trial}" if self.trial else ""
        return f"RustAgent({self.name!r}{trial})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, RustAgent) and (other.name, other.trial) == (self.name, self.trial)

    def __hash__(self) -> int:
        return hash((self.name, self.trial))


class PaperAgent(RustAgent):
    """The paper's agent (Billard et al., 2004), in Rust: strategy discovery by the metric's
    probabilities, the policies of levels 1-3, and the gesture HMMs of level 4.

    ``aligned=True`` reproduces letters from time-aligned models (the best found is the
    default of ``imitgym table1``: ``BEST_PAPER_AGENT``); ``intervals``/``symbols`` set the
    level-4 discretisation; ``ik="pinv"`` plans with the paper's pseudo-inverse instead of the
    Clarabel QP; ``trial`` (0, 1, ...) seeds the agent's own random choices as the harness
    does for that trial: stepping ``PaperAgent(trial=k)`` from
    ``env.reset(seed=imitgym.episode_seed(seed, k))`` gives trial ``k``'s result in
    ``benchmark(PaperAgent(), ..., seed=seed)``.
    """

    def __init__(
        self,
        aligned: bool = False,
        intervals: Optional[int] = None,
        symbols: Optional[int] = None,
        ik: str = "qp",
        trial: int = 0,
    ) -> None:
        if ik not in ("qp", "pinv"):
            raise OptionError(f"bad option `ik` = {ik!r}: 'qp' or 'pinv'")
        if (intervals is None) != (symbols is None):
            raise OptionError("give both `intervals` and `symbols`, or neither")
        name = "paper-aligned" if aligned else "paper"
        if intervals is not None:
            name += f"-n{int(intervals)}-m{int(symbols)}"  # type: ignore[arg-type]
        if ik == "pinv":
            name += "-pinv"
        super().__init__(name, trial)


def agent(name: str) -> RustAgent:
    """The Rust agent called ``name`` (checked when the benchmark starts)."""
    return RustAgent(name)


AgentLike = Any


def _named(agents: Any) -> List[Tuple[str, Any]]:
    """``[(name, agent)]`` from one agent, a list of agents, or a ``{name: agent}`` dict."""
    if isinstance(agents, Mapping):
        pairs = [(str(k), v) for k, v in agents.items()]
    elif isinstance(agents, (list, tuple)):
        pairs = [(_name_of(a), a) for a in agents]
    else:
        pairs = [(_name_of(agents), agents)]
    if not pairs:
        raise OptionError("bad option `agent` = []: at least one agent")
    names = [n for n, _ in pairs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise OptionError(f"two agents are called {dup}: pass a dict {{name: agent}}")
    for name, a in pairs:
        if isinstance(a, (RustAgent, str)):
            continue
        missing = [m for m in ("observe", "act", "report") if not callable(getattr(a, m, None))]
        if missing:
            raise OptionError(
                f"agent {name!r} has no {', '.join(missing)}: an agent is a RustAgent or an "
                "object with observe(observed), act(observation) and report()"
            )
    return pairs


def _name_of(a: Any) -> str:
    if isinstance(a, str):
        return a
    if isinstance(a, RustAgent):
        return a.name
    return str(getattr(a, "name", type(a).__name__))


def _payload(pairs: List[Tuple[str, Any]]) -> List[Tuple[str, Any]]:
    """What ``_core.benchmark`` takes: ``(name, None)`` for a Rust agent (by its own name),
    ``(name, object)`` for a Python one."""
    out = []
    for name, a in pairs:
        if isinstance(a, str):
            out.append((a, None))
        elif isinstance(a, RustAgent):
            out.append((a.name, None))
        else:
            out.append((name, a))
    return out


class Report(dict):  # type: ignore[type-arg]
    """The report of ``imitgym table1 --json``: ``seed``, ``trials``, ``tasks`` (per task, per
    agent: ``privileged``, ``reproduction_error_percent``, ``retrieval_error_percent``,
    ``success_rate``, ``episodes``), ``levels`` (Table 1 by level), ``confusion`` and
    ``paper`` (the paper's own Table 1)."""

    markdown: str

    def to_dataframe(self) -> Any:
        """One row per (task, agent, episode), with the summary columns; needs pandas."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Report.to_dataframe needs pandas: pip install pandas") from e
        rows = []
        for task, t in self["tasks"].items():
            for agent_name, s in t["agents"].items():
                for trial, ep in enumerate(s["episodes"]):
                    failure = ep.get("failure")
                    rows.append(
                        {
                            "task": task,
                            "level": ep["level"],
                            "agent": agent_name,
                            "privileged": s["privileged"],
                            "trial": self.get("first_trial", 0) + trial,
                            "seed": ep["seed"],
                            "error_percent": ep["error_percent"],
                            "success": ep["success"],
                            "retrieved": ep["retrieved"],
                            "true_strategy": ep["true_strategy"],
                            "reported_strategy": (ep.get("discovery") or {}).get("strategy"),
                            "steps": ep["steps"],
                            "diverged": ep["diverged"],
                            "failure": None if failure is None else failure["kind"],
                            "wall_time_s": ep["wall_time_s"],
                        }
                    )
        return pd.DataFrame(rows)


def _progress(total: int, enabled: bool) -> Any:
    if not enabled:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit="episode", desc="imitgym benchmark")


def _chunks(tasks: Sequence[str], trials: int, size: int) -> List[Tuple[str, int, int]]:
    """``(task, first_trial, trials)`` parts covering every task's trials once."""
    return [(t, k, min(size, trials - k)) for t in tasks for k in range(0, trials, size)]


def benchmark(
    agent: AgentLike,
    tasks: Union[str, Iterable[str], None] = None,
    trials: int = 10,
    seed: int = 0,
    *,
    workers: int = 0,
    layout: Optional[str] = None,
    backend: str = "local",
    progress: bool = True,
    ray_address: Optional[str] = None,
    chunk: Optional[int] = None,
    imitator: Optional[str] = None,
    hands: Optional[Sequence[str]] = None,
    hand_offsets: Optional[Sequence[Sequence[float]]] = None,
    package_paths: Optional[Sequence[str]] = None,
    base: Optional[Sequence[float]] = None,
    counterbalanced: bool = False,
    action_mode: Optional[str] = None,
) -> Report:
    """Runs ``agent`` (one agent, a list, or ``{name: agent}``) on ``trials`` seeded episodes of
    each of ``tasks`` (every built-in task by default) and returns the report of
    ``imitgym table1``.

    Trial ``k`` of every task has the seed ``imitgym.episode_seed(seed, k)``; every episode's
    result depends only on its task, seed and agent, so the report is the same for any
    ``workers``, ``backend`` and ``chunk``. ``backend="local"`` runs on ``workers`` threads (0:
    one per core); ``backend="ray"`` runs each part (a task's ``chunk`` trials) as a Ray task
    that makes its env by id in its own worker (``ray.init(address=ray_address)`` unless Ray
    is initialised already). Progress goes to a tqdm bar when tqdm is installed. Ctrl-C stops
    a local run after the episodes under way and raises ``KeyboardInterrupt``.

    Another robot than the DB humanoid reproduces with ``imitator`` (a URDF file) and its
    ``hands``, ``hand_offsets``, ``package_paths``, ``base`` and ``counterbalanced``, as for
    ``ImitgymEnv`` (the base
    by default where ``imitgym robot check`` puts it); the envs' ``action_mode`` is then
    ``hand_targets`` unless given (the paper's agent drives such a robot by its hands).
    """
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise OptionError(f"bad option `trials` = {trials!r}: at least 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
        raise OptionError(f"bad option `seed` = {seed!r}: an integer in 0..2**64")
    if backend not in ("local", "ray"):
        raise OptionError(f"bad option `backend` = {backend!r}: 'local' or 'ray'")
    task_list = list(ALL_TASKS) if tasks is None else [tasks] if isinstance(tasks, str) else list(tasks)
    pairs = _payload(_named(agent))
    robot = _robot(imitator, hands, hand_offsets, package_paths, base, counterbalanced, action_mode)
    t0 = time.monotonic()
    if backend == "ray":
        parts, used = _run_ray(
            pairs, task_list, trials, seed, layout, progress, ray_address, chunk or 1, robot
        )
    else:
        parts, used = _run_local(
            pairs, task_list, trials, seed, workers, layout, progress, chunk, robot
        )
    merged = parts[0] if len(parts) == 1 else _core.merge_reports(parts, used, time.monotonic() - t0)
    table, markdown = _core.table1(merged, [n for n, _ in pairs])
    report = Report(json.loads(table))
    report["wall_time_s"] = time.monotonic() - t0
    report.markdown = markdown
    return report


def _robot(
    imitator: Optional[str], hands: Any, hand_offsets: Any, package_paths: Any, base: Any,
    counterbalanced: bool, action_mode: Optional[str],
) -> Dict[str, Any]:
    """The imitator keywords of ``_core.benchmark``, as ``ImitgymEnv`` takes them."""
    return dict(
        imitator=None if imitator is None else os.fspath(imitator),
        hands=None if hands is None else [hands] if isinstance(hands, str) else list(hands),
        hand_offsets=None if hand_offsets is None else [list(o) for o in hand_offsets],
        package_paths=None if package_paths is None else [os.fspath(p) for p in package_paths],
        base=None if base is None else list(base),
        counterbalanced=bool(counterbalanced),
        action_mode=action_mode,
    )


def _run_local(
    pairs: List[Tuple[str, Any]], tasks: List[str], trials: int, seed: int, workers: int,
    layout: Optional[str], progress: bool, chunk: Optional[int], robot: Dict[str, Any],
) -> Tuple[List[str], int]:
    import os

    threads = workers or os.cpu_count() or 1
    bar = _progress(len(tasks) * trials, progress)
    if bar is None and chunk is None:
        # One run, with the Rust harness's own progress bar on stderr.
        return [
            _core.benchmark(pairs, tasks, trials, seed, 0, workers, layout, progress, **robot)
        ], threads
    size = chunk or max(1, 2 * threads)
    parts = []
    try:
        for task, first, n in _chunks(tasks, trials, size):
            parts.append(
                _core.benchmark(pairs, [task], n, seed, first, workers, layout, False, **robot)
            )
            if bar is not None:
                bar.update(n)
    finally:
        if bar is not None:
            bar.close()
    return parts, threads


def _run_ray(
    pairs: List[Tuple[str, Any]], tasks: List[str], trials: int, seed: int,
    layout: Optional[str], progress: bool, address: Optional[str], chunk: int,
    robot: Dict[str, Any],
) -> Tuple[List[str], int]:
    try:
        import ray
    except ImportError as e:
        raise ImportError("backend='ray' needs ray: pip install 'imitgym[ray]'") from e
    if not ray.is_initialized():
        ray.init(address=address)
    run = ray.remote(_ray_part)
    parts = _chunks(tasks, trials, chunk)
    futures = [run.remote(pairs, task, first, n, seed, layout, robot) for task, first, n in parts]
    bar = _progress(len(tasks) * trials, progress)
    index = {f: i for i, f in enumerate(futures)}
    results: List[Optional[str]] = [None] * len(futures)
    pending = list(futures)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for f in done:
                i = index[f]
                results[i] = ray.get(f)
                if bar is not None:
                    bar.update(parts[i][2])
    finally:
        if bar is not None:
            bar.close()
    cpus = int(ray.cluster_resources().get("CPU", 1))
    return [r for r in results if r is not None], cpus


def _ray_part(
    pairs: List[Tuple[str, Any]], task: str, first: int, n: int, seed: int, layout: Optional[str],
    robot: Dict[str, Any],
) -> str:
    """One part of a Ray benchmark, in a Ray worker: its own env, one thread."""
    from imitgym import _core as core

    return core.benchmark(pairs, [task], n, seed, first, 1, layout, False, **robot)


def discovery(
    strategy: Optional[str] = None, **invariant: Any
) -> Dict[str, Any]:
    """A report for ``report()``: ``discovery("s11", box="box_pink")``, ``discovery("s12",
    order=["box_blue", "box_green", "box_pink"])``, ``discovery("s21", direction=3)``,
    ``discovery("s31", hand="left")``, ``discovery("s32")``, ``discovery("s4", letter="A")``
    (boxes by name or index 0..3)."""
    if strategy is None:
        return {}
    inv = {"strategy": strategy, **invariant}
    return {"strategy": strategy, "invariant": inv}


__all__ = [
    "ALL_TASKS",
    "EVENT_DTYPE",
    "PaperAgent",
    "Report",
    "RustAgent",
    "agent",
    "benchmark",
    "discovery",
]

EVENT_DTYPE = _convert.EVENT_DTYPE
