#!/usr/bin/env python3
"""Writes the generated files of the bad-input corpus (Python's standard library only).

    python3 tests/bad_inputs/generate.py [OUT_DIR]

OUT_DIR defaults to this directory. The MJCF, task and `.npz` cases are written here; the URDF
cases (urdf/) are hand-written. `tests/tests/bad_inputs.rs` checks that running this
reproduces the checked-in files byte for byte, so the corpus can be read here and changed
here. What each case must produce is in cases.toml.
"""

import io
import os
import struct
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
# Every zip entry gets this time stamp, so that the files do not change from run to run.
EPOCH = (2004, 1, 1, 0, 0, 0)


def npy(descr, shape, data=b"", extra=""):
    """An .npy (version 1.0) of `descr` and `shape` followed by `data` (not checked); `extra`
    is more of the header's dictionary, after the shape."""
    # numpy's spelling: (3,) for one dimension, (3, 2) for two.
    shape_text = "(" + ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"
    header = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_text}, {extra}}}"
    pad = 64 - (10 + len(header) + 1) % 64
    header = header + " " * (pad % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode() + data


def f8(values):
    return struct.pack(f"<{len(values)}d", *values)


def npz(entries, compress=False):
    """A .npz of (name, bytes) entries, names without `.npy`."""
    buf = io.BytesIO()
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with zipfile.ZipFile(buf, "w", method) as z:
        for name, data in entries:
            info = zipfile.ZipInfo(name + ".npy", date_time=EPOCH)
            info.compress_type = method
            z.writestr(info, data)
    return buf.getvalue()


def events(rows):
    """A demo{i}_events array: rows of 8 float64 (start, end, box, direction, hand, closer,
    dx, dy)."""
    flat = [v for r in rows for v in r]
    return npy("<f8", (len(rows), 8), f8(flat))


GOOD_ROW = [0.5, 1.5, 1.0, 3.0, 0.0, 1.0, 0.0, 0.1]


def discover_cases():
    good = npz([("demo0_events", events([GOOD_ROW]))])
    nan_row = list(GOOD_ROW)
    nan_row[2] = float("nan")
    bad_box = list(GOOD_ROW)
    bad_box[2] = 7.0
    backwards = list(GOOD_ROW)
    backwards[0], backwards[1] = 2.0, 1.0
    return {
        "empty.npz": b"",
        "not_a_zip.npz": b"demonstrations, honestly\n",
        "truncated.npz": good[: len(good) // 2],
        "no_arrays.npz": npz([]),
        "wrong_dtype.npz": npz([("demo0_events", npy("<i8", (1, 8), struct.pack("<8q", *range(8))))]),
        "wrong_columns.npz": npz([("demo0_events", npy("<f8", (1, 5), f8([0.0] * 5)))]),
        "one_dimensional.npz": npz([("demo0_events", npy("<f8", (8,), f8(GOOD_ROW)))]),
        "ragged.npz": npz([("demo0_events", npy("|O", (2,), b"\x80\x04N."))]),
        "nan.npz": npz([("demo0_events", events([nan_row]))]),
        "bad_box.npz": npz([("demo0_events", events([bad_box]))]),
        "ends_before_it_starts.npz": npz([("demo0_events", events([backwards]))]),
        # A header that claims a trillion elements over no data: read as-is, it would make the
        # reader allocate 8 TB and abort.
        "shape_bomb.npz": npz([("demo0_events", npy("<f8", (1000000, 1000000)))]),
        # A shape of nothing, then, repeated, a shape of petabytes: the reader keeps the last.
        "repeated_shape.npz": npz(
            [("demo0_events", npy("<f8", (0, 8), extra="'shape': (100000000000000, 8), "))]
        ),
        # 300 MB of zeros deflated to a few hundred kB.
        "zip_bomb.npz": npz(
            [("demo0_events", npy("<f8", (4915200, 8), bytes(4915200 * 8 * 8)))], compress=True
        ),
    }


def gesture_cases():
    t = f8([0.0, 0.01, 0.02])
    x = f8([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    ex = npy("<f8", (3, 2), x)
    tt = npy("<f8", (3,), t)
    return {
        "empty.npz": b"",
        "not_a_zip.npz": b"gestures, honestly\n",
        "truncated.npz": npz([("A/0", ex), ("A/0/t", tt)])[:100],
        "no_examples.npz": npz([]),
        "bad_key.npz": npz([("letter A", ex), ("letter A/t", tt)]),
        "no_time_stamps.npz": npz([("A/0", ex)]),
        "time_without_example.npz": npz([("A/0", ex), ("A/0/t", tt), ("B/3/t", tt)]),
        "wrong_dtype.npz": npz([("A/0", npy("<f4", (3, 2), struct.pack("<6f", *[0.1] * 6))), ("A/0/t", tt)]),
        "time_two_dimensional.npz": npz([("A/0", ex), ("A/0/t", npy("<f8", (3, 1), t))]),
        "length_mismatch.npz": npz([("A/0", ex), ("A/0/t", npy("<f8", (2,), f8([0.0, 0.01])))]),
        "one_sample.npz": npz([("A/0", npy("<f8", (1, 2), f8([0.1, 0.2]))), ("A/0/t", npy("<f8", (1,), f8([0.0])))]),
        "nan.npz": npz([("A/0", npy("<f8", (3, 2), f8([0.1, float("nan"), 0.3, 0.4, 0.5, 0.6]))), ("A/0/t", tt)]),
        "time_goes_back.npz": npz([("A/0", ex), ("A/0/t", npy("<f8", (3,), f8([0.0, 0.02, 0.01])))]),
        "channels_differ.npz": npz(
            [("A/0", ex), ("A/0/t", tt), ("A/1", npy("<f8", (3, 3), f8([0.1] * 9))), ("A/1/t", tt)]
        ),
        "ragged.npz": npz([("A/0", npy("|O", (2,), b"\x80\x04N.")), ("A/0/t", tt)]),
        "time_in_nanoseconds.npz": npz([("A/0", ex), ("A/0/t", npy("<f8", (3,), f8([0.0, 1e7, 2e7])))]),
        "same_example_twice.npz": npz([("A/1", ex), ("A/1/t", tt), ("A/01", ex), ("A/01/t", tt)]),
        "shape_bomb.npz": npz([("A/0", npy("<f8", (1000000, 1000000))), ("A/0/t", tt)]),
    }


TASK_HEAD = 'id = "bad"\nstrategy = "s11"\nlevel = 1\ndescription = "a bad task"\n'


def task_cases():
    return {
        "empty.toml": "",
        "not_toml.toml": "this is [not toml\n",
        "wrong_type.toml": TASK_HEAD + 'horizon_s = "long"\n',
        "unknown_key.toml": TASK_HEAD + "horizon_s = 5.0\ncolour = 3\n",
        "missing_horizon.toml": TASK_HEAD,
        "nan_horizon.toml": TASK_HEAD + "horizon_s = nan\n",
        "inf_horizon.toml": TASK_HEAD + "horizon_s = inf\n",
        "negative_horizon.toml": TASK_HEAD + "horizon_s = -1.0\n",
        "absurd_horizon.toml": TASK_HEAD + "horizon_s = 1e9\n",
        "tiny_horizon.toml": TASK_HEAD + "horizon_s = 1e-9\n",
        "zero_demonstrations.toml": TASK_HEAD + "demonstrations = 0\nhorizon_s = 5.0\n",
        "negative_demonstrations.toml": TASK_HEAD + "demonstrations = -5\nhorizon_s = 5.0\n",
        "level_mismatch.toml": TASK_HEAD.replace("level = 1", "level = 3") + "horizon_s = 5.0\n",
        "unknown_strategy.toml": TASK_HEAD.replace('"s11"', '"s99"') + "horizon_s = 5.0\n",
        "nan_jitter.toml": TASK_HEAD + "horizon_s = 5.0\n[layout]\njitter_m = nan\n",
        "unknown_layout.toml": TASK_HEAD + 'horizon_s = 5.0\n[layout]\nreproduction = "upside-down"\n',
    }


def mjcf_cases():
    with open(os.path.join(ROOT, "mjcf", "scene.xml")) as f:
        scene = f.read()
    # From tests/bad_inputs/mjcf/, the robot is three directories up.
    scene = scene.replace('<include file="db_humanoid.xml"/>', '<include file="../../../mjcf/db_humanoid.xml"/>')

    def without(text, start, end):
        i = text.index(start)
        j = text.index(end, i) + len(end)
        return text[:i] + text[j:]

    no_table = without(scene, '    <body name="table"', "    </body>\n")
    no_box = without(scene, '    <body name="box_blue"', "    </body>\n")
    no_robot = scene.replace('  <include file="../../../mjcf/db_humanoid.xml"/>\n', "")
    depth = 10000
    deep = (
        '<mujoco model="deep">\n  <worldbody>\n'
        + '<body name="b">' * 1
        + "".join(f'<body name="b{i}">' for i in range(depth))
        + "</body>" * (depth + 1)
        + "\n  </worldbody>\n</mujoco>\n"
    )
    return {
        "empty.xml": "",
        "not_xml.xml": "a scene, in prose\n",
        "truncated.xml": scene[: len(scene) // 2],
        "unknown_element.xml": '<mujoco model="odd">\n  <worldbody>\n    <teapot size="1"/>\n  </worldbody>\n</mujoco>\n',
        "no_robot.xml": no_robot,
        "no_table.xml": no_table,
        "missing_box.xml": no_box,
        "deep_nesting.xml": deep,
        "missing_include.xml": scene.replace("../../../mjcf/db_humanoid.xml", "no_such_robot.xml"),
    }


def write(out, sub, name, data):
    d = os.path.join(out, sub)
    os.makedirs(d, exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(d, name), mode) as f:
        f.write(data)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else HERE
    for sub, cases in [
        ("mjcf", mjcf_cases()),
        ("task", task_cases()),
        ("npz_discover", discover_cases()),
        ("npz_gestures", gesture_cases()),
    ]:
        for name, data in cases.items():
            write(out, sub, name, data)


if __name__ == "__main__":
    main()
