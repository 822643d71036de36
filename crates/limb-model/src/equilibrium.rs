//! The quasistatic equilibrium (Eq. 6) and the normal-only support of a
//! configuration.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::error::{ModelError, check_finite};
use crate::linear::check_conditioning;
use crate::model::LimbModel;
use crate::stiffness::Stiffness;
use crate::{DIM, Matrix, Vector};

/// Settings of the Newton solver for the quasistatic equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EquilibriumOptions {
    /// Maximum Newton iterations.
    pub max_iterations: usize,
    /// Converged when `|g + h - J^T f| <= tolerance * (1 + |g + h|)`.
    pub tolerance: f64,
    /// Largest Newton step, rad (the step is scaled down to it).
    pub max_step_rad: f64,
}

impl Default for EquilibriumOptions {
    fn default() -> Self {
        Self { max_iterations: 100, tolerance: 1e-13, max_step_rad: 0.5 }
    }
}

/// A solved equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumSolution {
    /// Joint angles, rad.
    pub q: Vector,
    /// Contact forces `K (x_eq - x(q))` on the limb, stacked `nd`, N.
    pub forces_n: Vector,
    /// Newton iterations used.
    pub iterations: usize,
    /// Final residual norm `|g + h - J^T f|`, N m.
    pub residual_nm: f64,
}

/// Forces normal to the limb's surface that hold it still at `q`.
#[derive(Debug, Clone, PartialEq)]
pub struct Support {
    /// Compressive normal force magnitude at each contact, `-n_i^T f_i`, N.
    pub normal_forces_n: Vector,
    /// The contact forces on the limb, stacked `nd`, N.
    pub forces_n: Vector,
    /// Equilibrium positions `x_eq = x(q) + K^-1 f` that produce them, m.
    pub x_eq: Vector,
}

impl LimbModel {
    /// Residual of Eq. 6, `g(q) + h(q) - J^T K (x_eq - x(q))`, N m, and the forces.
    fn residual(&self, q: &Vector, k: &Matrix, x_eq: &Vector) -> Result<(Vector, Vector), ModelError> {
        let f = k * (x_eq - self.contact_positions(q)?);
        let r = self.static_load(q)? - self.contact_jacobian(q)?.transpose() * &f;
        Ok((r, f))
    }

    /// Solve the quasistatic equilibrium `g(q) + h(q) = J^T K (x_eq - x(q))`
    /// (Eq. 6) for `q` by Newton's method from `q0`, with the exact
    /// derivative `dg/dq + dh/dq + J^T K J - d(J^T f)/dq` and a backtracking
    /// line search on the residual norm.
    pub fn equilibrium(
        &self,
        x_eq: &Vector,
        stiffness: &Stiffness,
        q0: &Vector,
        options: &EquilibriumOptions,
    ) -> Result<EquilibriumSolution, ModelError> {
        self.check_contact_vector("x_eq", x_eq)?;
        self.check_q(q0)?;
        self.check_stiffness(stiffness)?;
        crate::check::all_positive(&[
            ("options.tolerance", options.tolerance),
            ("options.max_step_rad", options.max_step_rad),
        ])?;
        let k = stiffness.matrix();
        let mut q = q0.clone();
        let (mut r, mut f) = self.residual(&q, &k, x_eq)?;
        for it in 0..=options.max_iterations {
            let scale = 1.0 + self.static_load(&q)?.norm();
            if r.norm() <= options.tolerance * scale {
                return Ok(EquilibriumSolution { q, forces_n: f, iterations: it, residual_nm: r.norm() });
            }
            if it == options.max_iterations {
                break;
            }
            let jac = self.contact_jacobian(&q)?;
            let a = self.gravity_jacobian(&q)? + self.passive_jacobian(&q)? + jac.transpose() * &k * &jac
                - self.jacobian_transpose_derivative(&q, &f)?;
            let Some(mut step) = a.lu().solve(&(-&r)) else {
                break;
            };
            if !step.iter().all(|v| v.is_finite()) {
                break;
            }
            let len = step.amax();
            if len > options.max_step_rad {
                step *= options.max_step_rad / len;
            }
            // Backtracking: halve until the residual decreases.
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..30 {
                let trial = &q + t * &step;
                let (rt, ft) = self.residual(&trial, &k, x_eq)?;
                if rt.norm() < r.norm() {
                    q = trial;
                    r = rt;
                    f = ft;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        Err(ModelError::NotConverged { iterations: options.max_iterations, residual: r.norm() })
    }

    /// The contact forces normal to the limb's surface (`f_i = -lambda_i n_i`,
    /// `lambda_i > 0`) that balance `g(q) + h(q)` at `q`, and the `x_eq` that
    /// produces them with stiffness `K`: the start state of every trial
    /// (the limb resting on the pads before the lift, Section IV-D step (a)). With `n = m` contacts the support is
    /// unique; with `n > m` the minimum-norm one is returned; with `n < m` it
    /// exists only if the load happens to lie in the span of the normals.
    ///
    /// Errors with [`ModelError::NoSupport`] when no such forces exist or
    /// one of them would have to pull on the limb.
    pub fn support(&self, q: &Vector, stiffness: &Stiffness) -> Result<Support, ModelError> {
        self.check_q(q)?;
        self.check_stiffness(stiffness)?;
        let n = self.num_contacts();
        let load = self.static_load(q)?;
        let jac = self.contact_jacobian(q)?;
        let normals = self.normals(q)?;
        // Column i: the generalised force of a unit compressive normal force
        // at contact i, J_i^T (-n_i).
        let mut b = Matrix::zeros(self.num_links(), n);
        for i in 0..n {
            let ji = jac.rows(i * DIM, DIM);
            let ni: Vector2<f64> = normals.fixed_rows::<2>(i * DIM).into_owned();
            b.set_column(i, &(-(ji.transpose() * ni)));
        }
        let lambda = if b.nrows() == b.ncols() {
            check_conditioning("normal-force map J^T N", &b)?;
            b.clone()
                .lu()
                .solve(&load)
                .ok_or(ModelError::Singular { what: "normal-force map J^T N", rcond: 0.0 })?
        } else {
            b.clone()
                .svd(true, true)
                .solve(&load, 1e-12)
                .map_err(|e| ModelError::NoSupport { reason: e.into() })?
        };
        check_finite("support forces", lambda.iter())?;
        let residual = (&b * &lambda - &load).norm();
        if residual > 1e-9 * (1.0 + load.norm()) {
            return Err(ModelError::NoSupport {
                reason: format!("normal forces cannot balance the load (residual {residual:e} N m)"),
            });
        }
        if let Some(i) = lambda.iter().position(|&l| l <= 0.0) {
            return Err(ModelError::NoSupport {
                reason: format!("contact {i} would have to pull on the limb ({:.3} N)", lambda[i]),
            });
        }
        let mut forces = Vector::zeros(n * DIM);
        for i in 0..n {
            let ni: Vector2<f64> = normals.fixed_rows::<2>(i * DIM).into_owned();
            forces.fixed_rows_mut::<2>(i * DIM).copy_from(&(-lambda[i] * ni));
        }
        let x_eq = self.contact_positions(q)? + stiffness.compliance()? * &forces;
        Ok(Support { normal_forces_n: lambda, forces_n: forces, x_eq })
    }
}
