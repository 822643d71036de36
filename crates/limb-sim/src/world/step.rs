//! The world's 1 kHz step: the effectors' impedance law (Eq. 23) and
//! rotation servo, the joints' moments (passive and injected), Rapier, and
//! the contact forces on the limb read from the solver.

use nalgebra::Vector2;
use rapier2d_f64::prelude::*;

use super::{SimWorld, V2, na};
use crate::config::EffectorRotation;
use crate::error::SimError;

impl SimWorld {
    /// Advance one physics step: the impedance law (Eq. 23 with the damping
    /// sign corrected: damping opposes motion; the rotational damper of Eq. 24
    /// is the body's implicit angular damping), then Rapier, then the
    /// contact-force reading.
    pub fn step(&mut self) -> Result<(), SimError> {
        let e = &self.cfg.effector;
        let g = self.cfg.gravity_mps2;
        for i in 0..self.effectors.len() {
            let x = self.face_center(i);
            let eff = &mut self.effectors[i];
            let body = &mut self.world.bodies[eff.body];
            let v = body.linvel();
            // f = K (x_eq - x) - D x_dot + G_hat, G_hat = m g upward.
            let law = &eff.law;
            let f = (eff.x_eq - x) * law.stiffness_n_per_m - v * law.damping_ns_per_m
                + V2::new(0.0, body.mass() * g);
            body.reset_forces(true);
            body.add_force(f, true);
            eff.impedance_n = na(f - V2::new(0.0, body.mass() * g));
        }
        if let EffectorRotation::Servo { rate_per_s } = e.rotation {
            for eff in &self.effectors {
                let target = self.world.bodies[self.limb.links[eff.link]].rotation().angle() + eff.offset_rad;
                let body = &mut self.world.bodies[eff.body];
                let err = (target - body.rotation().angle() + std::f64::consts::PI)
                    .rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                body.set_angvel(rate_per_s * err, true);
            }
        }
        for &h in &self.limb.links {
            let b = &mut self.world.bodies[h];
            b.reset_forces(true);
            b.reset_torques(true);
        }
        self.apply_joint_moments();
        if let Some((link, d, f)) = self.loads.push {
            let b = &mut self.world.bodies[self.limb.links[link]];
            let point = b.position().transform_point(V2::new(d, 0.0));
            b.add_force_at_point(V2::new(f[0], f[1]), point, true);
        }
        self.world.step();
        self.t_s += self.cfg.dt_s;
        // The window holds at most `force_smoothing_steps` readings; once it
        // is full the oldest one's buffers hold this step's (no allocation
        // per physics step).
        let (mut raw, mut moments) = if self.force_hist.len() >= self.cfg.force_smoothing_steps {
            self.force_hist.pop_front().unwrap_or_default()
        } else {
            (Vec::with_capacity(self.effectors.len()), Vec::with_capacity(self.effectors.len()))
        };
        raw.clear();
        moments.clear();
        for i in 0..self.effectors.len() {
            let (f, m) = self.contact_force_on_leg(i);
            raw.push(f);
            moments.push(m);
        }
        if !(raw.iter().all(|f| f.iter().all(|c| c.is_finite())) && moments.iter().all(|m| m.is_finite())) {
            return Err(SimError::Simulation(format!("non-finite contact force at t = {:.3} s", self.t_s)));
        }
        self.force_hist.push_back((raw, moments));
        Ok(())
    }

    /// The moment at joint `j` this step, N m: joint `j` (between link `j`
    /// and its parent, the trunk for joint 0) carries `M_j`, its passive
    /// moment (`passive`, from [`SimWorld::passive_moments_nm`]) plus the
    /// loads' moment at joint 1 (the knee, [`LimbLoads::knee_torque_nm`]).
    fn joint_moment_nm(&self, passive: Option<&[f64]>, j: usize) -> f64 {
        let p = passive.map_or(0.0, |p| p[j]);
        if j == 1 { p + self.loads.knee_torque_nm } else { p }
    }

