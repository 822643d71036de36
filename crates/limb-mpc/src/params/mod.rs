//! Controller parameters, with the paper's defaults (Section IV-A).
//!
//! - [`JointLimit`] (`joint_limit`): the linear joint limits of Eq. 10;
//! - [`Preset`] (`preset`): the named settings (the paper's, this
//!   project's) and the fit of parameters to a limb.

mod joint_limit;
mod preset;

pub use joint_limit::JointLimit;
pub use preset::Preset;

use limb_model::Linearization;
use limb_model::check::{fraction, non_negative, positive};
use serde::{Deserialize, Serialize};

use crate::error::MpcError;
use crate::reserve::ForceReserve;

/// Largest step limit `MpcParams::validate` accepts, m per tick: 100 times
/// the paper's 1 cm. The QP's variables are scaled by the step limit, so a
/// limit of 1e10 m turns every other constraint into rounding noise (a
/// degenerate step reported as solved); no effector near a person moves a
/// metre per control tick.
pub const MAX_STEP_LIMIT_M: f64 = 1.0;

/// Parameters of the QP of Fig. 2. Unknown keys are errors; missing keys
/// take the paper's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcParams {
    /// `alpha`, weight of the joint-tracking term (Eq. 7), 1/rad^2.
    pub alpha: f64,
    /// `beta_i`, weight of each contact's force term (Eq. 8), 1/N^2; one per contact.
    pub beta: Vec<f64>,
    /// `gamma_ij`, weight of the normal-force balance term (Eq. 9) for every pair, 1/N^2.
    pub gamma: f64,
    /// `s_j`, the directions along which each effector's step is limited (Eq. 11).
    pub step_directions: Vec<[f64; 2]>,
    /// `dx_eq,step`, m (Eq. 11); at most [`MAX_STEP_LIMIT_M`].
    pub step_limit_m: f64,
    /// `mu`, the controller's friction coefficient (Eq. 12).
    pub mu: f64,
    /// `f_break`, smallest allowed compressive normal force, N (Eq. 13).
    pub f_break_n: f64,
    /// `f_discomfort`, largest allowed compressive normal force, N (Eq. 13).
    pub f_discomfort_n: f64,
    /// Linear limits on the predicted joint angles (Eq. 10).
    pub joint_limits: Vec<JointLimit>,
    /// Which linearisation of the quasistatic model to use.
    pub linearization: Linearization,
    /// Divide the cost by a constant that brings its Hessian to order one
    /// (the paper's alpha = 5e8 against beta = 500 leaves the Hessian badly
    /// scaled; a positive constant factor does not change the minimiser).
    pub scale_cost: bool,
    /// On an infeasible QP or a solver failure, solve a relaxed QP in which
    /// the joint-limit, friction, normal-force and stability constraints are
    /// soft (the step limits never are).
    pub relax_on_failure: bool,
    /// Exact (L1) penalty on each unit of violation of a softened constraint
    /// (N or rad), in the unscaled cost's units. It must exceed the largest
    /// Lagrange multiplier of the hard problem (tracking costs `2 alpha |dq|
    /// ~ 1e7` per rad and forces `2 beta |f| ~ 2e5` per N here) but not by
    /// so much that the relaxed QP becomes badly scaled: with 1e10 Clarabel
    /// stopped short (InsufficientProgress) on relaxed problems in the
    /// simulator; 1e9 leaves two orders of magnitude.
    pub relaxation_penalty: f64,
    /// Take the friction-cone and normal-force constraints (Eq. 12-13) in
    /// the contact frames of the *predicted* pose, to first order in the
    /// predicted joint change, instead of the current frames (the paper's
    /// form, `false`). The links turn by up to ~0.03 rad per step, which
    /// turns a 110 N normal force's frame enough to move ~3 N between the
    /// normal and tangential components: with the paper's form the actual
    /// forces leave the friction cone the QP kept them in.
    pub rotate_contact_frames: bool,
    /// Build the QP around the state the limb will settle to under the
    /// current `x_eq`, not the measured one (not in the paper). A real limb
    /// on damped effectors lags the commanded equilibrium (`D / K = 0.6 s`
    /// at the nominal setting, longer than the 0.33 s control period), so
    /// at each tick part of the last command has not taken effect yet;
    /// without this the controller commands it again and overshoots. The
    /// pending displacement `p = x_eq - x - K^-1 f` (zero in static
    /// equilibrium, Eq. 3) is applied through the linear model:
    /// `q' = q + dq/dx_eq p`, `f' = f + df/dx_eq p`.
    pub predict_settling: bool,
    /// Re-estimate each contact's distance along its link from the measured
    /// contact positions before linearising (not in the paper, off by
    /// default). The projection is onto the *model's* links, so a modelled
    /// length error moves the estimate: with the model 15% too long, the
    /// shank contact's distance from the model's knee comes out ~7 cm short
    /// of the true 0.198 m, and the Goal-1 trial stalls 0.03 rad short of the
    /// goal with both friction constraints active; with the nominal
    /// distances it succeeds. The effectors slip less than 0.5 cm in the
    /// trials, so there is little to re-estimate (docs/controller.md).
    pub estimate_contacts: bool,
    /// How the QP of Fig. 2 is solved (see [`QpMethod`]).
    pub qp_method: QpMethod,
    /// Fraction of the friction cone kept in reserve, in [0, 1): the QP's
    /// friction rows (Eq. 12) use `(1 - friction_reserve) mu` (not in the
    /// paper; 0 in `default()`, [`RECOMMENDED_FRICTION_RESERVE`] in
    /// `recommended()`). The QP keeps the *predicted* forces in the cone;
    /// under model error the actual ones land outside it.
    pub friction_reserve: f64,
    /// Newtons the QP's normal-force bounds (Eq. 13) keep inside `f_break`
    /// and `f_discomfort`, the supervisor's thresholds, against the
    /// readings' noise and bias ([`crate::NormalForceReserve`]; not in the
    /// paper). None in `default()`; in `recommended()`
    /// [`ForceReserve::FromSensing`]: the reserve the supervisor's stated
    /// sensing needs, so that a robot that states its sensors' noise gets
    /// the margin that noise requires, and exact readings get none.
    pub normal_force_reserve: ForceReserve,
    /// Keep the predicted pose statically stable (not in the paper; `None`,
    /// off, by default): the smallest eigenvalue of the Hessian of the
    /// limb's potential on the effectors' springs (the exact matrix of
    /// Eq. 16, [`limb_model::Stability`]) must stay at least this, N m/rad,
    /// to first order in the step. Where it reaches zero the limb's
    /// equilibrium branch folds and the limb falls off its supports or snaps
    /// to another pose. With the constraint the controller stops at the edge
    /// instead and [`crate::StepResult::at_stability_limit`] says so; the
    /// row is soft in the relaxed problem. `recommended()` uses
    /// [`RECOMMENDED_MIN_STABILITY_NM_PER_RAD`].
    pub min_stability_nm_per_rad: Option<f64>,
}

