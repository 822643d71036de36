//! [`StepResult`]: what one controller step commands, how it was obtained
//! ([`StepStatus`]) and by which solver ([`QpSolverUsed`]).

use serde::{Deserialize, Serialize};

use crate::Vector;
use crate::qp::{ConstraintFamily, ConstraintRow, CostTerms};
use crate::solver::QpStatus;

/// How a step's command was obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepStatus {
    /// The QP of Fig. 2 was solved.
    Solved,
    /// The QP was infeasible or the solver failed; a relaxed QP with soft
    /// joint-limit, friction, normal-force (and stability) constraints was solved. The
    /// families listed are those whose predicted values violate their limits.
    Relaxed {
        /// Families violated by the relaxed solution's prediction.
        violated: Vec<ConstraintFamily>,
        /// Largest predicted violation (N or rad).
        max_violation: f64,
        /// Clarabel's status on the hard problem.
        hard_status: QpStatus,
    },
    /// Both problems failed: the command is `dx_eq = 0`.
    ZeroStep {
        /// What failed.
        reason: String,
    },
}

impl StepStatus {
    /// True when the QP of Fig. 2 itself was solved.
    pub fn is_solved(&self) -> bool {
        matches!(self, StepStatus::Solved)
    }

    /// The variant's name, its serde tag: `solved`, `relaxed` or
    /// `zero_step`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Solved => "solved",
            Self::Relaxed { .. } => "relaxed",
            Self::ZeroStep { .. } => "zero_step",
        }
    }
}

/// The result of [`Controller::step`](crate::Controller::step).
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    /// The command, the change of the equilibrium positions, stacked `nd`, m.
    pub dx_eq: Vector,
    /// The new equilibrium positions `x_eq + dx_eq`, m.
    pub x_eq: Vector,
    /// Predicted joint angles `q + dq/dx_eq dx_eq`, rad.
    pub predicted_q: Vector,
    /// Predicted contact forces `f + df/dx_eq dx_eq`, N.
    pub predicted_f: Vector,
    /// How the command was obtained.
    pub status: StepStatus,
    /// Which solver produced the command.
    pub solver: QpSolverUsed,
    /// Status of the last problem solved: Clarabel's, or
    /// [`QpStatus::Solved`] for a certified active-set solution.
    pub solver_status: QpStatus,
    /// Iterations this step: Clarabel's interior-point iterations over all
    /// problems it solved, plus the active-set corrections.
    pub iterations: u32,
    /// Constraints of Fig. 2 active (or violated) at the command.
    pub active: Vec<ConstraintRow>,
    /// The cost terms of Eq. 7-9 at the command.
    pub cost: CostTerms,
}

/// The solver that produced a step's command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QpSolverUsed {
    /// The warm-started active-set solve, certified by the KKT conditions.
    ActiveSet,
    /// Clarabel, on the QP of Fig. 2 or on its relaxation.
    Clarabel,
    /// Nothing: the command is a zero step.
    None,
}

/// The serde form: `active_set`, `clarabel`, `none`.
impl std::fmt::Display for QpSolverUsed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::ActiveSet => "active_set",
            Self::Clarabel => "clarabel",
            Self::None => "none",
        })
    }
}

impl StepResult {
    /// True when a joint limit (Eq. 10) is active: the limb is being held at
    /// a limit rather than following the desired change.
    pub fn at_joint_limit(&self) -> bool {
        self.active.iter().any(|r| r.family == ConstraintFamily::JointLimit)
    }

    /// True when the stability constraint is active (or violated): the limb
    /// is held at the edge of static stability (see
    /// [`MpcParams::min_stability_nm_per_rad`](crate::MpcParams::min_stability_nm_per_rad)).
    pub fn at_stability_limit(&self) -> bool {
        self.active.iter().any(|r| r.family == ConstraintFamily::Stability)
    }
}
