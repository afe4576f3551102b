#!/usr/bin/env python3
"""Writes mjcf/db_humanoid.xml, the DB humanoid, from the numbers in mjcf/README.md.

The robot is written by a script so that the two arms and the two legs are exact mirror images
and every number lives in one place. Edit this file, then run

    python3 mjcf/generate_db_humanoid.py

and commit both files; `crates/sim/tests/model.rs` checks the result (joint names, ranges,
masses, actuators). Only the Python standard library is used.
"""

from __future__ import annotations

import math
import os
import sys

# ---- Proportions (m), from the SL model of DB's successor CB (DESIGN.md) -------------------
PELVIS_HEIGHT = 0.95  # assumption: pelvis origin above the floor; the feet then hang just clear
PELVIS_TO_THORAX = 0.1761
THORAX_TO_NECK = 0.3068
SHOULDER_X = 0.2768  # along the 45-degree shoulder axis
SHOULDER_Y = 0.024
SHOULDER_LATERAL = SHOULDER_X * math.cos(math.radians(45.0))  # 0.1957: joints ~0.39 m apart
UPPER_ARM = 0.2577
FOREARM = 0.2408
HAND = 0.136  # palm plate, no fingers
HEAD = 0.1356  # neck to eye height
TOP_OF_HEAD = 0.28
EYE_X = 0.0366  # lateral offset of each eye (assumption: SL's x is lateral)
EYE_Y = 0.0674  # forward offset of the eyes
EYE = 0.03  # eye diameter
HIP_X = 0.0889  # lateral
HIP_Y = 0.04  # downward
UPPER_LEG = 0.3817
LOWER_LEG = 0.3810
FOOT = 0.22

# ---- Link masses (kg) ----------------------------------------------------------------------
ARM_MASSES = {  # SL link masses, SFE..WAA
    "SFE": 1.717, "SAA": 0.287, "HR": 3.079, "EB": 0.346, "WR": 1.058, "WFE": 0.057, "WAA": 0.273,
}
# Assumptions, scaled so that the robot totals about 80 kg (DESIGN.md):
PELVIS_MASS = 11.0
THORAX_MASS = 25.5
HEAD_MASS = 4.5
EYE_MASS = 0.02
THIGH_MASS = 8.0
SHANK_MASS = 3.5
FOOT_MASS = 1.2

# ---- Joint ranges (rad) --------------------------------------------------------------------
RANGES = {
    "SFE": (-0.35, 1.75), "SAA": (-1.75, 0.0), "HR": (-0.79, 0.79), "EB": (0.0, 2.09),
    "WR": (-0.79, 0.79), "WFE": (-0.39, 0.39), "WAA": (-0.78, 0.78),
    "B_TR": (-0.31, 0.31), "B_TAA": (-0.48, 0.48), "B_TFE": (-0.17, 0.61),
    "B_HN": (-0.44, 0.44), "B_HT": (-0.22, 0.22), "B_HR": (-0.79, 0.79),
    "EP": (-0.65, 0.65), "ET": (-0.65, 0.65),
    "HFE": (-0.52, 1.57), "KFE": (0.0, 2.09),
    "AFE": (-0.87, 0.35),  # assumption: human ankle, 50 deg plantar- to 20 deg dorsiflexion
}

# Assumption: where SAA = 0 puts the arm. With SAA = 0 hanging straight down, the published
# range (-1.75..0) allows abduction only, and neither hand could cross the body's midline:
# the left hand could never push a box on the right, which the paper's tasks require ("use the
# left hand only" moves all three boxes). We read the 45-degree shoulder mounting of the SL
# model as shifting the zero: at SAA = 0 the upper arm is adducted by this angle, so the range
# spans 1.15 rad of abduction to 0.6 rad of adduction. The arm hangs straight at SAA = -0.6
# (the joint's `ref`). Measured by crates/sim/tests/reach.rs (both hands reach every box).
SAA_ZERO_ADDUCTION = 0.6

# ---- Torque limits (N m, assumed units) ----------------------------------------------------
TORQUE = {"arm": 100.0, "trunk": 500.0, "hip": 300.0, "leg": 100.0, "neck": 100.0, "eye": 5.0}