/// The stability margin of [`MpcParams::recommended`], N m/rad. Chosen by
/// the controller's tuning rule on the simulator's tuning set
/// (`examples/studies/tuning.toml`: goals between the paper's grid points,
/// three stiffnesses, model mass and length +/-15%, one factor at a time;
/// no goal or configuration of a reported study): the largest value tried
/// within one trial of the most successes, the other setting at its
/// default. `cargo run --release --example tune_controller` applies it and
/// writes docs/controller_tuning.md; a test checks that this is what it
/// printed.
pub const RECOMMENDED_MIN_STABILITY_NM_PER_RAD: f64 = 3.0;

/// The friction reserve of [`MpcParams::recommended`]: chosen as
/// [`RECOMMENDED_MIN_STABILITY_NM_PER_RAD`] was, by the same rule on the
/// same tuning set.
pub const RECOMMENDED_FRICTION_RESERVE: f64 = 0.1;

/// How the controller solves the QP of Fig. 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QpMethod {
    /// Clarabel (interior point) for every QP.
    Clarabel,
    /// First the previous step's active set, then the primal active-set
    /// method from a feasible point ([`crate::active_set`]), accepted only
    /// when the result satisfies the KKT conditions (so it is the QP's
    /// unique minimiser, to a tolerance stricter than Clarabel's); Clarabel
    /// whenever no such result is found. The relaxed problem of a failed
    /// step is always solved by Clarabel. How often each path is taken and
    /// what it costs: docs/benchmarks.md.
    WarmActiveSet,
}

