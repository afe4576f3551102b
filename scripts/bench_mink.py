#!/usr/bin/env python3
"""mink's timings for one differential-IK tick on the 7-DOF arm of `imitgym bench ik`, as JSON.

Usage:
    python3 scripts/bench_mink.py < spec.json    # the chain and ticks `imitgym bench ik` sends
    python3 scripts/bench_mink.py --standalone   # the DB right arm and ticks drawn here

Needs `pip install mink` (it pulls mujoco and qpsolvers; `pip install clarabel` adds the
solver imitgym-ik uses). The arm is built as an MJCF string from the chain description:
one body per revolute joint (joint at the body origin, body offset from its parent's origin,
no fixed rotations, as in imitgym-ik's SerialChain), the hand site on the last body.

The problem is the one imitgym-ik's QpIk solves (same weights, gains, margins, limits):
  - hand position task: mink has no world-frame point task (FrameTask's error is an SE(3) body
    twist whose translation rows carry a rotation coupling), so `PointTask` below is a mink
    `Task` subclass with error p - p* and Jacobian jacp from mj_jacSite, weight/gain/LM as given;
  - mink.PostureTask (cost = posture weight) toward the rest posture;
  - mink.DampingTask (cost = damping weight);
  - mink.ConfigurationLimit (gain, min_distance_from_limits = margin);
  - mink.VelocityLimit (max speed on every joint);
  - `TableLimit`: a mink `Limit` subclass, -jacp_z dq <= gain (z - table - margin).
A tick is configuration.update(q) + set the target + mink.solve_ik(...), timed with
time.perf_counter per tick. The same ticks are also timed with mink's own FrameTask
(orientation cost 0) for reference. Step vectors of the first ticks are returned so the caller
can check that both sides solve the same QP.

Input (stdin): {"chain": {"base": [3], "joints": [{"name", "parent": int|null, "offset": [3],
"axis": [3], "lower", "upper"}], "site": {"name", "joint", "offset": [3]}},
"problem": {"position_weight", "position_gain", "position_lm_damping", "posture_weight",
"posture_gain", "rest": [n], "damping_weight", "joint_limit_margin", "joint_limit_gain",
"max_velocity", "table_height", "table_margin", "half_space_gain"}, "dt",
"ticks": [{"q": [n], "target": [3]}], "solvers": [str], "repeats": int, "agreement_ticks": int}
"""
import json
import platform
import statistics
import sys
import time

import mink
import mujoco
import numpy as np
import qpsolvers


def mjcf(chain):
    joints = chain["joints"]
    children = {}
    for i, j in enumerate(joints):
        children.setdefault(j["parent"], []).append(i)
    site = chain["site"]
    fmt = lambda v: " ".join(repr(float(x)) for x in v)

    def body(i):
        j = joints[i]
        pos = np.asarray(j["offset"], float)
        if j["parent"] is None:
            pos = pos + np.asarray(chain["base"], float)
        out = [f'<body name="b{i}" pos="{fmt(pos)}">',
               '<inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>',
               f'<joint name="{j["name"]}" type="hinge" axis="{fmt(j["axis"])}" '
               f'range="{j["lower"]!r} {j["upper"]!r}" limited="true"/>']
        if site["joint"] == i:
            out.append(f'<site name="{site["name"]}" pos="{fmt(site["offset"])}"/>')
        out += [body(c) for c in children.get(i, [])]
        out.append("</body>")
        return "\n".join(out)

    roots = "\n".join(body(i) for i in children.get(None, []))
    return (f'<mujoco model="chain"><compiler angle="radian"/>'
            f"<worldbody>{roots}</worldbody></mujoco>")


class PointTask(mink.Task):
    """World-frame position of a site: error p - p*, Jacobian jacp (mj_jacSite)."""

    def __init__(self, model, site, weight, gain, lm_damping):
        super().__init__(cost=np.full(3, weight), gain=gain, lm_damping=lm_damping)
        self.model, self.site = model, model.site(site).id
        self.target = np.zeros(3)
        self.jacp = np.zeros((3, model.nv))

    def compute_error(self, configuration):
        return configuration.data.site_xpos[self.site] - self.target

    def compute_jacobian(self, configuration):
        mujoco.mj_jacSite(self.model, configuration.data, self.jacp, None, self.site)
        return self.jacp

    def compute_qp_residual(self, configuration):
        return self._weighted_residual(self.compute_error(configuration),
                                       self.compute_jacobian(configuration))


class TableLimit(mink.Limit):
    """Keep a site above z = height + margin, linearised: -jacp_z dq <= gain (z - height - margin)."""

    def __init__(self, model, site, height, margin, gain):
        self.model, self.site = model, model.site(site).id
        self.height, self.margin, self.gain = height, margin, gain
        self.jacp = np.zeros((3, model.nv))

    def compute_qp_inequalities(self, configuration, dt):
        mujoco.mj_jacSite(self.model, configuration.data, self.jacp, None, self.site)
        z = configuration.data.site_xpos[self.site][2]
        return mink.Constraint(G=-self.jacp[2:3].copy(),
                               h=np.array([self.gain * (z - self.height - self.margin)]))


