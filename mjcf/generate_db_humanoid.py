#!/usr/bin/env python3
"""Writes mjcf/db_humanoid.xml, the DB humanoid, from the numbers in mjcf/README.md, and the same
robot as a URDF, mjcf/db_humanoid.urdf (for the URDF importer's round trip).

The robot is written by a script so that the two arms and the two legs are exact mirror images
and every number lives in one place. Edit this file, then run

    python3 mjcf/generate_db_humanoid.py

and commit the files; `crates/sim/tests/model.rs` checks the result (joint names, ranges,
masses, actuators). Only the Python standard library is used.
"""

from __future__ import annotations

import math
import os
import sys

# ---- Proportions (m), from the SL model of DB's successor CB (docs/ARCHITECTURE.md) -------------------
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
# Assumptions, scaled so that the robot totals about 80 kg (docs/ARCHITECTURE.md):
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


# ---- The same robot as a URDF (mjcf/db_humanoid.urdf) -------------------------------------
# Written from the MJCF above, so both files hold one set of numbers. URDF has one joint per
# link: a body with several joints becomes a chain of empty links (imitgym's importer folds
# them back into one body). A joint `ref` is folded into its origin (URDF has no ref): MuJoCo
# rotates a body by q - ref from its written pose, so the URDF origin carries R(axis, -ref)
# and the same q gives the same pose. Masses: an explicit <inertial>, or the geoms' masses
# with MuJoCo's own formulas for each shape's inertia. Visuals are every geom (the head's
# ellipsoid as a sphere), collisions the `contact` geoms; capsules are urdf-rs' <capsule>.
# `velocity` is required by URDF and unused by imitgym: a nominal 6.28 rad/s.
URDF_VELOCITY = 6.28


def floats(text: str) -> list[float]:
    return [float(x) for x in text.split()]


