//! [`SpatialWorld`]: the Rapier 3D world of a [`SpatialWorldConfig`]: the
//! spatial leg (capsule thigh and shank, a spherical hip fixed in space, a
//! hinged knee), two box pads under it on Cartesian impedances, a bed
//! below; stepped at the physics rate and sensed as a robot would (joint
//! angles, each pad's force on the limb as an F/T sensor reads it, the
//! pads' positions).

use std::collections::VecDeque;

use limb_model::spatial::DIM3;
use limb_model::{SpatialModel, Vector};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

use crate::angles::{about_z, zyx};
use crate::config::SpatialWorldConfig;
use crate::error::{Sim3dError, config_err};

mod build;

/// Rapier's 3-vector (glam).
type V3 = rapier3d_f64::math::Vector;
/// Rapier's rotation (glam's quaternion).
type Rot = rapier3d_f64::math::Rotation;

fn na(v: V3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn gl(v: &Vector3<f64>) -> V3 {
    V3::new(v.x, v.y, v.z)
}

fn to_rot(m: &Matrix3<f64>) -> Rot {
    let q = UnitQuaternion::from_matrix(m);
    Rot::from_xyzw(q.i, q.j, q.k, q.w)
}

fn to_matrix(r: &Rot) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(r.w, r.x, r.y, r.z)).to_rotation_matrix().into_inner()
}

/// Collision groups: the bed (1), the leg (2), the pads (3). The leg's
/// links do not touch each other (the knee holds them); the pads touch
/// only the leg.
const G_BED: Group = Group::GROUP_1;
const G_LEG: Group = Group::GROUP_2;
const G_PAD: Group = Group::GROUP_3;

/// The thickness of the flat slab under each link, m: thin against the
/// link's radius, thick enough for the contact solver.
pub const SLAB_THICKNESS_M: f64 = 0.01;

/// The world's leg's joint coordinates (`SpatialModel::leg()`'s: the hip's
/// three, the knee), the length of [`SpatialWorld::joint_angles`].
pub(crate) const JOINT_COORDINATES: usize = 4;

/// One pad: its body, the link it holds, its rotation relative to that
/// link, and what the impedance and the contact did at the last step.
#[derive(Debug, Clone)]
struct Pad {
    body: RigidBodyHandle,
    collider: ColliderHandle,
    link: usize,
    /// The point on the link the pad's face centre started at (link frame).
    contact_local_m: Vector3<f64>,
    x_eq: Vector3<f64>,
    /// The impedance force applied this step (with the weight's
    /// compensation), N.
    applied_n: Vector3<f64>,
}

/// What the controller can measure.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialSensed {
    /// Simulated time, s.
    pub t_s: f64,
    /// The joint coordinates of `SpatialModel::leg()`: hip flexion,
    /// abduction, rotation, knee, rad.
    pub q: Vector,
    /// Each pad's force on the limb (stacked `3n`), averaged over
    /// `force_smoothing_steps` steps, N.
    pub forces_n: Vector,
    /// Where each pad's normal force acts across its face (from the face's
    /// centre line, towards the link frame's `+z`), averaged like
    /// `forces_n`, m.
    pub pressure_offsets_m: Vec<f64>,
    /// Where each pad's normal force acts along its face (from the face's
    /// centre, along the pad frame's `+x`: along the link towards its tip),
    /// averaged like `forces_n`, m (an F/T sensor's moment gives both);
    /// empty: not measured (a world without the sensor).
    pub pressure_along_m: Vec<f64>,
    /// The centres of the pads' faces (stacked `3n`), m.
    pub contact_m: Vector,
    /// The effectors' equilibrium positions (stacked `3n`), m.
    pub x_eq: Vector,
}

/// Where on its face a pad's force acts, m: across, along.
type FacePoint = [f64; 2];

/// The 3D world.
pub struct SpatialWorld {
    cfg: SpatialWorldConfig,
    model: SpatialModel,
    world: PhysicsWorld,
    links: Vec<RigidBodyHandle>,
    link_colliders: Vec<ColliderHandle>,
    pads: Vec<Pad>,
    /// The last steps' forces of the pads on the limb and their centres of
    /// pressure on the face.
    history: VecDeque<(Vec<Vector3<f64>>, Vec<FacePoint>)>,
    t_s: f64,
}

impl std::fmt::Debug for SpatialWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpatialWorld").field("t_s", &self.t_s).finish()
    }
}

