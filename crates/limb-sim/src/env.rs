//! [`LiftEnv`]: a trial as a step-by-step environment for learning and
//! for comparing controllers (the core of the Python `LegLiftEnv`).
//!
//! [`LiftEnv::new`] builds the world of a [`TrialConfig`] (the leg, or the
//! limb of its `world.limb`) and places the limb at the start pose exactly
//! as [`run_trial`](crate::run_trial) does (step (a) of Section IV-D). Each
//! [`LiftEnv::step`] is then one controller tick: the action (the change of
//! every effector's equilibrium position, `2 n` entries, clipped to the step
//! limits of Eq. 11) is applied and the world advances 1 / control rate of
//! simulated time at its 1 kHz physics rate. The observation's layout
//! follows the limb's `m` links and `n` effectors ([`Observation::layout`]).
//!
//! The reward is the negative of the paper's cost (Eq. 7-9) evaluated on
//! the measured state, with the tracking term measured to the goal (the
//! environment has no waypoints of its own) and every term divided by
//! `alpha` so that the reward is of order one:
//! `c = |q_goal - q|^2 + sum_i beta_i |f_i|^2 / alpha + gamma sum_{i<j} (fn_i - fn_j)^2 / alpha`,
//! `r = -c`.
//!
//! So that the reward's optimum is the task, the step that ends an episode
//! adds a term: reaching the goal earns [`SUCCESS_BONUS`]; a safety stop
//! costs the rest of the episode as if its last state were held to the
//! time-out (`c` times the ticks left) and the bonus besides. Ending early by
//! tripping a check is then never better than staying where the limb is,
//! and always [`SUCCESS_BONUS`] worse than succeeding from there.

use crate::world::flat;
use limb_mpc::{SafetyEvent, SafetyEventKind, SafetyMonitor, Vector};
use serde::Serialize;

use crate::error::{SimError, config_err};
use crate::trial::episode::Episode;
use crate::trial::{GOAL_THRESHOLD_RAD, TrialConfig};
use crate::world::{Sensed, SimWorld};

/// What the environment observes, in SI units: `m` link angles and `n`
/// effectors' points and forces.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observation {
    /// Absolute link angles (the leg's thigh and shank), rad.
    pub q_rad: Vec<f64>,
    /// The goal, rad.
    pub goal_rad: Vec<f64>,
    /// Contact positions (the centres of the effectors' contact faces),
    /// `[x0, y0, x1, y1, ...]`, m.
    pub contact_m: Vec<f64>,
    /// Equilibrium positions of the effectors, `[x0, y0, x1, y1, ...]`, m.
    pub x_eq_m: Vec<f64>,
    /// Contact forces of the effectors on the limb, `[fx0, fy0, fx1, fy1, ...]`, N.
    pub force_n: Vec<f64>,
}

/// One field of [`Observation::to_vec`]: its name, its entries
/// `start..end`, and the bound of the observation space on them
/// (`[-bound, bound]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObservationField {
    /// The field's name in [`Observation`].
    pub name: &'static str,
    /// First entry.
    pub start: usize,
    /// One past the last entry.
    pub end: usize,
    /// The space's bound on each entry (angles within a turn, rad;
    /// positions within 10 m; forces within 10 kN: the leg is 1 m long and
    /// a trial stops above f_discomfort = 150 N).
    pub bound: f64,
}

impl Observation {
    /// Number of entries of [`Observation::to_vec`] for `num_links` links
    /// and `num_effectors` effectors (16 for the leg).
    pub fn len_for(num_links: usize, num_effectors: usize) -> usize {
        2 * num_links + 6 * num_effectors
    }

