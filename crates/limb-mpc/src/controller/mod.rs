//! [`Controller::step`]: one MPC step (Section III-D) with its safe fallbacks.
//!
//! - `build`: the QP of Fig. 2 at a measured state
//!   ([`Controller::build_qp`]);
//! - `state`: [`MpcState`], what the controller measures;
//! - `result`: [`StepResult`], what a step commands and how it was
//!   obtained.

mod build;
mod result;
mod state;

pub use result::{QpSolverUsed, StepResult, StepStatus};
pub use state::MpcState;

use limb_model::{LimbModel, Stiffness};

use crate::active_set;
use crate::error::MpcError;
use crate::noise::SensorNoise;
use crate::params::{MpcParams, QpMethod};
use crate::qp::{ConstraintFamily, ConstraintRow, QpData};
use crate::reserve::NormalForceReserve;
use crate::solver::{FixedPatternQp, QpSolveError, QpStatus, SolveOutcome};
use crate::{Matrix, Vector};
use clarabel::solver::SolverStatus;

/// Tolerance on a constraint's slack for reporting it active: 1e-6 of its
/// scale (rad, m or N).
const ACTIVE_TOL: f64 = 1e-6;

/// The one-step MPC controller of Fig. 2. Holds the controller's limb model,
/// the effectors' stiffness, the parameters and the two Clarabel problems
/// (hard and relaxed), set up once and updated every step.
#[derive(Debug)]
pub struct Controller {
    model: LimbModel,
    stiffness: Stiffness,
    params: MpcParams,
    /// `params.normal_force_reserve` resolved: for the sensing a supervisor
    /// states, or the standalone default.
    force_reserve: NormalForceReserve,
    hard: FixedPatternQp,
    relaxed: FixedPatternQp,
    soft_rows: Vec<usize>,
    last_qp: Option<QpData>,
    last_z: Option<Vector>,
    /// The active set of the last solved hard QP: the warm start.
    warm: Vec<usize>,
}

/// Primal active-set iterations after the warm-start guess before falling
/// back to Clarabel. Each iteration adds or drops one row (20 rows for the
/// leg), so 30 allows a cold start to reach any active set of the 4
/// variables with room for drops; it is a safety bound, not a tuned value.
pub const ACTIVE_SET_MAX_CORRECTIONS: u32 = 30;

/// Default interior-point iteration limit per solve (Clarabel's default is
/// 200; these QPs take 8-15).
pub const DEFAULT_MAX_ITER: u32 = 100;

impl Controller {
    /// A controller for `model` with effector stiffness `stiffness`.
    pub fn new(model: LimbModel, stiffness: Stiffness, params: MpcParams) -> Result<Self, MpcError> {
        Self::with_max_iter(model, stiffness, params, DEFAULT_MAX_ITER)
    }

    /// As [`Controller::new`] with Clarabel's iteration limit set (a limit of
    /// 1 forces solver failures, for testing the fallbacks).
    pub fn with_max_iter(
        model: LimbModel,
        stiffness: Stiffness,
        params: MpcParams,
        max_iter: u32,
    ) -> Result<Self, MpcError> {
        params.validate_for(model.num_links(), model.num_contacts())?;
        model.check_stiffness(&stiffness)?;
        let n = model.num_contacts();
        let nd = 2 * n;
        let rows = QpData::num_rows(&params, n);
        // The row layout is fixed by the parameters and sizes; assemble a
        // QP from zeros to learn it.
        let layout = Self::row_layout(&params, model.num_links(), n);
        let soft_rows: Vec<usize> =
            layout.iter().enumerate().filter(|(_, r)| r.family.is_softenable()).map(|(k, _)| k).collect();
        let s = soft_rows.len();
        // Structural non-zeros of G: every entry except, in a step-limit row
        // of effector i along s_j, the columns of other effectors and the
        // zero components of s_j.
        let entry = |r: &ConstraintRow, col: usize| match r.family {
            ConstraintFamily::StepLimit => {
                col / 2 == r.index && params.step_directions[r.direction][col % 2] != 0.0
            }
            _ => true,
        };
        let hard_mask: Vec<bool> =
            (0..nd).flat_map(|c| layout.iter().map(move |r| (r, c))).map(|(r, c)| entry(r, c)).collect();
        // Relaxed: [G 0; 0 0] plus -1 at (soft row k, slack k) and (rows + k, slack k).
        let mut relaxed_mask = vec![false; (rows + s) * (nd + s)];
        for c in 0..nd {
            for (k, r) in layout.iter().enumerate() {
                relaxed_mask[c * (rows + s) + k] = entry(r, c);
            }
        }
        for (k, &row) in soft_rows.iter().enumerate() {
            relaxed_mask[(nd + k) * (rows + s) + row] = true;
            relaxed_mask[(nd + k) * (rows + s) + rows + k] = true;
        }
        Ok(Self {
            hard: FixedPatternQp::new(nd, rows, hard_mask, max_iter)?,
            relaxed: FixedPatternQp::new(nd + s, rows + s, relaxed_mask, max_iter)?,
            model,
            stiffness,
            force_reserve: params.normal_force_reserve.standalone(),
            params,
            soft_rows,
            last_qp: None,
            last_z: None,
            warm: Vec::new(),
        })
    }