impl SpatialWorld {
    /// The configuration.
    pub fn config(&self) -> &SpatialWorldConfig {
        &self.cfg
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// How many pads hold the limb.
    pub fn num_pads(&self) -> usize {
        self.pads.len()
    }

    /// The centre of pad `i`'s face, m.
    fn face_center(&self, i: usize) -> Vector3<f64> {
        let b = &self.world.bodies[self.pads[i].body];
        let r = to_matrix(b.rotation());
        // The face is the box's side towards the limb: `+y` of the pad's
        // frame (the link's frame at the start, whose contact normal is -y).
        na(b.translation()) + r * Vector3::new(0.0, 0.5 * self.cfg.effector.height_m, 0.0)
    }

    /// One physics step: each pad's impedance `K (x_eq - x) - D x_dot` plus
    /// its weight, its rotation servoed to the link's, Rapier, and each
    /// pad's force on the limb from its momentum (`m dv/dt` less the forces
    /// applied: what an F/T sensor between pad and limb reads).
    pub fn step(&mut self) -> Result<(), Sim3dError> {
        let e = self.cfg.effector.clone();
        let g = self.cfg.gravity_mps2;
        let mut before = Vec::with_capacity(self.pads.len());
        // The pads turn with the limb's flexion and abduction and hold their
        // roll: the limb's pose with the hip's rotation at zero.
        let mut level = self.joint_angles();
        level[2] = 0.0;
        let level = self.model.pose(&level)?;
        for i in 0..self.pads.len() {
            let x = self.face_center(i);
            let target = level.rotations[self.pads[i].link];
            let pad = &mut self.pads[i];
            let body = &mut self.world.bodies[pad.body];
            let v = na(body.linvel());
            let weight = Vector3::new(0.0, body.mass() * g, 0.0);
            let f = (pad.x_eq - x) * e.stiffness_n_per_m - v * e.damping_ns_per_m + weight;
            body.reset_forces(true);
            body.add_force(gl(&f), true);
            pad.applied_n = f;
            // Rotation error as a rotation vector, in the world frame; its
            // pitch (about the pad's lateral axis, its frame's z) is left
            // to the contact, against a damper, as the planar world's
            // passive pads: a face held in pitch would carry a moment along
            // the link by where its pressure sits, which no model of the
            // contact as points across the face has.
            let r = to_matrix(body.rotation());
            let err = nalgebra::Rotation3::from_matrix_unchecked(target * r.transpose());
            let lateral = r * Vector3::z();
            let servo = err.scaled_axis() * e.rotation_rate_per_s;
            let pitch_rate = na(body.angvel()).dot(&lateral);
            let w = servo - lateral * servo.dot(&lateral) + lateral * pitch_rate;
            body.set_angvel(gl(&w), true);
            body.reset_torques(true);
            body.add_torque(gl(&(lateral * (-e.rotational_damping_nms_per_rad * pitch_rate))), true);
            before.push(v);
        }
        self.world.step();
        self.t_s += self.cfg.dt_s;
        let (mut forces, mut offsets) = if self.history.len() >= self.cfg.force_smoothing_steps {
            self.history.pop_front().unwrap_or_default()
        } else {
            (Vec::with_capacity(self.pads.len()), Vec::with_capacity(self.pads.len()))
        };
        forces.clear();
        offsets.clear();
        for i in 0..self.pads.len() {
            offsets.push(self.pressure_offset_m(i));
        }
        for (pad, v0) in self.pads.iter().zip(&before) {
            let body = &self.world.bodies[pad.body];
            let m = body.mass();
            // m dv/dt = applied + gravity + contact: the contact on the pad,
            // and its opposite on the limb.
            let dv = na(body.linvel()) - v0;
            let gravity = Vector3::new(0.0, -m * self.cfg.gravity_mps2, 0.0);
            let on_pad = dv * (m / self.cfg.dt_s) - pad.applied_n - gravity;
            forces.push(-on_pad);
        }
        if !forces.iter().all(|f| f.iter().all(|c| c.is_finite())) {
            return Err(Sim3dError::Simulation(format!("non-finite contact force at t = {:.3} s", self.t_s)));
        }
        self.history.push_back((forces, offsets));
        Ok(())
    }

    /// Where pad `i`'s normal force acts on its face at the last step, m:
    /// across it (along the pad frame's `z`, from the face's centre line)
    /// and along it (its `x`), the mean of the contact points weighted by
    /// the solver's normal impulses, as an F/T sensor's moment gives it. 0
    /// without contact.
    fn pressure_offset_m(&self, i: usize) -> [f64; 2] {
        let pad = &self.pads[i];
        let pose = self.world.bodies[pad.body].position();
        let (mut total, mut moment, mut along) = (0.0, 0.0, 0.0);
        for &leg in &self.link_colliders {
            let Some(pair) = self.world.narrow_phase.contact_pair(pad.collider, leg) else { continue };
            let pos1 = self.world.colliders[pair.collider1].position();
            for m in pair.solver_manifolds() {
                for p in &m.points {
                    let local = pose.inverse_transform_point(pos1.transform_point(p.local_p1));
                    total += p.data.impulse;
                    moment += p.data.impulse * local.z;
                    along += p.data.impulse * local.x;
                }
            }
        }
        if total > 0.0 { [moment / total, along / total] } else { [0.0, 0.0] }
    }

    /// `n` physics steps.
    pub fn step_n(&mut self, n: usize) -> Result<(), Sim3dError> {
        (0..n).try_for_each(|_| self.step())
    }

    /// The joint coordinates now: the hip's z-y-x angles of the thigh
    /// (the pelvis does not turn), the knee's of the shank relative to it.
    pub fn joint_angles(&self) -> Vector {
        Vector::from_row_slice(&self.joint_angles_now())
    }

    /// [`Self::joint_angles`] without an allocation (read at every physics
    /// step of an advance).
    pub(crate) fn joint_angles_now(&self) -> [f64; JOINT_COORDINATES] {
        let r0 = to_matrix(self.world.bodies[self.links[0]].rotation());
        let r1 = to_matrix(self.world.bodies[self.links[1]].rotation());
        let [a, b, c] = zyx(&r0);
        [a, b, c, about_z(&(r0.transpose() * r1))]
    }

    /// Each pad's force on the limb at the last step, N (stacked `3n`).
    pub fn last_forces_n(&self) -> Vector {
        let mut out = Vector::zeros(DIM3 * self.pads.len());
        if let Some((last, _)) = self.history.back() {
            for (i, f) in last.iter().enumerate() {
                out.fixed_rows_mut::<3>(DIM3 * i).copy_from(f);
            }
        }
        out
    }

    /// Pad `i`'s compressive normal force on the limb at the last step
    /// (along the link surface's inward normal), N.
    pub fn normal_force_n(&self, i: usize) -> f64 {
        // Read off the last step's forces (this runs every physics step).
        let f = self.history.back().map_or_else(Vector3::zeros, |(forces, _)| forces[i]);
        let r = to_matrix(self.world.bodies[self.links[self.pads[i].link]].rotation());
        // The limb's outward normal under the link is -y of its frame.
        (r * Vector3::new(0.0, 1.0, 0.0)).dot(&f)
    }

    /// How far pad `i`'s face centre has moved on its link from where it
    /// started, m (slip, in the link's frame).
    pub fn slip_m(&self, i: usize) -> f64 {
        let link = &self.world.bodies[self.links[self.pads[i].link]];
        let local = link.position().inverse_transform_point(gl(&self.face_center(i)));
        let d = na(local) - self.pads[i].contact_local_m;
        // Along the surface: the link's axis and across it.
        d.x.hypot(d.z)
    }

    /// Set the effectors' equilibrium positions (stacked `3n`, m).
    pub fn set_equilibrium(&mut self, x_eq: &Vector) -> Result<(), Sim3dError> {
        if x_eq.len() != DIM3 * self.pads.len() || !x_eq.iter().all(|v| v.is_finite()) {
            return Err(config_err("x_eq", format!("needs {} finite coordinates", DIM3 * self.pads.len())));
        }
        for (i, pad) in self.pads.iter_mut().enumerate() {
            pad.x_eq = x_eq.fixed_rows::<3>(DIM3 * i).into_owned();
        }
        Ok(())
    }

    /// What the controller measures now.
    pub fn sense(&self) -> SpatialSensed {
        let n = self.pads.len();
        let mut forces = Vector::zeros(DIM3 * n);
        let mut offsets = vec![0.0; n];
        let mut along = vec![0.0; n];
        for (step, cop) in &self.history {
            for (i, f) in step.iter().enumerate() {
                let mut fi = forces.fixed_rows_mut::<3>(DIM3 * i);
                fi += f;
                offsets[i] += cop[i][0];
                along[i] += cop[i][1];
            }
        }
        let steps = self.history.len().max(1) as f64;
        forces /= steps;
        offsets.iter_mut().chain(along.iter_mut()).for_each(|o| *o /= steps);
        let mut contact = Vector::zeros(DIM3 * n);
        let mut x_eq = Vector::zeros(DIM3 * n);
        for i in 0..n {
            contact.fixed_rows_mut::<3>(DIM3 * i).copy_from(&self.face_center(i));
            x_eq.fixed_rows_mut::<3>(DIM3 * i).copy_from(&self.pads[i].x_eq);
        }
        SpatialSensed {
            t_s: self.t_s,
            q: self.joint_angles(),
            forces_n: forces,
            pressure_offsets_m: offsets,
            pressure_along_m: along,
            contact_m: contact,
            x_eq,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worlds_joint_coordinates_are_the_models() {
        assert_eq!(limb_model::SpatialModel::leg().num_dofs(), JOINT_COORDINATES);
    }
}