    /// The joints' moments ([`SimWorld::joint_moment_nm`]) as body torques:
    /// `+M_j` on link `j` and `-M_j` on its parent, so that link `j` feels
    /// `M_j - M_{j+1}` and the trunk `-M_0`. Allocates only for a limb with
    /// passive moments (this runs every physics step).
    fn apply_joint_moments(&mut self) {
        let passive = self.passive_moments_nm();
        let passive = passive.as_deref();
        let m = self.limb.links.len();
        let first = self.joint_moment_nm(passive, 0);
        let mut here = first;
        for j in 0..m {
            let beyond = if j + 1 < m { self.joint_moment_nm(passive, j + 1) } else { 0.0 };
            let link = self.limb.links[j];
            self.world.bodies[link].add_torque(here - beyond, true);
            here = beyond;
        }
        let t = &mut self.world.bodies[self.trunk];
        t.reset_torques(true);
        t.add_torque(-first, true);
    }

    /// The limb's passive joint moments (`RagdollConfig::passive`, or the
    /// limb's `passive`), `None` without them: with `h` the model's `h(q)`
    /// at the link angles relative to the trunk, joint `j` carries
    /// `M_j = -(h_j + ... + h_{m-1})`, so that link `j` feels
    /// `M_j - M_{j+1} = -h_j` (`limb_model::PassiveModel`; the leg's hip
    /// `M_H = -(h_t + h_s)` and knee flexion moment `-M_1 = h_s`).
    fn passive_moments_nm(&self) -> Option<Vec<f64>> {
        let (passive, scale) = self.limb.passive;
        if passive == limb_model::PassiveModel::None {
            return None;
        }
        let angle = |h: RigidBodyHandle| self.world.bodies[h].rotation().angle();
        let trunk = angle(self.trunk);
        let links = &self.limb.links;
        let q = limb_model::Vector::from_iterator(links.len(), links.iter().map(|&l| angle(l) - trunk));
        let h = passive.torque(&q) * scale;
        // Sums from the distal end: s_j = h_j + s_{j+1}, M_j = -s_j.
        let m = links.len();
        let mut sums = vec![0.0; m];
        for j in (0..m).rev() {
            sums[j] = if j + 1 < m { h[j] + sums[j + 1] } else { h[j] };
        }
        Some(sums.iter().map(|s| -s).collect())
    }

    /// Advance `n` physics steps.
    pub fn step_n(&mut self, n: usize) -> Result<(), SimError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// The force effector `i` applies to the leg at the last step, from the
    /// contact solver's impulses: for each solver contact point, the normal
    /// impulse along the manifold normal plus the friction impulse along its
    /// tangent `[-n_y, n_x]` (Rapier's 2-D basis), divided by `dt`. The
    /// impulses act on collider 1 of the pair, along `-normal`. With it, the
    /// moment of those forces about the face's centre, N m.
    fn contact_force_on_leg(&self, i: usize) -> (Vector2<f64>, f64) {
        let eff = self.effectors[i].collider;
        let face = self.face_center(i);
        let (mut total, mut moment) = (V2::ZERO, 0.0);
        for &leg in &self.limb.colliders {
            let Some(pair) = self.world.narrow_phase.contact_pair(eff, leg) else { continue };
            // Sign: +1 if the leg is collider 1 of the pair.
            let sign = if pair.collider1 == leg { 1.0 } else { -1.0 };
            let pos1 = self.world.colliders[pair.collider1].position();
            for m in pair.solver_manifolds() {
                let n = m.data.normal;
                let t = V2::new(-n.y, n.x);
                for p in &m.points {
                    let f = (n * p.data.impulse + t * p.data.tangent_impulse[0]) * (-sign);
                    total += f;
                    moment += (pos1.transform_point(p.local_p1) - face).perp_dot(f);
                }
            }
        }
        (na(total / self.cfg.dt_s), moment / self.cfg.dt_s)
    }
}
