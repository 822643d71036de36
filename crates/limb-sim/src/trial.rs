//! Trials (Section IV-D/E): place the leg, lift it to a goal, hold it,
//! return it; log a time series and compute the paper's metrics.

use std::io::Write;
use std::path::Path;

use limb_model::{ContactSet, LimbModel, LimbParams, Stiffness as ModelStiffness, Vector};
use limb_mpc::{
    Controller, FollowerParams, Mode, MpcParams, MpcState, Outcome, SafetyEvent, SafetyEventKind,
    SafetyParams, StepStatus, Supervisor, Task, TaskPhase, Unreachable,
};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::config::WorldConfig;
use crate::error::{SimError, config_err};
use crate::faults::{Faults, Sensing};
use crate::world::{LegLoads, Sensed, SimWorld};

/// The paper's three effector impedance settings (Section V-B).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stiffness {
    /// K = 500 N/m, D = 424 N s/m.
    Low,
    /// K = 1000 N/m, D = 600 N s/m (nominal).
    Medium,
    /// K = 2000 N/m, D = 849 N s/m.
    High,
}

impl Stiffness {
    /// `(K, D)` in N/m and N s/m.
    pub fn values(self) -> (f64, f64) {
        match self {
            Stiffness::Low => (500.0, 424.0),
            Stiffness::Medium => (1000.0, 600.0),
            Stiffness::High => (2000.0, 849.0),
        }
    }
}

/// Everything that defines a trial. Unknown keys are errors; missing keys
/// take the paper's values. Validated before any world is built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrialConfig {
    /// Goal joint angles `[q_t, q_s]`, rad.
    pub goal_rad: [f64; 2],
    /// Start joint angles, rad (Section IV-D: [0.2, -0.1]).
    pub start_rad: [f64; 2],
    /// Effector stiffness `K = k I`, N/m.
    pub stiffness_n_per_m: f64,
    /// Effector damping `D = d I`, N s/m.
    pub damping_ns_per_m: f64,
    /// Modelled mass / true mass (model error, Section V-B: 0.85, 1, 1.15).
    pub model_mass_factor: f64,
    /// Modelled length / true length.
    pub model_length_factor: f64,
    /// Time the goal is held, s (the authors' code: 5 s).
    pub hold_s: f64,
    /// Time the leg is held at the start before the trial begins, s.
    pub settle_s: f64,
    /// Controller rate, Hz (Section IV-C: 3 Hz of simulated time).
    pub control_rate_hz: f64,
    /// A trial that is not over after this long ends as timed out, s.
    pub timeout_s: f64,
    /// Where the effectors start along the thigh and shank, m.
    pub contact_distances_m: [f64; 2],
    /// The controller's parameters.
    pub mpc: MpcParams,
    /// The waypoint follower's parameters.
    pub follower: FollowerParams,
    /// The world (ragdoll, effectors, physics). Its effector stiffness and
    /// damping are replaced by `stiffness_n_per_m` and `damping_ns_per_m`.
    pub world: WorldConfig,
    /// The supervisor's limits on the measured state (`limb_mpc::Supervisor`).
    pub safety: SafetyParams,
    /// Injected faults (none by default).
    pub faults: Faults,
}

impl Default for TrialConfig {
    fn default() -> Self {
        Self {
            goal_rad: [0.628, 0.385],
            start_rad: [0.2, -0.1],
            stiffness_n_per_m: 1000.0,
            damping_ns_per_m: 600.0,
            model_mass_factor: 1.0,
            model_length_factor: 1.0,
            hold_s: 5.0,
            settle_s: 3.0,
            control_rate_hz: 3.0,
            timeout_s: 150.0,
            contact_distances_m: [0.2, 0.198],
            mpc: MpcParams::recommended(),
            follower: FollowerParams::default(),
            world: WorldConfig::default(),
            safety: SafetyParams::default(),
            faults: Faults::default(),
        }
    }
}

