"""A second engine for the 3D trial: the spatial leg in MuJoCo (extra
``limb_mpc[mujoco]``), following the protocol of ``limb_sim3d::World``
(``sense``, ``set_equilibrium``, ``advance``, ``time_s``,
``joint_angles``), run by :func:`limb_mpc.run_trial_in` with
``limb="leg3d"``.

The world is MuJoCo's own, not a copy of the Rapier 3D one: the leg as
capsules with a flat slab under each (the tissue a pad presses flat), the
hip three hinges in the model's order (flexion about ``z``, abduction about
``y``, the thigh's rotation about its ``x``) so that the joint coordinates
are MuJoCo's ``qpos``, the knee a limited hinge; each pad a box on three
slides driven by the robot's Cartesian impedance at the physics rate, on
three hinges (``z`` free against a damper, ``y`` and ``x`` held by position
servos to the link's turn with the hip's rotation zeroed), its force on
the limb read from MuJoCo's constraint solver (``mj_contactForce``) with
its centre of pressure; a bed below. The limb's geometry is read from the
extension (:func:`limb_mpc.spatial_leg`), the trial's world settings from
its ``SpatialTrialConfig``.

>>> from limb_mpc import mujoco_world3d
>>> r = mujoco_world3d.run_trial({"hold_s": 0.5, "q_goal_rad": [0.3, 0.1, 0.0, -0.25]})
>>> r.summary["reached"] and r.summary["completed"] and r.summary["max_normal_force_n"] < 155.0
True
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Optional

import numpy as np

from limb_mpc import _core
from limb_mpc.errors import ConfigError, SimulationError

try:  # the optional extra
    import mujoco
except ImportError as e:  # pragma: no cover - exercised without the extra
    raise ImportError("limb_mpc.mujoco_world3d needs MuJoCo: pip install 'limb_mpc[mujoco]'") from e

__all__ = ["FINGERPRINT", "SpatialContact", "SpatialMujocoWorld", "run_trial"]


def _fingerprint() -> str:
    import hashlib
    import pathlib

    digest = hashlib.sha256(pathlib.Path(__file__).read_bytes()).hexdigest()[:16]
    return f"mujoco-{mujoco.__version__}+{digest}"


#: What a trial in this world depends on besides the library's own code:
#: MuJoCo's version and a hash of this file.
FINGERPRINT = _fingerprint()

#: How long the pads press on the leg held still before the world's clock
#: starts, s: several of the contacts' time constants and the pads'
#: impedance's settling (``D / K`` = 0.6 s at the paper's setting).
PLACE_S = 1.0


@dataclasses.dataclass(frozen=True)
class SpatialContact:
    """The contact physics of the MuJoCo 3D world. Defaults: the trial's
    pad friction (``None``), MuJoCo's soft contact, the Rapier pads'
    pitch damping."""

    #: Friction coefficient of pad and limb; None: the trial's
    #: ``world.effector.friction``.
    friction: Optional[float] = None
    #: MuJoCo's contact ``solref`` time constant, s.
    time_constant_s: float = 0.005
    #: Damping of each pad's free pitch, N m s/rad; None: the trial's
    #: ``world.effector.rotational_damping_nms_per_rad``.
    pitch_damping_nms_per_rad: Optional[float] = None
    #: Damping of each hip and knee hinge, N m s/rad.
    joint_damping_nms_per_rad: float = 1.0
    #: The pads' yaw and roll servos: stiffness, N m/rad, and the hinges'
    #: armature, kg m^2 (a servo stiff against the leg's roll moment on a
    #: pad, 250 N m/rad, stable at 1 kHz with the armature's inertia).
    servo_kp_nm_per_rad: float = 250.0
    servo_armature_kgm2: float = 0.1


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    x, y, z = a
    c, s = math.cos(angle), math.sin(angle)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) * c + s * k + (1 - c) * np.outer(a, a)


def _zyx(r: np.ndarray) -> tuple:
    """The angles (a, b, c) of ``r = Rz(a) Ry(b) Rx(c)``."""
    b = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    a = math.atan2(r[1, 0], r[0, 0])
    c = math.atan2(r[2, 1], r[2, 2])
    return a, b, c


def _pose(leg: dict, q: np.ndarray) -> tuple:
    """Each link's rotation and origin at joint coordinates ``q`` (the
    model's chain: each link's axes in order, in the turned frame)."""
    rot, origin = np.eye(3), np.zeros(3)
    rotations, origins, k = [], [], 0
    for link in leg["links"]:
        for axis in link["axes"]:
            rot = rot @ _rot(np.array(axis), float(q[k]))
            k += 1
        rotations.append(rot.copy())
        origins.append(origin.copy())
        origin = origin + rot @ np.array([link["length_m"], 0.0, 0.0])
    return rotations, origins


def _vec(v) -> str:
    return " ".join(f"{float(x):.9g}" for x in v)


class SpatialMujocoWorld:
    """The spatial leg of a ``SpatialTrialConfig`` dict in MuJoCo at the
    trial's start, each pad's face on its contact and its equilibrium at
    ``x_eq0`` (stacked 3n, m; None: where it holds the leg there by the
    model's statics, ``SpatialSupervisor(config).x_eq``). The MJCF is
    ``xml``; angles in it are radians."""

    #: The world's fingerprint (:data:`FINGERPRINT`).
    fingerprint = FINGERPRINT

    def __init__(self, config: Optional[dict] = None, contact: Optional[SpatialContact] = None, x_eq0: Any = None):
        if config is not None and not isinstance(config, dict):
            raise TypeError("`config` must be a SpatialTrialConfig dict")
        sup = _core.SpatialSupervisor(config)
        self._cfg = sup.config
        self.contact = contact or SpatialContact()
        c, w = self.contact, self._cfg["world"]
        e = w["effector"]
        self._leg = _core.spatial_leg()
        links, pads = self._leg["links"], self._leg["contacts"]
        self._n = len(pads)
        q0 = np.array(self._cfg["q_start_rad"], dtype=float)
        x_eq = np.array(sup.x_eq if x_eq0 is None else x_eq0, dtype=float)
        if x_eq.shape != (3 * self._n,) or not np.all(np.isfinite(x_eq)):
            raise ConfigError(f"x_eq0 must be {3 * self._n} finite numbers")
        self._x_eq = x_eq
        self._k, self._d = float(e["stiffness_n_per_m"]), float(e["damping_ns_per_m"])
        self._g, self._dt = float(w["gravity_mps2"]), float(w["dt_s"])
        self._pad_mass, self._height = float(e["mass_kg"]), float(e["height_m"])
        self._smoothing = int(w["force_smoothing_steps"])
        friction = float(e["friction"] if c.friction is None else c.friction)
        pitch_damping = float(
            e["rotational_damping_nms_per_rad"] if c.pitch_damping_nms_per_rad is None else c.pitch_damping_nms_per_rad
        )
        rotations, origins = _pose(self._leg, q0)
        lowest = min(
            min(origins[k][1], (origins[k] + rotations[k] @ np.array([l["length_m"], 0, 0]))[1]) - l["radius_m"]
            for k, l in enumerate(links)
        )
        t = float(self._leg["slab_thickness_m"])
        cone = f'friction="{friction:.6g} 0.005 0.0001" solref="{c.time_constant_s:.6g} 1" condim="4"'
        mass = float(w["mass_scale"])
        # The leg, built at zero joint coordinates (qpos is then the model's
        # coordinates) and placed at the start by qpos.
        body = []
        for k, l in enumerate(links):
            length, r, m = float(l["length_m"]), float(l["radius_m"]), float(l["mass_kg"]) * mass
            along, across = 0.5 * m * r * r, m * (3 * r * r + length * length) / 12.0
            pos = "0 0 0" if k == 0 else f"{float(links[k - 1]['length_m']):.9g} 0 0"
            joints = []
            for j, axis in enumerate(l["axes"]):
                limited = ""
                if k > 0:
                    lo, hi = w["knee_limits_rad"]
                    limited = f' limited="true" range="{lo:.9g} {hi:.9g}"'
                joints.append(
                    f'<joint name="q{k}_{j}" type="hinge" axis="{_vec(axis)}" damping="{c.joint_damping_nms_per_rad:.6g}"{limited}/>'
                )
            body.append(
                f'<body name="link{k}" pos="{pos}">'
                + "".join(joints)
                + f'<inertial pos="{_vec(l["com_m"])}" mass="{m:.9g}" diaginertia="{along:.9g} {across:.9g} {across:.9g}"/>'
                + f'<geom name="limb{k}" type="capsule" fromto="0 0 0 {length:.9g} 0 0" size="{r:.9g}" mass="0" contype="1" conaffinity="0" {cone}/>'
                + f'<geom name="slab{k}" type="box" pos="{0.5 * length:.9g} {-r + 0.5 * t:.9g} 0" size="{0.5 * length:.9g} {0.5 * t:.9g} {0.5 * float(w["tissue_width_m"]):.9g}" mass="0" contype="1" conaffinity="0" {cone}/>'
            )
        leg_xml = "".join(body) + "</body>" * len(body)
        # The pads: each on three world slides and three hinges (pitch
        # free, yaw and roll servoed), its face on its contact at the start.
        pad_xml, actuators = [], []
        self._contact_local = []
        for i, p in enumerate(pads):
            rot = rotations[p["link"]]
            face = origins[p["link"]] + rot @ np.array(p["point_m"])
            outward = rot @ np.array(p["normal"])
            centre = face + outward * (0.5 * self._height)
            self._contact_local.append(np.array(p["point_m"], dtype=float))
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, rot.flatten())
            hl, hw = 0.5 * float(e["face_length_m"]), 0.5 * float(e["face_width_m"])
            inertia = [
                self._pad_mass * (s1 * s1 + s2 * s2) / 3.0
                for s1, s2 in ((0.5 * self._height, hw), (hl, hw), (hl, 0.5 * self._height))
            ]
            arm = c.servo_armature_kgm2
            # The body is built turned as its link at the start (R0): the
            # slides' axes, in its frame, are the world's axes turned back by
            # R0; the hinges turn it from R0 (qpos 0), pitch about its own
            # lateral axis, then yaw and roll.
            slides = "".join(
                f'<joint name="pad{i}{n}" type="slide" axis="{_vec(rot.T @ axis)}"/>'
                for n, axis in zip("xyz", np.eye(3))
            )
            pad_xml.append(
                f'<body name="pad{i}" pos="{_vec(centre)}" quat="{_vec(quat)}">'
                + slides
                + f'<joint name="pad{i}pitch" type="hinge" axis="0 0 1" damping="{pitch_damping:.6g}"/>'
                f'<joint name="pad{i}yaw" type="hinge" axis="0 1 0" armature="{arm:.6g}"/>'
                f'<joint name="pad{i}roll" type="hinge" axis="1 0 0" armature="{arm:.6g}"/>'
                f'<inertial pos="0 0 0" mass="{self._pad_mass:.9g}" diaginertia="{_vec(inertia)}"/>'
                f'<geom name="padgeom{i}" type="box" size="{hl:.9g} {0.5 * self._height:.9g} {hw:.9g}" mass="0" contype="0" conaffinity="1" {cone}/>'
                f'<site name="face{i}" pos="0 {0.5 * self._height:.9g} 0"/>'
                "</body>"
            )
            kp = c.servo_kp_nm_per_rad
            kv = 2.0 * math.sqrt(kp * arm)
            actuators.append(f'<position name="yaw{i}" joint="pad{i}yaw" kp="{kp:.6g}" kv="{kv:.6g}"/>')
            actuators.append(f'<position name="roll{i}" joint="pad{i}roll" kp="{kp:.6g}" kv="{kv:.6g}"/>')
        bed_y = lowest - float(w["bed_gap_m"]) - 0.05
        self.xml = (
            '<mujoco><compiler angle="radian"/>'
            f'<option timestep="{self._dt:.9g}" gravity="0 {-self._g:.9g} 0" cone="elliptic" impratio="10" integrator="implicitfast"/>'
            "<worldbody>"
            f'<geom name="bed" type="box" pos="0.4 {bed_y:.9g} 0" size="1.5 0.05 0.6" contype="0" conaffinity="1" {cone}/>'
            + leg_xml
            + "".join(pad_xml)
            + "</worldbody><actuator>"
            + "".join(actuators)
            + "</actuator><equality>"
            + "".join(
                f'<joint name="hold{k}_{j}" joint1="q{k}_{j}" solref="0.002 1" polycoef="{float(q0[sum(len(x["axes"]) for x in links[:k]) + j]):.9g} 0 0 0 0"/>'
                for k, l in enumerate(links)
                for j in range(len(l["axes"]))
            )
            + "</equality></mujoco>"
        )
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._hinge_q = [
            m.joint(f"q{k}_{j}").qposadr[0] for k, l in enumerate(self._leg["links"]) for j in range(len(l["axes"]))
        ]
        for adr, v in zip(self._hinge_q, q0):
            self.data.qpos[adr] = v
        self._slides = [[m.joint(f"pad{i}{x}").dofadr[0] for x in "xyz"] for i in range(self._n)]
        self._servo = [(m.actuator(f"yaw{i}").id, m.actuator(f"roll{i}").id) for i in range(self._n)]
        self._pad_body = [m.body(f"pad{i}").id for i in range(self._n)]
        self._pad_geom = {m.geom(f"padgeom{i}").id: i for i in range(self._n)}
        self._faces = [m.site(f"face{i}").id for i in range(self._n)]
        self._link_body = [m.body(f"link{k}").id for k in range(len(self._leg["links"]))]
        self._limb_geoms = set()
        for k in range(len(self._leg["links"])):
            self._limb_geoms |= {m.geom(f"limb{k}").id, m.geom(f"slab{k}").id}
        self._pad_link = [p["link"] for p in pads]
        self._pad_rot0 = [rotations[p["link"]].copy() for p in pads]
        mujoco.mj_forward(m, self.data)
        self._history: list = []
        self._last = [np.zeros(3) for _ in range(self._n)]
        # Placing the leg on its pads: MuJoCo's soft contacts carry force
        # (and friction) only once pressed, so the pads press on the leg
        # held still at the start (its joints held by equality
        # constraints), their equilibrium moved from their faces to `x_eq0`
        # over the first half of the placing, normal and tangential force
        # growing together; then the leg is released and the clock starts.
        faces0 = np.concatenate([self._face(i) for i in range(self._n)])
        steps = int(round(PLACE_S / self._dt))
        for k in range(steps):
            self._x_eq = faces0 + (x_eq - faces0) * min(1.0, 2.0 * (k + 1) / steps)
            self._step()
        self._x_eq = x_eq
        # Released: the leg's joints free.
        self.data.eq_active[:] = 0
        mujoco.mj_forward(m, self.data)
        self.data.time = 0.0
        self._history.clear()
        self._read()

    # -- geometry -----------------------------------------------------------

    def _link_rot(self, k: int) -> np.ndarray:
        return self.data.xmat[self._link_body[k]].reshape(3, 3)

    def _face(self, i: int) -> np.ndarray:
        return self.data.site_xpos[self._faces[i]].copy()

    def _q(self) -> np.ndarray:
        return np.array([self.data.qpos[a] for a in self._hinge_q])

    def _servo_targets(self) -> None:
        """Each pad's yaw and roll toward its link's turn with the hip's
        rotation zeroed, relative to the pad's start turn."""
        level = self._q()
        level[2] = 0.0
        rotations, _ = _pose(self._leg, level)
        for i, (yaw, roll) in enumerate(self._servo):
            # The pad's hinges act after its start turn R0: R = R0 Rz Ry Rx.
            rel = self._pad_rot0[i].T @ rotations[self._pad_link[i]]
            _, b, c = _zyx(rel)
            self.data.ctrl[yaw], self.data.ctrl[roll] = b, c

    def _contacts(self) -> tuple:
        """Each pad's force on the limb (world frame) and its centre of
        pressure across and along its face (pad frame), from the solver."""
        force = [np.zeros(3) for _ in range(self._n)]
        across, along, weight = [0.0] * self._n, [0.0] * self._n, [0.0] * self._n
        out6 = np.zeros(6)
        for k in range(self.data.ncon):
            con = self.data.contact[k]
            g1, g2 = con.geom1, con.geom2
            if g1 in self._pad_geom and g2 in self._limb_geoms:
                i, sign = self._pad_geom[g1], 1.0
            elif g2 in self._pad_geom and g1 in self._limb_geoms:
                i, sign = self._pad_geom[g2], -1.0
            else:
                continue
            mujoco.mj_contactForce(self.model, self.data, k, out6)
            # The force on geom2 in world coordinates: on the limb when the
            # limb is geom2.
            f = con.frame.reshape(3, 3).T @ out6[:3] * sign
            force[i] += f
            b = self._pad_body[i]
            local = self.data.xmat[b].reshape(3, 3).T @ (con.pos - self.data.xpos[b])
            w = abs(out6[0])
            across[i] += w * local[2]
            along[i] += w * local[0]
            weight[i] += w
        cop = [(across[i] / weight[i], along[i] / weight[i]) if weight[i] > 0 else (0.0, 0.0) for i in range(self._n)]
        return force, cop

    def _read(self) -> None:
        force, cop = self._contacts()
        if not all(np.all(np.isfinite(f)) for f in force):
            raise SimulationError(f"non-finite contact force at t = {self.data.time:.3f} s")
        self._history.append((force, cop))
        del self._history[: -self._smoothing]
        self._last = force

    def _normal(self, i: int, f: np.ndarray) -> float:
        # The limb's outward normal under the link is -y of its frame.
        return float((self._link_rot(self._pad_link[i]) @ np.array([0.0, 1.0, 0.0])) @ f)

    def _slip(self, i: int) -> float:
        k = self._pad_link[i]
        local = self._link_rot(k).T @ (self._face(i) - self.data.xpos[self._link_body[k]])
        d = local - self._contact_local[i]
        return float(math.hypot(d[0], d[2]))

    def _step(self) -> None:
        """One physics step: each pad's impedance ``K (x_eq - x) - D v``
        plus its weight on its slides, the servos' targets, MuJoCo, and the
        contact forces read."""
        qfrc = self.data.qfrc_applied
        qfrc[:] = 0.0
        for i, dofs in enumerate(self._slides):
            x = self._face(i)
            v = np.array([self.data.qvel[d] for d in dofs])
            f = self._k * (self._x_eq[3 * i : 3 * i + 3] - x) - self._d * v
            f[1] += self._pad_mass * self._g
            for d, fd in zip(dofs, f):
                qfrc[d] += fd
        self._servo_targets()
        mujoco.mj_step(self.model, self.data)
        self._read()

    # -- the protocol -------------------------------------------------------

    def sense(self) -> dict:
        """The sensed state (the keys of ``limb_sim3d::SpatialSensed``)."""
        k = len(self._history)
        forces = [sum(h[0][i] for h in self._history) / k for i in range(self._n)]
        return {
            "t_s": float(self.data.time),
            "q": self._q(),
            "forces_n": np.concatenate(forces),
            "pressure_offsets_m": np.array([sum(h[1][i][0] for h in self._history) / k for i in range(self._n)]),
            "pressure_along_m": np.array([sum(h[1][i][1] for h in self._history) / k for i in range(self._n)]),
            "contact_m": np.concatenate([self._face(i) for i in range(self._n)]),
            "x_eq": self._x_eq.copy(),
        }

    def set_equilibrium(self, x_eq: Any) -> None:
        """Move the pads' equilibrium positions (stacked 3n, m)."""
        v = np.asarray(x_eq, dtype=np.float64)
        if v.shape != (3 * self._n,) or not np.all(np.isfinite(v)):
            raise ConfigError(f"x_eq must be {3 * self._n} finite numbers")
        self._x_eq = v.copy()

    def advance(self, duration_s: float) -> dict:
        """Physics steps of ``dt_s`` for ``duration_s``: each pad's
        impedance ``K (x_eq - x) - D v`` plus its weight on its slides, the
        servos' targets, MuJoCo; every step's normal forces, slip and joint
        coordinates."""
        steps = int(round(float(duration_s) / self._dt))
        if steps < 0:
            raise ConfigError(f"duration_s must be non-negative, got {duration_s}")
        normal, slip = np.zeros((steps, self._n)), np.zeros((steps, self._n))
        q = np.zeros((steps, len(self._q())))
        for s in range(steps):
            self._step()
            for i in range(self._n):
                normal[s, i] = self._normal(i, self._last[i])
                slip[s, i] = self._slip(i)
            q[s] = self._q()
        return {"normal_force_n": normal, "slip_m": slip, "q": q}

    def time_s(self) -> float:
        """The world's time, s."""
        return float(self.data.time)

    def joint_angles(self) -> np.ndarray:
        """The leg's joint coordinates (MuJoCo's ``qpos``), rad."""
        return self._q()


def run_trial(config: Optional[dict] = None, contact: Optional[SpatialContact] = None) -> "_core.SpatialTrialResult":
    """One 3D trial in MuJoCo: ``config`` a ``SpatialTrialConfig`` dict, as
    in ``limb_mpc.run_trial(limb="leg3d")``; ``contact`` the world's contact
    physics (:class:`SpatialContact`)."""
    world = SpatialMujocoWorld(config, contact)
    return _core.run_trial_in(world, config, limb="leg3d")