def axis_angle_rpy(axis: list[float], angle: float) -> tuple[float, float, float]:
    """Roll, pitch, yaw of the rotation by `angle` about the unit `axis` (Rodrigues)."""
    x, y, z = axis
    c, s, t = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
    r = [[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
         [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
         [t * x * z - s * y, t * y * z + s * x, t * z * z + c]]
    yaw = math.atan2(r[1][0], r[0][0])
    pitch = math.atan2(-r[2][0], math.hypot(r[2][1], r[2][2]))
    roll = math.atan2(r[2][1], r[2][2])
    return roll, pitch, yaw


def geom_inertia(g, mass: float) -> tuple[list[float], list[float]]:
    """(centre, principal moments along the body axes) of one geom, as MuJoCo computes them."""
    kind = g.get("type", "sphere")
    size = floats(g.get("size", "0"))
    if kind == "capsule":
        a, b = floats(g.get("fromto"))[:3], floats(g.get("fromto"))[3:]
        assert a[0] == b[0] and a[1] == b[1], "DB's capsules lie along z"
        centre = [a[0], a[1], (a[2] + b[2]) / 2]
        r, h = size[0], abs(b[2] - a[2])
        ms = mass * 4 * r / (4 * r + 3 * h)
        mc = mass - ms
        ixx = mc * (3 * r * r + h * h) / 12 + 2 * ms * r * r / 5 + ms * h * (3 * r + 2 * h) / 8
        izz = mc * r * r / 2 + 2 * ms * r * r / 5
        return centre, [ixx, ixx, izz]
    centre = floats(g.get("pos", "0 0 0"))
    if kind == "sphere":
        i = 2 * mass * size[0] ** 2 / 5
        return centre, [i, i, i]
    if kind == "box":
        a, b, c = size
        return centre, [mass * (b * b + c * c) / 3, mass * (a * a + c * c) / 3, mass * (a * a + b * b) / 3]
    if kind == "ellipsoid":
        a, b, c = size
        return centre, [mass * (b * b + c * c) / 5, mass * (a * a + c * c) / 5, mass * (a * a + b * b) / 5]
    raise ValueError(f"geom type {kind}")


def body_inertial(body) -> tuple[float, list[float], list[float]] | None:
    """(mass, centre, inertia ixx iyy izz ixy ixz iyz) of a body, as MuJoCo's compiler sees it."""
    explicit = body.find("inertial")
    if explicit is not None:
        d = floats(explicit.get("diaginertia"))
        return float(explicit.get("mass")), floats(explicit.get("pos")), d + [0.0, 0.0, 0.0]
    parts = [(float(g.get("mass")), *geom_inertia(g, float(g.get("mass"))))
             for g in body.findall("geom")]
    if not parts:
        return None
    m = sum(p[0] for p in parts)
    com = [sum(p[0] * p[1][k] for p in parts) / m for k in range(3)]
    tensor = [[0.0] * 3 for _ in range(3)]
    for pm, c, moments in parts:
        d = [c[k] - com[k] for k in range(3)]
        dd = sum(x * x for x in d)
        for i in range(3):
            for j in range(3):
                tensor[i][j] += (moments[i] if i == j else 0.0) + pm * ((dd if i == j else 0.0) - d[i] * d[j])
    return m, com, [tensor[0][0], tensor[1][1], tensor[2][2], tensor[0][1], tensor[0][2], tensor[1][2]]


def urdf_geometry(g) -> str:
    kind = g.get("type", "sphere")
    size = floats(g.get("size", "0"))
    if kind == "box":
        return f'<box size="{v(*[2 * x for x in size])}"/>'
    if kind == "sphere":
        return f'<sphere radius="{v(size[0])}"/>'
    if kind == "ellipsoid":
        return f'<sphere radius="{v(max(size))}"/>'
    if kind == "capsule":
        a, b = floats(g.get("fromto"))[:3], floats(g.get("fromto"))[3:]
        return f'<capsule radius="{v(size[0])}" length="{v(abs(b[2] - a[2]))}"/>'
    raise ValueError(f"geom type {kind}")


def geom_origin(g) -> list[float]:
    if g.get("type") == "capsule":
        a, b = floats(g.get("fromto"))[:3], floats(g.get("fromto"))[3:]
        return [a[0], a[1], (a[2] + b[2]) / 2]
    return floats(g.get("pos", "0 0 0"))


def write_urdf(mjcf_text: str) -> str:
    import xml.etree.ElementTree as ET

    root = ET.fromstring(mjcf_text)
    damping = {d.get("class"): float(d.find("joint").get("damping"))
               for d in root.iter("default") if d.find("joint") is not None and d.get("class") in DYNAMICS}
    effort = {m.get("joint"): floats(m.get("ctrlrange"))[1] for m in root.iter("motor")}
    links: list[str] = []
    joints: list[str] = []

    def link(name: str, body=None) -> None:
        lines = [f'  <link name="{name}">']
        if body is not None:
            inertial = body_inertial(body)
            if inertial is not None:
                m, c, i = inertial
                lines.append(f'    <inertial><origin xyz="{v(*c)}"/><mass value="{v(m)}"/>'
                             f'<inertia ixx="{v(i[0])}" iyy="{v(i[1])}" izz="{v(i[2])}" '
                             f'ixy="{v(i[3])}" ixz="{v(i[4])}" iyz="{v(i[5])}"/></inertial>')
            for g in body.findall("geom"):
                origin = f'<origin xyz="{v(*geom_origin(g))}"/>'
                geometry = f"<geometry>{urdf_geometry(g)}</geometry>"
                lines.append(f"    <visual>{origin}{geometry}</visual>")
                if g.get("class") == "contact":
                    lines.append(f"    <collision>{origin}{geometry}</collision>")
        lines.append("  </link>")
        links.append("\n".join(lines))

    def joint(name: str, kind: str, parent: str, child: str, xyz, rpy=(0.0, 0.0, 0.0), j=None) -> None:
        lines = [f'  <joint name="{name}" type="{kind}">',
                 f'    <parent link="{parent}"/><child link="{child}"/>',
                 f'    <origin xyz="{v(*xyz)}" rpy="{v(*rpy)}"/>']
        if j is not None:
            lo, hi = floats(j.get("range"))
            lines.append(f'    <axis xyz="{v(*floats(j.get("axis")))}"/>')
            lines.append(f'    <limit lower="{v(lo)}" upper="{v(hi)}" effort="{v(effort[name])}" '
                         f'velocity="{v(URDF_VELOCITY)}"/>')
            lines.append(f'    <dynamics damping="{v(damping[j.get("class")])}" friction="0"/>')
        lines.append("  </joint>")
        joints.append("\n".join(lines))

    def body(b, parent: str) -> None:
        name = b.get("name")
        pos = floats(b.get("pos", "0 0 0"))
        js = b.findall("joint")
        if not js:
            joint(f"{name}_fixed", "fixed", parent, name, pos)
        at = parent
        for k, j in enumerate(js):
            child = name if k == len(js) - 1 else f"{name}__{j.get('name')}"
            ref = float(j.get("ref", "0"))
            rpy = axis_angle_rpy(floats(j.get("axis")), -ref) if ref else (0.0, 0.0, 0.0)
            joint(j.get("name"), "revolute", at, child, pos if k == 0 else (0, 0, 0), rpy, j)
            if child != name:
                link(child)
            at = child
        link(name, b)
        for site in b.findall("site"):
            if site.get("name").endswith("_hand"):
                tip = f"{site.get('name')}_tip"
                joint(f"{tip}_fixed", "fixed", name, tip, floats(site.get("pos")))
                link(tip)
        for child in b.findall("body"):
            body(child, name)

    pelvis = root.find("worldbody/body")
    link("world")
    joint("world_to_pelvis", "fixed", "world", "pelvis", floats(pelvis.get("pos")))
    link("pelvis", pelvis)
    for child in pelvis.findall("body"):
        body(child, "pelvis")
    head = ['<?xml version="1.0"?>',
            "<!-- Generated by mjcf/generate_db_humanoid.py from db_humanoid.xml: edit that script,",
            "     not this file. The hands are the links r_hand_tip and l_hand_tip. -->",
            '<robot name="db_humanoid">']
    return "\n".join(head + links + joints + ["</robot>"]) + "\n"


def write_atomically(path: str, text: str) -> None:
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
    # An optional output directory (tests/tests/urdf_imitators.rs regenerates both files
    # there and compares them with the checked-in ones).
    here = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    mjcf_text = "\n".join(out) + "\n"
    write_atomically(os.path.join(here, "db_humanoid.xml"), mjcf_text)
    write_atomically(os.path.join(here, "db_humanoid.urdf"), write_urdf(mjcf_text))