# ---- Joint damping (N m s/rad) and armature (kg m^2): assumptions for a stable 2 ms step ----
# Armature stands for the reflected inertia of DB's hydraulic actuators; it also keeps the
# tiny eye bodies well conditioned. Damping is a little viscous friction. Both are compensated
# by the computed-torque tracker, which reads them from the model.
DYNAMICS = {
    "arm": (1.0, 0.05), "trunk": (5.0, 0.5), "hip": (3.0, 0.2), "leg": (2.0, 0.1),
    "neck": (1.0, 0.05), "eye": (0.01, 0.002),
}

out = []


def emit(line: str, depth: int) -> None:
    out.append("  " * depth + line)


def v(*xs: float) -> str:
    return " ".join(f"{x:.6g}" for x in xs)


def joint(name: str, axis: tuple[float, float, float], rng: str, cls: str, depth: int,
          ref: float = 0.0) -> None:
    lo, hi = RANGES[rng]
    ref_attr = f' ref="{v(ref)}"' if ref else ""
    emit(f'<joint name="{name}" class="{cls}"{ref_attr} axis="{v(*axis)}" range="{v(lo, hi)}"/>',
         depth)


def arm(side: str, s: int, depth: int) -> None:
    """One arm. s = -1 for the right arm (y < 0), +1 for the left."""
    p = side.upper()
    y = s * SHOULDER_LATERAL
    z = THORAX_TO_NECK - SHOULDER_Y
    emit(f'<site name="{side}_shoulder" class="marker" pos="{v(0, y, z)}"/>', depth)
    # SFE: flexion raises the arm forward (axis -y for both arms).
    emit(f'<body name="{side}_shoulder_fe" pos="{v(0, y, z)}">', depth)
    emit(f'<inertial pos="0 0 0" mass="{ARM_MASSES["SFE"]}" diaginertia="{v(*[2.5e-3] * 3)}"/>', depth + 1)
    joint(f"{p}_SFE", (0, -1, 0), "SFE", "arm", depth + 1)
    emit('<geom class="visual" type="sphere" size="0.055"/>', depth + 1)
    # SAA: negative angles abduct the arm away from the body (mirrored axis).
    emit(f'<body name="{side}_shoulder_aa">', depth + 1)
    emit(f'<inertial pos="0 0 0" mass="{ARM_MASSES["SAA"]}" diaginertia="{v(*[4e-4] * 3)}"/>', depth + 2)
    joint(f"{p}_SAA", (-s, 0, 0), "SAA", "arm", depth + 2, ref=-SAA_ZERO_ADDUCTION)
    # HR: rotation about the upper arm.
    emit(f'<body name="{side}_upper_arm">', depth + 2)
    joint(f"{p}_HR", (0, 0, -s), "HR", "arm", depth + 3)
    emit(f'<geom class="visual" type="capsule" fromto="{v(0, 0, -0.03, 0, 0, -UPPER_ARM + 0.03)}" '
         f'size="0.045" mass="{ARM_MASSES["HR"]}"/>', depth + 3)
    # EB: elbow flexion brings the forearm forward and up.
    emit(f'<body name="{side}_elbow" pos="{v(0, 0, -UPPER_ARM)}">', depth + 3)
    joint(f"{p}_EB", (0, -1, 0), "EB", "arm", depth + 4)
    emit(f'<geom class="visual" type="sphere" size="0.042" mass="{ARM_MASSES["EB"]}"/>', depth + 4)
    # WR: rotation about the forearm.
    emit(f'<body name="{side}_forearm">', depth + 4)
    joint(f"{p}_WR", (0, 0, -s), "WR", "arm", depth + 5)
    emit(f'<geom class="contact" type="capsule" fromto="{v(0, 0, -0.04, 0, 0, -FOREARM + 0.02)}" '
         f'size="0.035" mass="{ARM_MASSES["WR"]}"/>', depth + 5)
    # WFE and WAA: wrist flexion and abduction.
    emit(f'<body name="{side}_wrist" pos="{v(0, 0, -FOREARM)}">', depth + 5)
    emit(f'<inertial pos="0 0 0" mass="{ARM_MASSES["WFE"]}" diaginertia="{v(*[2e-5] * 3)}"/>', depth + 6)
    joint(f"{p}_WFE", (0, -1, 0), "WFE", "arm", depth + 6)
    emit(f'<body name="{side}_hand">', depth + 6)
    joint(f"{p}_WAA", (-s, 0, 0), "WAA", "arm", depth + 7)
    # The end effector is a flat plate; its palm faces the body's midline in the zero posture.
    emit(f'<geom name="{side}_palm" class="contact" type="box" pos="{v(0, 0, -HAND / 2)}" '
         f'size="{v(0.035, 0.008, HAND / 2)}" mass="{ARM_MASSES["WAA"]}"/>', depth + 7)
    emit(f'<site name="{side}_hand" class="marker" pos="{v(0, 0, -HAND)}"/>', depth + 7)
    for d in range(depth + 6, depth - 1, -1):
        emit("</body>", d)