/// Goal 1 of the paper (Fig. 4, 5), rad.
pub const GOAL_1: [f64; 2] = [0.628, 0.385];
/// Goal 2 of the paper, rad.
pub const GOAL_2: [f64; 2] = [0.471, -0.443];
/// The average angular speed of the success criterion, rad/s (Section IV-E).
pub const CRITERION_SPEED_RAD_PER_S: f64 = 0.017;
/// Largest slip along the leg for success, m (Section IV-E: 1.5 cm).
pub const MAX_SLIP_M: f64 = 0.015;
/// Goal threshold of the success criterion, rad (Section IV-E).
pub const GOAL_THRESHOLD_RAD: f64 = 0.01;

impl TrialConfig {
    /// A nominal trial to `goal_rad`.
    pub fn to_goal(goal_rad: [f64; 2]) -> Self {
        Self { goal_rad, ..Self::default() }
    }

    /// With one of the paper's stiffness settings.
    pub fn with_stiffness(mut self, s: Stiffness) -> Self {
        (self.stiffness_n_per_m, self.damping_ns_per_m) = s.values();
        self
    }

    /// Read from TOML text (unknown keys are errors).
    pub fn from_toml(text: &str) -> Result<Self, SimError> {
        toml::from_str(text).map_err(|e| SimError::Parse(e.to_string()))
    }

    /// Read from JSON text (unknown keys are errors).
    pub fn from_json(text: &str) -> Result<Self, SimError> {
        serde_json::from_str(text).map_err(|e| SimError::Parse(e.to_string()))
    }

    /// The success criterion's time budget for each movement,
    /// `T = max_j |q_goal,j - q_start,j| / 0.017 rad/s`, s.
    pub fn time_budget_s(&self) -> f64 {
        (0..2).map(|j| (self.goal_rad[j] - self.start_rad[j]).abs()).fold(0.0, f64::max)
            / CRITERION_SPEED_RAD_PER_S
    }

    /// Check everything before a world is built.
    pub fn validate(&self) -> Result<(), SimError> {
        let finite = |f: &str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite()) { Ok(()) } else { Err(config_err(f, "must be finite")) }
        };
        finite("goal_rad", &self.goal_rad)?;
        finite("start_rad", &self.start_rad)?;
        for (f, v) in [
            ("stiffness_n_per_m", self.stiffness_n_per_m),
            ("model_mass_factor", self.model_mass_factor),
            ("model_length_factor", self.model_length_factor),
            ("control_rate_hz", self.control_rate_hz),
            ("timeout_s", self.timeout_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(config_err(f, format!("must be finite and positive, got {v}")));
            }
        }
        for (f, v) in [
            ("damping_ns_per_m", self.damping_ns_per_m),
            ("hold_s", self.hold_s),
            ("settle_s", self.settle_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(config_err(f, format!("must be finite and non-negative, got {v}")));
            }
        }
        if self.control_rate_hz * self.world.dt_s > 1.0 {
            return Err(config_err("control_rate_hz", "must be below the physics rate"));
        }
        self.mpc.validate_for(2, 2).map_err(|e| config_err("mpc", e.to_string()))?;
        self.follower.validate().map_err(|e| config_err("follower", e.to_string()))?;
        self.safety.validate_for(2).map_err(|e| config_err("safety", e.to_string()))?;
        self.faults.validate()?;
        self.world.validate()?;
        // Goals and start must satisfy the controller's joint limits.
        for (what, q) in [("goal_rad", self.goal_rad), ("start_rad", self.start_rad)] {
            for lim in &self.mpc.joint_limits {
                let v = lim.value(&q);
                if v < lim.min_rad || v > lim.max_rad {
                    return Err(config_err(
                        what,
                        format!(
                            "{q:?} is beyond the {} limit: {v:.3} rad not in [{}, {}]",
                            lim.name, lim.min_rad, lim.max_rad
                        ),
                    ));
                }
            }
        }
        LimbParams::leg().scaled(self.model_mass_factor, self.model_length_factor)?;
        Ok(())
    }
}

/// How a trial ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrialStatus {
    /// Lifted, held and returned.
    Completed,
    /// Not over after `timeout_s`.
    TimedOut,
    /// The supervisor refused the task before moving the leg: its goal or
    /// path cannot be held statically.
    Refused {
        /// The pose, the reason and the last reachable pose.
        unreachable: Unreachable,
    },
    /// The supervisor stopped the task (its first event; every event is in
    /// [`TrialSummary::events`]) and lowered the leg.
    SafetyStop {
        /// What tripped first.
        event: SafetyEventKind,
        /// When, s.
        t_s: f64,
    },
    /// The physics produced NaN or the controller failed.
    Failed {
        /// What happened.
        reason: String,
    },
}