    /// The layout of [`Observation::to_vec`], in order, for `num_links`
    /// links and `num_effectors` effectors (Python's gym reads it from
    /// here).
    pub fn layout(num_links: usize, num_effectors: usize) -> Vec<ObservationField> {
        let sizes = [
            ("q_rad", num_links, std::f64::consts::PI),
            ("goal_rad", num_links, std::f64::consts::PI),
            ("contact_m", 2 * num_effectors, 10.0),
            ("x_eq_m", 2 * num_effectors, 10.0),
            ("force_n", 2 * num_effectors, 1e4),
        ];
        let mut start = 0;
        sizes
            .iter()
            .map(|&(name, size, bound)| {
                let field = ObservationField { name, start, end: start + size, bound };
                start += size;
                field
            })
            .collect()
    }

    /// Flattened in the order of [`Observation::layout`] (tested to agree).
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(Self::len_for(self.q_rad.len(), self.contact_m.len() / 2));
        v.extend_from_slice(&self.q_rad);
        v.extend_from_slice(&self.goal_rad);
        v.extend_from_slice(&self.contact_m);
        v.extend_from_slice(&self.x_eq_m);
        v.extend_from_slice(&self.force_n);
        v
    }
}

/// The reward of the step that reaches the goal, on top of its cost: ten
/// ticks at 1 rad^2 of tracking error, more than the whole cost of a
/// controller's lift of the paper's goals (the MPC's return on Goal 1 is
/// in the Python package's README), so that a success returns more than 0
/// (the environment's reward threshold).
pub const SUCCESS_BONUS: f64 = 10.0;

/// The reward's terms (costs >= 0 and the bonus; the reward is
/// `success_bonus - (tracking + force + balance + stop_penalty)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RewardTerms {
    /// `|q_goal - q|^2`, rad^2 (Eq. 7 against the goal).
    pub tracking: f64,
    /// `sum_i beta_i |f_i|^2 / alpha` (Eq. 8).
    pub force: f64,
    /// `gamma sum_{i<j} (fn_i - fn_j)^2 / alpha` (Eq. 9).
    pub balance: f64,
    /// A safety stop's cost: this step's cost times the ticks left to the
    /// time-out, plus [`SUCCESS_BONUS`]; 0 on any other step.
    pub stop_penalty: f64,
    /// [`SUCCESS_BONUS`] on the step that reaches the goal, 0 otherwise.
    pub success_bonus: f64,
}

impl RewardTerms {
    /// The step's reward: the bonus less every cost.
    pub fn reward(&self) -> f64 {
        self.success_bonus - (self.tracking + self.force + self.balance + self.stop_penalty)
    }
}

/// Safety terms of the measured state, so that a user can shape their own reward.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Safety {
    /// Friction-cone margin `mu fn_i - |ft_i|` per contact, N (>= 0 inside the cone, Eq. 12).
    pub friction_margin_n: Vec<f64>,
    /// Normal-force margin `min(fn_i - f_break, f_discomfort - fn_i)` per contact, N (Eq. 13).
    pub normal_margin_n: Vec<f64>,
    /// Normal forces, N (compressive positive).
    pub normal_force_n: Vec<f64>,
    /// Tangential forces along the link, N (distal positive).
    pub tangential_force_n: Vec<f64>,
    /// Slip of each contact along its link since the reset, m.
    pub slip_m: Vec<f64>,
}

/// The outcome of one [`LiftEnv::step`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnvStep {
    /// The observation after the step.
    pub observation: Observation,
    /// The step's reward ([`RewardTerms::reward`] of `terms`).
    pub reward: f64,
    /// The reward's terms.
    pub terms: RewardTerms,
    /// Safety terms after the step.
    pub safety: Safety,
    /// The action actually applied (after clipping), m.
    pub applied_action_m: Vec<f64>,
    /// The episode ended: the goal was reached or the safety monitor
    /// (`limb_mpc::SafetyMonitor`, the supervisor's checks) tripped.
    pub terminated: bool,
    /// The episode ran out of time (`timeout_s` of the config).
    pub truncated: bool,
    /// Every joint is within the success threshold (0.01 rad) of the goal.
    pub goal_reached: bool,
    /// The first safety event of this step, which ended the episode, if any
    /// (the supervisor's checks: contact lost, slip, force above its limit,
    /// force rate, joint limit, instability, sensor faults).
    pub violation: Option<SafetyEventKind>,
    /// Every safety event raised this step.
    pub events: Vec<SafetyEvent>,
}