def leg(side: str, s: int, depth: int) -> None:
    p = side.upper()
    emit(f'<body name="{side}_thigh" pos="{v(0, s * HIP_X, -HIP_Y)}">', depth)
    joint(f"{p}_HFE", (0, -1, 0), "HFE", "hip", depth + 1)
    emit(f'<geom class="visual" type="capsule" fromto="{v(0, 0, -0.02, 0, 0, -UPPER_LEG + 0.03)}" '
         f'size="0.07" mass="{THIGH_MASS}"/>', depth + 1)
    emit(f'<body name="{side}_shank" pos="{v(0, 0, -UPPER_LEG)}">', depth + 1)
    joint(f"{p}_KFE", (0, 1, 0), "KFE", "leg", depth + 2)
    emit(f'<geom class="visual" type="capsule" fromto="{v(0, 0, -0.02, 0, 0, -LOWER_LEG + 0.03)}" '
         f'size="0.05" mass="{SHANK_MASS}"/>', depth + 2)
    emit(f'<body name="{side}_foot" pos="{v(0, 0, -LOWER_LEG)}">', depth + 2)
    joint(f"{p}_AFE", (0, -1, 0), "AFE", "leg", depth + 3)
    emit(f'<geom class="visual" type="box" pos="{v(FOOT / 2 - 0.05, 0, -0.04)}" '
         f'size="{v(FOOT / 2, 0.045, 0.03)}" mass="{FOOT_MASS}"/>', depth + 3)
    emit("</body>", depth + 2)
    emit("</body>", depth + 1)
    emit("</body>", depth)


def eye(side: str, s: int, depth: int) -> None:
    p = side.upper()
    emit(f'<body name="{side}_eye" pos="{v(EYE_Y, s * EYE_X, HEAD)}">', depth)
    joint(f"{p}_EP", (0, 0, 1), "EP", "eye", depth + 1)
    joint(f"{p}_ET", (0, -1, 0), "ET", "eye", depth + 1)
    emit(f'<geom class="eye" type="sphere" size="{EYE / 2}" mass="{EYE_MASS}"/>', depth + 1)
    # MuJoCo cameras look along their -z axis with +y up: this one looks along +x (forward).
    emit(f'<camera name="{side}_eye" pos="{v(EYE / 2, 0, 0)}" xyaxes="0 -1 0 0 0 1" fovy="60"/>',
         depth + 1)
    emit("</body>", depth)


