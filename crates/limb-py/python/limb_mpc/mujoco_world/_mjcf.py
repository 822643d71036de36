"""The MJCF model of a trial's limb: the chain read from a trial config
(the world's limb description, else the ragdoll) and the XML of the world
MuJoCo builds from it (platform, obstacle, limb, foot, effectors)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Optional

import numpy as np

#: Mass of each effector's slide carriage, kg (part of the effector's mass:
#: MuJoCo needs every moving body to have one).
_CARRIAGE_KG = 0.01

#: Where the obstacle waits until it is placed, m (far below the platform).
_PARKED_Z_M = -10.0

#: The foot of the paper's ragdoll in its own frame (toes up), m: heel at
#: -0.03, toes at 0.2, 0.08 m thick (the Rapier ragdoll's outline).
FOOT_BOX_M = (-0.03, 0.2, 0.04)


@dataclasses.dataclass
class _Link:
    length_m: float
    mass_kg: float
    com_m: tuple
    radius_m: float
    range_rad: tuple
    damping: float


def _chain(cfg: dict) -> tuple:
    """Links, the foot (or None), the pads (link, face width, stiffness,
    damping) and the platform's top of a trial config's true limb: its
    world's limb description, else the ragdoll."""
    world = cfg["world"]
    effector = world["effector"]
    limb = world.get("limb")
    if limb:
        default_damping = world["ragdoll"]["joint_damping_nms_per_rad"]
        links = [
            _Link(
                l["length_m"],
                l["mass_kg"],
                (l["com_m"], l.get("com_across_m", 0.0)),
                0.5 * (l["radius_m"][0] + l["radius_m"][1]),
                tuple(j["range_rad"]),
                j.get("damping_nms_per_rad") or default_damping,
            )
            for l, j in zip(limb["links"], limb["joints"])
        ]
        own = limb.get("effectors") or []
        pads = []
        for i, c in enumerate(limb["contacts"]):
            e = (own[i] if i < len(own) else None) or {}
            pads.append(
                (
                    c["link"],
                    e.get("face_width_m") or effector["face_width_m"],
                    e.get("stiffness_n_per_m") or cfg["stiffness_n_per_m"],
                    e.get("damping_ns_per_m") or cfg["damping_ns_per_m"],
                )
            )
        platform = limb.get("platform_top_m")
        if platform is None:
            platform = world["leg_platform_top_m"]
        # A distal load (a hand, a foot the model lumps): a point mass on a
        # free hinge at the last link's end, as in the Rapier world.
        load = limb.get("distal_load") or {}
        distal = None
        if load.get("mass_kg", 0.0) > 0.0:
            distal = {
                "mass_kg": load["mass_kg"],
                "com_m": (0.0, 0.0),
                "range_rad": None,
                "damping": default_damping,
                "box": None,
            }
        return links, distal, pads, platform
    r = world["ragdoll"]
    mean = lambda pair: 0.5 * (pair[0] + pair[1])  # noqa: E731
    across = r.get("com_across_m", [0.0, 0.0])
    links = [
        _Link(
            r["thigh_length_m"],
            r["thigh_mass_kg"],
            (r["thigh_com_fraction"] * r["thigh_length_m"], across[0]),
            mean(r["thigh_radius_m"]),
            tuple(r["hip_limits_rad"]),
            r["joint_damping_nms_per_rad"],
        ),
        _Link(
            r["shank_length_m"],
            r["shank_mass_kg"],
            (r["shank_com_fraction"] * r["shank_length_m"], across[1]),
            mean(r["shank_radius_m"]),
            tuple(r["knee_limits_rad"]),
            r["joint_damping_nms_per_rad"],
        ),
    ]
    foot = {
        "mass_kg": r["foot_mass_kg"],
        "com_m": tuple(r.get("foot_com_m", [0.06, 0.0])),
        "range_rad": tuple(r["ankle_limits_rad"]),
        "damping": r["joint_damping_nms_per_rad"],
        "box": FOOT_BOX_M,
    }
    pad = (effector["face_width_m"], cfg["stiffness_n_per_m"], cfg["damping_ns_per_m"])
    return links, foot, [(0, *pad), (1, *pad)], world["leg_platform_top_m"]


def _fmt(*v: float) -> str:
    return " ".join(f"{x:.9g}" for x in v)


def _rod_inertia(mass: float, length: float, radius: float) -> str:
    """Diagonal inertia of a solid cylinder along x, kg m^2."""
    axial = 0.5 * mass * radius**2
    across = mass * (3 * radius**2 + length**2) / 12.0
    return _fmt(axial, across, across)