/// A trial, one controller tick at a time.
#[derive(Debug)]
pub struct LiftEnv {
    cfg: TrialConfig,
    episode: Episode,
    ticks: usize,
    max_ticks: usize,
    done: bool,
    monitor: SafetyMonitor,
}

impl LiftEnv {
    /// Build the world of `cfg` and place the leg at its start pose.
    pub fn new(cfg: TrialConfig) -> Result<Self, SimError> {
        let (episode, controller) = Episode::place(&cfg)?;
        let max_ticks = (cfg.timeout_s * cfg.control_rate_hz).ceil() as usize;
        let monitor = SafetyMonitor::new(
            controller.model().clone(),
            controller.stiffness().clone(),
            controller.params().clone(),
            cfg.safety.clone(),
        )?;
        Ok(Self { cfg, episode, ticks: 0, max_ticks, done: false, monitor })
    }

    /// The configuration of this episode.
    pub fn config(&self) -> &TrialConfig {
        &self.cfg
    }

    /// The world (for drawing and inspection).
    pub fn world(&self) -> &SimWorld {
        self.episode.world()
    }

    /// Number of links `m` of the limb (the observation's angles).
    pub fn num_links(&self) -> usize {
        self.episode.world().num_links()
    }

    /// Number of effectors `n` (the action holds two entries per effector).
    pub fn num_effectors(&self) -> usize {
        self.episode.world().num_effectors()
    }

    /// Ticks taken since the reset.
    pub fn ticks(&self) -> usize {
        self.ticks
    }

    /// Ticks after which an episode is truncated.
    pub fn max_ticks(&self) -> usize {
        self.max_ticks
    }

    /// The current observation.
    pub fn observation(&self) -> Observation {
        observe(&self.episode.world().sense(), &self.cfg.goal_rad)
    }

    /// The current safety terms.
    pub fn safety(&self) -> Safety {
        let s = self.episode.world().sense();
        self.safety_of(&s)
    }

    /// Clip an action to the step limits (Eq. 11) as the controller does
    /// (`limb_mpc::MpcParams::clip_step`): each effector's step is scaled
    /// down, keeping its direction, until every `|s_j . dx_i| <= step_limit`.
    /// NaN or infinite actions, and actions without two entries per
    /// effector, are errors.
    pub fn clip_action(&self, action: &[f64]) -> Result<Vec<f64>, SimError> {
        let len = 2 * self.num_effectors();
        if action.len() != len {
            return Err(config_err(
                "action",
                format!("needs {len} entries (two per effector), got {}", action.len()),
            ));
        }
        if action.iter().any(|a| !a.is_finite()) {
            return Err(config_err("action", format!("must be finite, got {action:?}")));
        }
        let u = self.cfg.mpc.clip_step(&Vector::from_column_slice(action));
        Ok(u.iter().copied().collect())
    }

