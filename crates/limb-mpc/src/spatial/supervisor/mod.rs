//! The 3D supervisor ([`SpatialSupervisor`]): the planar
//! [`crate::Supervisor`]'s responses around the 3D controller and monitor,
//! so that a robot running the 3D controller gets them from the library,
//! not from a simulator's loop. Each tick: the monitor's checks
//! ([`SpatialMonitor`]), the stall and move time-out rules
//! ([`ProgressCheck`], [`SafetyParams::move_timeout_s`]), a solver failing
//! [`SafetyParams::solver_failure_ticks`] ticks in a row; each event's
//! response ([`SafetyEventKind::response`]) as the planar supervisor takes
//! it:
//!
//! - hold then retreat: the last command undone, the effectors held for
//!   [`SafetyParams::hold_before_retreat_s`], then the retreat;
//! - retreat: the equilibrium positions go back along the path they were
//!   commanded by, each effector at most the step limit per tick (Eq. 11:
//!   a move within the ball of radius `step_limit_m` is within the sampled
//!   polytope too, which contains the ball), to where the task began;
//! - hold until sane: the effectors held until
//!   [`SafetyParams::sensor_recovery_ticks`] sane readings in a row, then
//!   the retreat.
//!
//! Before its first command it refuses a task whose start or goals the
//! limb cannot rest at ([`first_unreachable`], by
//! [`SafetyParams::reachability`]: `refuse`, or `off`; the 3D check tests
//! the poses a task rests at, not the path between them, so it has no
//! `go_as_far_as_reachable`). With [`SafetyParams::enforce`] off the events
//! are reported and nothing acts.

use limb_model::spatial::DIM3;

use super::controller::SpatialController;
use super::monitor::{SpatialMonitor, SpatialReading, SpatialReadings};
use super::reach::first_unreachable;
use super::{ProgressCheck, SpatialStep};
use crate::Vector;
use crate::controller::QpSolverUsed;
use crate::error::MpcError;
use crate::observer::AngleObserver;
use crate::safety::{Prediction, ReachabilityPolicy, Response, SafetyEvent, SafetyEventKind, SafetyParams};
use crate::supervisor::modes::{Modes, State};
use crate::supervisor::{Command, Mode, Outcome};
use crate::trajectory::{Task, TaskCommand};

/// What the supervisor reads each tick.
#[derive(Debug, Clone, Copy)]
pub struct SpatialMeasurement<'a> {
    /// Its time, s (advancing from tick to tick).
    pub t_s: f64,
    /// Joint coordinates, rad.
    pub q: &'a Vector,
    /// The contact points' forces on the limb (stacked `3n`), N.
    pub forces_n: &'a Vector,
    /// The centre of each effector's pad face (stacked `3E`), m.
    pub pads_m: &'a Vector,
    /// Each effector's equilibrium less its pad's position, m (stacked
    /// `3E`), when the controller predicts the settling still to come
    /// ([`SpatialController::step_settling`]); none: it does not.
    pub pending_m: Option<&'a Vector>,
    /// Where along its face each pad's force acts (from the face's centre,
    /// along its link towards the tip), m, when an F/T sensor gives it
    /// (the external-moment check then places the force there); none: not
    /// measured.
    pub pressure_along_m: Option<&'a [f64]>,
}

/// The result of one [`SpatialSupervisor::tick`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialTick {
    /// What to do with the effectors' equilibrium positions (stacked `3E`).
    pub command: Command,
    /// Events raised this tick, with the response taken.
    pub events: Vec<SafetyEvent>,
    /// The mode after this tick.
    pub mode: Mode,
    /// The task's request this tick, when the task ran.
    pub task: Option<TaskCommand>,
    /// The controller's step this tick, when it ran.
    pub step: Option<SpatialStep>,
}

/// The 3D controller, a task and the safety checks (see the module docs).
#[derive(Debug)]
pub struct SpatialSupervisor {
    controller: SpatialController,
    monitor: SpatialMonitor,
    task: Task,
    params: SafetyParams,
    progress: ProgressCheck,
    /// The mode, the outcome and the commanded path.
    modes: Modes,
    commanded: Vector,
    /// The angles the last command was predicted to give.
    predicted_q: Option<Vector>,
    /// The last command was a relaxed step's, whose linear prediction
    /// violates the constraints it relaxed: not the model's to be checked
    /// against, nor the angle observer's to blend with.
    prediction_untrusted: bool,
    failed_steps: usize,
    /// When not enforcing: the move phase whose stall or time-out has been
    /// reported (once per phase).
    progress_reported: Option<usize>,
    events: Vec<SafetyEvent>,
    /// The mode and task phase of the last tick: a change starts a new
    /// phase of the monitor ([`SpatialMonitor::begin_phase`]).
    phase: Option<(Mode, usize)>,
    /// The angle observer, when on ([`Self::with_angle_filter`]).
    observer: Option<AngleObserver>,
    /// The refusal found before the first command, reported on the first
    /// tick.
    pending: Option<SafetyEventKind>,
}

