//! The supervisor's responses: its one transition function (an event's
//! response against the current state) and the retreat along the path the
//! limb was lifted by, at most the step limit per tick.

use super::{Outcome, State, Supervisor};
use crate::Vector;
use crate::safety::Response;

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