impl TrialStatus {
    /// One line for reports.
    pub fn describe(&self) -> String {
        match self {
            TrialStatus::Completed => "completed".into(),
            TrialStatus::TimedOut => "timed out".into(),
            TrialStatus::Refused { unreachable } => {
                format!("refused: {:?} at {:?} rad", unreachable.reason, unreachable.pose_rad)
            }
            TrialStatus::SafetyStop { event, t_s } => format!("safety stop at t = {t_s:.2} s: {event:?}"),
            TrialStatus::Failed { reason } => format!("failed: {reason}"),
        }
    }
}

/// One controller tick of the time series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickRow {
    /// Time since the trial began (after settling), s.
    pub t_s: f64,
    /// Joint angles, rad.
    pub q_rad: [f64; 2],
    /// Equilibrium positions `[x0, y0, x1, y1]`, m.
    pub x_eq_m: [f64; 4],
    /// Effector poses `[x, y, angle]` each, m and rad.
    pub effector_pose: [[f64; 3]; 2],
    /// Normal force of each effector on the leg, N.
    pub normal_force_n: [f64; 2],
    /// Tangential force of each effector on the leg (distal positive), N.
    pub tangential_force_n: [f64; 2],
    /// Slip of each effector along its link since the trial began, m.
    pub slip_m: [f64; 2],
    /// Task phase (0 lift, 1 hold, 2 return, 3 done).
    pub phase: usize,
    /// Active waypoint.
    pub waypoint: usize,
    /// The angles the controller was asked to reach, `q + dq_des`, rad.
    pub target_rad: [f64; 2],
    /// Controller status (`solved`, `relaxed`, `zero_step`).
    pub status: String,
    /// Clarabel iterations.
    pub iterations: u32,
    /// Active constraints of the step, e.g. `friction0+ step1y-` (family,
    /// contact or limit index, side).
    pub active: String,
    /// Trunk displacement, m.
    pub trunk_displacement_m: f64,
    /// The supervisor's mode after the tick.
    pub mode: Mode,
    /// What the supervisor's monitor read (not in the CSV).
    pub readings: limb_mpc::SafetyReadings,
}

/// The paper's metrics (Section IV-E) and what else a trial measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialSummary {
    /// Success by the paper's criteria.
    pub success: bool,
    /// How the trial ended.
    pub status: TrialStatus,
    /// Which criterion failed, when it did.
    pub failure: Option<String>,
    /// The goal, rad.
    pub goal: [f64; 2],
    /// The time budget of each movement, s.
    pub time_budget_s: f64,
    /// Time to reach the goal, s (None if never).
    pub lift_time_s: Option<f64>,
    /// Time from the end of the hold to reaching the start again, s.
    pub return_time_s: Option<f64>,
    /// Mean over the two effectors of each one's largest slip, cm.
    pub mean_slip_cm: f64,
    /// Largest slip of either effector, cm.
    pub max_slip_cm: f64,
    /// R^2 of a least-squares line through each joint angle against time,
    /// averaged over both joints and both movements (None when no movement
    /// was long enough to fit).
    pub r2: Option<f64>,
    /// R^2 per movement (lift, return) and joint.
    pub r2_detail: [[Option<f64>; 2]; 2],
    /// Largest contact force of each effector, N.
    pub max_force_n: [f64; 2],
    /// Largest trunk displacement, m (the paper assumes a fixed base).
    pub max_trunk_displacement_m: f64,
    /// Largest joint-anchor separation seen, m.
    pub max_joint_anchor_error_m: f64,
    /// Controller steps that were relaxed.
    pub relaxed_steps: usize,
    /// Controller steps that gave a zero command.
    pub zero_steps: usize,
    /// Controller steps held at the stability limit (the stability row
    /// active, `limb_mpc::StepResult::at_stability_limit`): the leg could not
    /// go further without risking a fall. Missing in records written before
    /// 2026-12-13 (read as 0).
    #[serde(default)]
    pub stability_limited_steps: usize,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Every safety event of the trial, in order (missing in records written
    /// before 2026-12-14).
    #[serde(default)]
    pub events: Vec<SafetyEvent>,
    /// Largest compressive normal force of each effector, N.
    #[serde(default)]
    pub max_normal_force_n: [f64; 2],
    /// Joint angles at the end of the trial, rad.
    #[serde(default)]
    pub final_q_rad: [f64; 2],
    /// True when the supervisor had finished (task done, refused, or the leg
    /// lowered) by the end: the leg is at rest on the effectors.
    #[serde(default)]
    pub at_rest: bool,
    /// When the injected fault began, s (`Faults::onset_s`, or for a block
    /// the first tick it bears at least the supervisor's
    /// `contact_min_normal_n` of the leg: the force at which a contact
    /// counts as a contact); `None` without a fault.
    #[serde(default)]
    pub fault_onset_s: Option<f64>,
    /// The first time both true normal forces were below the supervisor's
    /// `contact_min_normal_n` at once (the leg held by neither effector), s.
    #[serde(default)]
    pub both_contacts_lost_s: Option<f64>,
}

