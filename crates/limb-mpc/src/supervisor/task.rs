//! The supervisor running its task: the waypoint follower and the
//! controller on the measured state, and the watch on the task's progress
//! (stall, per-move timeout).

use super::{Command, Outcome, State, Supervisor};
use crate::Vector;
use crate::controller::{MpcState, StepResult, StepStatus};
use crate::error::MpcError;
use crate::safety::{Measurement, Response, SafetyEvent, SafetyEventKind};
use crate::trajectory::TaskCommand;

impl Supervisor {
    /// The task and the controller for one tick. `None`: the mode changed,
    /// run the tick again in the new mode.
    #[allow(clippy::type_complexity)]
    pub(super) fn run_task(
        &mut self,
        m: &Measurement,
        current: &Vector,
        events: &mut Vec<SafetyEvent>,
    ) -> Result<Option<(Command, Option<TaskCommand>, Option<StepResult>)>, MpcError> {
        let q = &m.state.q;
        let cmd = self.task.update(q, m.t_s)?;
        if cmd.done {
            self.modes.state = State::Done;
            self.modes.outcome = Outcome::Completed;
            return Ok(Some((Command::Done { x_eq: current.clone() }, Some(cmd), None)));
        }
        // Stall and per-move timeout.
        if let Some(kind) = self.watch_progress(&cmd, q, m.t_s) {
            if self.params.enforce {
                let response = self.transition(kind.response(), m.t_s);
                events.push(SafetyEvent { t_s: m.t_s, kind, response });
                return Ok(None);
            }
            // Observing only: recorded once per move, and the task goes on.
            if self.progress_reported != Some(cmd.phase) {
                self.progress_reported = Some(cmd.phase);
                events.push(SafetyEvent { t_s: m.t_s, kind, response: Response::None });
            }
        }
        // The controller starts from what was commanded (a copy only when
        // the measurement reports other equilibrium positions).
        let state = if m.state.x_eq == *current {
            std::borrow::Cow::Borrowed(&m.state)
        } else {
            let s = &m.state;
            std::borrow::Cow::Owned(MpcState {
                q: s.q.clone(),
                x: s.x.clone(),
                f: s.f.clone(),
                x_eq: current.clone(),
            })
        };
        let (failed, status) = match self.controller.step(&state, &cmd.dq_des) {
            Ok(r) => {
                let ok = matches!(r.status, StepStatus::Solved);
                if ok {
                    self.solver_failures = 0;
                } else {
                    self.solver_failures += 1;
                }
                if !self.params.enforce && self.solver_failures == self.params.solver_failure_ticks {
                    // Observing only: the streak is recorded once and the
                    // controller's own step (relaxed or zero) is sent.
                    let kind = SafetyEventKind::SolverFailure {
                        ticks: self.solver_failures,
                        status: format!("{:?}", r.status),
                    };
                    events.push(SafetyEvent { t_s: m.t_s, kind, response: Response::None });
                }
                if self.solver_failures < self.params.solver_failure_ticks || !self.params.enforce {
                    // A relaxed step's linear prediction violates the
                    // constraints it relaxed (near the fold of a noisy
                    // state it is off by radians): not the model's to check.
                    if ok {
                        self.predicted_q = Some(r.predicted_q.clone());
                    } else {
                        self.prediction_untrusted = true;
                    }
                    let x_eq = self.toward(current, &r.x_eq);
                    self.modes.path.push(x_eq.clone());
                    return Ok(Some((Command::Move { x_eq }, Some(cmd), Some(r))));
                }
                (self.solver_failures, format!("{:?}", r.status))
            }
            Err(e) if !self.params.enforce => {
                // Observing only: the error is recorded and the limb held
                // where it is, as a controller without a step would.
                let kind =
                    SafetyEventKind::SolverFailure { ticks: self.solver_failures + 1, status: e.to_string() };
                events.push(SafetyEvent { t_s: m.t_s, kind, response: Response::None });
                return Ok(Some((Command::Hold { x_eq: current.clone() }, Some(cmd), None)));
            }
            Err(e) => (self.solver_failures + 1, e.to_string()),
        };
        let kind = SafetyEventKind::SolverFailure { ticks: failed, status };
        let response = self.transition(kind.response(), m.t_s);
        events.push(SafetyEvent { t_s: m.t_s, kind, response });
        Ok(None)
    }

    pub(super) fn watch_progress(
        &mut self,
        cmd: &TaskCommand,
        q: &Vector,
        t_s: f64,
    ) -> Option<SafetyEventKind> {
        if !self.task.in_move() {
            self.progress.reset();
            return None;
        }
        let elapsed = self.task.phase_elapsed_s(t_s);
        if let Some(limit) = self.params.move_timeout_s
            && elapsed > limit
        {
            return Some(SafetyEventKind::MoveTimeout { phase: cmd.phase, elapsed_s: elapsed });
        }
        let stall = self.progress.check(&self.task, cmd, q, t_s, &self.params);
        self.stalled_now = self.progress.stalled_s();
        stall
    }
}
