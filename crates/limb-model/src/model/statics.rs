//! The statics of a [`LimbModel`]: gravity's potential and moments (the
//! replacement of the paper's Eq. 20), the passive moments `h(q)` of Eq. 5
//! and their derivatives.

use nalgebra::Vector2;

use super::LimbModel;
use crate::error::{ModelError, check_len};
use crate::pose::{Pose, along};
use crate::{Matrix, Vector};

impl LimbModel {
    /// Gravitational potential energy `V(q) = g_a sum_k m_k y_k`, J, where
    /// `y_k` is the height of link `k`'s centre of mass above the base.
    pub fn potential_energy(&self, q: &Vector) -> Result<f64, ModelError> {
        self.check_q(q)?;
        let mut base_y = 0.0;
        let mut v = 0.0;
        for (link, &a) in self.params.links.iter().zip(q.iter()) {
            v += link.mass_kg * (base_y + link.com_m * a.sin());
            base_y += link.length_m * a.sin();
        }
        Ok(self.params.gravity_mps2 * v)
    }

    /// The gravity vector `g(q) = dV/dq`, N m, in absolute link angles:
    /// `g_j = g_a cos q_j (m_j c_j + L_j sum_{k > j} m_k)`. This replaces the
    /// paper's Eq. 20, whose first row is written for relative joint angles
    /// (its `m_t c_t + L_t m_s` row is right only for absolute angles with
    /// the shank's term `m_s c_s cos q_s` in both rows).
    pub fn gravity(&self, q: &Vector) -> Result<Vector, ModelError> {
        self.check_q(q)?;
        Ok(Vector::from_fn(self.num_links(), |j, _| self.gravity_moment(j) * q[j].cos()))
    }

    /// [`Self::gravity`] at a pose, into `out` (its storage reused).
    pub fn gravity_into(&self, pose: &Pose, out: &mut Vector) -> Result<(), ModelError> {
        self.check_pose(pose)?;
        let m = self.num_links();
        if out.len() != m {
            *out = Vector::zeros(m);
        }
        for j in 0..m {
            out[j] = self.gravity_moment(j) * pose.along(j).x;
        }
        Ok(())
    }

    /// `dg/dq`, N m/rad, `m x m` (diagonal in absolute angles).
    pub fn gravity_jacobian(&self, q: &Vector) -> Result<Matrix, ModelError> {
        self.check_q(q)?;
        let m = self.num_links();
        let mut out = Matrix::zeros(m, m);
        self.add_gravity_jacobian(|j| along(q[j]), &mut out);
        Ok(out)
    }

    /// `out += dg/dq` (`m x m`, [`Self::gravity_jacobian`]) at a pose.
    pub fn add_gravity_jacobian_at(&self, pose: &Pose, out: &mut Matrix) -> Result<(), ModelError> {
        self.check_pose(pose)?;
        let m = self.num_links();
        check_len("out (rows)", m, out.nrows())?;
        check_len("out (columns)", m, out.ncols())?;
        self.add_gravity_jacobian(|j| pose.along(j), out);
        Ok(())
    }

    /// `out += dg/dq` (its diagonal), from each link's direction `u(q_j)`.
    pub(crate) fn add_gravity_jacobian(&self, along: impl Fn(usize) -> Vector2<f64>, out: &mut Matrix) {
        for j in 0..self.num_links() {
            out[(j, j)] -= self.gravity_moment(j) * along(j).y;
        }
    }

    /// `g_a (m_j c_j + L_j sum_{k>j} m_k)`, N m: the moment of link `j` and
    /// everything distal to it when link `j` is horizontal.
    pub(crate) fn gravity_moment(&self, j: usize) -> f64 {
        let l = &self.params.links[j];
        self.params.gravity_mps2 * (l.mass_kg * l.com_m + l.length_m * self.distal_mass_kg[j])
    }

    /// Passive torques `h(q)`, N m (Eq. 5): the [`crate::PassiveModel`]'s
    /// times [`crate::LimbParams::passive_scale`].
    pub fn passive_torque(&self, q: &Vector) -> Result<Vector, ModelError> {
        self.check_q(q)?;
        let mut h = self.params.passive.torque(q);
        h *= self.params.passive_scale;
        Ok(h)
    }

    /// [`Self::passive_torque`] at a pose, into `out` (its storage reused).
    pub fn passive_torque_into(&self, pose: &Pose, out: &mut Vector) -> Result<(), ModelError> {
        self.check_pose(pose)?;
        self.params.passive.torque_into(pose.q(), out);
        *out *= self.params.passive_scale;
        Ok(())
    }

    /// `dh/dq`, N m/rad, `m x m`.
    pub fn passive_jacobian(&self, q: &Vector) -> Result<Matrix, ModelError> {
        self.check_q(q)?;
        let mut d = self.params.passive.jacobian(q);
        d *= self.params.passive_scale;
        Ok(d)
    }

    /// [`Self::passive_jacobian`] at a pose, into `out` (its storage reused).
    pub fn passive_jacobian_into(&self, pose: &Pose, out: &mut Matrix) -> Result<(), ModelError> {
        self.check_pose(pose)?;
        self.params.passive.jacobian_into(pose.q(), out);
        *out *= self.params.passive_scale;
        Ok(())
    }

    /// `g(q) + h(q)`: the generalised force the contacts must supply in
    /// static equilibrium (Eq. 5), N m.
    pub fn static_load(&self, q: &Vector) -> Result<Vector, ModelError> {
        Ok(self.gravity(q)? + self.passive_torque(q)?)
    }
}