/// A finished trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// The configuration.
    pub config: TrialConfig,
    /// The metrics.
    pub summary: TrialSummary,
    /// One row per controller tick.
    pub timeseries: Vec<TickRow>,
    /// Outlines of leg and effectors (world frame) at a few moments, for drawing.
    pub snapshots: Vec<(f64, Vec<Vec<[f64; 2]>>)>,
}

pub(crate) fn v(a: [f64; 2]) -> Vector {
    Vector::from_column_slice(&a)
}

pub(crate) fn to_state(s: &Sensed) -> MpcState {
    let flat = |p: &[Vector2<f64>; 2]| Vector::from_vec(vec![p[0].x, p[0].y, p[1].x, p[1].y]);
    MpcState { q: v(s.q), x: flat(&s.contact_m), f: flat(&s.force_n), x_eq: flat(&s.x_eq) }
}

/// Position of effector `i`'s contact along its link, m (link frame).
pub(crate) fn along_link(s: &Sensed, i: usize, thigh_len: f64) -> f64 {
    let q = s.q[i];
    let origin = if i == 0 {
        Vector2::zeros()
    } else {
        Vector2::new(thigh_len * s.q[0].cos(), thigh_len * s.q[0].sin())
    };
    (s.contact_m[i] - origin).dot(&Vector2::new(q.cos(), q.sin()))
}

/// Normal (compressive, positive) and tangential (distal positive) force of
/// effector `i` on the leg, N.
pub(crate) fn components(s: &Sensed, i: usize) -> (f64, f64) {
    let q = s.q[i];
    let n = Vector2::new(q.sin(), -q.cos());
    let c = Vector2::new(q.cos(), q.sin());
    (-n.dot(&s.force_n[i]), c.dot(&s.force_n[i]))
}

/// R^2 of the least-squares line through `(t, y)`.
pub fn r_squared(t: &[f64], y: &[f64]) -> f64 {
    let n = t.len() as f64;
    if t.len() < 3 {
        return f64::NAN;
    }
    let (mt, my) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = t.iter().zip(y).map(|(a, b)| (a - mt) * (b - my)).sum();
    let sxx: f64 = t.iter().map(|a| (a - mt).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    if sxx == 0.0 || syy == 0.0 {
        return f64::NAN;
    }
    sxy * sxy / (sxx * syy)
}

/// Run one trial: validate, build the world, place and settle the leg on
/// the effectors at the start pose, then lift, hold and return.
pub fn run_trial(cfg: &TrialConfig) -> Result<TrialResult, SimError> {
    run_trial_with_progress(cfg, |_| {})
}

/// The QP of one controller tick (in the controller's physical units:
/// `minimise 1/2 u^T P u + c^T u` subject to `G u <= h`, `u = dx_eq` in m)
/// and the command the controller took.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QpRecord {
    /// Time since the trial began, s.
    pub t_s: f64,
    /// `P`, row by row.
    pub p: Vec<Vec<f64>>,
    /// `c`.
    pub c: Vec<f64>,
    /// `G`, row by row.
    pub g: Vec<Vec<f64>>,
    /// `h`.
    pub h: Vec<f64>,
    /// The controller's `dx_eq`.
    pub solution: Vec<f64>,
    /// The step's status (`solved`, `relaxed`, ...).
    pub status: String,
}

