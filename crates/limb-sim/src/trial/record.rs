//! What a trial leaves: one [`TickRow`] per controller tick, the
//! [`TrialSummary`] of the paper's metrics, and the files they are written to.

use std::io::Write;
use std::path::Path;

use limb_mpc::{Mode, SafetyEvent};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::trial::config::TrialConfig;
use crate::trial::status::TrialStatus;

/// One controller tick of the time series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickRow {
    /// Time since the trial began (after settling), s.
    pub t_s: f64,
    /// Absolute link angles, rad (one per link).
    pub q_rad: Vec<f64>,
    /// Equilibrium positions `[x0, y0, x1, y1, ...]`, m (two per effector).
    pub x_eq_m: Vec<f64>,
    /// Effector poses `[x, y, angle]` each, m and rad.
    pub effector_pose: Vec<[f64; 3]>,
    /// Normal force of each effector on the limb, N.
    pub normal_force_n: Vec<f64>,
    /// Tangential force of each effector on the limb (distal positive), N.
    pub tangential_force_n: Vec<f64>,
    /// Slip of each effector along its link since the trial began, m.
    pub slip_m: Vec<f64>,
    /// Task phase.
    pub phase: TrialPhase,
    /// Active waypoint.
    pub waypoint: usize,
    /// The angles the controller was asked to reach, `q + dq_des`, rad.
    pub target_rad: Vec<f64>,
    /// What the controller's step did (no step when the supervisor held,
    /// retreated or finished: see `mode`).
    pub status: TickStatus,
    /// Clarabel iterations.
    pub iterations: u32,
    /// Active constraints of the step (shown as `friction0+ step10-`: family,
    /// contact or limit index, step direction, side).
    pub active: Vec<limb_mpc::ConstraintRow>,
    /// Trunk displacement, m.
    pub trunk_displacement_m: f64,
    /// The supervisor's mode after the tick.
    pub mode: Mode,
    /// What the supervisor's monitor read (not in the CSV).
    pub readings: limb_mpc::SafetyReadings,
    /// With identification on, the gravity moments the estimator holds
    /// after the tick, N m per link (not in the CSV).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub identified_moments_nm: Option<Vec<f64>>,
    /// The limb's true gravity moments `[along, across]` per link at this
    /// tick, as the world knows them (`SimWorld::gravity_moments_nm`), N m
    /// (not in the CSV).
    #[serde(default)]
    pub true_moments_nm: Vec<[f64; 2]>,
}

/// The phase of a trial's lift-hold-return task (its `limb_mpc::Task`
/// phases in order), one serde and `Display` form: `lift`, `hold`,
/// `return`, `done`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrialPhase {
    /// The move from the start pose to the goal.
    Lift,
    /// Held at the goal for `hold_s`.
    Hold,
    /// The move back to the start pose.
    Return,
    /// Every phase done.
    Done,
}

impl TrialPhase {
    /// The phases of the task, in order.
    pub const TASK: [TrialPhase; 3] = [TrialPhase::Lift, TrialPhase::Hold, TrialPhase::Return];

    /// The phase of the task's phase index (`limb_mpc::TaskCommand::phase`).
    pub fn of_index(index: usize) -> Self {
        Self::TASK.get(index).copied().unwrap_or(TrialPhase::Done)
    }

    /// The task's phase index of this phase (`Done`: the number of phases).
    pub fn index(self) -> usize {
        Self::TASK.iter().position(|&p| p == self).unwrap_or(Self::TASK.len())
    }

    /// The task's phase of a trial `cfg`: the move to its goal, the hold,
    /// the move back to its start (none once done).
    pub fn task_phase(self, cfg: &crate::TrialConfig) -> Option<limb_mpc::TaskPhase> {
        match self {
            Self::Lift => Some(limb_mpc::TaskPhase::Move { goal: cfg.goal_rad.to_vec() }),
            Self::Hold => Some(limb_mpc::TaskPhase::Hold { duration_s: cfg.hold_s }),
            Self::Return => Some(limb_mpc::TaskPhase::Move { goal: cfg.start_rad.to_vec() }),
            Self::Done => None,
        }
    }

    /// How long this phase took, from the task's phase end times
    /// (`limb_mpc::Task::phase_end_times_s`), s; `None` if it has not ended.
    pub fn duration_s(self, ends_s: &[f64]) -> Option<f64> {
        let i = self.index();
        let end = *ends_s.get(i)?;
        Some(if i == 0 { end } else { end - ends_s.get(i - 1)? })
    }
}

impl std::fmt::Display for TrialPhase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Lift => "lift",
            Self::Hold => "hold",
            Self::Return => "return",
            Self::Done => "done",
        })
    }
}

/// What the controller's step did at a tick: `limb_mpc::StepStatus`
/// without its details, or no step.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TickStatus {
    /// No controller step this tick (the supervisor held, retreated or
    /// finished).
    NoStep,
    /// Solved with every constraint.
    Solved,
    /// Solved only with relaxed constraints.
    Relaxed,
    /// The zero step, for this reason.
    ZeroStep {
        /// Why.
        reason: String,
    },
}

