//! The supervisor's responses: its one transition function (an event's
//! response against the current state) and the retreat, the controller's
//! move back to the task's start with the recorded path replayed on a tick
//! it cannot make (the module docs of [`crate::supervisor`] say when and why).

use super::{Outcome, State, Supervisor};
use crate::Vector;
use crate::controller::{MpcState, StepStatus};
use crate::error::MpcError;
use crate::safety::{Measurement, Response};
use crate::trajectory::{Task, TaskPhase};

impl Supervisor {
    /// The transition on an event whose table response is `r`, at `t_s`:
    /// the response actually taken (none when observing only, when done,
    /// or when the present mode already answers it).
    pub(super) fn transition(&mut self, r: Response, t_s: f64) -> Response {
        if !self.params.enforce {
            return Response::None;
        }
        match (self.state, r) {
            (State::Done, _) => Response::None,
            (State::SensorHold { .. }, Response::HoldUntilSane) => r,
            (_, Response::HoldUntilSane) => {
                self.state = State::SensorHold { sane_ticks: 0 };
                self.mark_stopped();
                r
            }
            (State::Running, Response::HoldThenRetreat) => {
                // Undo the command after which the event was measured.
                if self.path.len() > 1 {
                    self.path.pop();
                }
                self.state = State::Holding { until_s: t_s + self.params.hold_before_retreat_s };
                self.mark_stopped();
                r
            }
            (State::Running | State::Holding { .. }, Response::Retreat) => {
                self.start_retreat();
                self.mark_stopped();
                r
            }
            _ => Response::None,
        }
    }

    pub(super) fn mark_stopped(&mut self) {
        if self.outcome == Outcome::Running {
            self.outcome = Outcome::Stopped;
        }
    }

    pub(super) fn start_retreat(&mut self) {
        self.state = State::Retreating { index: self.path.len().saturating_sub(1) };
        self.return_task = None;
        self.return_reached = false;
    }

    /// The retreat's closed-loop step from the measurement `m` (sane or
    /// not): the controller's solved step toward the task's start, or none
    /// this tick (an insane reading, a QP not solved, the start reached:
    /// the path instead, and only the path once the start is reached).
    pub(super) fn retreat_closed_loop(
        &mut self,
        m: &Measurement,
        current: &Vector,
        sane: bool,
    ) -> Result<Option<Vector>, MpcError> {
        if !sane || self.return_reached {
            return Ok(None);
        }
        if self.return_task.is_none() {
            let goal = self.task.start_q().iter().copied().collect();
            self.return_task =
                Some(Task::new(&m.state.q, vec![TaskPhase::Move { goal }], *self.task.params())?);
        }
        let Some(task) = self.return_task.as_mut() else { return Ok(None) };
        let cmd = task.update(&m.state.q, m.t_s)?;
        if cmd.done {
            self.return_reached = true;
            return Ok(None);
        }
        let state = MpcState {
            q: m.state.q.clone(),
            x: m.state.x.clone(),
            f: m.state.f.clone(),
            x_eq: current.clone(),
        };
        match self.controller.step(&state, &cmd.dq_des) {
            Ok(r) if matches!(r.status, StepStatus::Solved) => Ok(Some(self.toward(current, &r.x_eq))),
            _ => Ok(None),
        }
    }

    /// The path entry the replay aims back from: `index` while the
    /// controller has not moved the limb, the start's once the move back
    /// has reached it, and otherwise the entry nearest `current` (the
    /// closed loop's steps are not the path's).
    pub(super) fn path_index_from(&self, current: &Vector, index: usize) -> usize {
        if self.return_reached {
            return 0;
        }
        if self.return_task.is_none() {
            return index;
        }
        let distance = |k: usize| (&self.path[k] - current).amax();
        (0..=index.min(self.path.len().saturating_sub(1)))
            .min_by(|&a, &b| distance(a).total_cmp(&distance(b)))
            .unwrap_or(0)
    }

    /// From `current` toward `target`, within the step limits.
    pub(super) fn toward(&self, current: &Vector, target: &Vector) -> Vector {
        let d = target - current;
        let p = self.controller.params();
        if p.within_step_limits(&d) {
            return target.clone();
        }
        // `current + u` rounds; shrink `u` until the step as represented is
        // within the limits too.
        let mut u = p.clip_step(&d);
        for _ in 0..8 {
            let next = current + &u;
            if p.within_step_limits(&(&next - current)) {
                return next;
            }
            u *= 1.0 - 1e-12;
        }
        current.clone()
    }

    /// The next equilibrium along the recorded path, backwards from entry
    /// `index`: as far back as one step from `current` reaches; returns it
    /// and the entry it aims at.
    pub(super) fn retreat_step(&self, current: &Vector, index: usize) -> (Vector, usize) {
        let p = self.controller.params();
        // Consecutive commands were within the step limits; recomputed
        // differences may exceed them by rounding, hence the tolerance here
        // (the command itself is clipped exactly by `toward`).
        let slack = 1.0 + 1e-9;
        let reachable = |d: &Vector| p.within_step_limits(&(d / slack));
        let mut k = index.min(self.path.len().saturating_sub(1));
        while k > 0 && reachable(&(&self.path[k - 1] - current)) {
            k -= 1;
        }
        if k > 0 && self.path.get(k) == Some(current) {
            k -= 1;
        }
        let next = match self.path.get(k) {
            Some(target) => self.toward(current, target),
            None => current.clone(),
        };
        (next, k)
    }
}