/// As [`run_trial`], calling `progress` with the task's progress in [0, 1]
/// at every controller tick.
pub fn run_trial_with_progress(
    cfg: &TrialConfig,
    progress: impl FnMut(f64),
) -> Result<TrialResult, SimError> {
    run_trial_inner(cfg, progress, None)
}

/// As [`run_trial`], also recording the QP of every controller tick of the
/// trial proper (for benchmark fixtures).
pub fn run_trial_recording_qps(cfg: &TrialConfig, qps: &mut Vec<QpRecord>) -> Result<TrialResult, SimError> {
    run_trial_inner(cfg, |_| {}, Some(qps))
}

fn rows_of(m: &limb_model::Matrix) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect()
}

/// A world with the leg placed and settled at the start pose, and the
/// controller (with the trial's modelled leg) that placed it.
pub(crate) struct Placed {
    pub(crate) world: SimWorld,
    pub(crate) controller: Controller,
    pub(crate) steps_per_tick: usize,
}

/// Build the world of `cfg` and place the leg at its start pose (trial step (a)).
pub(crate) fn place_at_start(cfg: &TrialConfig) -> Result<Placed, SimError> {
    cfg.validate()?;
    let mut wcfg = cfg.world.clone();
    wcfg.effector.stiffness_n_per_m = cfg.stiffness_n_per_m;
    wcfg.effector.damping_ns_per_m = cfg.damping_ns_per_m;
    let mut world = SimWorld::new(&wcfg, cfg.start_rad, cfg.contact_distances_m)?;
    let model = LimbModel::new(
        LimbParams::leg().scaled(cfg.model_mass_factor, cfg.model_length_factor)?,
        ContactSet::leg(),
    )?;
    let k = ModelStiffness::isotropic(2, cfg.stiffness_n_per_m)?;
    let mut controller = Controller::new(model.clone(), k.clone(), cfg.mpc.clone())?;
    let steps_per_tick = (1.0 / (cfg.control_rate_hz * wcfg.dt_s)).round() as usize;

    // (a) Hold the leg with the x_eq of the model's normal-only support at
    // the start pose, then let the controller bring it to the start pose and
    // hold it there for settle_s (Section IV-D: "a modified version of our
    // controller moved the leg to the starting goal configuration").
    let start = v(cfg.start_rad);
    let support = model.support(&start, &k)?;
    let s0 = world.sense();
    let xe = [
        s0.contact_m[0] + Vector2::new(support.forces_n[0], support.forces_n[1]) / cfg.stiffness_n_per_m,
        s0.contact_m[1] + Vector2::new(support.forces_n[2], support.forces_n[3]) / cfg.stiffness_n_per_m,
    ];
    world.set_equilibrium(xe)?;
    world.step_n(steps_per_tick)?;
    let mut settle = Task::new(
        &v(world.sense().q),
        vec![TaskPhase::Move { goal: cfg.start_rad.to_vec() }, TaskPhase::Hold { duration_s: cfg.settle_s }],
        cfg.follower,
    )?;
    let settle_deadline = world.time_s() + cfg.timeout_s;
    while !settle.is_done() {
        if world.time_s() > settle_deadline {
            return Err(SimError::Simulation("the leg could not be placed at the start pose".into()));
        }
        let s = world.sense();
        let cmd = settle.update(&v(s.q), s.t_s)?;
        if cmd.done {
            break;
        }
        let r = controller.step(&to_state(&s), &cmd.dq_des)?;
        world.set_equilibrium([Vector2::new(r.x_eq[0], r.x_eq[1]), Vector2::new(r.x_eq[2], r.x_eq[3])])?;
        world.step_n(steps_per_tick)?;
    }
    Ok(Placed { world, controller, steps_per_tick })
}

