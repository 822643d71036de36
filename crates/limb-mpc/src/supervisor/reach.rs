//! The supervisor's check, before its first command, that the task's goals
//! and paths can be held at all ([`crate::Reachability`], by the policy
//! of `SafetyParams::reachability`).

use super::{Outcome, State, Supervisor};
use crate::Vector;
use crate::error::MpcError;
use crate::safety::{ReachabilityPolicy, Response, SafetyEventKind};
use crate::trajectory::{Task, TaskPhase};

impl Supervisor {
    pub(super) fn check_reachability(&mut self) -> Result<(), MpcError> {
        if self.params.reachability == ReachabilityPolicy::Off || !self.params.enforce {
            return Ok(());
        }
        let reach = self.reachability()?;
        let q_step = self.task.params().q_step_rad;
        let mut from = self.task.start_q().clone();
        let mut phases = self.task.phases().to_vec();
        let mut changed = false;
        for (k, phase) in phases.iter_mut().enumerate() {
            let TaskPhase::Move { goal } = phase else { continue };
            let to = Vector::from_column_slice(goal);
            let Some(u) = reach.first_unreachable(k, &from, &to, q_step)? else {
                from = to;
                continue;
            };
            match self.params.reachability {
                ReachabilityPolicy::GoAsFarAsReachable => {
                    let stop = u
                        .last_reachable_rad
                        .as_deref()
                        .map_or_else(|| from.clone(), Vector::from_column_slice);
                    *goal = stop.iter().copied().collect();
                    from = stop;
                    changed = true;
                    self.pending.push((SafetyEventKind::Unreachable(u), Response::Shorten));
                }
                _ => {
                    self.pending.push((SafetyEventKind::Unreachable(u), Response::Refuse));
                    self.modes.state = State::Done;
                    self.modes.outcome = Outcome::Refused;
                    return Ok(());
                }
            }
        }
        if changed {
            self.task = Task::new(&self.task.start_q().clone(), phases, *self.task.params())?;
        }
        Ok(())
    }
}
