//! The 3D QP's parameters ([`SpatialQpParams`]) and the two forms of each
//! conic constraint: Eq. 11 ([`SpatialStepLimit`]) and Eq. 12
//! ([`SpatialFriction`]), sampled as in the paper or exact.

use serde::{Deserialize, Serialize};

use crate::error::MpcError;

/// Eq. 11 in three dimensions (serde: `"exact"` or `{ sampled = {
/// directions = 26 } }`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SpatialStepLimit {
    /// `s_j . u_i <= step` over this many directions spread over the unit
    /// sphere ([`super::sphere_directions`]; the polytope contains the ball).
    Sampled {
        /// How many directions (at least 6).
        directions: usize,
    },
    /// `|u_i| <= step`, a second-order cone.
    Exact,
}

/// Eq. 12 in three dimensions (serde: `"exact"` or `{ pyramid = { facets
/// = 8 } }`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SpatialFriction {
    /// `c_j . f_i <= mu N_i` over this many tangent directions, evenly
    /// around the tangent circle (the paper's sampled cone).
    Pyramid {
        /// How many facets (at least 3).
        facets: usize,
    },
    /// `|f_t,i| <= mu N_i`, a second-order cone.
    Exact,
}

/// The 3D QP's parameters, with the paper's weights and limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpatialQpParams {
    /// `alpha`, weight of the joint-tracking term (Eq. 7), 1/rad^2.
    pub alpha: f64,
    /// `beta`, weight of every contact's force term (Eq. 8), 1/N^2.
    pub beta: f64,
    /// `gamma`, weight of the normal-force balance term (Eq. 9), 1/N^2.
    pub gamma: f64,
    /// The step limit of each effector, m (Eq. 11).
    pub step_limit_m: f64,
    /// How Eq. 11 is written.
    pub step: SpatialStepLimit,
    /// The controller's friction coefficient (Eq. 12).
    pub mu: f64,
    /// How Eq. 12 is written.
    pub friction: SpatialFriction,
    /// Not in the paper: the share of a pad's lean beyond the cone that one
    /// step must remove, in `[0, 1]`. A pad whose measured lean `|f_t| / N`
    /// is `l > mu` (noise, a lift that needs more than the cone) gets the
    /// cone `mu + (1 - r) (l - mu)` for this step: 1 is Eq. 12 as written
    /// (the step must bring the pad back inside at once, and where the step
    /// limit cannot the QP is infeasible and the paper's answer is no step,
    /// which leaves the lean at `l`); 0 only keeps the lean from growing
    /// (no worse than that no step), and lets model error ratchet it up
    /// step by step; in between the excess shrinks by `1 - r` a step to
    /// first order. Pads inside the cone are unaffected.
    pub friction_recovery: f64,
    /// Smallest compressive normal force, N (Eq. 13).
    pub f_break_n: f64,
    /// Largest compressive normal force, N (Eq. 13).
    pub f_discomfort_n: f64,
    /// Each joint coordinate's `[min, max]` angle, rad (Eq. 10); empty: none.
    pub joint_limits_rad: Vec<[f64; 2]>,
    /// Not in the paper: the predicted pose's stability (the smallest
    /// curvature of the potential, `SpatialModel::stability_gradient`) at
    /// least this, to first order, N m/rad, or at least its value now where
    /// that is lower (never made worse); none: no such row. The planar
    /// controller's row (`crate::MpcParams::min_stability_nm_per_rad`, whose
    /// doc says how its recommended margin was chosen).
    pub min_stability_nm_per_rad: Option<f64>,
    /// On an infeasible QP, solve a relaxed one in which the joint-limit,
    /// friction and normal-force constraints are soft (the step limit never
    /// is), instead of commanding no step (the paper's response). Off by
    /// default in 3D: the planar controller relaxes under a supervisor that
    /// retreats when a relaxed step goes wrong, and the 3D trial's monitor
    /// only holds; in the 3D world's lifts a state outside the controller's
    /// friction cone relaxed step after step while the hip's abduction ran
    /// past its range and the leg fell, where no step held it.
    pub relax_on_failure: bool,
    /// Exact (L1) penalty on each unit of a softened constraint's violation
    /// (N or rad), in the unscaled cost's units: the planar controller's
    /// (`crate::MpcParams::relaxation_penalty`, whose doc gives the rule),
    /// the cost's weights being the same.
    pub relaxation_penalty: f64,
}

impl Default for SpatialQpParams {
    fn default() -> Self {
        Self {
            alpha: 5e8,
            beta: 500.0,
            gamma: 1.0,
            step_limit_m: 0.01,
            step: SpatialStepLimit::Exact,
            mu: 0.15,
            friction: SpatialFriction::Exact,
            friction_recovery: 1.0,
            f_break_n: 5.0,
            f_discomfort_n: 150.0,
            joint_limits_rad: Vec::new(),
            min_stability_nm_per_rad: None,
            relax_on_failure: false,
            relaxation_penalty: 1e9,
        }
    }
}

fn invalid(field: &str, reason: impl Into<String>) -> MpcError {
    MpcError::InvalidParameter { field: field.into(), reason: reason.into() }
}

impl SpatialQpParams {
    /// Check every field for a model with `dofs` joint coordinates.
    pub fn validate(&self, dofs: usize) -> Result<(), MpcError> {
        limb_model::check::all_positive(&[
            ("alpha", self.alpha),
            ("step_limit_m", self.step_limit_m),
            ("mu", self.mu),
            ("f_discomfort_n", self.f_discomfort_n),
            ("relaxation_penalty", self.relaxation_penalty),
        ])?;
        limb_model::check::all_non_negative(&[
            ("beta", self.beta),
            ("gamma", self.gamma),
            ("f_break_n", self.f_break_n),
        ])?;
        if let Some(m) = self.min_stability_nm_per_rad
            && !m.is_finite()
        {
            return Err(invalid("min_stability_nm_per_rad", format!("must be finite, got {m}")));
        }
        if !(0.0..=1.0).contains(&self.friction_recovery) {
            return Err(invalid(
                "friction_recovery",
                format!("must be within [0, 1], got {}", self.friction_recovery),
            ));
        }
        if self.f_break_n >= self.f_discomfort_n {
            return Err(invalid("f_break_n", "must be below f_discomfort_n"));
        }
        if let SpatialStepLimit::Sampled { directions } = self.step
            && directions < 6
        {
            return Err(invalid("step.directions", format!("needs at least 6, got {directions}")));
        }
        if let SpatialFriction::Pyramid { facets } = self.friction
            && facets < 3
        {
            return Err(invalid("friction.facets", format!("needs at least 3, got {facets}")));
        }
        if !self.joint_limits_rad.is_empty() {
            if self.joint_limits_rad.len() != dofs {
                return Err(invalid(
                    "joint_limits_rad",
                    format!(
                        "needs one [min, max] per joint coordinate ({dofs}), got {}",
                        self.joint_limits_rad.len()
                    ),
                ));
            }
            for (j, l) in self.joint_limits_rad.iter().enumerate() {
                if !(l[0].is_finite() && l[1].is_finite() && l[0] < l[1]) {
                    return Err(invalid(
                        &format!("joint_limits_rad[{j}]"),
                        format!("needs min < max, got {l:?}"),
                    ));
                }
            }
        }
        Ok(())
    }
}