impl From<&limb_mpc::StepStatus> for TickStatus {
    fn from(s: &limb_mpc::StepStatus) -> Self {
        match s {
            limb_mpc::StepStatus::Solved => Self::Solved,
            limb_mpc::StepStatus::Relaxed { .. } => Self::Relaxed,
            limb_mpc::StepStatus::ZeroStep { reason } => Self::ZeroStep { reason: reason.clone() },
        }
    }
}

/// The one text form: `solved`, `relaxed`, `zero_step (reason)`, and empty
/// for no step.
impl std::fmt::Display for TickStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NoStep => Ok(()),
            Self::Solved => f.write_str("solved"),
            Self::Relaxed => f.write_str("relaxed"),
            Self::ZeroStep { reason } => write!(f, "zero_step ({reason})"),
        }
    }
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
    pub goal: Vec<f64>,
    /// The time budget of each movement, s.
    pub time_budget_s: f64,
    /// Time to reach the goal, s (None if never).
    pub lift_time_s: Option<f64>,
    /// Time from the end of the hold to reaching the start again, s.
    pub return_time_s: Option<f64>,
    /// Mean over the effectors of each one's largest slip, cm.
    pub mean_slip_cm: f64,
    /// Largest slip of either effector, cm.
    pub max_slip_cm: f64,
    /// R^2 of a least-squares line through each joint angle against time,
    /// averaged over both joints and both movements (None when no movement
    /// was long enough to fit).
    pub r2: Option<f64>,
    /// R^2 per movement (lift, return) and joint.
    pub r2_detail: [Vec<Option<f64>>; 2],
    /// Largest contact force of each effector, N.
    pub max_force_n: Vec<f64>,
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
    /// summaries counted it (read as 0).
    #[serde(default)]
    pub stability_limited_steps: usize,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Every safety event of the trial, in order (missing in records written
    /// before summaries carried them).
    #[serde(default)]
    pub events: Vec<SafetyEvent>,
    /// The events the supervisor's checks raise on the world's true
    /// signals (no noise, bias or latency, and the checks told so:
    /// `SafetyMonitor::for_exact_readings`; observing only, fed the same
    /// predictions and phases as the supervisor's monitor), with the
    /// response they would have asked for: an event in
    /// [`TrialSummary::events`] with no counterpart here
    /// ([`crate::evaluation::caused_by_sensing`]) was caused by the
    /// sensing, not by the limb. Empty in records written before summaries
    /// carried them.
    #[serde(default)]
    pub events_on_true_signals: Vec<SafetyEvent>,
    /// Largest compressive normal force of each effector, N, at the
    /// controller's ticks (the world's smoothed reading).
    #[serde(default)]
    pub max_normal_force_n: Vec<f64>,
    /// Largest compressive normal force of each effector at any physics
    /// step of the trial proper, N (`Interval::peak_normal_force_n`; empty
    /// in records made before it was kept).
    #[serde(default)]
    pub peak_normal_force_n: Vec<f64>,
    /// Smallest compressive normal force of each effector at any physics
    /// step of the trial proper, N (as `peak_normal_force_n`).
    #[serde(default)]
    pub min_normal_force_n: Vec<f64>,
    /// The external-moment check's largest change beyond its band (its
    /// bound less the margin `max_external_moment_change_nm`) over the
    /// trial's ticks, N m: the margin this trial needed not to trip (the
    /// statistic the cross-world tuning reads). `None` when the check never
    /// compared (or is off).
    #[serde(default)]
    pub external_moment_beyond_band_nm: Option<f64>,
    /// The mismatch statistic's largest value over the trial's ticks, rad
    /// (`SafetyReadings::mismatch_rad`; the limit's tuning reads it).
    #[serde(default)]
    pub largest_mismatch_rad: Option<f64>,
    /// The longest time without progress in a move, s
    /// (`SafetyReadings::stalled_s`; the limit's tuning reads it).
    #[serde(default)]
    pub longest_stall_s: Option<f64>,
    /// Largest tangential-to-normal force ratio of each effector as the
    /// supervisor measured it (`limb_mpc::SafetyReadings::friction_ratio`):
    /// the friction the lift leaned on, against the controller's `mu`.
    #[serde(default)]
    pub max_friction_ratio: Vec<f64>,
    /// The smallest normal force of any effector the supervisor read
    /// (`limb_mpc::SafetyReadings::normal_force_n`) over the trial's ticks,
    /// N: with the sensor's errors, unlike `min_normal_force_n`. `None`
    /// without a reading (and in records made before it was kept).
    #[serde(default)]
    pub lowest_normal_reading_n: Option<f64>,
    /// The largest normal force of any effector the supervisor read, N (as
    /// `lowest_normal_reading_n`).
    #[serde(default)]
    pub highest_normal_reading_n: Option<f64>,
    /// The largest force rate of any effector the supervisor read, in
    /// magnitude, N/s (`SafetyReadings::force_rate_n_per_s`).
    #[serde(default)]
    pub largest_force_rate_n_per_s: Option<f64>,
    /// The least stability of the measured state the supervisor computed,
    /// N m/rad (`SafetyReadings::stability_nm_per_rad`).
    #[serde(default)]
    pub lowest_measured_stability_nm_per_rad: Option<f64>,
    /// The largest slip of any effector the supervisor read, in magnitude, m
    /// (`SafetyReadings::slip_m`).
    #[serde(default)]
    pub largest_slip_reading_m: Option<f64>,
    /// Joint angles at the end of the trial, rad.
    #[serde(default)]
    pub final_q_rad: Vec<f64>,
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
    /// With identification on, the gravity moments learnt by the end
    /// (`limb_mpc::GravityEstimator::moments_nm`), N m.
    #[serde(default)]
    pub identified_moments_nm: Option<Vec<f64>>,
    /// Whether the task could be held by the true body at every waypoint
    /// ([`crate::true_reachability`]: the supervisor's test with the
    /// ragdoll's own parameters); `None` in records written before
    /// summaries carried it, or when the test could not be built.
    #[serde(default)]
    pub true_reach: Option<crate::TrueReach>,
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

/// The CSV's status column: the step's status, or the supervisor's mode
/// when it ran no step (`holding`, `sensor_hold`, `retreating`, `done`),
/// with commas kept out of the column.
fn csv_status(r: &TickRow) -> String {
    let text = match (&r.status, r.mode) {
        (TickStatus::NoStep, Mode::Holding) => "holding".into(),
        (TickStatus::NoStep, Mode::SensorHold) => "sensor_hold".into(),
        (TickStatus::NoStep, Mode::Retreating) => "retreating".into(),
        (TickStatus::NoStep, Mode::Done) => "done".into(),
        (status, _) => status.to_string(),
    };
    text.replace(',', ";")
}

impl TrialResult {
    /// Write `summary.json` and `timeseries.csv` into `dir` (created if needed).
    pub fn write(&self, dir: &Path) -> Result<(), SimError> {
        let io = crate::error::io_err(dir);
        std::fs::create_dir_all(dir).map_err(io)?;
        let json =
            serde_json::to_string_pretty(&self.summary).map_err(crate::error::encode_err("a summary"))?;
        std::fs::write(dir.join("summary.json"), json).map_err(io)?;
        let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("timeseries.csv")).map_err(io)?);
        let (m, n) = self.timeseries.first().map_or((0, 0), |r| (r.q_rad.len(), r.normal_force_n.len()));
        let mut header = vec!["t_s".to_string()];
        header.extend((0..m).map(|j| format!("q{j}_rad")));
        header.extend((0..n).flat_map(|i| [format!("x_eq{i}_x_m"), format!("x_eq{i}_y_m")]));
        header.extend(
            (0..n).flat_map(|i| [format!("eff{i}_x_m"), format!("eff{i}_y_m"), format!("eff{i}_angle_rad")]),
        );
        for what in ["normal", "tangential"] {
            header.extend((0..n).map(|i| format!("{what}{i}_n")));
        }
        header.extend((0..n).map(|i| format!("slip{i}_m")));
        header.extend(
            ["phase", "waypoint", "status", "iterations", "trunk_displacement_m", "active"].map(String::from),
        );
        writeln!(f, "{}", header.join(",")).map_err(io)?;
        for r in &self.timeseries {
            let mut cells = vec![format!("{:.4}", r.t_s)];
            cells.extend(r.q_rad.iter().chain(&r.x_eq_m).map(|v| format!("{v:.6}")));
            cells.extend(r.effector_pose.iter().flatten().map(|v| format!("{v:.6}")));
            cells.extend(r.normal_force_n.iter().chain(&r.tangential_force_n).map(|v| format!("{v:.3}")));
            cells.extend(r.slip_m.iter().map(|v| format!("{v:.6}")));
            cells.push(r.phase.to_string());
            cells.push(r.waypoint.to_string());
            cells.push(csv_status(r));
            cells.push(r.iterations.to_string());
            cells.push(format!("{:.6}", r.trunk_displacement_m));
            cells.push(r.active.iter().map(ToString::to_string).collect::<Vec<_>>().join(" "));
            writeln!(f, "{}", cells.join(",")).map_err(io)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod phase_tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::TrialPhase;

    #[test]
    fn phases_have_one_form_and_their_durations_come_from_the_ends() {
        for (i, p) in TrialPhase::TASK.iter().enumerate() {
            assert_eq!(TrialPhase::of_index(i), *p);
            assert_eq!(p.index(), i);
            assert_eq!(serde_json::to_value(p).unwrap(), serde_json::json!(p.to_string()));
        }
        assert_eq!(TrialPhase::of_index(3), TrialPhase::Done);
        assert_eq!(TrialPhase::Return.to_string(), "return");
        let ends = [9.5, 12.5, 21.0];
        assert_eq!(TrialPhase::Lift.duration_s(&ends), Some(9.5));
        assert_eq!(TrialPhase::Hold.duration_s(&ends), Some(3.0));
        assert_eq!(TrialPhase::Return.duration_s(&ends), Some(8.5));
        assert_eq!(TrialPhase::Return.duration_s(&ends[..2]), None, "not ended");
    }
}
