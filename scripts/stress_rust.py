#!/usr/bin/env python3
"""Runs the Rust tests that use threads, child processes or signals REPEAT times each, one
test a process, in a random order (the seed is printed; --seed repeats an order), JOBS at a
time, and prints "N passed, N failed". Part of `make test-stress`.

The test binaries are the ones `make test` builds (the same cargo invocation and
environment, so nothing is rebuilt); each test runs as cargo runs it, from its package's
directory.

    scripts/stress_rust.py [--repeat 20] [--jobs 2] [--seed S] [--list]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

# The concurrency tests: (package, test target, name prefixes). Threads (writers racing one
# file, renderers kept per thread, rayon's pools performing demonstrations and reading the
# cache, the parallel E-step and the switches of its form, the vector env's workers, the
# harness's workers and its cancel), child processes and signals (interrupted writes,
# MuJoCo's log and fatal errors), and the counts a pool's scheduling could change.
CONCURRENCY_TESTS = [
    ("imitgym-tests", "integration", ["interrupted_writes::"]),
    ("imitgym-sim", "integration", [
        "render::render_rgb_repeats_frames_and_follows_size_scene_state_and_thread",
        "render::renderers_",
    ]),
    ("imitgym-sim", "mujoco_log", [""]),
    ("imitgym-sim", "imitgym_sim", ["atomic_file::"]),
    ("imitgym-env", "integration", [
        "parallel_demonstrations::", "cache::resets_from_the_cache_run_at_once",
        "demonstrator_profile::", "drift::", "env_api::vec_env",
    ]),
    ("imitgym-hmm", "integration", [
        "baum_welch::an_impossible_sequence_among_many_is_named",
        "baum_welch::portable_and_avx2_kernels_give_the_same_bits",
        "baum_welch::the_parallel_e_step_gives_the_sequential_bits",
    ]),
    ("imitgym-agents", "integration", ["harness::"]),
    ("imitgym-cli", "integration", ["cli::cache_build_info_clear", "cli::table1_pools"]),
]


def test_binaries(root: Path) -> dict[tuple[str, str], tuple[Path, Path]]:
    """(package, target) -> (executable, package directory), from cargo's build messages."""
    out = subprocess.run(
        ["cargo", "test", "--workspace", "--all-targets", "--no-run", "--message-format=json"],
        cwd=root, check=True, stdout=subprocess.PIPE, text=True).stdout
    found = {}
    for line in out.splitlines():
        msg = json.loads(line)
        if msg.get("reason") != "compiler-artifact" or not msg.get("executable"):
            continue
        if not msg["profile"]["test"]:
            continue
        manifest = Path(msg["manifest_path"]).parent
        found[(manifest_package(manifest), msg["target"]["name"])] = (
            Path(msg["executable"]), manifest)
    return found


def manifest_package(directory: Path) -> str:
    """The package name in `directory`/Cargo.toml."""
    for line in (directory / "Cargo.toml").read_text().splitlines():
        if line.startswith("name"):
            return line.split("=", 1)[1].strip().strip('"')
    raise SystemExit(f"no package name in {directory / 'Cargo.toml'}")


def listed(exe: Path, cwd: Path) -> list[str]:
    """The tests of `exe` that run without --ignored."""

    def names(*flags: str) -> list[str]:
        out = subprocess.run([exe, "--list", "--format", "terse", *flags], cwd=cwd,
                             check=True, stdout=subprocess.PIPE, text=True).stdout
        return [line[: -len(": test")] for line in out.splitlines() if line.endswith(": test")]

    ignored = set(names("--ignored"))
    return [t for t in names() if t not in ignored]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--list", action="store_true", help="print the tests and stop")
    args = ap.parse_args()
    root = Path(__file__).resolve().parent.parent
    binaries = test_binaries(root)
    tests = []
    for package, target, prefixes in CONCURRENCY_TESTS:
        if (package, target) not in binaries:
            raise SystemExit(f"no test binary {package} --test {target}: is the list stale?")
        exe, cwd = binaries[(package, target)]
        chosen = [t for t in listed(exe, cwd) if any(t.startswith(p) for p in prefixes)]
        if not chosen:
            raise SystemExit(f"{package} {target}: no test starts with {prefixes}")
        tests += [(package, target, exe, cwd, t) for t in chosen]
    if args.list:
        for package, target, _, _, name in tests:
            print(f"{package} {target} {name}")
        print(f"{len(tests)} tests")
        return 0
    seed = args.seed if args.seed is not None else random.SystemRandom().randrange(2**32)
    runs = [t for t in tests for _ in range(args.repeat)]
    random.Random(seed).shuffle(runs)
    print(f"stress: {len(tests)} tests x {args.repeat} = {len(runs)} runs, {args.jobs} at a "
          f"time, order seed {seed} (--seed {seed} repeats it)", flush=True)

    def run(job):
        package, target, exe, cwd, name = job
        env = dict(os.environ, CARGO_MANIFEST_DIR=str(cwd), RUST_BACKTRACE="1")
        p = subprocess.run([exe, "--exact", name, "--test-threads", "1", "-q"], cwd=cwd,
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        return job, p.returncode, p.stdout

    failed: dict[str, int] = {}
    passed = 0
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for k, (job, rc, output) in enumerate(pool.map(run, runs), 1):
            label = f"{job[0]} {job[1]} {job[4]}"
            if rc == 0:
                passed += 1
            else:
                failed[label] = failed.get(label, 0) + 1
                print(f"FAILED ({k}/{len(runs)}) {label}\n{output}", flush=True)
            if k % 50 == 0:
                print(f"  {k}/{len(runs)} runs, {sum(failed.values())} failed", flush=True)
    for label, n in sorted(failed.items()):
        print(f"  {label}: failed {n} of {args.repeat}")
    print(f"{passed} passed, {sum(failed.values())} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