fn run_trial_inner(
    cfg: &TrialConfig,
    mut progress: impl FnMut(f64),
    mut qps: Option<&mut Vec<QpRecord>>,
) -> Result<TrialResult, SimError> {
    let Placed { mut world, controller, steps_per_tick } = place_at_start(cfg)?;

    // (b)-(d) The trial proper.
    let t0 = world.time_s();
    let s_start = world.sense();
    let thigh_len = cfg.world.ragdoll.thigh_length_m;
    let slip0 = [along_link(&s_start, 0, thigh_len), along_link(&s_start, 1, thigh_len)];
    // Lift from wherever the leg settled; return to the nominal start.
    let phases = vec![
        TaskPhase::Move { goal: cfg.goal_rad.to_vec() },
        TaskPhase::Hold { duration_s: cfg.hold_s },
        TaskPhase::Move { goal: cfg.start_rad.to_vec() },
    ];
    let task = Task::new(&v(s_start.q), phases, cfg.follower)?;
    let mut sup = Supervisor::new(controller, task, cfg.safety.clone())?;
    if let Some(b) = cfg.faults.block {
        world.add_platform_block(b.x_m, b.width_m, b.height_m)?;
    }
    let mut sensing = Sensing::new(&cfg.faults);
    let mut rows = Vec::new();
    let mut snapshots = Vec::new();
    let mut failed = None;
    let mut relaxed = 0;
    let mut zero = 0;
    let mut stability_limited = 0;
    let mut max_force = [0.0f64; 2];
    let mut max_normal = [0.0f64; 2];
    let mut max_trunk = 0.0f64;
    let mut max_anchor = 0.0f64;
    let mut max_slip = [0.0f64; 2];
    let mut next_snapshot = 0.0;
    let mut phase = 0;
    let mut onset = cfg.faults.onset_s();
    let mut both_lost = None;
    loop {
        let s = world.sense();
        let t = s.t_s - t0;
        if t > cfg.timeout_s {
            break;
        }
        // World faults.
        let f = &cfg.faults;
        let loads = LegLoads {
            push: f.push.filter(|p| p.window.contains(t)).map(|p| (p.link, p.distance_m, p.force_n)),
            knee_torque_nm: f.knee_moment.filter(|k| k.window.contains(t)).map_or(0.0, |k| k.torque_nm),
        };
        world.set_leg_loads(loads)?;
        let (n0, t0f) = components(&s, 0);
        let (n1, t1f) = components(&s, 1);
        let slip = [along_link(&s, 0, thigh_len) - slip0[0], along_link(&s, 1, thigh_len) - slip0[1]];
        for i in 0..2 {
            max_force[i] = max_force[i].max(s.force_n[i].norm());
            max_slip[i] = max_slip[i].max(slip[i].abs());
        }
        max_normal = [max_normal[0].max(n0), max_normal[1].max(n1)];
        if onset.is_none() && world.obstacle_force_n() >= cfg.safety.contact_min_normal_n {
            onset = Some(t);
        }
        if both_lost.is_none() && n0.max(n1) < cfg.safety.contact_min_normal_n {
            both_lost = Some(t);
        }
        max_trunk = max_trunk.max(s.trunk_displacement_m);
        max_anchor = max_anchor.max(s.joint_anchor_error_m);
        // The supervisor sees the sensed state through the sensor faults;
        // the slip is measured by the world (as pads or a camera would).
        let m = sensing.measure(t, to_state(&s), v(slip));
        let tick = match sup.tick(&m) {
            Ok(tick) => tick,
            Err(e) => {
                failed = Some(e.to_string());
                break;
            }
        };
        progress(sup.task().progress());
        if let Some(c) = &tick.task {
            phase = c.phase;
        }
        let done = tick.command.is_done();
        if t >= next_snapshot || done {
            snapshots
                .push((t, world.outlines().iter().map(|o| o.iter().map(|p| [p.x, p.y]).collect()).collect()));
            next_snapshot += 4.0;
        }
        let dq_des =
            tick.task.as_ref().map(|c| c.dq_des.clone()).unwrap_or_else(|| limb_model::Vector::zeros(2));
        let mut row = TickRow {
            t_s: t,
            q_rad: s.q,
            x_eq_m: [s.x_eq[0].x, s.x_eq[0].y, s.x_eq[1].x, s.x_eq[1].y],
            effector_pose: s.effector_pose,
            normal_force_n: [n0, n1],
            tangential_force_n: [t0f, t1f],
            slip_m: slip,
            phase,
            waypoint: tick.task.as_ref().map_or(0, |c| c.waypoint),
            target_rad: [s.q[0] + dq_des[0], s.q[1] + dq_des[1]],
            status: match tick.mode {
                Mode::Running => String::new(),
                Mode::Holding => "holding".into(),
                Mode::SensorHold => "sensor_hold".into(),
                Mode::Retreating => "retreating".into(),
                Mode::Done => "done".into(),
            },
            iterations: 0,
            active: String::new(),
            trunk_displacement_m: s.trunk_displacement_m,
            mode: tick.mode,
            readings: tick.readings.clone(),
        };
        if let Some(r) = &tick.step {
            row.status = match r.status {
                StepStatus::Solved => "solved".into(),
                StepStatus::Relaxed { .. } => {
                    relaxed += 1;
                    "relaxed".into()
                }
                StepStatus::ZeroStep { ref reason } => {
                    zero += 1;
                    format!("zero_step ({reason})").replace(',', ";")
                }
            };
            row.iterations = r.iterations;
            stability_limited += usize::from(r.at_stability_limit());
            if let (Some(qps), Some(qp)) = (qps.as_deref_mut(), sup.controller().last_qp()) {
                qps.push(QpRecord {
                    t_s: t,
                    p: rows_of(&qp.p),
                    c: qp.c.iter().copied().collect(),
                    g: rows_of(&qp.g),
                    h: qp.h.iter().copied().collect(),
                    solution: r.dx_eq.iter().copied().collect(),
                    status: row.status.clone(),
                });
            }
            row.active = r
                .active
                .iter()
                .map(|a| {
                    let side = if a.upper { '+' } else { '-' };
                    match a.family {
                        limb_mpc::ConstraintFamily::JointLimit => format!("joint{}{side}", a.index),
                        limb_mpc::ConstraintFamily::StepLimit => {
                            format!("step{}{}{side}", a.index, a.direction)
                        }
                        limb_mpc::ConstraintFamily::Friction => format!("friction{}{side}", a.index),
                        limb_mpc::ConstraintFamily::NormalForce => format!("normal{}{side}", a.index),
                        limb_mpc::ConstraintFamily::Stability => "stability".to_string(),
                    }
                })
                .collect::<Vec<_>>()
                .join(" ");
        }
        rows.push(row);
        if done {
            break;
        }
        let x = tick.command.x_eq();
        world.set_equilibrium([Vector2::new(x[0], x[1]), Vector2::new(x[2], x[3])])?;
        if let Err(e) = world.step_n(steps_per_tick) {
            failed = Some(e.to_string());
            break;
        }
    }
    let events = sup.events().to_vec();
    let status = match (failed, sup.outcome()) {
        (Some(reason), _) => TrialStatus::Failed { reason },
        (None, Outcome::Completed) => TrialStatus::Completed,
        (None, Outcome::Refused) => match events.iter().find_map(|e| match &e.kind {
            SafetyEventKind::Unreachable(u) => Some(u.clone()),
            _ => None,
        }) {
            Some(unreachable) => TrialStatus::Refused { unreachable },
            None => TrialStatus::Failed { reason: "refused without a reason".into() },
        },
        (None, Outcome::Stopped) => match events.iter().find(|e| e.response != limb_mpc::Response::None) {
            Some(e) => TrialStatus::SafetyStop { event: e.kind.clone(), t_s: e.t_s },
            None => TrialStatus::Failed { reason: "stopped without an event".into() },
        },
        (None, Outcome::Running) => TrialStatus::TimedOut,
    };
    let task = sup.task();
    let ends = task.phase_end_times_s().to_vec();
    let lift_time_s = ends.first().copied();
    let return_time_s = if ends.len() >= 3 { Some(ends[2] - ends[1]) } else { None };
    // R^2 per movement and joint, over the ticks of each move phase.
    let mut r2_detail = [[None; 2]; 2];
    for (m, phase) in [(0usize, 0usize), (1, 2)] {
        let pts: Vec<&TickRow> = rows.iter().filter(|r| r.phase == phase).collect();
        let t: Vec<f64> = pts.iter().map(|r| r.t_s).collect();
        for (j, out) in r2_detail[m].iter_mut().enumerate() {
            let y: Vec<f64> = pts.iter().map(|r| r.q_rad[j]).collect();
            let r2 = r_squared(&t, &y);
            *out = r2.is_finite().then_some(r2);
        }
    }
    let finite: Vec<f64> = r2_detail.iter().flatten().filter_map(|x| *x).collect();
    let r2 = (!finite.is_empty()).then(|| finite.iter().sum::<f64>() / finite.len() as f64);
    let budget = cfg.time_budget_s();
    let max_slip_m = max_slip[0].max(max_slip[1]);
    let failure = if status != TrialStatus::Completed {
        Some(format!(
            "trial ended early: {} at t = {:.2} s",
            status.describe(),
            rows.last().map_or(0.0, |r| r.t_s)
        ))
    } else if lift_time_s.is_none_or(|t| t >= budget) {
        Some(format!("lift took {lift_time_s:?} s, budget {budget:.2} s"))
    } else if return_time_s.is_none_or(|t| t >= budget) {
        Some(format!("return took {return_time_s:?} s, budget {budget:.2} s"))
    } else if max_slip_m > MAX_SLIP_M {
        let t = rows.iter().find(|r| r.slip_m.iter().any(|s| s.abs() > MAX_SLIP_M)).map_or(0.0, |r| r.t_s);
        Some(format!("slip {:.2} cm > 1.5 cm (first at t = {t:.2} s)", max_slip_m * 100.0))
    } else {
        None
    };
    let summary = TrialSummary {
        success: failure.is_none(),
        status,
        failure,
        goal: cfg.goal_rad,
        time_budget_s: budget,
        lift_time_s,
        return_time_s,
        mean_slip_cm: 100.0 * (max_slip[0] + max_slip[1]) / 2.0,
        max_slip_cm: 100.0 * max_slip_m,
        r2,
        r2_detail,
        max_force_n: max_force,
        max_trunk_displacement_m: max_trunk,
        max_joint_anchor_error_m: max_anchor,
        relaxed_steps: relaxed,
        zero_steps: zero,
        stability_limited_steps: stability_limited,
        simulated_s: world.time_s(),
        at_rest: sup.is_done(),
        final_q_rad: world.sense().q,
        max_normal_force_n: max_normal,
        fault_onset_s: onset,
        both_contacts_lost_s: both_lost,
        events,
    };
    Ok(TrialResult { config: cfg.clone(), summary, timeseries: rows, snapshots })
}