impl SpatialSupervisor {
    /// Supervise `task` with `controller`, checked by `monitor` (whose
    /// [`SafetyParams`] the responses follow), the effectors' equilibrium
    /// positions at `x_eq_m` (stacked `3E`, m) when it begins. A task the
    /// limb cannot rest at is refused here ([`Outcome::Refused`], its
    /// [`SafetyEventKind::Unreachable`] on the first tick); the policy
    /// `go_as_far_as_reachable` is an error naming
    /// `safety.reachability` (see the module docs).
    pub fn new(
        controller: SpatialController,
        monitor: SpatialMonitor,
        task: Task,
        x_eq_m: Vector,
    ) -> Result<Self, MpcError> {
        let ne = controller.num_effectors();
        if x_eq_m.len() != DIM3 * ne || x_eq_m.iter().any(|v| !v.is_finite()) {
            return Err(MpcError::InvalidState {
                what: "x_eq_m",
                reason: format!(
                    "needs {} finite values (3 per effector), got {:?}",
                    DIM3 * ne,
                    x_eq_m.as_slice()
                ),
            });
        }
        let params = monitor.params().clone();
        let pending = match params.reachability {
            ReachabilityPolicy::Off => None,
            ReachabilityPolicy::GoAsFarAsReachable => {
                return Err(MpcError::InvalidParameter {
                    field: "safety.reachability".into(),
                    reason:
                        "the 3D supervisor tests the poses a task rests at, not its path: use refuse or off"
                            .into(),
                });
            }
            ReachabilityPolicy::Refuse if params.enforce => {
                first_unreachable(&controller, &task, &params)?.map(SafetyEventKind::Unreachable)
            }
            ReachabilityPolicy::Refuse => None,
        };
        let (state, outcome) = if pending.is_some() {
            (State::Done, Outcome::Refused)
        } else {
            (State::Running, Outcome::Running)
        };
        Ok(Self {
            controller,
            monitor,
            task,
            params,
            progress: ProgressCheck::default(),
            modes: Modes { state, outcome, path: vec![x_eq_m.clone()] },
            commanded: x_eq_m,
            predicted_q: None,
            prediction_untrusted: false,
            failed_steps: 0,
            progress_reported: None,
            events: Vec::new(),
            phase: None,
            observer: None,
            pending,
        })
    }

    /// Give the task and the controller the measured joint coordinates
    /// blended with the controller's own prediction of them, `q_hat = p +
    /// gain (q - p)` with `p` the last step's predicted angles
    /// ([`AngleObserver`], whose doc says why; the planar supervisor's).
    /// `gain` in (0, 1]; 1 is the raw measurement.
    /// Without a trusted prediction (the first tick, after a mode change,
    /// an insane reading) the raw angles are used; the safety checks always
    /// read the raw measurement.
    pub fn with_angle_filter(mut self, gain: f64) -> Result<Self, MpcError> {
        self.observer = Some(AngleObserver::new(gain)?);
        Ok(self)
    }

    /// How the task ended, or that it is still running.
    pub fn outcome(&self) -> &Outcome {
        &self.modes.outcome
    }

    /// Every event so far, with the response taken.
    pub fn events(&self) -> &[SafetyEvent] {
        &self.events
    }

    /// The equilibrium positions last commanded (stacked `3E`, m; at the
    /// start, those it began with).
    pub fn commanded(&self) -> &Vector {
        &self.commanded
    }

    /// What the monitor's checks read on the last sane tick.
    pub fn readings(&self) -> &SpatialReadings {
        self.monitor.readings()
    }

    /// The mode it is in.
    pub fn mode(&self) -> Mode {
        self.modes.state.mode()
    }

