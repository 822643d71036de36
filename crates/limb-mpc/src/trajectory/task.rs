//! [`Task`]: a sequence of phases (moves along waypoints, holds), each
//! followed by a [`WaypointFollower`], with the desired change it asks of
//! the controller at each tick ([`TaskCommand`]).

use serde::{Deserialize, Serialize};

use super::{FollowerParams, WaypointFollower};
use crate::Vector;
use crate::error::{MpcError, check_vec};

/// One phase of a [`Task`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TaskPhase {
    /// Move to a configuration along waypoints generated from wherever the
    /// limb is when the phase starts.
    Move {
        /// Goal joint angles, rad.
        goal: Vec<f64>,
    },
    /// Hold the previous goal for a time.
    Hold {
        /// Duration, s.
        duration_s: f64,
    },
}

/// What a [`Task`] asks for at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskCommand {
    /// The desired change of the joint angles, rad.
    pub dq_des: Vector,
    /// Index of the current phase (the number of phases once done).
    pub phase: usize,
    /// Active waypoint within a move phase (0 while holding).
    pub waypoint: usize,
    /// True once every phase is complete.
    pub done: bool,
}

/// A chain of phases, for example start -> lifted -> hold -> start.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    phases: Vec<TaskPhase>,
    params: FollowerParams,
    current: usize,
    follower: Option<WaypointFollower>,
    phase_start_s: Option<f64>,
    hold_target: Vector,
    phase_end_s: Vec<f64>,
    aborted: Option<usize>,
    q_start: Vector,
}

impl Task {
    /// A task of `phases` for a limb that starts at `q_start`.
    pub fn new(q_start: &Vector, phases: Vec<TaskPhase>, params: FollowerParams) -> Result<Self, MpcError> {
        params.validate()?;
        check_vec("q_start", q_start, q_start.len())?;
        for (k, p) in phases.iter().enumerate() {
            match p {
                TaskPhase::Move { goal } => {
                    check_vec("goal", &Vector::from_column_slice(goal), q_start.len()).map_err(|e| {
                        MpcError::InvalidParameter {
                            field: format!("phases[{k}].goal"),
                            reason: e.to_string(),
                        }
                    })?
                }
                TaskPhase::Hold { duration_s } => {
                    limb_model::check::non_negative(format!("phases[{k}].duration_s"), *duration_s)?
                }
            }
        }
        Ok(Self {
            phases,
            params,
            current: 0,
            follower: None,
            phase_start_s: None,
            hold_target: q_start.clone(),
            phase_end_s: Vec::new(),
            aborted: None,
            q_start: q_start.clone(),
        })
    }

    /// The paper's task (Section IV-B): start -> lifted, hold for `hold_s`,
    /// lifted -> start.
    pub fn lift_and_return(
        q_start: &Vector,
        q_lifted: &Vector,
        hold_s: f64,
        params: FollowerParams,
    ) -> Result<Self, MpcError> {
        let phases = vec![
            TaskPhase::Move { goal: q_lifted.iter().copied().collect() },
            TaskPhase::Hold { duration_s: hold_s },
            TaskPhase::Move { goal: q_start.iter().copied().collect() },
        ];
        Self::new(q_start, phases, params)
    }

    /// Where the limb was when the task was made, rad.
    pub fn start_q(&self) -> &Vector {
        &self.q_start
    }

    /// The follower's parameters.
    pub fn params(&self) -> &FollowerParams {
        &self.params
    }

    /// The angles the task is steering toward now: the active waypoint of a
    /// move, or the held pose (`None` before the first update of a move).
    pub fn target(&self) -> Option<&Vector> {
        match self.phases.get(self.current) {
            Some(TaskPhase::Move { .. }) => self.follower.as_ref().map(|f| f.target()),
            _ => Some(&self.hold_target),
        }
    }

    /// True when the current phase is a move.
    pub fn in_move(&self) -> bool {
        matches!(self.phases.get(self.current), Some(TaskPhase::Move { .. }))
    }

    /// The phases.
    pub fn phases(&self) -> &[TaskPhase] {
        &self.phases
    }

