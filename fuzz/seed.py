#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets (Python's standard library only):

    python3 fuzz/seed.py

corpus/<target>/ gets the project's own good inputs (the task files of envs/, the DB humanoid's
URDF and the test robots, a small valid `.npz` of each kind) and the bad-input corpus of
tests/bad_inputs/ (without its 300 MB zip bomb, which the bad-input tests cover). libFuzzer
starts from these and keeps what it finds in a working directory, so the checked-in seeds only
change when this script runs.
"""

import glob
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tests", "bad_inputs"))
import generate  # noqa: E402  (the bad-input corpus' .npy/.npz writers)


def copy(target, pattern, skip=()):
    out = os.path.join(HERE, "corpus", target)
    os.makedirs(out, exist_ok=True)
    for path in sorted(glob.glob(os.path.join(ROOT, pattern))):
        if os.path.basename(path) in skip:
            continue
        prefix = os.path.basename(os.path.dirname(path))
        shutil.copyfile(path, os.path.join(out, f"{prefix}-{os.path.basename(path)}"))


def write(target, name, data):
    out = os.path.join(HERE, "corpus", target)
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, name), "wb") as f:
        f.write(data)


def main():
    shutil.rmtree(os.path.join(HERE, "corpus"), ignore_errors=True)
    copy("task_spec", "envs/*.toml")
    copy("task_spec", "tests/bad_inputs/task/*.toml")
    copy("urdf", "mjcf/db_humanoid.urdf")
    copy("urdf", "tests/fixtures/robots/*.urdf")
    copy("urdf", "tests/bad_inputs/urdf/*.urdf")
    copy("npz_discover", "tests/bad_inputs/npz_discover/*.npz", skip=("zip_bomb.npz",))
    copy("npz_gestures", "tests/bad_inputs/npz_gestures/*.npz")
    g = generate
    rows = [g.GOOD_ROW, [2.0, 3.0, 2.0, 1.0, 1.0, 0.0, 0.1, 0.0]]
    write("npz_discover", "good.npz", g.npz([(f"demo{i}_events", g.events(rows)) for i in range(5)]))
    t = g.npy("<f8", (3,), g.f8([0.0, 0.01, 0.02]))
    ex = g.npy("<f8", (3, 2), g.f8([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]))
    write("npz_gestures", "good.npz", g.npz([("A/0", ex), ("A/0/t", t), ("B/0", ex), ("B/0/t", t)]))


if __name__ == "__main__":
    main()
