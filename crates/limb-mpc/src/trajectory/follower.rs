//! The waypoints from a start to a goal and the follower that feeds the
//! controller its desired change along them (Section IV-B).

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
