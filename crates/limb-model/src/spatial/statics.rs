//! The spatial chain's statics: its potential energy, gravity and their
//! derivatives, and the derivative of `J^T f` with the forces held.

use nalgebra::Vector3;

use super::{DIM3, SpatialModel, SpatialPose};
use crate::error::{ModelError, check_len};
use crate::{Matrix, Vector};

impl SpatialModel {
    /// Gravitational potential energy `V = -sum_k m_k g . c_k`, J, with `c_k`
    /// link `k`'s centre of mass.
    pub fn potential_energy(&self, q: &Vector) -> Result<f64, ModelError> {
        let pose = self.pose(q)?;
        Ok(self
            .links
            .iter()
            .enumerate()
            .map(|(k, l)| -l.mass_kg * self.gravity_mps2.dot(&Self::point(&pose, k, &l.com_m)))
            .sum())
    }

    /// The gravity vector `G = dV/dq`, N m (the `g(q)` of Eq. 5).
    pub fn gravity(&self, q: &Vector) -> Result<Vector, ModelError> {
        Ok(self.gravity_at(&self.pose(q)?))
    }

    /// Link `k`'s share of [`Self::gravity`], N m (the vector sums these
    /// over the links): `-J_c(q)^T m_k g` at its centre of mass `c`.
    pub fn link_gravity(&self, q: &Vector, k: usize) -> Result<Vector, ModelError> {
        let Some(l) = self.links.get(k) else {
            return Err(ModelError::DimensionMismatch { what: "link", expected: self.num_links(), got: k });
        };
        let pose = self.pose(q)?;
        let c = Self::point(&pose, k, &l.com_m);
        Ok(-(self.point_jacobian(&pose, k, &c).transpose() * (l.mass_kg * self.gravity_mps2)))
    }

    /// [`Self::gravity`] at a pose.
    pub(super) fn gravity_at(&self, pose: &SpatialPose) -> Vector {
        let mut g = Vector::zeros(self.num_dofs());
        for (k, l) in self.links.iter().enumerate() {
            let c = Self::point(pose, k, &l.com_m);
            g -= self.point_jacobian(pose, k, &c).transpose() * (l.mass_kg * self.gravity_mps2);
        }
        g
    }

    /// `out += sum_i w_i . d^2 x_i / dq dq` over the points `x_i` on links
    /// `k_i` with weights `w_i` (symmetric: each pair once, mirrored).
    pub(super) fn add_weighted_hessians(
        &self,
        pose: &SpatialPose,
        points: impl Iterator<Item = (usize, Vector3<f64>, Vector3<f64>)>,
        out: &mut Matrix,
    ) {
        let m = self.num_dofs();
        for (k, x, w) in points {
            for i in 0..m {
                for j in i..m {
                    let v = w.dot(&self.point_hessian(pose, k, &x, i, j));
                    out[(i, j)] += v;
                    if i != j {
                        out[(j, i)] += v;
                    }
                }
            }
        }
    }

    /// `dG/dq`, N m/rad, `m x m` (symmetric: the potential's Hessian).
    pub fn gravity_jacobian(&self, q: &Vector) -> Result<Matrix, ModelError> {
        let pose = self.pose(q)?;
        let mut out = Matrix::zeros(self.num_dofs(), self.num_dofs());
        self.add_gravity_jacobian(&pose, &mut out);
        Ok(out)
    }

    /// `out += dG/dq` at a pose.
    pub(super) fn add_gravity_jacobian(&self, pose: &SpatialPose, out: &mut Matrix) {
        let coms = self
            .links
            .iter()
            .enumerate()
            .map(|(k, l)| (k, Self::point(pose, k, &l.com_m), -l.mass_kg * self.gravity_mps2));
        self.add_weighted_hessians(pose, coms, out);
    }

    /// `d(J^T f)/dq`, `m x m`, at fixed forces `forces_n` (stacked `3n`, N):
    /// the term Eq. 16's paper form drops.
    pub fn jacobian_transpose_derivative(&self, q: &Vector, forces_n: &Vector) -> Result<Matrix, ModelError> {
        check_len("forces_n", DIM3 * self.num_contacts(), forces_n.len())?;
        let pose = self.pose(q)?;
        let mut out = Matrix::zeros(self.num_dofs(), self.num_dofs());
        self.add_jacobian_transpose_derivative(&pose, forces_n, 1.0, &mut out);
        Ok(out)
    }

    /// `out += sign d(J^T f)/dq` at a pose (`forces_n` of the right length).
    pub(super) fn add_jacobian_transpose_derivative(
        &self,
        pose: &SpatialPose,
        forces_n: &Vector,
        sign: f64,
        out: &mut Matrix,
    ) {
        let points = self.contacts.iter().enumerate().map(|(i, c)| {
            let f: Vector3<f64> = forces_n.fixed_rows::<3>(DIM3 * i).into_owned();
            (c.link, Self::point(pose, c.link, &c.point_m), f * sign)
        });
        self.add_weighted_hessians(pose, points, out);
    }
}
