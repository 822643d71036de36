//! What the world senses and what is known of its limb: the controller's
//! readings ([`Sensed`]), the true gravity moments, the segments' masses,
//! the outlines for drawing.

use nalgebra::Vector2;
use rapier2d_f64::prelude::*;

use super::{Sensed, SimWorld, V2, na};

impl SimWorld {
    /// Each effector's compressive normal force on the limb at the last
    /// physics step (the contact solver's, unsmoothed), in the frame of the
    /// link it holds, N (none before the first step).
    pub(crate) fn last_step_normal_forces_n(&self) -> impl Iterator<Item = f64> + '_ {
        let raw = self.force_hist.back().map_or(&[][..], |(raw, _)| raw.as_slice());
        self.effectors.iter().zip(raw).map(|(e, f)| {
            let a = self.world.bodies[self.limb.links[e.link]].rotation().angle();
            limb_model::contact::compressive_and_tangential(a, f).0
        })
    }

    /// Relative joint angles, rad (see [`Sensed::joint_angles_rad`]).
    fn joint_angles(&self) -> Vec<f64> {
        let a = |h: RigidBodyHandle| self.world.bodies[h].rotation().angle();
        let wrap =
            |x: f64| (x + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
        let mut out = Vec::with_capacity(self.limb.links.len() + 1);
        let mut parent = self.trunk;
        for &l in &self.limb.links {
            out.push(wrap(a(l) - a(parent)));
            parent = l;
        }
        if let Some((d, rest)) = self.limb.distal {
            out.push(wrap(a(d) - a(parent) - rest));
        }
        out
    }

    /// Everything the controller and the logs need, at the current time.
    pub fn sense(&self) -> Sensed {
        let body = |h: RigidBodyHandle| &self.world.bodies[h];
        let q = self.limb.links.iter().map(|&l| body(l).rotation().angle()).collect();
        let n = self.effectors.len();
        let count = self.force_hist.len().max(1) as f64;
        let (mut avg, mut moment) = (vec![Vector2::zeros(); n], vec![0.0; n]);
        for (f, m) in &self.force_hist {
            for i in 0..n {
                avg[i] += f[i] / count;
                moment[i] += m[i] / count;
            }
        }
        let pose = |i: usize| {
            let b = body(self.effectors[i].body);
            let t = b.translation();
            [t.x, t.y, b.rotation().angle()]
        };
        let anchor_error = self
            .anchors
            .iter()
            .map(|a| {
                let p1 = body(a.body1).position().transform_point(a.local1);
                let p2 = body(a.body2).position().transform_point(a.local2);
                (p1 - p2).length()
            })
            .fold(0.0, f64::max);
        Sensed {
            t_s: self.t_s,
            q,
            contact_m: (0..n).map(|i| na(self.face_center(i))).collect(),
            pressure_center_m: (0..n).map(|i| self.pressure_center(i, avg[i], moment[i])).collect(),
            force_n: avg,
            impedance_n: self.effectors.iter().map(|e| e.impedance_n).collect(),
            effector_pose: (0..n).map(pose).collect(),
            x_eq: self.equilibrium(),
            trunk_displacement_m: (body(self.trunk).translation() - self.trunk_start).length(),
            joint_anchor_error_m: anchor_error,
            joint_angles_rad: self.joint_angles(),
        }
    }

    /// Mass (kg) and world centre of mass (m) of each segment of the limb:
    /// its links from the base out, then the distal segment (the leg's
    /// thigh, shank and foot).
    pub fn segments(&self) -> Vec<(f64, Vector2<f64>)> {
        self.limb
            .links
            .iter()
            .chain(self.limb.distal.as_ref().map(|(d, _)| d))
            .map(|&h| {
                let b = &self.world.bodies[h];
                (b.mass(), na(b.center_of_mass()))
            })
            .collect()
    }

    /// The limb's true gravity moments at the current pose, `[along, across]`
    /// per link, N m, in the form the planar model and
    /// `limb_mpc::GravityEstimator` use: the gravity torque on link `j` in
    /// absolute angles is `G_j cos q_j + G'_j sin q_j`. Computed from the
    /// bodies' masses and centres of mass as Rapier holds them: for link `j`
    /// its own segment and everything beyond it at its distal joint, for the
    /// last link the distal segment where it hangs now (the leg's foot
    /// against its ankle limit loads the shank with its offset too, which the
    /// model's lumped foot leaves out).
    pub fn gravity_moments_nm(&self) -> Vec<[f64; 2]> {
        let g = self.cfg.gravity_mps2;
        let segs = self.segments();
        let joints = self.joint_positions();
        let m = self.limb.links.len();
        let angle = |h: RigidBodyHandle| self.world.bodies[h].rotation().angle();
        // Along and across link j's axis, for a mass at `c` measured from
        // the joint `o`: G += g m (c - o).u, G' -= g m (c - o).n.
        let moment = |q: f64, o: Vector2<f64>, parts: &[(f64, Vector2<f64>)]| {
            let (u, n) = (Vector2::new(q.cos(), q.sin()), Vector2::new(-q.sin(), q.cos()));
            parts
                .iter()
                .fold([0.0, 0.0], |[a, b], (m, c)| [a + g * m * (c - o).dot(&u), b - g * m * (c - o).dot(&n)])
        };
        (0..m)
            .map(|j| {
                let parts: Vec<(f64, Vector2<f64>)> = if j + 1 < m {
                    let beyond = segs[j + 1..].iter().skip(1).fold(segs[j + 1].0, |acc, s| acc + s.0);
                    vec![segs[j], (beyond, joints[j + 1])]
                } else {
                    segs[j..].to_vec()
                };
                moment(angle(self.limb.links[j]), joints[j], &parts)
            })
            .collect()
    }

    /// World position of each link's proximal joint (the leg's hip and
    /// knee), m.
    pub fn joint_positions(&self) -> Vec<Vector2<f64>> {
        self.limb.links.iter().map(|&l| na(self.world.bodies[l].translation())).collect()
    }

    /// Total mass of the limb (its links and the distal segment), kg.
    pub fn limb_mass_kg(&self) -> f64 {
        self.segments().iter().map(|s| s.0).sum()
    }

    /// World-frame outline of the limb's segments and of the effectors, for
    /// drawing.
    pub fn outlines(&self) -> Vec<Vec<Vector2<f64>>> {
        let mut out = Vec::new();
        for c in self.limb.colliders.iter().copied().chain(self.effectors.iter().map(|e| e.collider)) {
            let col = &self.world.colliders[c];
            let pos = col.position();
            let pts: Vec<Vector2<f64>> = if let Some(poly) = col.shape().as_convex_polygon() {
                poly.points().iter().map(|p| na(pos.transform_point(*p))).collect()
            } else if let Some(cub) = col.shape().as_cuboid() {
                let h = cub.half_extents;
                [V2::new(-h.x, -h.y), V2::new(h.x, -h.y), V2::new(h.x, h.y), V2::new(-h.x, h.y)]
                    .iter()
                    .map(|p| na(pos.transform_point(*p)))
                    .collect()
            } else {
                Vec::new()
            };
            out.push(pts);
        }
        out
    }
}

impl From<&Sensed> for limb_mpc::MpcState {
    /// The controller's view of the sensed state: the stacked vectors of
    /// Eq. 1 (`limb_model::points::stack`).
    fn from(s: &Sensed) -> Self {
        use limb_model::points::stack;
        limb_mpc::MpcState {
            q: limb_model::Vector::from_column_slice(&s.q),
            x: stack(&s.contact_m),
            f: stack(&s.force_n),
            x_eq: stack(&s.x_eq),
        }
    }
}

/// Points as the flat row `[x0, y0, x1, y1, ...]` of a record or an
/// observation.
pub fn flat(points: &[Vector2<f64>]) -> Vec<f64> {
    points.iter().flat_map(|p| [p.x, p.y]).collect()
}
