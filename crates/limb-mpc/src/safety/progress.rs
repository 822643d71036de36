//! The stall rule of a task's moves ([`ProgressCheck`]), the planar
//! supervisor's and the 3D trial's, on [`SafetyParams`]. A move stalls when
//! neither a new waypoint is reached nor the smallest distance read to the
//! active one (the largest joint coordinate's difference) shrinks by
//! [`SafetyParams::stall_progress_rad`] for [`SafetyParams::stall_s`]; the
//! statistic is the smallest distance read, so angle noise delays a stall
//! and never causes one (the derivation is [`SafetyParams::stall_s`]'s).
//! Holding phases do not stall.

use crate::Vector;
use crate::distance::max_abs_diff;
use crate::safety::{SafetyEventKind, SafetyParams};
use crate::trajectory::{Task, TaskCommand};

/// Progress toward the active waypoint: which one it is (phase, waypoint),
/// the smallest distance read to it and since when.
#[derive(Debug, Clone, Default)]
pub struct ProgressCheck {
    key: Option<(usize, usize)>,
    best_rad: f64,
    since_s: f64,
    stalled_s: Option<f64>,
}

impl ProgressCheck {
    /// Forget the move (a new task).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// How long the active move has made no progress, s, as of the last
    /// [`check`](Self::check); `None` outside a move.
    pub fn stalled_s(&self) -> Option<f64> {
        self.stalled_s
    }

    /// The stall event of this tick, if the move stalls: `task` after its
    /// update to `cmd` at the measured coordinates `q`, time `t_s`.
    pub fn check(
        &mut self,
        task: &Task,
        cmd: &TaskCommand,
        q: &Vector,
        t_s: f64,
        p: &SafetyParams,
    ) -> Option<SafetyEventKind> {
        if !task.in_move() {
            self.reset();
            return None;
        }
        let dist = task.target().map_or(0.0, |target| max_abs_diff(target.as_slice(), q.as_slice()));
        let key = Some((cmd.phase, cmd.waypoint));
        if self.key != key || dist < self.best_rad - p.stall_progress_rad {
            *self = Self { key, best_rad: dist, since_s: t_s, stalled_s: Some(0.0) };
            return None;
        }
        let stalled_s = t_s - self.since_s;
        self.stalled_s = Some(stalled_s);
        (stalled_s > p.stall_s).then_some(SafetyEventKind::Stall {
            phase: cmd.phase,
            waypoint: cmd.waypoint,
            stalled_s,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;
    use crate::FollowerParams;

    #[test]
    fn a_move_that_stops_shrinking_stalls_after_stall_s_and_progress_resets_the_clock() {
        let (start, goal) =
            (Vector::from_row_slice(&[0.1, 0.0, 0.0, -0.1]), Vector::from_row_slice(&[0.5, 0.2, 0.0, -0.4]));
        let p = SafetyParams::default();
        let tick = 1.0 / 3.0;
        let stalled_at = |moving_until_s: f64| {
            let mut task = Task::lift_and_return(&start, &goal, 2.0, FollowerParams::default()).unwrap();
            let mut check = ProgressCheck::default();
            let mut q = start.clone();
            for k in 0..600 {
                let t = k as f64 * tick;
                let cmd = task.update(&q, t).unwrap();
                if let Some(SafetyEventKind::Stall { stalled_s, .. }) = check.check(&task, &cmd, &q, t, &p) {
                    assert!(stalled_s > p.stall_s && stalled_s <= p.stall_s + tick + 1e-9, "{stalled_s}");
                    return Some(t);
                }
                // The limb follows the command until `moving_until_s`, then stops.
                if t < moving_until_s {
                    q += &cmd.dq_des;
                }
            }
            None
        };
        // Stuck from the start: a stall once stall_s has passed.
        let t = stalled_at(0.0).unwrap();
        assert!((t - p.stall_s).abs() <= 2.0 * tick, "{t}");
        // Moving for 5 s first: the clock starts when the progress stops.
        let later = stalled_at(5.0).unwrap();
        assert!(later > t + 4.0, "{later} against {t}");
    }
}
