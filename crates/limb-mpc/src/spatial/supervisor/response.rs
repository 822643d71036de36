//! The 3D supervisor's responses: its one transition function (an event's
//! response against the present state) and the retreat back along the
//! commanded path, each effector at most the step limit per tick.

use limb_model::spatial::DIM3;

use super::{Outcome, SpatialSupervisor, State};
use crate::Vector;
use crate::safety::Response;

impl SpatialSupervisor {
    /// The transition on an event whose table response is `r`, at `t_s`:
    /// the response actually taken (none when observing only, when done,
    /// or when the present mode already answers it).
    pub(super) fn transition(&mut self, r: Response, t_s: f64) -> Response {
        if !self.params.enforce {
            return Response::None;
        }
        let taken = match (self.state, r) {
            (State::Done, _) => Response::None,
            (State::SensorHold { .. }, Response::HoldUntilSane) => r,
            (_, Response::HoldUntilSane) => {
                self.state = State::SensorHold { sane_ticks: 0 };
                r
            }
            (State::Running, Response::HoldThenRetreat) => {
                // Undo the command after which the event was measured.
                if self.path.len() > 1 {
                    self.path.pop();
                }
                self.state = State::Holding { until_s: t_s + self.params.hold_before_retreat_s };
                r
            }
            (State::Running | State::Holding { .. }, Response::Retreat) => {
                self.start_retreat();
                r
            }
            _ => Response::None,
        };
        if taken != Response::None && self.outcome == Outcome::Running {
            self.outcome = Outcome::Stopped;
        }
        taken
    }

    pub(super) fn start_retreat(&mut self) {
        self.state = State::Retreating { index: self.path.len().saturating_sub(1) };
    }

    /// The largest of the effectors' displacements in `d`, m.
    pub(super) fn largest_move_m(d: &Vector) -> f64 {
        d.as_slice().chunks(DIM3).map(|u| u.iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max)
    }

    /// From `current` toward `target`, each effector at most the step limit.
    pub(super) fn toward(&self, current: &Vector, target: &Vector) -> Vector {
        let limit = self.controller.params().step_limit_m;
        let d = target - current;
        let largest = Self::largest_move_m(&d);
        if largest <= limit {
            return target.clone();
        }
        // `current + u` rounds; shrink `u` until the step as represented is
        // within the limit too.
        let mut u = d * (limit / largest);
        for _ in 0..8 {
            let next = current + &u;
            if Self::largest_move_m(&(&next - current)) <= limit {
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
        // Consecutive commands were within the step limit; recomputed
        // differences may exceed it by rounding, hence the tolerance here
        // (the command itself is clipped exactly by `toward`).
        let reach = self.controller.params().step_limit_m * (1.0 + 1e-9);
        let mut k = index.min(self.path.len().saturating_sub(1));
        while k > 0 && Self::largest_move_m(&(&self.path[k - 1] - current)) <= reach {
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