    /// Index of the current phase.
    pub fn current_phase(&self) -> usize {
        self.current
    }

    /// When each completed phase ended, s (task time).
    pub fn phase_end_times_s(&self) -> &[f64] {
        &self.phase_end_s
    }

    /// True once every phase is complete (after [`Task::abort_to`], once the
    /// limb is back where it was sent).
    pub fn is_done(&self) -> bool {
        self.current >= self.phases.len()
    }

    /// Time spent in the current phase at task time `t_s`, s (0 before the
    /// phase's first update). A caller's timeout, for example the paper's
    /// 60 s per movement, compares this with its limit.
    pub fn phase_elapsed_s(&self, t_s: f64) -> f64 {
        self.phase_start_s.map_or(0.0, |start| (t_s - start).max(0.0))
    }

    /// Abandon the rest of the task at task time `t_s` (a timeout, a stall
    /// at a limit, an operator's stop) and move the limb to `goal` instead:
    /// the current phase ends here, the remaining phases are dropped and a
    /// single move to `goal` follows, along waypoints from wherever the limb
    /// is at the next update. [`Task::aborted_phase`] then says which phase
    /// was abandoned.
    pub fn abort_to(&mut self, goal: &Vector, t_s: f64) -> Result<(), MpcError> {
        check_vec("goal", goal, self.hold_target.len())?;
        if !t_s.is_finite() {
            return Err(MpcError::InvalidState { what: "t_s", reason: "must be finite".into() });
        }
        if self.aborted.is_none() {
            self.aborted = Some(self.current.min(self.phases.len()));
        }
        if self.current < self.phases.len() {
            self.phase_end_s.push(t_s);
            self.current += 1;
        }
        self.phases.truncate(self.current);
        self.phases.push(TaskPhase::Move { goal: goal.iter().copied().collect() });
        self.follower = None;
        self.phase_start_s = None;
        Ok(())
    }

    /// The phase abandoned by [`Task::abort_to`], if any.
    pub fn aborted_phase(&self) -> Option<usize> {
        self.aborted
    }

    /// Fraction of the task complete, in [0, 1]: whole phases plus the
    /// fraction of waypoints passed in the current move.
    pub fn progress(&self) -> f64 {
        if self.phases.is_empty() {
            return 1.0;
        }
        let within = match &self.follower {
            Some(f) => f.active() as f64 / f.trajectory().waypoints().len() as f64,
            None => 0.0,
        };
        ((self.current as f64 + within) / self.phases.len() as f64).min(1.0)
    }

    /// The command at joint angles `q` and time `t_s`.
    pub fn update(&mut self, q: &Vector, t_s: f64) -> Result<TaskCommand, MpcError> {
        check_vec("q", q, self.hold_target.len())?;
        if !t_s.is_finite() {
            return Err(MpcError::InvalidState { what: "t_s", reason: "must be finite".into() });
        }
        loop {
            let Some(phase) = self.phases.get(self.current) else {
                return Ok(TaskCommand {
                    dq_des: &self.hold_target - q,
                    phase: self.current,
                    waypoint: 0,
                    done: true,
                });
            };
            let start = *self.phase_start_s.get_or_insert(t_s);
            match phase {
                TaskPhase::Move { goal } => {
                    let goal = Vector::from_column_slice(goal);
                    if self.follower.is_none() {
                        self.follower = Some(WaypointFollower::new(q, &goal, self.params)?);
                    }
                    let Some(follower) = self.follower.as_mut() else { continue };
                    let out = follower.update(q)?;
                    if !out.reached {
                        return Ok(TaskCommand {
                            dq_des: out.dq_des,
                            phase: self.current,
                            waypoint: out.active,
                            done: false,
                        });
                    }
                    self.hold_target = goal;
                }
                TaskPhase::Hold { duration_s } => {
                    if t_s - start < *duration_s {
                        return Ok(TaskCommand {
                            dq_des: &self.hold_target - q,
                            phase: self.current,
                            waypoint: 0,
                            done: false,
                        });
                    }
                }
            }
            self.phase_end_s.push(t_s);
            self.current += 1;
            self.follower = None;
            self.phase_start_s = None;
        }
    }
}