    /// Apply `action` (the change of `[x0, y0, x1, y1, ...]` of the
    /// equilibrium positions, m; clipped by [`LiftEnv::clip_action`]) and
    /// advance one controller tick. Stepping a finished episode is an error.
    ///
    /// # Examples
    ///
    /// Push both effectors 5 mm up for three ticks; an action beyond the
    /// step limit is clipped to it:
    ///
    /// ```
    /// use limb_sim::{LiftEnv, TrialConfig};
    ///
    /// let mut env = LiftEnv::new(TrialConfig { settle_s: 0.5, ..TrialConfig::default() })?;
    /// let q0 = env.observation().q_rad;
    /// for _ in 0..3 {
    ///     let out = env.step(&[0.0, 0.005, 0.0, 0.005])?;
    ///     assert!(!out.terminated);
    /// }
    /// let out = env.step(&[0.0, 1.0, 0.0, 0.0])?;
    /// assert!(out.applied_action_m[1] < 1.0, "clipped to the step limit");
    /// assert!(out.observation.q_rad[0] > q0[0], "the thigh rose");
    /// # Ok::<(), limb_sim::SimError>(())
    /// ```
    pub fn step(&mut self, action: &[f64]) -> Result<EnvStep, SimError> {
        if self.done {
            return Err(SimError::Simulation("the episode has ended; reset the environment".into()));
        }
        let a = self.clip_action(action)?;
        let x_eq =
            limb_model::points::stack(&self.episode.world().equilibrium()) + Vector::from_column_slice(&a);
        let (m, n) = (self.num_links(), self.num_effectors());
        let now = self.episode.world().sense();
        self.episode.apply_world_faults(self.episode.trial_time_s(&now))?;
        self.episode.command(&x_eq)?;
        self.ticks += 1;
        let s = self.episode.world().sense();
        let safety = self.safety_of(&s);
        let p = &self.cfg.mpc;
        let goal = &self.cfg.goal_rad;
        let tracking = (0..m).map(|j| (goal[j] - s.q[j]).powi(2)).sum::<f64>();
        let force = (0..n).map(|i| p.beta[i] * s.force_n[i].norm_squared()).sum::<f64>() / p.alpha;
        let fn_ = &safety.normal_force_n;
        let pairs = (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j)));
        let balance = p.gamma * pairs.map(|(i, j)| (fn_[i] - fn_[j]).powi(2)).sum::<f64>() / p.alpha;
        let goal_reached = (0..m).all(|j| (goal[j] - s.q[j]).abs() <= GOAL_THRESHOLD_RAD);
        // The monitor sees the state through the trial's sensor faults.
        let meas = self.episode.measure(&s);
        let t = meas.t_s;
        let (kinds, _) = self.monitor.check(&meas, limb_mpc::Prediction::Restart)?;
        let events: Vec<SafetyEvent> =
            kinds.into_iter().map(|kind| SafetyEvent { t_s: t, response: kind.response(), kind }).collect();
        let violation = events.first().map(|e| e.kind.clone());
        let terminated = goal_reached || violation.is_some();
        let truncated = !terminated && self.ticks >= self.max_ticks;
        self.done = terminated || truncated;
        let cost = tracking + force + balance;
        let left = self.max_ticks.saturating_sub(self.ticks) as f64;
        let stopped = violation.is_some() && !goal_reached;
        let terms = RewardTerms {
            tracking,
            force,
            balance,
            stop_penalty: if stopped { cost * left + SUCCESS_BONUS } else { 0.0 },
            success_bonus: if goal_reached { SUCCESS_BONUS } else { 0.0 },
        };
        Ok(EnvStep {
            observation: observe(&s, goal),
            reward: terms.reward(),
            terms,
            safety,
            applied_action_m: a,
            terminated,
            truncated,
            goal_reached,
            violation,
            events,
        })
    }

    fn safety_of(&self, s: &Sensed) -> Safety {
        let p = &self.cfg.mpc;
        let (normal, tangential) = self.episode.force_components(s);
        let margin = |n: f64| (n - p.f_break_n).min(p.f_discomfort_n - n);
        Safety {
            friction_margin_n: normal.iter().zip(&tangential).map(|(n, t)| p.mu * n - t.abs()).collect(),
            normal_margin_n: normal.iter().map(|&n| margin(n)).collect(),
            normal_force_n: normal,
            tangential_force_n: tangential,
            slip_m: self.episode.slip_m(s),
        }
    }
}

fn observe(s: &Sensed, goal_rad: &[f64]) -> Observation {
    Observation {
        q_rad: s.q.clone(),
        goal_rad: goal_rad.to_vec(),
        contact_m: flat(&s.contact_m),
        x_eq_m: flat(&s.x_eq),
        force_n: flat(&s.force_n),
    }
}