def main() -> None:
    emit('<mujoco model="db_humanoid">', 0)
    emit("<!-- Generated by mjcf/generate_db_humanoid.py: edit that script, not this file. -->", 1)
    emit("<default>", 1)
    emit('<default class="db">', 2)
    emit('<joint type="hinge" limited="true"/>', 3)
    emit('<geom contype="0" conaffinity="0" rgba="0.72 0.74 0.78 1"/>', 3)
    emit('<site size="0.012" rgba="1 0.9 0.1 1" group="4"/>', 3)
    for cls, (damping, armature) in DYNAMICS.items():
        # The eyes' class also colours their geoms.
        geom = '<geom rgba="0.1 0.1 0.1 1"/>' if cls == "eye" else ""
        emit(f'<default class="{cls}"><joint damping="{damping}" armature="{armature}"/>{geom}'
             '</default>', 3)
    emit('<default class="visual"><geom contype="0" conaffinity="0"/></default>', 3)
    # Hands and forearms collide with the boxes and the table (conaffinity 3 there); the robot
    # never collides with itself, which would only cost time.
    emit('<default class="contact"><geom contype="2" conaffinity="0" friction="0.6 0.005 0.0001" '
         'rgba="0.55 0.57 0.62 1"/></default>', 3)
    emit('<default class="marker"><site/></default>', 3)
    emit("</default>", 2)
    emit("</default>", 1)
    emit("<worldbody>", 1)
    d = 2
    # The pelvis is fixed to the world: balance is handled by supporting the hips (Section 3.1).
    emit(f'<body name="pelvis" childclass="db" pos="{v(0, 0, PELVIS_HEIGHT)}">', d)
    emit(f'<geom class="visual" type="box" size="0.11 0.16 0.08" mass="{PELVIS_MASS}"/>', d + 1)
    emit(f'<body name="thorax" pos="{v(0, 0, PELVIS_TO_THORAX)}">', d + 1)
    emit('<joint name="B_TR" class="trunk" axis="0 0 1" range="{}"/>'.format(v(*RANGES["B_TR"])), d + 2)
    emit('<joint name="B_TAA" class="trunk" axis="1 0 0" range="{}"/>'.format(v(*RANGES["B_TAA"])), d + 2)
    emit('<joint name="B_TFE" class="trunk" axis="0 1 0" range="{}"/>'.format(v(*RANGES["B_TFE"])), d + 2)
    emit(f'<geom class="visual" type="box" pos="{v(0, 0, THORAX_TO_NECK / 2)}" '
         f'size="{v(0.11, 0.16, THORAX_TO_NECK / 2)}" mass="{THORAX_MASS}"/>', d + 2)
    arm("r", -1, d + 2)
    arm("l", +1, d + 2)
    emit(f'<body name="head" pos="{v(0, 0, THORAX_TO_NECK)}">', d + 2)
    emit('<joint name="B_HN" class="neck" axis="0 1 0" range="{}"/>'.format(v(*RANGES["B_HN"])), d + 3)
    emit('<joint name="B_HT" class="neck" axis="1 0 0" range="{}"/>'.format(v(*RANGES["B_HT"])), d + 3)
    emit('<joint name="B_HR" class="neck" axis="0 0 1" range="{}"/>'.format(v(*RANGES["B_HR"])), d + 3)
    emit(f'<geom class="visual" type="capsule" fromto="0 0 0 0 0 0.06" size="0.045" mass="0.5"/>', d + 3)
    emit(f'<geom class="visual" type="ellipsoid" pos="{v(0, 0, HEAD)}" '
         f'size="{v(0.09, 0.08, TOP_OF_HEAD - HEAD)}" mass="{HEAD_MASS - 0.5}"/>', d + 3)
    eye("r", -1, d + 3)
    eye("l", +1, d + 3)
    emit("</body>", d + 2)
    emit("</body>", d + 1)
    leg("r", -1, d + 1)
    leg("l", +1, d + 1)
    emit("</body>", d)
    emit("</worldbody>", 1)
    emit("<actuator>", 1)
    for name, cls in joints_in_order():
        lim = TORQUE[cls]
        emit(f'<motor name="{name}" joint="{name}" gear="1" ctrllimited="true" '
             f'ctrlrange="{v(-lim, lim)}"/>', 2)
    emit("</actuator>", 1)
    emit("</mujoco>", 0)


def joints_in_order() -> list[tuple[str, str]]:
    """The 30 joints in model order, each with its torque class."""
    arm_j = ["SFE", "SAA", "HR", "EB", "WR", "WFE", "WAA"]
    names = [("B_TR", "trunk"), ("B_TAA", "trunk"), ("B_TFE", "trunk")]
    names += [(f"R_{j}", "arm") for j in arm_j] + [(f"L_{j}", "arm") for j in arm_j]
    names += [("B_HN", "neck"), ("B_HT", "neck"), ("B_HR", "neck")]
    names += [("R_EP", "eye"), ("R_ET", "eye"), ("L_EP", "eye"), ("L_ET", "eye")]
    names += [("R_HFE", "hip"), ("R_KFE", "leg"), ("R_AFE", "leg")]
    names += [("L_HFE", "hip"), ("L_KFE", "leg"), ("L_AFE", "leg")]
    return names


if __name__ == "__main__":
    main()
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "db_humanoid.xml")
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(out) + "\n")
    os.replace(tmp, path)
    print(f"wrote {path}", file=sys.stderr)
