//! Can a pose be held at all ([`spatial_holding`])? The 3D form of the
//! planar reachability test's statics: pad forces that balance gravity at
//! the pose (`J^T f = G`, Eq. 14 at rest) inside every limit the controller
//! keeps: each pad's resultant in its friction cone (exact, `|f_t| <= mu
//! N`), its normal force within `[f_break, f_discomfort]` (Eq. 13), every
//! point of a patch compressive, the joints within their ranges (Eq. 10).
//! A pose for which no such forces exist cannot be held by any command;
//! one for which they exist can be held by effectors placed where those
//! forces put them (the stability of that equilibrium is reported beside,
//! for the forces found). Solved by Clarabel as a second-order cone
//! program (the least-norm forces).

use clarabel::solver::{SolverStatus, SupportedConeT};
use limb_model::SpatialModel;
use limb_model::spatial::DIM3;
use nalgebra::Vector3;

use super::conic::clarabel;
use super::directions::tangent_basis;
use super::effectors::SpatialEffectors;
use super::params::SpatialQpParams;
use crate::error::MpcError;
use crate::{Matrix, Vector};

/// The answer of [`spatial_holding`].
#[derive(Debug, Clone, PartialEq)]
pub enum SpatialHolding {
    /// Forces exist: the least-norm ones (points, stacked `3n`, N), and the
    /// stability of the equilibrium they make with `stiffness`, N m/rad.
    Holdable {
        /// The contact points' forces on the limb.
        forces_n: Vector,
        /// [`SpatialModel::min_stability`] at the pose with them.
        stability_nm_per_rad: f64,
    },
    /// A joint coordinate outside its range.
    OutOfRange {
        /// Its index.
        joint: usize,
    },
    /// No pad forces inside the limits balance gravity at the pose.
    NoForces,
}

impl SpatialHolding {
    /// Whether the pose can be held.
    pub fn is_holdable(&self) -> bool {
        matches!(self, SpatialHolding::Holdable { .. })
    }
}

/// Whether `model` at `q`, its points held by `effectors` with `stiffness`
/// (`3n x 3n`, N/m), can be held within `params`' limits.
pub fn spatial_holding(
    model: &SpatialModel,
    effectors: &SpatialEffectors,
    stiffness: &Matrix,
    q: &Vector,
    params: &SpatialQpParams,
) -> Result<SpatialHolding, MpcError> {
    params.validate(model.num_dofs())?;
    effectors.check_for(model)?;
    model.check_q(q)?;
    if let Some(j) = params.joint_limits_rad.iter().enumerate().position(|(j, l)| q[j] < l[0] || q[j] > l[1])
    {
        return Ok(SpatialHolding::OutOfRange { joint: j });
    }
    let (m, n, ne) = (model.num_dofs(), model.num_contacts(), effectors.num_effectors());
    let jac = model.contact_jacobian(q)?;
    let g = model.gravity(q)?;
    let normals = model.normals(q)?;
    let nf = DIM3 * n;
    // Rows of A f + s = b: the balance (zero cone), then the bounds and
    // compressive points (non-negative cone), then each pad's cone.
    let mut rows: Vec<(Vector, f64)> = Vec::new();
    for r in 0..m {
        rows.push((jac.column(r).clone_owned(), g[r]));
    }
    let pad_row = |e: usize, d: &Vector3<f64>| {
        let mut row = Vector::zeros(nf);
        for i in effectors.contacts_of(e) {
            row.fixed_rows_mut::<3>(DIM3 * i).copy_from(d);
        }
        row
    };
    let pad_normal: Vec<Vector3<f64>> = (0..ne)
        .map(|e| effectors.contacts_of(e).map(|i| normals[i]).sum::<Vector3<f64>>().normalize())
        .collect();
    let mut nonneg = 0;
    for (e, n_e) in pad_normal.iter().enumerate() {
        // N_e = -n_e . f_e within [f_break, f_discomfort].
        rows.push((pad_row(e, n_e), -params.f_break_n));
        rows.push((-pad_row(e, n_e), params.f_discomfort_n));
        nonneg += 2;
        if effectors.contacts_of(e).count() > 1 {
            for i in effectors.contacts_of(e) {
                let mut row = Vector::zeros(nf);
                row.fixed_rows_mut::<3>(DIM3 * i).copy_from(&normals[i]);
                rows.push((row, 0.0));
                nonneg += 1;
            }
        }
    }
    let mut cones = vec![SupportedConeT::ZeroConeT(m), SupportedConeT::NonnegativeConeT(nonneg)];
    for n_e in &pad_normal {
        let e = cones.len() - 2;
        let (t1, t2) = tangent_basis(n_e);
        rows.push((pad_row(e, n_e) * params.mu, 0.0));
        rows.push((-pad_row(e, &t1), 0.0));
        rows.push((-pad_row(e, &t2), 0.0));
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }
    let a = Matrix::from_fn(rows.len(), nf, |r, c| rows[r].0[c]);
    let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let p = Matrix::identity(nf, nf);
    let Some((status, x, _)) = clarabel(&p, &Vector::zeros(nf), &a, &b, &cones) else {
        return Err(MpcError::InvalidState {
            what: "holding",
            reason: "Clarabel could not be set up".into(),
        });
    };
    match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let forces_n = Vector::from_vec(x);
            let stability_nm_per_rad = model.min_stability(q, stiffness, &forces_n)?;
            Ok(SpatialHolding::Holdable { forces_n, stability_nm_per_rad })
        }
        _ => Ok(SpatialHolding::NoForces),
    }
}