impl Default for MpcParams {
    fn default() -> Self {
        Self {
            alpha: 5e8,
            beta: vec![500.0, 500.0],
            gamma: 1.0,
            step_directions: vec![[1.0, 0.0], [0.0, 1.0]],
            step_limit_m: 0.01,
            mu: 0.15,
            f_break_n: 5.0,
            f_discomfort_n: 150.0,
            joint_limits: vec![JointLimit::leg_hip(), JointLimit::leg_knee()],
            linearization: Linearization::ConstantJacobian,
            scale_cost: true,
            relax_on_failure: true,
            relaxation_penalty: 1e9,
            rotate_contact_frames: false,
            predict_settling: false,
            estimate_contacts: false,
            qp_method: QpMethod::WarmActiveSet,
            friction_reserve: 0.0,
            normal_force_reserve: ForceReserve::None,
            min_stability_nm_per_rad: None,
        }
    }
}

impl MpcParams {
    /// The paper's parameters with this project's measured improvements
    /// switched on (the `recommended` [`Preset`]): the exact linearisation
    /// (`Linearization::Exact`), the contact frames of the predicted pose
    /// (`rotate_contact_frames`), the settling prediction
    /// (`predict_settling`), the stability constraint
    /// ([`RECOMMENDED_MIN_STABILITY_NM_PER_RAD`]) and a friction reserve
    /// ([`RECOMMENDED_FRICTION_RESERVE`]), the last two chosen on the
    /// simulator's tuning set (docs/controller_tuning.md); what each does
    /// on the quasistatic plant: docs/controller.md. Its normal-force
    /// bounds keep the reserve that the supervisor's stated sensing needs
    /// ([`MpcParams::normal_force_reserve`]).
    pub fn recommended() -> Self {
        Preset::Recommended.mpc()
    }

