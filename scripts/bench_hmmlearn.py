#!/usr/bin/env python3
"""hmmlearn's timings for the cases of `imitgym bench hmm`, printed as one JSON object.

Usage:
    python3 scripts/bench_hmmlearn.py < cases.json    # the cases `imitgym bench hmm` sends
    python3 scripts/bench_hmmlearn.py --standalone    # same sizes, data drawn here

Input (stdin): {"cases": [case, ...]} where a case is
    {"name", "kind": "baum_welch", "start": {initial, transition, emission},
     "sequences": [[int]], "iterations": int, "samples": int, "inner": int}
or  {"name", "kind": "viterbi_and_score", "model": {...}, "sequence": [int],
     "samples": int, "inner": int}.
Each sample times `inner` calls; the reported time is the median sample divided by `inner`.
Baum-Welch runs exactly `iterations` re-estimations (tol = -inf) from the given start with
CategoricalHMM(implementation="scaling", init_params="") and hmmlearn's default priors (no
pseudo-counts), so that its final log-likelihood can be checked against imitgym-hmm's.
Nothing here changes thread settings (OPENBLAS_* etc.): hmmlearn runs as installed.
"""
import json
import statistics
import sys
import time
import warnings

import hmmlearn
import numpy as np
from hmmlearn.hmm import CategoricalHMM


def make(params, n_iter=1):
    start = np.asarray(params["initial"], dtype=float)
    trans = np.asarray(params["transition"], dtype=float)
    emit = np.asarray(params["emission"], dtype=float)
    h = CategoricalHMM(n_components=len(start), n_features=emit.shape[1], init_params="",
                       params="ste", n_iter=n_iter, tol=-np.inf, implementation="scaling")
    h.startprob_, h.transmat_, h.emissionprob_ = start, trans, emit
    return h


def timed(fn, samples, inner):
    times = []
    for _ in range(samples):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t0) / inner)
    return statistics.median(times), times


def baum_welch(case):
    x = np.concatenate(case["sequences"]).reshape(-1, 1)
    lengths = [len(s) for s in case["sequences"]]
    holder = {}

    def run():
        h = make(case["start"], case["iterations"])
        h.fit(x, lengths)
        holder["h"] = h

    median, times = timed(run, case["samples"], case["inner"])
    h = holder["h"]
    return {"median_s": median, "min_s": min(times), "samples": case["samples"],
            "inner": case["inner"], "iterations": int(h.monitor_.iter),
            "final_log_likelihood": float(h.score(x, lengths))}


def viterbi_and_score(case):
    h = make(case["model"])
    x = np.asarray(case["sequence"]).reshape(-1, 1)

    def run():
        h.decode(x, algorithm="viterbi")
        h.score(x)

    median, times = timed(run, case["samples"], case["inner"])
    log_p, path = h.decode(x, algorithm="viterbi")
    return {"median_s": median, "min_s": min(times), "samples": case["samples"],
            "inner": case["inner"], "viterbi_log_probability": float(log_p),
            "log_likelihood": float(h.score(x))}


def standalone_cases():
    rng = np.random.default_rng(7)

    def params(n, m):
        return {"initial": rng.dirichlet(np.ones(n)).tolist(),
                "transition": rng.dirichlet(np.ones(n), size=n).tolist(),
                "emission": rng.dirichlet(np.ones(m), size=n).tolist()}

    def seqs(k, t, m):
        return [rng.integers(0, m, size=t).tolist() for _ in range(k)]

    return [
        {"name": "paper_baum_welch", "kind": "baum_welch", "start": params(7, 5),
         "sequences": seqs(4, 7, 5), "iterations": 50, "samples": 15, "inner": 1},
        {"name": "paper_viterbi_and_score", "kind": "viterbi_and_score", "model": params(7, 5),
         "sequence": seqs(1, 7, 5)[0], "samples": 31, "inner": 20},
        {"name": "large_baum_welch", "kind": "baum_welch", "start": params(20, 16),
         "sequences": seqs(4, 1000, 16), "iterations": 20, "samples": 5, "inner": 1},
    ]


def main():
    if "--standalone" in sys.argv:
        cases = standalone_cases()
    else:
        cases = json.load(sys.stdin)["cases"]
    # hmmlearn warns about degenerate fits on the paper's tiny data; timings only here.
    warnings.simplefilter("ignore")
    import logging
    logging.getLogger("hmmlearn").setLevel(logging.ERROR)
    out = {"hmmlearn": hmmlearn.__version__, "numpy": np.__version__,
           "python": sys.version.split()[0], "cases": {}}
    for case in cases:
        run = {"baum_welch": baum_welch, "viterbi_and_score": viterbi_and_score}[case["kind"]]
        out["cases"][case["name"]] = run(case)
    json.dump(out, sys.stdout)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