    /// Replace the limb model's physical parameters (same links and
    /// contacts), e.g. with identified gravity moments
    /// ([`crate::GravityEstimator`]); the next step linearises the new model.
    pub fn set_model_params(&mut self, params: limb_model::LimbParams) -> Result<(), MpcError> {
        if params.links.len() != self.model.num_links() {
            return Err(MpcError::InvalidParameter {
                field: "params".into(),
                reason: format!("needs {} links, got {}", self.model.num_links(), params.links.len()),
            });
        }
        self.model = LimbModel::new(params, self.model.contacts().clone())?;
        Ok(())
    }

    /// The controller's limb model.
    pub fn model(&self) -> &LimbModel {
        &self.model
    }

    /// The parameters.
    pub fn params(&self) -> &MpcParams {
        &self.params
    }

    /// The normal-force reserve the QP keeps (its parameters'
    /// [`MpcParams::normal_force_reserve`] resolved).
    pub fn force_reserve(&self) -> NormalForceReserve {
        self.force_reserve
    }

    /// Resolve the normal-force reserve for readings with `noise` under a
    /// contact check of `contact_lost_ticks` ticks
    /// ([`crate::ForceReserve::resolve`]); a [`crate::Supervisor`] does this
    /// with its stated sensing when it takes the controller. Refused,
    /// naming the field, when the reserve leaves no normal force between
    /// the bounds.
    pub fn set_sensing(&mut self, noise: &SensorNoise, contact_lost_ticks: usize) -> Result<(), MpcError> {
        let reserve = self.params.normal_force_reserve.resolve(noise, contact_lost_ticks);
        reserve.validate(self.params.f_break_n, self.params.f_discomfort_n)?;
        self.force_reserve = reserve;
        Ok(())
    }

    /// The effectors' stiffness.
    pub fn stiffness(&self) -> &Stiffness {
        &self.stiffness
    }

    /// The QP of the last step (for inspection, fixtures and tests).
    pub fn last_qp(&self) -> Option<&QpData> {
        self.last_qp.as_ref()
    }

    /// Clarabel's multipliers of `G u <= h` at the last step, when the hard
    /// QP was solved (for checking the KKT conditions).
    pub fn last_multipliers(&self) -> Option<Vector> {
        self.last_z.clone()
    }