def mjcf(
    links: list,
    foot: Optional[dict],
    pads: list,
    q0: list,
    distances: list,
    widths: list,
    height: float,
    eff_mass: float,
    dt: float,
    g: float,
    platform_top: float,
    block: tuple,
    c: Any,
) -> tuple:
    """The world's MJCF for the chain ``links`` (with ``foot`` or none) at
    ``q0``, the pads (``_chain``'s) at ``distances`` along their links,
    ``widths`` wide and ``height`` high, effectors of ``eff_mass``, time
    step ``dt``, gravity ``g``, the platform's top, the obstacle's size
    ``block`` and the contact physics ``c`` (a ``Contact``). Returns the
    XML, each pad face's start position and the joints' start angles
    relative to their parents."""
    # The chain's joints by forward kinematics.
    joints = [np.zeros(2)]
    for l, q in zip(links, q0):
        joints.append(joints[-1] + l.length_m * np.array([math.cos(q), math.sin(q)]))
    solref = f'solref="{_fmt(c.time_constant_s, 1.0)}"'
    fr = f'friction="{_fmt(c.friction, 0.005, 0.0001)}"'
    limb_geom = f'contype="2" conaffinity="5" condim="3" {fr} {solref}'
    xml = [
        '<mujoco model="limb">',
        '<compiler angle="radian" inertiafromgeom="false"/>',
        f'<option timestep="{dt}" gravity="0 0 {-g}" cone="elliptic" impratio="10" '
        'integrator="implicitfast"/>',
        "<worldbody>",
        # The platform under the limb, its top at platform_top (the
        # Rapier world's box: x from -0.1 to 1.5).
        f'<geom name="platform" type="box" pos="{_fmt(0.7, 0, platform_top - 0.1)}" '
        f'size="{_fmt(0.8, 0.3, 0.1)}" contype="1" conaffinity="2" {fr} {solref}/>',
        # The trial's obstacle (its faults.block), parked far below the
        # platform on a mocap body until add_platform_block places it.
        f'<body name="block" mocap="true" pos="{_fmt(0.7, 0, _PARKED_Z_M)}">'
        f'<geom name="block" type="box" size="{_fmt(0.5 * block[0], 0.2, 0.5 * block[1])}" '
        f'contype="1" conaffinity="2" friction="0.5 0.005 0.0001" {solref}/></body>',
    ]
    # The limb: nested bodies, one hinge each (about -y).
    indent = []
    for j, l in enumerate(links):
        q_rel = q0[j] - (q0[j - 1] if j else 0.0)
        pos = _fmt(0, 0, 0) if j == 0 else _fmt(links[j - 1].length_m, 0, 0)
        body = (
            f'<body name="link{j}" pos="{pos}" axisangle="0 -1 0 {q_rel:.12g}">'
            f'<inertial pos="{_fmt(l.com_m[0], 0, l.com_m[1])}" mass="{l.mass_kg:.9g}" '
            f'diaginertia="{_rod_inertia(l.mass_kg, l.length_m, l.radius_m)}"/>'
            f'<joint name="joint{j}" type="hinge" axis="0 -1 0" limited="true" '
            f'range="{_fmt(l.range_rad[0] - q_rel, l.range_rad[1] - q_rel)}" '
            f'damping="{l.damping * c.joint_damping_scale:.9g}"/>'
            f'<geom name="limb{j}" type="capsule" fromto="{_fmt(0, 0, 0, l.length_m, 0, 0)}" '
            f'size="{l.radius_m:.9g}" {limb_geom}/>'
        )
        xml.append(body)
        indent.append("</body>")
    q_rel0 = [q0[j] - (q0[j - 1] if j else 0.0) for j in range(len(links))]
    if foot is not None:
        # The foot toes up (a quarter turn from the shank) on a limited
        # ankle; a description's distal load hangs free, without a shape.
        limits = (
            f'limited="true" range="{_fmt(*foot["range_rad"])}"' if foot["range_rad"] else 'limited="false"'
        )
        turn = math.pi / 2 if foot["box"] else 0.0
        inertia = 0.006 if foot["box"] else foot["mass_kg"] * 0.05**2
        xml.append(
            f'<body name="foot" pos="{_fmt(links[-1].length_m, 0, 0)}" axisangle="0 -1 0 {turn:.12g}">'
            f'<inertial pos="{_fmt(foot["com_m"][0], 0, foot["com_m"][1])}" mass="{foot["mass_kg"]:.9g}" '
            f'diaginertia="{_fmt(inertia, inertia, inertia)}"/>'
            f'<joint name="ankle" type="hinge" axis="0 -1 0" {limits} '
            f'damping="{foot["damping"] * c.joint_damping_scale:.9g}"/>'
        )
        if foot["box"]:
            heel, toe, half = foot["box"]
            xml.append(
                f'<geom name="foot" type="box" pos="{_fmt(0.5 * (heel + toe), 0, 0.005)}" '
                f'size="{_fmt(0.5 * (toe - heel), 0.04, half)}" {limb_geom}/>'
            )
        xml.append("</body>")
    xml.extend(indent)
    # The effectors: a box pad on a body that slides in x and z and
    # turns (about -y) on a damped hinge through the pad's centre, half
    # its height behind the face.
    faces0 = []
    for i, ((link, *_), d, w) in enumerate(zip(pads, distances, widths)):
        q = q0[link]
        u = np.array([math.cos(q), math.sin(q)])
        n = np.array([-math.sin(q), math.cos(q)])
        face = joints[link] + d * u - links[link].radius_m * n
        centre = face - 0.5 * height * n
        faces0.append(face)
        # The slides' carriage is world-aligned; the pad turns on it.
        xml.append(
            f'<body name="carriage{i}" pos="{_fmt(centre[0], 0, centre[1])}">'
            f'<inertial pos="0 0 0" mass="{_CARRIAGE_KG}" diaginertia="1e-5 1e-5 1e-5"/>'
            f'<joint name="eff{i}x" type="slide" axis="1 0 0"/>'
            f'<joint name="eff{i}z" type="slide" axis="0 0 1"/>'
            f'<body name="eff{i}" axisangle="0 -1 0 {q:.12g}">'
            f'<inertial pos="0 0 0" mass="{eff_mass - _CARRIAGE_KG:.9g}" '
            f'diaginertia="0.002 0.002 0.002"/>'
            f'<joint name="eff{i}r" type="hinge" axis="0 -1 0" '
            f'damping="{c.pad_rotation_damping_nms_per_rad:.9g}"/>'
            f'<geom name="pad{i}" type="box" size="{_fmt(0.5 * w, 0.1, 0.5 * height)}" '
            f'contype="4" conaffinity="2" condim="3" {fr} {solref}/>'
            f'<site name="face{i}" pos="{_fmt(0, 0, 0.5 * height)}"/>'
            "</body></body>"
        )
    xml.append("</worldbody></mujoco>")
    return "".join(xml), faces0, q_rel0