    /// One control tick: check `m`, respond, and return the command. Errors
    /// on vectors of the wrong length or non-finite readings (naming the
    /// field) and on the controller's errors.
    pub fn tick(&mut self, m: SpatialMeasurement<'_>) -> Result<SpatialTick, MpcError> {
        let running = self.modes.state == State::Running;
        let predicted = self.predicted_q.take().filter(|_| running);
        let untrusted = std::mem::take(&mut self.prediction_untrusted) && running;
        let prediction = match (&predicted, untrusted) {
            (Some(p), _) => Prediction::Angles(p),
            (None, true) => Prediction::Untrusted,
            (None, false) => Prediction::Restart,
        };
        let reading = SpatialReading {
            t_s: m.t_s,
            prediction,
            q: m.q,
            forces_n: m.forces_n,
            pads_m: m.pads_m,
            pressure_along_m: m.pressure_along_m,
        };
        let kinds = self.monitor.check(reading)?;
        let sane = !kinds.iter().any(|k| matches!(k, SafetyEventKind::Sensor { .. }));
        let mut events = Vec::new();
        if let Some(kind) = self.pending.take() {
            events.push(SafetyEvent { t_s: m.t_s, kind, response: Response::Refuse });
        }
        for kind in kinds {
            let response = self.transition(kind.response(), m.t_s);
            events.push(SafetyEvent { t_s: m.t_s, kind, response });
        }
        // What the task and the controller are given: the raw angles, or
        // their blend with the prediction (`with_angle_filter`).
        let observed = match (&self.observer, &predicted) {
            (Some(o), Some(p)) if sane => o.blend(p, m.q),
            _ => m.q.clone(),
        };
        let q = &observed;
        let current = self.commanded.clone();
        let (mut task_cmd, mut step) = (None, None);
        let command = loop {
            let limits = BallLimit(self.controller.params().step_limit_m);
            if let Some(c) = self.modes.respond(m.t_s, &current, sane, &self.params, &limits) {
                break c;
            }
            // Running. Observing only (an enforcing supervisor holds until
            // sane): a reading that cannot be trusted gets no step.
            if !sane {
                break Command::Hold { x_eq: current.clone() };
            }
            let cmd = self.task.update(q, m.t_s)?;
            if cmd.done {
                self.modes.state = State::Done;
                self.modes.outcome = Outcome::Completed;
                task_cmd = Some(cmd);
                break Command::Done { x_eq: current.clone() };
            }
            if let Some(kind) = self.watch_progress(&cmd, q, m.t_s) {
                let response = self.transition(kind.response(), m.t_s);
                events.push(SafetyEvent { t_s: m.t_s, kind, response });
                if self.modes.state != State::Running {
                    continue;
                }
            }
            let st = match m.pending_m {
                Some(p) => self.controller.step_settling(q, m.forces_n, p, &cmd.dq_des)?,
                None => self.controller.step(q, m.forces_n, &cmd.dq_des)?,
            };
            self.failed_steps = if st.solver == QpSolverUsed::None { self.failed_steps + 1 } else { 0 };
            // Reported once per streak (acted on when enforcing).
            if self.failed_steps == self.params.solver_failure_ticks {
                let kind = SafetyEventKind::SolverFailure {
                    ticks: self.failed_steps,
                    status: format!("{:?}", st.status),
                };
                let response = self.transition(kind.response(), m.t_s);
                events.push(SafetyEvent { t_s: m.t_s, kind, response });
                if self.modes.state != State::Running {
                    continue;
                }
            }
            // A relaxed step's prediction violates the constraints it
            // relaxed: not the model's to be checked. A failed solve's
            // (no step) is the pending settling carried through the
            // linear model, and is checked as a solved step's: near a
            // fold of the potential, where the model's `dq/dx_eq` grows
            // without bound, it is off by radians, and the mismatch it
            // raises is the first sign that the model has lost the
            // limb, where a hold that runs on can end with the limb
            // dropped. (The planar supervisor trusts solved steps only.)
            if st.relaxed {
                self.prediction_untrusted = true;
            } else {
                self.predicted_q = Some(q + &st.dq_pred);
            }
            let next = &current + &st.dx_eq;
            self.modes.path.push(next.clone());
            task_cmd = Some(cmd);
            step = Some(st);
            break Command::Move { x_eq: next };
        };
        let phase = (self.modes.state.mode(), task_cmd.as_ref().map_or(0, |c| c.phase));
        if self.phase.is_some_and(|p| p != phase) {
            self.monitor.begin_phase();
        }
        self.phase = Some(phase);
        self.commanded.copy_from(command.x_eq());
        self.events.extend(events.iter().cloned());
        Ok(SpatialTick { command, events, mode: self.modes.state.mode(), task: task_cmd, step })
    }

    /// The stall and move time-out rules on the task's request `cmd`, once
    /// per move phase when not enforcing.
    fn watch_progress(&mut self, cmd: &TaskCommand, q: &Vector, t_s: f64) -> Option<SafetyEventKind> {
        let elapsed = self.task.phase_elapsed_s(t_s);
        let timeout = self
            .params
            .move_timeout_s
            .filter(|limit| self.task.in_move() && elapsed > *limit)
            .map(|_| SafetyEventKind::MoveTimeout { phase: cmd.phase, elapsed_s: elapsed });
        let stall = self.progress.check(&self.task, cmd, q, t_s, &self.params);
        let event = timeout.or(stall)?;
        if self.params.enforce {
            return Some(event);
        }
        (self.progress_reported != Some(cmd.phase)).then(|| {
            self.progress_reported = Some(cmd.phase);
            event
        })
    }
}

mod response;

use response::BallLimit;
