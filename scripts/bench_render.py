#!/usr/bin/env python3
"""MuJoCo's own Python ``Renderer`` on the scene `imitgym bench step` renders, timed the same
way, printed as one JSON object.

Usage:
    python3 scripts/bench_render.py < spec.json    # the spec `imitgym bench step` sends

Input (stdin): {"files": [[name, text], ...], "scene": "scene.xml", "qpos": [float],
"width": int, "height": int, "camera": str, "frames": int, "rounds": int}. The files are
written to a temporary directory and the scene compiled from there; ``qpos`` is set and
``mj_forward`` run, so that both sides draw the same state. Each round renders ``frames``
frames (``update_scene`` then ``render``, which returns a new (H, W, 3) uint8 array, rows top
to bottom: what imitgym's ``Renderer::render`` returns too) after one warm-up frame; the
output has the frames per second of each round. ``MUJOCO_GL`` defaults to ``osmesa``, the
backend imitgym renders with here.
"""
import json
import os
import sys
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "osmesa")

import mujoco  # noqa: E402  (MUJOCO_GL must be set first)
import numpy as np  # noqa: E402


def main() -> None:
    spec = json.load(sys.stdin)
    with tempfile.TemporaryDirectory() as d:
        for name, text in spec["files"]:
            with open(os.path.join(d, name), "w") as f:
                f.write(text)
        model = mujoco.MjModel.from_xml_path(os.path.join(d, spec["scene"]))
    data = mujoco.MjData(model)
    data.qpos[:] = np.asarray(spec["qpos"], dtype=float)
    mujoco.mj_forward(model, data)
    renderer = mujoco.Renderer(model, height=spec["height"], width=spec["width"])
    camera = spec["camera"]
    renderer.update_scene(data, camera=camera)
    frame = renderer.render()  # warm-up: context, shaders, textures
    fps = []
    for _ in range(spec["rounds"]):
        t = time.perf_counter()
        for _ in range(spec["frames"]):
            renderer.update_scene(data, camera=camera)
            frame = renderer.render()
        fps.append(spec["frames"] / (time.perf_counter() - t))
    renderer.close()
    json.dump(
        {
            "fps": fps,
            "shape": list(frame.shape),
            "mean_pixel": float(frame.mean()),
            "mujoco": mujoco.__version__,
            "mujoco_gl": os.environ["MUJOCO_GL"],
            "python": sys.version.split()[0],
        },
        sys.stdout,
    )


if __name__ == "__main__":
    main()