def run(spec):
    chain, p = spec["chain"], spec["problem"]
    model = mujoco.MjModel.from_xml_string(mjcf(chain))
    names = [j["name"] for j in chain["joints"]]
    for i, name in enumerate(names):
        assert model.joint(name).qposadr[0] == i, "joint order differs from the chain's"
    configuration = mink.Configuration(model)
    site = chain["site"]["name"]
    point = PointTask(model, site, p["position_weight"], p["position_gain"],
                      p["position_lm_damping"])
    frame = mink.FrameTask(site, "site", position_cost=p["position_weight"],
                           orientation_cost=0.0, gain=p["position_gain"],
                           lm_damping=p["position_lm_damping"])
    posture = mink.PostureTask(model, cost=p["posture_weight"], gain=p["posture_gain"])
    posture.set_target(np.asarray(p["rest"], float))
    damping = mink.DampingTask(model, cost=p["damping_weight"])
    limits = [
        mink.ConfigurationLimit(model, gain=p["joint_limit_gain"],
                                min_distance_from_limits=p["joint_limit_margin"]),
        mink.VelocityLimit(model, {n: p["max_velocity"] for n in names}),
        TableLimit(model, site, p["table_height"], p["table_margin"], p["half_space_gain"]),
    ]
    dt = spec["dt"]
    ticks = [(np.asarray(t["q"], float), np.asarray(t["target"], float)) for t in spec["ticks"]]

    def tick(q, target, solver, use_frame):
        configuration.update(q)
        if use_frame:
            pose = configuration.get_transform_frame_to_world(site, "site")
            frame.set_target(mink.SE3.from_rotation_and_translation(pose.rotation(), target))
            tasks = [frame, posture, damping]
        else:
            point.target = target
            tasks = [point, posture, damping]
        return mink.solve_ik(configuration, tasks, dt, solver, damping=1e-12,
                             limits=limits) * dt

    results = {}
    for solver in spec["solvers"]:
        if solver not in qpsolvers.available_solvers:
            results[solver] = {"error": f"qpsolvers has no {solver!r} "
                                        f"(available: {qpsolvers.available_solvers})"}
            continue
        entry = {}
        for name, use_frame in (("point_task", False), ("frame_task", True)):
            for q, target in ticks[:20]:  # warm-up
                tick(q, target, solver, use_frame)
            times = []
            for _ in range(spec["repeats"]):
                for q, target in ticks:
                    t0 = time.perf_counter()
                    tick(q, target, solver, use_frame)
                    times.append(time.perf_counter() - t0)
            times.sort()
            entry[name] = {
                "median_us": 1e6 * statistics.median(times),
                "p99_us": 1e6 * times[min(len(times) - 1, int(0.99 * len(times)))],
                "min_us": 1e6 * times[0],
                "ticks_timed": len(times),
            }
        entry["dq"] = [tick(q, target, solver, False).tolist()
                       for q, target in ticks[:spec["agreement_ticks"]]]
        results[solver] = entry
    return {
        "mink": getattr(mink, "__version__", None) or _version("mink"),
        "mujoco": mujoco.__version__,
        "qpsolvers": qpsolvers.__version__,
        "python": platform.python_version(),
        "solvers": results,
    }


def _version(package):
    try:
        from importlib.metadata import version
        return version(package)
    except Exception:  # noqa: BLE001 - a version string is informative only
        return None


def standalone_spec():
    """The DB right arm (imitgym_ik::db::DbChain::RightArm) and ticks drawn here."""
    s = 0.2768 / np.sqrt(2.0)
    limits = [(-0.35, 1.75), (-1.75, 0.0), (-0.79, 0.79), (0.0, 2.09), (-0.79, 0.79),
              (-0.39, 0.39), (-0.78, 0.78)]
    axes = [(0, -1, 0), (1, 0, 0), (0, 0, 1), (0, -1, 0), (0, 0, 1), (0, 1, 0), (1, 0, 0)]
    offsets = [(0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, -0.2577), (0, 0, -0.2408), (0, 0, 0),
               (0, 0, 0)]
    names = ["SFE", "SAA", "HR", "EB", "WR", "WFE", "WAA"]
    joints = [{"name": f"R_{n}", "parent": None if i == 0 else i - 1, "offset": offsets[i],
               "axis": axes[i], "lower": limits[i][0], "upper": limits[i][1]}
              for i, n in enumerate(names)]
    chain = {"base": (0.0, -s, 0.95 + 0.1761 + s), "joints": joints,
             "site": {"name": "R_HAND", "joint": 6, "offset": (0, 0, -0.136)}}
    # Configurations with the hand 5 cm or more above the table's margin, targets 5 cm away.
    model = mujoco.MjModel.from_xml_string(mjcf(chain))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(2004)
    lo, hi = np.array(limits).T
    ticks = []
    while len(ticks) < 300:
        data.qpos[:] = lo + 0.01 + (hi - lo - 0.02) * rng.random(7)
        mujoco.mj_kinematics(model, data)
        hand = data.site_xpos[0].copy()
        if hand[2] >= 0.8 + 0.02 + 0.05:
            ticks.append({"q": data.qpos.tolist(),
                          "target": (hand + rng.uniform(-0.05, 0.05, 3)).tolist()})
    problem = {"position_weight": 1.0, "position_gain": 1.0, "position_lm_damping": 0.1,
               "posture_weight": 1e-3, "posture_gain": 1.0,
               "rest": [0.5, -0.3, 0.0, 1.4, 0.0, 0.0, 0.0], "damping_weight": 1e-2,
               "joint_limit_margin": 0.01, "joint_limit_gain": 0.95, "max_velocity": 4.0,
               "table_height": 0.8, "table_margin": 0.02, "half_space_gain": 0.85}
    return {"chain": chain, "problem": problem, "dt": 0.01, "ticks": ticks,
            "solvers": ["daqp", "clarabel"], "repeats": 3, "agreement_ticks": 0}


if __name__ == "__main__":
    spec = standalone_spec() if "--standalone" in sys.argv else json.load(sys.stdin)
    json.dump(run(spec), sys.stdout)
    sys.stdout.write("\n")