    /// The paper's QP as the authors ran it: [`MpcParams::default`] with a
    /// zero step when the QP fails (`relax_on_failure` off), as the
    /// authors' code sent.
    pub fn paper() -> Self {
        Preset::Paper.mpc()
    }
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> MpcError {
    MpcError::InvalidParameter { field: field.into(), reason: reason.into() }
}

impl MpcParams {
    /// Check every field on its own; [`MpcParams::validate_for`] also checks
    /// the sizes against a limb.
    pub fn validate(&self) -> Result<(), MpcError> {
        positive("alpha", self.alpha)?;
        for (i, &b) in self.beta.iter().enumerate() {
            non_negative(format!("beta[{i}]"), b)?;
        }
        non_negative("gamma", self.gamma)?;
        positive("step_limit_m", self.step_limit_m)?;
        if self.step_limit_m > MAX_STEP_LIMIT_M {
            return Err(invalid(
                "step_limit_m",
                format!(
                    "must be at most {MAX_STEP_LIMIT_M} m per tick (the QP is scaled by it; far larger \
                     limits make it degenerate), got {}",
                    self.step_limit_m
                ),
            ));
        }
        non_negative("mu", self.mu)?;
        fraction("friction_reserve", self.friction_reserve)?;
        if let Some(v) = self.min_stability_nm_per_rad {
            non_negative("min_stability_nm_per_rad", v)?;
        }
        non_negative("f_break_n", self.f_break_n)?;
        positive("f_discomfort_n", self.f_discomfort_n)?;
        positive("relaxation_penalty", self.relaxation_penalty)?;
        if self.f_break_n >= self.f_discomfort_n {
            return Err(invalid("f_break_n", "must be below f_discomfort_n"));
        }
        self.normal_force_reserve.standalone().validate(self.f_break_n, self.f_discomfort_n)?;
        if self.step_directions.is_empty() {
            return Err(invalid("step_directions", "at least one direction is required"));
        }
        for (j, s) in self.step_directions.iter().enumerate() {
            let norm = (s[0] * s[0] + s[1] * s[1]).sqrt();
            if !(norm.is_finite() && (norm - 1.0).abs() < 1e-9) {
                return Err(invalid(
                    format!("step_directions[{j}]"),
                    format!("must be a unit vector, got {s:?}"),
                ));
            }
        }
        for (k, lim) in self.joint_limits.iter().enumerate() {
            if !lim.coefficients.iter().all(|a| a.is_finite()) || lim.coefficients.iter().all(|&a| a == 0.0) {
                return Err(invalid(
                    format!("joint_limits[{k}].coefficients"),
                    "must be finite and not all zero",
                ));
            }
            if lim.min_rad.is_nan() || lim.max_rad.is_nan() || lim.min_rad > lim.max_rad {
                return Err(invalid(
                    format!("joint_limits[{k}]"),
                    format!("needs min_rad <= max_rad, got [{}, {}]", lim.min_rad, lim.max_rad),
                ));
            }
        }
        Ok(())
    }

    /// [`MpcParams::validate`] plus sizes for a limb of `num_links` links and
    /// `num_contacts` contacts.
    pub fn validate_for(&self, num_links: usize, num_contacts: usize) -> Result<(), MpcError> {
        self.validate()?;
        if self.beta.len() != num_contacts {
            return Err(invalid(
                "beta",
                format!("needs one weight per contact ({num_contacts}), got {}", self.beta.len()),
            ));
        }
        for (k, lim) in self.joint_limits.iter().enumerate() {
            if lim.coefficients.len() != num_links {
                return Err(invalid(
                    format!("joint_limits[{k}].coefficients"),
                    format!("needs one coefficient per link ({num_links}), got {}", lim.coefficients.len()),
                ));
            }
        }
        Ok(())
    }
}

impl MpcParams {
    /// `u` (stacked effector steps, m) made to satisfy every step limit
    /// `|s_j^T u_i| <= step_limit_m` (Eq. 11) exactly: each effector's step
    /// is scaled down uniformly when it is outside (scaling keeps every
    /// symmetric limit and the step's direction). Non-finite entries become 0.
    pub fn clip_step(&self, u: &crate::Vector) -> crate::Vector {
        let mut u = u.map(|v| if v.is_finite() { v } else { 0.0 });
        let lim = self.step_limit_m;
        for i in 0..u.len() / 2 {
            let worst = self
                .step_directions
                .iter()
                .map(|s| (s[0] * u[2 * i] + s[1] * u[2 * i + 1]).abs())
                .fold(0.0, f64::max);
            if worst > lim {
                let t = lim / worst;
                u[2 * i] *= t;
                u[2 * i + 1] *= t;
                // Rounding of the product may leave it one ulp above.
                for k in [2 * i, 2 * i + 1] {
                    u[k] = u[k].clamp(-lim, lim);
                }
            }
        }
        u
    }

    /// True when `u` already satisfies every step limit (Eq. 11).
    pub fn within_step_limits(&self, u: &crate::Vector) -> bool {
        u.iter().all(|v| v.is_finite())
            && (0..u.len() / 2).all(|i| {
                self.step_directions
                    .iter()
                    .all(|s| (s[0] * u[2 * i] + s[1] * u[2 * i + 1]).abs() <= self.step_limit_m)
            })
    }
}
