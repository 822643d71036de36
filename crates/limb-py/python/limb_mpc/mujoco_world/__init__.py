"""A second physics engine for the trial protocol: a MuJoCo world built from
a trial's limb (extra ``limb_mpc[mujoco]``).

The world is MuJoCo's own, not a copy of the Rapier one: capsule links on
damped hinges, box pads on effector bodies that slide in the plane and turn
passively on a damped hinge behind their face, the robot's Cartesian
impedance law at 1 kHz, contact forces read from MuJoCo's constraint solver
(``mj_contactForce``), a platform under the limb and, for the paper's leg, a
foot on a free ankle. The plane of the limb is MuJoCo's x-z plane; its
angles turn about -y, so that they are the absolute link angles of the
planar model (counter-clockwise from the horizontal).

>>> import limb_mpc
>>> from limb_mpc import mujoco_world
>>> result = mujoco_world.run_trial({"goal_rad": [0.35, 0.0], "hold_s": 0.5})
>>> result.success
True

Any object with the methods of :class:`MujocoWorld` (``sense``,
``set_equilibrium``, ``advance``, ``pad_links``, ``link_lengths_m``) runs
the same protocol through :func:`limb_mpc.run_trial_in`: a robot's driver
as well as an engine.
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
    raise ImportError(
        "limb_mpc.mujoco_world needs MuJoCo: pip install 'limb_mpc[mujoco]'"
    ) from e

from limb_mpc.mujoco_world._mjcf import FOOT_BOX_M, _chain, mjcf

__all__ = ["Contact", "FINGERPRINT", "MujocoWorld", "run_trial"]


def _fingerprint() -> str:
    import hashlib
    import pathlib

    h = hashlib.sha256()
    for p in sorted(pathlib.Path(__file__).parent.glob("*.py")):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    digest = h.hexdigest()[:16]
    return f"mujoco-{mujoco.__version__}+{digest}"


#: What a trial in this world depends on besides the library's own code
#: (``limb_mpc.evaluate_in`` stores it in each record): MuJoCo's version and
#: a hash of this package's sources (this file and the MJCF's, ``_mjcf``).
FINGERPRINT = _fingerprint()

@dataclasses.dataclass(frozen=True)
class Contact:
    """The contact physics of a MuJoCo world: what the cross-world tuning
    randomises. Defaults are MuJoCo's own soft contact with friction that
    holds a limb (an elliptic cone, ``impratio`` 10)."""

    #: Friction coefficient of pad and limb.
    friction: float = 0.5
    #: MuJoCo's contact ``solref`` time constant, s: the contact's softness.
    time_constant_s: float = 0.005
    #: Damping of each pad's passive rotation, N m s/rad (the Rapier
    #: effectors' 20).
    pad_rotation_damping_nms_per_rad: float = 20.0
    #: Factor on the limb's joint damping.
    joint_damping_scale: float = 1.0
    #: Factor on each pad's face width.
    pad_width_scale: float = 1.0
    #: Whether the paper's leg has its foot on a free ankle.
    foot: bool = True


class MujocoWorld:
    """The limb of a trial configuration (``limb_mpc.trial_config(...)``)
    in MuJoCo, at the trial's start pose, its effectors under it with their
    equilibrium positions at their faces (no force).

    ``contact`` sets the contact physics (:class:`Contact`). The world
    follows the protocol of ``limb_sim::World``: :meth:`sense`,
    :meth:`set_equilibrium`, :meth:`advance`, ``pad_links``,
    ``link_lengths_m``, and the fault hooks :meth:`set_loads`,
    :meth:`add_platform_block`, :meth:`obstacle_force_n`.
    """

    #: The world's fingerprint in records (:data:`FINGERPRINT`).
    fingerprint = FINGERPRINT

    def __init__(self, config: dict, contact: Optional[Contact] = None) -> None:
        if not isinstance(config, dict):
            raise TypeError("`config` must be a trial config dict (limb_mpc.trial_config())")
        self.contact = contact or Contact()
        c = self.contact
        links, foot, pads, platform_top = _chain(config)
        if not c.foot:
            foot = None
        faults_block = (config.get("faults") or {}).get("block")
        block = (faults_block["width_m"], faults_block["height_m"]) if faults_block else (0.02, 0.02)
        self._block_size = block if faults_block else None
        self._platform_top = float(platform_top)
        q0 = [float(v) for v in config["start_rad"]]
        distances = [float(d) for d in config["contact_distances_m"]]
        if len(q0) != len(links) or len(distances) != len(pads):
            raise ConfigError("start_rad and contact_distances_m must fit the limb")
        eff = config["world"]["effector"]
        self._pad_k = [float(p[2]) for p in pads]
        self._pad_d = [float(p[3]) for p in pads]
        self._g = float(config["world"]["gravity_mps2"])
        self._dt = float(config["world"]["dt_s"])
        self._smoothing = int(config["world"]["force_smoothing_steps"])
        self.pad_links = [p[0] for p in pads]
        self.link_lengths_m = [l.length_m for l in links]
        self._eff_mass = float(eff["mass_kg"])
        height = float(eff["height_m"])
        self._height = height
        widths = [p[1] * c.pad_width_scale for p in pads]
        self._widths = widths

        self.xml, self._faces0, self._q_rel0 = mjcf(
            links, foot, pads, q0, distances, widths, height, self._eff_mass, self._dt, self._g, platform_top, block, c
        )
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._hinges = [m.joint(f"joint{j}").dofadr[0] for j in range(len(links))]
        self._hinge_q = [m.joint(f"joint{j}").qposadr[0] for j in range(len(links))]
        self._slides = [
            (m.joint(f"eff{i}x").dofadr[0], m.joint(f"eff{i}z").dofadr[0]) for i in range(len(pads))
        ]
        self._eff_rot = [m.joint(f"eff{i}r").qposadr[0] for i in range(len(pads))]
        self._eff_bodies = [m.body(f"eff{i}").id for i in range(len(pads))]
        self._pad_geoms = [m.geom(f"pad{i}").id for i in range(len(pads))]
        self._face_sites = [m.site(f"face{i}").id for i in range(len(pads))]
        self._limb_geoms = {m.geom(f"limb{j}").id: j for j in range(len(links))}
        if foot is not None and foot["box"]:
            self._limb_geoms[m.geom("foot").id] = len(links) - 1
        self._link_bodies = [m.body(f"link{j}").id for j in range(len(links))]
        self._block = m.geom("block").id
        self._block_mocap = m.body("block").mocapid[0]
        self._block_active = False
        self._pad_q0 = [q0[p[0]] for p in pads]
        mujoco.mj_forward(m, self.data)
        self._x_eq = [self._face(i).copy() for i in range(len(pads))]
        self._loads: tuple[Optional[tuple], float] = (None, 0.0)
        self._history: list = []
        # Each pad's smoothed force and centre of pressure (arrays; sums of
        # them in `_read_forces`).
        self._force: list[Any] = [np.zeros(2) for _ in pads]
        self._cop: list[Any] = [f.copy() for f in self._x_eq]
        self._read_forces()

    # -- geometry -----------------------------------------------------------

    def _face(self, i: int) -> np.ndarray:
        p = self.data.site_xpos[self._face_sites[i]]
        return np.array([p[0], p[2]])

    def _q(self) -> list:
        out, acc = [], 0.0
        for adr in self._hinge_q:
            acc += self.data.qpos[adr] + 0.0
            out.append(acc)
        # The bodies were built turned by their start angles.
        return [a + b for a, b in zip(out, np.cumsum(self._q_rel0))]

    def _pad_forces(self) -> tuple:
        """Each pad's force on the limb (x, z) and its centre of pressure,
        from the constraint solver's contact forces."""
        n = len(self._pad_geoms)
        force = [np.zeros(2) for _ in range(n)]
        moment_points = [np.zeros(2) for _ in range(n)]
        weight = [0.0] * n
        out6 = np.zeros(6)
        pad_index = {g: i for i, g in enumerate(self._pad_geoms)}
        for k in range(self.data.ncon):
            con = self.data.contact[k]
            g1, g2 = con.geom1, con.geom2
            if g1 in pad_index and g2 in self._limb_geoms:
                i, sign = pad_index[g1], 1.0
            elif g2 in pad_index and g1 in self._limb_geoms:
                i, sign = pad_index[g2], -1.0
            else:
                continue
            mujoco.mj_contactForce(self.model, self.data, k, out6)
            frame = con.frame.reshape(3, 3)
            # World force on geom2; on the limb when the limb is geom2.
            f = frame.T @ out6[:3] * sign
            force[i] += np.array([f[0], f[2]])
            w = abs(out6[0])
            moment_points[i] += w * np.array([con.pos[0], con.pos[2]])
            weight[i] += w
        cop = [moment_points[i] / weight[i] if weight[i] > 0 else self._face(i) for i in range(n)]
        return force, cop

    def _read_forces(self) -> None:
        force, cop = self._pad_forces()
        self._history.append((force, cop))
        del self._history[: -self._smoothing]
        k = len(self._history)
        self._force = [sum(h[0][i] for h in self._history) / k for i in range(len(force))]
        self._cop = [sum(h[1][i] for h in self._history) / k for i in range(len(force))]
        self._last_raw = force

    def _normals(self, forces: list) -> list:
        q = self._q()
        return [
            float(-(math.sin(q[l]) * f[0] - math.cos(q[l]) * f[1])) for l, f in zip(self.pad_links, forces)
        ]

    # -- the protocol -------------------------------------------------------

    def sense(self) -> dict:
        """The sensed state (the keys of ``limb_sim::Sensed``)."""
        poses = []
        for i, b in enumerate(self._eff_bodies):
            p = self.data.xpos[b]
            poses.append([p[0], p[2], self._pad_q0[i] + self.data.qpos[self._eff_rot[i]]])
        return {
            "t_s": float(self.data.time),
            "q": np.array(self._q()),
            "contact_m": np.concatenate([self._face(i) for i in range(len(self._pad_geoms))]),
            "force_n": np.concatenate(self._force),
            "pressure_center_m": np.concatenate(self._cop),
            "x_eq": np.concatenate(self._x_eq),
            "effector_pose": np.array(poses),
        }

    def set_equilibrium(self, x_eq: Any) -> None:
        """Move the effectors' equilibrium positions, ``[x0, y0, ...]``, m."""
        v = np.asarray(x_eq, dtype=np.float64)
        if v.shape != (2 * len(self._pad_geoms),) or not np.all(np.isfinite(v)):
            raise ConfigError(f"x_eq must be {2 * len(self._pad_geoms)} finite numbers")
        self._x_eq = [v[2 * i : 2 * i + 2].copy() for i in range(len(self._pad_geoms))]

    def _impedance(self) -> None:
        """The robot's law on each effector: ``K (x_eq - x) - D v + m g``
        (Eq. 23, with the damping opposing motion), on its slides."""
        qfrc = self.data.qfrc_applied
        qfrc[:] = 0.0
        for i, (dx, dz) in enumerate(self._slides):
            x = self._face(i)
            v = np.array([self.data.qvel[dx], self.data.qvel[dz]])
            f = self._pad_k[i] * (self._x_eq[i] - x) - self._pad_d[i] * v
            qfrc[dx] += f[0]
            qfrc[dz] += f[1] + self._eff_mass * self._g
        push, knee = self._loads
        if knee and len(self._hinges) > 1:
            qfrc[self._hinges[1]] += knee
        self.data.xfrc_applied[:] = 0.0
        if push is not None:
            link, d, f = push
            b = self._link_bodies[link]
            q = self._q()[link]
            joint = self.data.xpos[b]
            point = np.array([joint[0] + d * math.cos(q), 0.0, joint[2] + d * math.sin(q)])
            force = np.array([f[0], 0.0, f[1]])
            torque = np.cross(point - self.data.xipos[b], force)
            self.data.xfrc_applied[b, :3] = force
            self.data.xfrc_applied[b, 3:] = torque

    def advance(self, duration_s: float) -> dict:
        """Physics steps of ``dt_s`` for ``duration_s``; the interval's
        smallest and largest normal force of each pad."""
        steps = int(round(float(duration_s) / self._dt))
        n = len(self._pad_geoms)
        peak, low = [-math.inf] * n, [math.inf] * n
        for _ in range(steps):
            self._impedance()
            mujoco.mj_step(self.model, self.data)
            self._read_forces()
            if not all(np.all(np.isfinite(f)) for f in self._last_raw):
                raise SimulationError(f"non-finite contact force at t = {self.data.time:.3f} s")
            for i, f in enumerate(self._normals(self._last_raw)):
                peak[i], low[i] = max(peak[i], f), min(low[i], f)
        return {"peak_normal_force_n": peak, "min_normal_force_n": low}

    # -- faults -------------------------------------------------------------

    def set_loads(self, push: Optional[tuple], knee_torque_nm: float) -> None:
        """A push ``(link, distance_m, [fx, fy])`` and a knee moment, N m."""
        self._loads = (push, float(knee_torque_nm))

    def add_platform_block(self, x_m: float, width_m: float, height_m: float) -> None:
        """Put the trial's block (its ``faults.block``, built with the
        world) on the platform, centred at ``x_m``."""
        if self._block_size is None or not np.allclose(self._block_size, (width_m, height_m)):
            raise ConfigError(
                f"faults.block: this world was built with block {self._block_size}, "
                f"not ({width_m}, {height_m}); build it from the trial's config"
            )
        self.data.mocap_pos[self._block_mocap] = [x_m, 0.0, self._platform_top + 0.5 * height_m]
        self._block_active = True
        mujoco.mj_forward(self.model, self.data)

    def obstacle_force_n(self) -> float:
        """The force the block exerts on the limb at the last step, N."""
        if not self._block_active:
            return 0.0
        total = np.zeros(3)
        out6 = np.zeros(6)
        for k in range(self.data.ncon):
            con = self.data.contact[k]
            if self._block in (con.geom1, con.geom2) and (
                con.geom1 in self._limb_geoms or con.geom2 in self._limb_geoms
            ):
                mujoco.mj_contactForce(self.model, self.data, k, out6)
                total += con.frame.reshape(3, 3).T @ out6[:3]
        return float(np.linalg.norm(total))


def run_trial(
    config: Any = None,
    preset: Optional[_core.Preset] = None,
    limb: Any = None,
    contact: Optional[Contact] = None,
) -> "_core.TrialResult":
    """One trial in MuJoCo: ``config``, ``preset`` and ``limb`` as in
    :func:`limb_mpc.run_trial`, ``contact`` the world's contact physics."""
    cfg = _core.trial_config(config, preset=preset, limb=limb)
    world = MujocoWorld(cfg, contact)
    return _core.run_trial_in(world, cfg)