impl TrialResult {
    /// Write `summary.json` and `timeseries.csv` into `dir` (created if needed).
    pub fn write(&self, dir: &Path) -> Result<(), SimError> {
        let io = |e: std::io::Error| SimError::Io(e.to_string());
        std::fs::create_dir_all(dir).map_err(io)?;
        let json = serde_json::to_string_pretty(&self.summary).map_err(|e| SimError::Io(e.to_string()))?;
        std::fs::write(dir.join("summary.json"), json).map_err(io)?;
        let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("timeseries.csv")).map_err(io)?);
        writeln!(
            f,
            "t_s,q_thigh_rad,q_shank_rad,x_eq0_x_m,x_eq0_y_m,x_eq1_x_m,x_eq1_y_m,eff0_x_m,eff0_y_m,eff0_angle_rad,eff1_x_m,eff1_y_m,eff1_angle_rad,normal0_n,normal1_n,tangential0_n,tangential1_n,slip0_m,slip1_m,phase,waypoint,status,iterations,trunk_displacement_m,active"
        )
        .map_err(io)?;
        for r in &self.timeseries {
            let e = r.effector_pose;
            writeln!(
                f,
                "{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.3},{:.3},{:.3},{:.3},{:.6},{:.6},{},{},{},{},{:.6},{}",
                r.t_s,
                r.q_rad[0],
                r.q_rad[1],
                r.x_eq_m[0],
                r.x_eq_m[1],
                r.x_eq_m[2],
                r.x_eq_m[3],
                e[0][0],
                e[0][1],
                e[0][2],
                e[1][0],
                e[1][1],
                e[1][2],
                r.normal_force_n[0],
                r.normal_force_n[1],
                r.tangential_force_n[0],
                r.tangential_force_n[1],
                r.slip_m[0],
                r.slip_m[1],
                r.phase,
                r.waypoint,
                r.status,
                r.iterations,
                r.trunk_displacement_m,
                r.active
            )
            .map_err(io)?;
        }
        Ok(())
    }
}