    /// One control step: linearise the model at `state`, solve the QP of
    /// Fig. 2 for the change of the equilibrium positions that best achieves
    /// `dq_des` (rad), and fall back safely when it cannot be solved.
    ///
    /// Errors only on malformed input or a model that cannot be linearised;
    /// an infeasible QP or a solver failure is reported in
    /// [`StepResult::status`]. In every case the command satisfies the step
    /// limits (Eq. 11) exactly.
    ///
    /// # Examples
    ///
    /// One step of the paper's leg at rest at its start pose, asked to raise
    /// the thigh by 0.01 rad:
    ///
    /// ```
    /// use limb_model::{LimbModel, Stiffness, Vector};
    /// use limb_mpc::{Controller, MpcParams, MpcState, StepStatus};
    ///
    /// let (model, k) = (LimbModel::leg(), Stiffness::isotropic(2, 1000.0)?);
    /// let state = MpcState::at_rest(&model, &k, &Vector::from_row_slice(&[0.2, -0.1]))?;
    /// let mut controller = Controller::new(model, k, MpcParams::recommended())?;
    /// let r = controller.step(&state, &Vector::from_row_slice(&[0.01, 0.0]))?;
    /// assert_eq!(r.status, StepStatus::Solved);
    /// assert!(controller.params().within_step_limits(&r.dx_eq));
    /// assert!(r.predicted_q[0] > state.q[0], "the thigh is predicted to rise");
    /// # Ok::<(), limb_mpc::MpcError>(())
    /// ```
    pub fn step(&mut self, state: &MpcState, dq_des: &Vector) -> Result<StepResult, MpcError> {
        let qp = self.build_qp(state, dq_des)?;
        let mut iterations = 0;
        // Variable scaling: the solver works in v = u / s with s the step
        // limit, so that |v| <= 1, and with the objective multiplied by
        // 1/s^2: 1/2 v'Pv + (c/s)'v subject to (s G) v <= h. The minimiser is
        // unchanged (u = s v) and Clarabel's absolute tolerances act on O(1)
        // numbers.
        let s = if self.params.scale_cost { self.params.step_limit_m } else { 1.0 };
        let c_v = &qp.c / s;
        let g_v = &qp.g * s;
        self.last_z = None;
        let certified = match self.params.qp_method {
            QpMethod::WarmActiveSet => active_set::solve(
                active_set::Qp { p: &qp.p, c: &c_v, g: &g_v, h: &qp.h },
                &self.warm,
                ACTIVE_SET_MAX_CORRECTIONS,
            ),
            QpMethod::Clarabel => None,
        };
        let hard = match certified {
            Some(_) => None,
            None => Some(self.hard.solve(&qp.p, c_v.as_slice(), &g_v, qp.h.as_slice())),
        };
        let hard_status = status_name(hard.as_ref());
        let hard = hard.and_then(Result::ok);
        iterations += hard.as_ref().map_or(0, |o| o.iterations);
        // Clarabel's AlmostSolved (reduced accuracy) is accepted when the
        // solution, checked here, violates no constraint by more than 1e-6.
        let hard_ok = |o: &SolveOutcome| {
            all_finite(&o.x)
                && (o.status == SolverStatus::Solved
                    || (o.status == SolverStatus::AlmostSolved
                        && qp.max_violation(&(Vector::from_column_slice(&o.x) * s)) <= 1e-6))
        };
        let mut solver = QpSolverUsed::Clarabel;
        let (u, status, solver_status) = match (certified, hard) {
            (Some(sol), _) => {
                iterations += sol.corrections;
                solver = QpSolverUsed::ActiveSet;
                self.last_z = Some(sol.z * (s * s));
                self.warm = sol.active;
                (sol.x * s, StepStatus::Solved, QpStatus::Solved)
            }
            (None, Some(o)) if hard_ok(&o) => {
                // The rows Clarabel found binding (positive multiplier) are
                // the next step's warm start.
                self.warm = active_set::binding_rows(&o.z);
                // Multipliers of G u <= h: z_u = s^2 z_v.
                self.last_z = Some(Vector::from_vec(o.z) * (s * s));
                (Vector::from_vec(o.x) * s, StepStatus::Solved, hard_status)
            }
            _ if !self.params.relax_on_failure => (
                Vector::zeros(qp.c.len()),
                StepStatus::ZeroStep {
                    reason: format!("QP not solved ({hard_status}); relaxation disabled"),
                },
                hard_status,
            ),
            _ => {
                self.warm.clear();
                let relaxed = self.solve_relaxed(&qp, &c_v, &g_v, s);
                let relaxed_status = status_name(Some(&relaxed));
                let relaxed = relaxed.ok();
                iterations += relaxed.as_ref().map_or(0, |o| o.iterations);
                // The relaxed problem is always feasible; a reduced-accuracy
                // solution of it is still a safe command (the step limits are
                // enforced below).
                let relaxed_ok = |o: &SolveOutcome| {
                    all_finite(&o.x) && matches!(o.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
                };
                match relaxed {
                    Some(o) if relaxed_ok(&o) => {
                        let u = Vector::from_column_slice(&o.x[..qp.c.len()]) * s;
                        let (violated, max_violation) = violated_families(&qp, &u);
                        (u, StepStatus::Relaxed { violated, max_violation, hard_status }, relaxed_status)
                    }
                    _ => (
                        Vector::zeros(qp.c.len()),
                        StepStatus::ZeroStep {
                            reason: format!(
                                "QP not solved ({hard_status}); relaxed QP not solved ({relaxed_status})"
                            ),
                        },
                        relaxed_status,
                    ),
                }
            }
        };
        let u = self.params.clip_step(&u);
        let slack = qp.slack(&u);
        let active = qp
            .rows
            .iter()
            .zip(slack.iter().zip(qp.h.iter()))
            .filter(|(_, (s, h))| **s <= ACTIVE_TOL * (1.0 + h.abs()))
            .map(|(r, _)| *r)
            .collect();
        let result = StepResult {
            x_eq: &state.x_eq + &u,
            predicted_q: qp.predicted_q(&u),
            predicted_f: qp.predicted_f(&u),
            cost: qp.cost_terms(&u),
            dx_eq: u,
            solver: if matches!(status, StepStatus::ZeroStep { .. }) { QpSolverUsed::None } else { solver },
            status,
            solver_status,
            iterations,
            active,
        };
        self.last_qp = Some(qp);
        Ok(result)
    }

    /// The relaxed problem: variables `[u; sigma]`, the softenable rows
    /// become `G_s u - sigma <= h_s`, `sigma >= 0`, and the cost gains
    /// `(penalty / scale) sum sigma`, an exact L1 penalty. Works in the
    /// solver's scaled variable `v = u / s` (see [`Controller::step`]).
    fn solve_relaxed(
        &mut self,
        qp: &QpData,
        c_v: &Vector,
        g_v: &Matrix,
        s: f64,
    ) -> Result<SolveOutcome, QpSolveError> {
        let nd = qp.c.len();
        let m = qp.h.len();
        let soft = self.soft_rows.len();
        let mut p = Matrix::zeros(nd + soft, nd + soft);
        p.view_mut((0, 0), (nd, nd)).copy_from(&qp.p);
        let mut c = Vector::zeros(nd + soft);
        c.rows_mut(0, nd).copy_from(c_v);
        c.rows_mut(nd, soft).fill(self.params.relaxation_penalty / (qp.scale * s * s));
        let mut a = Matrix::zeros(m + soft, nd + soft);
        a.view_mut((0, 0), (m, nd)).copy_from(g_v);
        let mut b = Vector::zeros(m + soft);
        b.rows_mut(0, m).copy_from(&qp.h);
        for (k, &row) in self.soft_rows.iter().enumerate() {
            a[(row, nd + k)] = -1.0;
            a[(m + k, nd + k)] = -1.0;
        }
        self.relaxed.solve(&p, c.as_slice(), &a, b.as_slice())
    }
}

fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Clarabel's status of a solve, or why it did not run (`SetupFailed`, with
/// the reason when there was a solve to run).
fn status_name(o: Option<&Result<SolveOutcome, QpSolveError>>) -> QpStatus {
    match o {
        Some(Ok(o)) => o.status.into(),
        Some(Err(_)) | None => QpStatus::SetupFailed,
    }
}

/// Families whose predicted values violate their limits at `u`, and the
/// largest violation.
fn violated_families(qp: &QpData, u: &Vector) -> (Vec<ConstraintFamily>, f64) {
    let slack = qp.slack(u);
    let mut fams = Vec::new();
    let mut worst = 0.0f64;
    for (r, s) in qp.rows.iter().zip(slack.iter()) {
        if *s < -ACTIVE_TOL {
            worst = worst.max(-s);
            if !fams.contains(&r.family) {
                fams.push(r.family);
            }
        }
    }
    (fams, worst)
}
