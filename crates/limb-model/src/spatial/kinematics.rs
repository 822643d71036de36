//! Where a spatial chain's points are and how they move: points in a
//! link's frame, their Jacobians and second derivatives, the contacts'
//! positions, normals and Jacobian.

use nalgebra::Vector3;

use super::{DIM3, SpatialModel, SpatialPose};
use crate::error::ModelError;
use crate::{Matrix, Vector};

impl SpatialModel {
    /// The world position of a point at `local` in link `k`'s frame.
    pub(super) fn point(pose: &SpatialPose, k: usize, local: &[f64; 3]) -> Vector3<f64> {
        pose.origins[k] + pose.rotations[k] * Vector3::from(*local)
    }

    /// `dx/dq` (`3 x m`) of the point `x` on link `k`.
    pub(super) fn point_jacobian(&self, pose: &SpatialPose, k: usize, x: &Vector3<f64>) -> Matrix {
        let mut out = Matrix::zeros(DIM3, self.num_dofs());
        for (j, &l) in self.dof_link.iter().enumerate().take_while(|(_, l)| **l <= k) {
            let col = pose.axes[j].cross(&(x - pose.origins[l]));
            out.fixed_view_mut::<3, 1>(0, j).copy_from(&col);
        }
        out
    }

    /// `d^2 x / dq_i dq_j` of the point `x` on link `k`, for `i, j` of
    /// links up to `k` (zero otherwise).
    pub(super) fn point_hessian(
        &self,
        pose: &SpatialPose,
        k: usize,
        x: &Vector3<f64>,
        i: usize,
        j: usize,
    ) -> Vector3<f64> {
        let (i, j) = (i.min(j), i.max(j));
        if self.dof_link[j] > k {
            return Vector3::zeros();
        }
        let r = x - pose.origins[self.dof_link[j]];
        pose.axes[i].cross(&pose.axes[j].cross(&r))
    }

    /// The contact positions, stacked `3n`, m.
    pub fn contact_positions(&self, q: &Vector) -> Result<Vector, ModelError> {
        Ok(self.contact_positions_at(&self.pose(q)?))
    }

    /// [`Self::contact_positions`] at a pose.
    pub(super) fn contact_positions_at(&self, pose: &SpatialPose) -> Vector {
        let mut x = Vector::zeros(DIM3 * self.num_contacts());
        for (i, c) in self.contacts.iter().enumerate() {
            x.fixed_rows_mut::<3>(DIM3 * i).copy_from(&Self::point(pose, c.link, &c.point_m));
        }
        x
    }

    /// Each contact's outward surface normal in the world (unit).
    pub fn normals(&self, q: &Vector) -> Result<Vec<Vector3<f64>>, ModelError> {
        let pose = self.pose(q)?;
        Ok(self
            .contacts
            .iter()
            .map(|c| (pose.rotations[c.link] * Vector3::from(c.normal)).normalize())
            .collect())
    }

    /// The contact Jacobian `J = dx/dq`, `3n x m`.
    pub fn contact_jacobian(&self, q: &Vector) -> Result<Matrix, ModelError> {
        Ok(self.contact_jacobian_at(&self.pose(q)?))
    }

    /// [`Self::contact_jacobian`] at a pose.
    pub(super) fn contact_jacobian_at(&self, pose: &SpatialPose) -> Matrix {
        let mut out = Matrix::zeros(DIM3 * self.num_contacts(), self.num_dofs());
        for (i, c) in self.contacts.iter().enumerate() {
            let x = Self::point(pose, c.link, &c.point_m);
            out.rows_mut(DIM3 * i, DIM3).copy_from(&self.point_jacobian(pose, c.link, &x));
        }
        out
    }
}
