//! Trajectory generation and following (Section IV-B).

use serde::{Deserialize, Serialize};

use crate::Vector;
use crate::error::{MpcError, check_vec};

/// Waypoint spacing and arrival thresholds, with the paper's values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FollowerParams {
    /// Largest joint step between waypoints, rad (`q_step` = 0.01).
    pub q_step_rad: f64,
    /// A waypoint is passed when every joint is within this of it, rad (`q_thresh` = 0.05).
    pub q_thresh_rad: f64,
    /// The last waypoint is reached within this, rad (`q_thresh_goal` = 0.01).
    pub q_thresh_goal_rad: f64,
    /// Integral action on the last waypoint, per control step (not in the
    /// paper; 0 disables it). While the goal is active and not reached,
    /// `dq_des = e + integral_gain * sum(e)` with `e = q_goal - q`, the
    /// integral's contribution clamped to `q_thresh` per joint (anti-windup). It removes the
    /// steady-state error of the one-step QP, whose force term (Eq. 8, beta =
    /// 500) balances the tracking term (Eq. 7, alpha = 5e8) at an offset of
    /// about `beta |F^T f| / (alpha |Q|^2) ~ 0.005-0.015 rad`: measured on the
    /// quasistatic plant, Goal 2 stalls 0.012 rad short without it.
    pub integral_gain: f64,
    /// How far the active waypoint may advance in one update.
    pub advance: Advance,
}

/// How the follower advances its active waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Advance {
    /// Past every waypoint within `q_thresh` in one update (this project's
    /// follower: the active waypoint runs about `q_thresh` ahead of the limb).
    #[default]
    SkipAhead,
    /// At most one waypoint per update, as the authors' code
    /// (`hrl_lmpc/robotic_repositioning`) did: at 3 Hz and `q_step` = 0.01
    /// rad the reference moves at most 0.03 rad/s.
    OnePerTick,
}

impl Default for FollowerParams {
    fn default() -> Self {
        Self {
            q_step_rad: 0.01,
            q_thresh_rad: 0.05,
            q_thresh_goal_rad: 0.01,
            integral_gain: 0.2,
            advance: Advance::SkipAhead,
        }
    }
}

impl FollowerParams {
    /// The paper's follower (Section IV-B, as the authors' code ran it): one
    /// waypoint per update, no integral action.
    pub fn paper() -> Self {
        Self { integral_gain: 0.0, advance: Advance::OnePerTick, ..Self::default() }
    }

    /// The thresholds must be finite and positive, the gain in [0, 1].
    pub fn validate(&self) -> Result<(), MpcError> {
        if !(self.integral_gain.is_finite() && (0.0..=1.0).contains(&self.integral_gain)) {
            return Err(MpcError::InvalidParameter {
                field: "integral_gain".into(),
                reason: format!("must lie in [0, 1], got {}", self.integral_gain),
            });
        }
        Ok(limb_model::check::all_positive(&[
            ("q_step_rad", self.q_step_rad),
            ("q_thresh_rad", self.q_thresh_rad),
            ("q_thresh_goal_rad", self.q_thresh_goal_rad),
        ])?)
    }
}

/// Waypoints `T = [q_1, ..., q_goal]` evenly spaced per joint from a start
/// to a goal, the largest joint step at most `q_step`.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    waypoints: Vec<Vector>,
}

/// Most waypoints of a [`Trajectory`]: 1000 rad at the paper's 0.01 rad
/// spacing, far beyond any limb's range, checked before any is allocated.
pub const MAX_WAYPOINTS: usize = 100_000;

impl Trajectory {
    /// `N = max(1, ceil(max_j |q_goal,j - q_start,j| / q_step))` waypoints
    /// `q_start + k/N (q_goal - q_start)`, `k = 1..N`.
    pub fn new(q_start: &Vector, q_goal: &Vector, q_step_rad: f64) -> Result<Self, MpcError> {
        check_vec("q_start", q_start, q_start.len())?;
        check_vec("q_goal", q_goal, q_start.len())?;
        limb_model::check::positive("q_step_rad", q_step_rad)?;
        let delta = q_goal - q_start;
        let count = (delta.amax() / q_step_rad).ceil();
        if count.is_nan() || count > MAX_WAYPOINTS as f64 {
            return Err(MpcError::InvalidParameter {
                field: "q_goal".into(),
                reason: format!(
                    "{} rad from q_start at q_step_rad = {q_step_rad} would take {count:e} waypoints, more than {MAX_WAYPOINTS}",
                    delta.amax()
                ),
            });
        }
        let n = (count as usize).max(1);
        let waypoints = (1..=n).map(|k| q_start + &delta * (k as f64 / n as f64)).collect();
        Ok(Self { waypoints })
    }

    /// The waypoints, the last being the goal.
    pub fn waypoints(&self) -> &[Vector] {
        &self.waypoints
    }

    /// The goal.
    pub fn goal(&self) -> &Vector {
        // A trajectory has at least one waypoint by construction.
        &self.waypoints[self.waypoints.len() - 1]
    }
}

/// Follows a [`Trajectory`]: one waypoint is active; `dq_des = T_i - q`.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointFollower {
    trajectory: Trajectory,
    active: usize,
    params: FollowerParams,
    integral: Vector,
}

/// What the follower asks for at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowerOutput {
    /// `T_i - q`, rad.
    pub dq_des: Vector,
    /// Index of the active waypoint.
    pub active: usize,
    /// True once every joint is within `q_thresh_goal` of the goal.
    pub reached: bool,
}

fn within(a: &Vector, b: &Vector, tol: f64) -> bool {
    a.iter().zip(b.iter()).all(|(x, y)| (x - y).abs() <= tol)
}

impl WaypointFollower {
    /// Follow the trajectory from `q_start` to `q_goal`.
    pub fn new(q_start: &Vector, q_goal: &Vector, params: FollowerParams) -> Result<Self, MpcError> {
        params.validate()?;
        Ok(Self {
            trajectory: Trajectory::new(q_start, q_goal, params.q_step_rad)?,
            active: 0,
            params,
            integral: Vector::zeros(q_start.len()),
        })
    }

    /// The trajectory.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// Index of the active waypoint.
    pub fn active(&self) -> usize {
        self.active
    }

    /// The active waypoint, rad.
    pub fn target(&self) -> &Vector {
        &self.trajectory.waypoints[self.active]
    }

    /// Advance past every waypoint that `q` is within `q_thresh` of (never
    /// past the last) and return `dq_des` for the active one.
    pub fn update(&mut self, q: &Vector) -> Result<FollowerOutput, MpcError> {
        check_vec("q", q, self.trajectory.goal().len())?;
        let last = self.trajectory.waypoints.len() - 1;
        while self.active < last
            && within(&self.trajectory.waypoints[self.active], q, self.params.q_thresh_rad)
        {
            self.active += 1;
            if self.params.advance == Advance::OnePerTick {
                break;
            }
        }
        let target = &self.trajectory.waypoints[self.active];
        let reached = self.active == last && within(target, q, self.params.q_thresh_goal_rad);
        let error = target - q;
        let mut dq_des = error.clone();
        if self.active == last && !reached && self.params.integral_gain > 0.0 {
            // Anti-windup: the integral's contribution is held within
            // q_thresh per joint.
            let cap = self.params.q_thresh_rad / self.params.integral_gain;
            self.integral += &error;
            self.integral.apply(|v| *v = v.clamp(-cap, cap));
            dq_des += self.params.integral_gain * &self.integral;
        }
        Ok(FollowerOutput { dq_des, active: self.active, reached })
    }
}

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
