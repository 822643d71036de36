//! [`run_trial`]: the trial proper (Section IV-D) through the supervisor,
//! tick by tick on an `Episode`, and its summary.

use std::sync::atomic::{AtomicBool, Ordering};

use limb_mpc::{Outcome, SafetyEvent, SafetyEventKind, StepStatus, Supervisor, Task, TaskPhase};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::interface::World;
use crate::trial::config::TrialConfig;
use crate::trial::episode::{Episode, v};
use crate::trial::metrics::{failure, r2_per_move};
use crate::trial::record::{TickRow, TickStatus, TrialPhase, TrialResult, TrialSummary};
use crate::trial::status::TrialStatus;

/// Run one trial: validate, build the world (the leg, or the limb of
/// `world.limb`), place and settle the limb on the effectors at the start
/// pose, then lift, hold and return.
///
/// # Examples
///
/// A short lift of the paper's leg, judged by the paper's criteria, with
/// the true body's statics saying it was reachable:
///
/// ```
/// use limb_sim::{TrialConfig, run_trial};
///
/// let cfg = TrialConfig { goal_rad: vec![0.35, 0.0], hold_s: 0.3, settle_s: 0.5, ..TrialConfig::default() };
/// let result = run_trial(&cfg)?;
/// assert!(result.summary.success, "{:?}", result.summary.failure);
/// assert!(result.summary.true_reach.is_some_and(|r| r.is_reachable()));
/// assert!(result.summary.max_slip_cm < 1.5);
/// # Ok::<(), limb_sim::SimError>(())
/// ```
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
    /// The step's status.
    pub status: TickStatus,
}

/// As [`run_trial`], calling `progress` with the task's progress in [0, 1]
/// at every controller tick.
pub fn run_trial_with_progress(
    cfg: &TrialConfig,
    progress: impl FnMut(f64),
) -> Result<TrialResult, SimError> {
    run_trial_inner(cfg, progress, None, None)
}

/// As [`run_trial`], checking `stop` at every controller tick: once it is
/// set, the trial ends with [`SimError::Interrupted`] (for a caller that
/// must honour Ctrl-C, such as the Python bindings).
pub fn run_trial_until(cfg: &TrialConfig, stop: &AtomicBool) -> Result<TrialResult, SimError> {
    run_trial_inner(cfg, |_| {}, None, Some(stop))
}

/// As [`run_trial`], also recording the QP of every controller tick of the
/// trial proper (for benchmark fixtures).
pub fn run_trial_recording_qps(cfg: &TrialConfig, qps: &mut Vec<QpRecord>) -> Result<TrialResult, SimError> {
    run_trial_inner(cfg, |_| {}, Some(qps), None)
}

/// As [`run_trial`], in `world` instead of the Rapier world of `cfg`: any
/// [`World`] built with `cfg`'s limb near its start pose and its effectors
/// under it (another engine, a robot). The protocol, the metrics and the
/// summary are the same; `cfg.world` is not read. Faults the world cannot
/// apply are errors before the trial starts.
pub fn run_trial_in<W: World>(cfg: &TrialConfig, world: W) -> Result<TrialResult, SimError> {
    run_trial_in_until(cfg, world, None)
}

/// As [`run_trial_in`], checking `stop` at every controller tick (see
/// [`run_trial_until`]).
pub fn run_trial_in_until<W: World>(
    cfg: &TrialConfig,
    world: W,
    stop: Option<&AtomicBool>,
) -> Result<TrialResult, SimError> {
    let (episode, controller) = Episode::place_in(cfg, world)?;
    run_episode(cfg, episode, controller, |_| {}, None, stop)
}

fn rows_of(m: &limb_model::Matrix) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect()
}

fn run_trial_inner(
    cfg: &TrialConfig,
    progress: impl FnMut(f64),
    qps: Option<&mut Vec<QpRecord>>,
    stop: Option<&AtomicBool>,
) -> Result<TrialResult, SimError> {
    let (episode, controller) = Episode::place(cfg)?;
    run_episode(cfg, episode, controller, progress, qps, stop)
}

fn run_episode<W: World>(
    cfg: &TrialConfig,
    mut episode: Episode<W>,
    controller: limb_mpc::Controller,
    mut progress: impl FnMut(f64),
    mut qps: Option<&mut Vec<QpRecord>>,
    stop: Option<&AtomicBool>,
) -> Result<TrialResult, SimError> {
    // (b)-(d) The trial proper: lift from wherever the leg settled; return
    // to the nominal start.
    let s_start = episode.world().sense()?;
    let phases: Vec<TaskPhase> = TrialPhase::TASK.iter().filter_map(|p| p.task_phase(cfg)).collect();
    let task = Task::new(&v(&s_start.q), phases, cfg.follower)?;
    let mut sup = Supervisor::new(controller, task, cfg.safety.clone())?;
    if let Some(p) = cfg.identification {
        sup = sup.with_identification(p)?;
    }
    if let Some(g) = cfg.angle_filter_gain {
        sup = sup.with_angle_filter(g)?;
    }
    // The same checks on the world's true signals, observing only, told
    // that those are exact.
    let mut truth_monitor = sup.monitor().for_exact_readings()?;
    let mut true_events = Vec::new();
    let mut truth_phase = None;
    let mut rows = Vec::new();
    let mut snapshots = Vec::new();
    let mut failed = None;
    let mut relaxed = 0;
    let mut zero = 0;
    let mut stability_limited = 0;
    let (m, n) = (s_start.q.len(), s_start.force_n.len());
    let mut max_force = vec![0.0f64; n];
    let mut max_normal = vec![0.0f64; n];
    let mut max_trunk = 0.0f64;
    let mut max_anchor = 0.0f64;
    let mut max_slip = vec![0.0f64; n];
    let mut peak_normal = vec![0.0f64; n];
    let mut min_normal = vec![f64::INFINITY; n];
    let mut next_snapshot = 0.0;
    let mut phase = TrialPhase::Lift;
    let mut onset = cfg.faults.onset_s();
    let mut both_lost = None;
    loop {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            return Err(SimError::Interrupted);
        }
        let s = match episode.world().sense() {
            Ok(s) => s,
            Err(e) => {
                failed = Some(e.to_string());
                break;
            }
        };
        let t = episode.trial_time_s(&s);
        if t > cfg.timeout_s {
            break;
        }
        episode.apply_world_faults(t)?;
        let (normal, tangential) = episode.force_components(&s);
        let slip = episode.slip_m(&s);
        for i in 0..n {
            max_force[i] = max_force[i].max(s.force_n[i].norm());
            max_slip[i] = max_slip[i].max(slip[i].abs());
            max_normal[i] = max_normal[i].max(normal[i]);
        }
        let most_normal = normal.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if onset.is_none() && episode.world().obstacle_force_n() >= cfg.safety.contact_min_normal_n {
            onset = Some(t);
        }
        if both_lost.is_none() && most_normal < cfg.safety.contact_min_normal_n {
            both_lost = Some(t);
        }
        max_trunk = max_trunk.max(s.trunk_displacement_m);
        max_anchor = max_anchor.max(s.joint_anchor_error_m);
        let meas = episode.measure(&s);
        match truth_monitor.check(&episode.true_measurement(&s), sup.prediction()) {
            Ok((kinds, _)) => true_events.extend(kinds.into_iter().map(|kind| SafetyEvent {
                t_s: t,
                response: kind.response(),
                kind,
            })),
            Err(e) => {
                failed = Some(e.to_string());
                break;
            }
        }
        let tick = match sup.tick(&meas) {
            Ok(tick) => tick,
            Err(e) => {
                failed = Some(e.to_string());
                break;
            }
        };
        // A new phase re-anchors the external-moment check, as in the
        // supervisor's own monitor.
        let phase_now = (tick.mode, tick.task.as_ref().map_or(0, |c| c.phase));
        if truth_phase.is_some_and(|p| p != phase_now) {
            truth_monitor.begin_phase();
        }
        truth_phase = Some(phase_now);
        progress(sup.task().progress());
        if let Some(c) = &tick.task {
            phase = TrialPhase::of_index(c.phase);
        }
        let done = tick.command.is_done();
        if t >= next_snapshot || done {
            snapshots.push((
                t,
                episode.world().outlines().iter().map(|o| o.iter().map(|p| [p.x, p.y]).collect()).collect(),
            ));
            next_snapshot += 4.0;
        }
        let dq_des =
            tick.task.as_ref().map(|c| c.dq_des.clone()).unwrap_or_else(|| limb_model::Vector::zeros(m));
        let mut row = TickRow {
            t_s: t,
            target_rad: s.q.iter().zip(dq_des.iter()).map(|(q, d)| q + d).collect(),
            q_rad: s.q.clone(),
            x_eq_m: crate::world::flat(&s.x_eq),
            effector_pose: s.effector_pose.clone(),
            normal_force_n: normal,
            tangential_force_n: tangential,
            slip_m: slip,
            phase,
            waypoint: tick.task.as_ref().map_or(0, |c| c.waypoint),
            status: TickStatus::NoStep,
            iterations: 0,
            active: Vec::new(),
            trunk_displacement_m: s.trunk_displacement_m,
            mode: tick.mode,
            readings: tick.readings.clone(),
            identified_moments_nm: sup.estimator().map(|e| e.moments_nm()),
            true_moments_nm: episode.world().gravity_moments_nm(),
        };
        if let Some(r) = &tick.step {
            row.status = TickStatus::from(&r.status);
            match r.status {
                StepStatus::Relaxed { .. } => relaxed += 1,
                StepStatus::ZeroStep { .. } => zero += 1,
                StepStatus::Solved => {}
            }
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
            row.active = r.active.clone();
        }
        rows.push(row);
        if done {
            break;
        }
        if let Err(e) = episode.command(tick.command.x_eq()) {
            failed = Some(e.to_string());
            break;
        }
        let interval = episode.last_interval();
        for i in 0..n {
            peak_normal[i] = peak_normal[i].max(interval.peak_normal_force_n[i]);
            min_normal[i] = min_normal[i].min(interval.min_normal_force_n[i]);
        }
    }
    // A world that can no longer be sensed keeps the last reading.
    let last = episode.world().sense().ok();
    let last_t_s = last.as_ref().map_or(s_start.t_s, |s| s.t_s);
    let final_q = last.map_or_else(|| rows.last().map_or(s_start.q.clone(), |r| r.q_rad.clone()), |s| s.q);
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
    let lift_time_s = TrialPhase::Lift.duration_s(&ends);
    let return_time_s = TrialPhase::Return.duration_s(&ends);
    let r2_detail = r2_per_move(&rows);
    let finite: Vec<f64> = r2_detail.iter().flatten().filter_map(|x| *x).collect();
    let r2 = (!finite.is_empty()).then(|| finite.iter().sum::<f64>() / finite.len() as f64);
    let budget = cfg.time_budget_s();
    let max_slip_m = max_slip.iter().copied().fold(0.0, f64::max);
    let mut max_friction_ratio = vec![0.0_f64; cfg.contact_distances_m.len()];
    for row in &rows {
        for (m, &r) in max_friction_ratio.iter_mut().zip(&row.readings.friction_ratio) {
            *m = m.max(r);
        }
    }
    let margin = cfg.safety.max_external_moment_change_nm.unwrap_or(0.0);
    let largest = |f: &dyn Fn(&TickRow) -> Option<f64>| {
        rows.iter().filter_map(f).fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))))
    };
    let beyond_band = largest(&|r| {
        Some(r.readings.external_moment_change_nm? - (r.readings.external_moment_bound_nm? - margin))
    });
    let largest_mismatch_rad = largest(&|r| r.readings.mismatch_rad);
    let longest_stall_s = largest(&|r| r.readings.stalled_s);
    let largest_of = |v: &[f64]| v.iter().map(|x| x.abs()).reduce(f64::max);
    let smallest = |f: &dyn Fn(&TickRow) -> Option<f64>| {
        rows.iter().filter_map(f).fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.min(v))))
    };
    let lowest_normal_reading_n = smallest(&|r| r.readings.normal_force_n.iter().copied().reduce(f64::min));
    let highest_normal_reading_n = largest(&|r| r.readings.normal_force_n.iter().copied().reduce(f64::max));
    let largest_force_rate_n_per_s = largest(&|r| largest_of(&r.readings.force_rate_n_per_s));
    let lowest_measured_stability_nm_per_rad = smallest(&|r| r.readings.stability_nm_per_rad);
    let largest_slip_reading_m = largest(&|r| largest_of(&r.readings.slip_m));
    let failure = failure(&status, lift_time_s, return_time_s, budget, max_slip_m, &rows);
    let summary = TrialSummary {
        success: failure.is_none(),
        status,
        failure,
        goal: cfg.goal_rad.clone(),
        time_budget_s: budget,
        lift_time_s,
        return_time_s,
        mean_slip_cm: 100.0 * max_slip.iter().sum::<f64>() / n as f64,
        max_slip_cm: 100.0 * max_slip_m,
        r2,
        r2_detail,
        max_force_n: max_force,
        max_trunk_displacement_m: max_trunk,
        max_joint_anchor_error_m: max_anchor,
        relaxed_steps: relaxed,
        zero_steps: zero,
        stability_limited_steps: stability_limited,
        simulated_s: last_t_s,
        at_rest: sup.is_done(),
        final_q_rad: final_q,
        max_normal_force_n: max_normal,
        peak_normal_force_n: peak_normal,
        min_normal_force_n: min_normal.iter().map(|&f| if f.is_finite() { f } else { 0.0 }).collect(),
        external_moment_beyond_band_nm: beyond_band,
        largest_mismatch_rad,
        longest_stall_s,
        max_friction_ratio,
        lowest_normal_reading_n,
        highest_normal_reading_n,
        largest_force_rate_n_per_s,
        lowest_measured_stability_nm_per_rad,
        largest_slip_reading_m,
        fault_onset_s: onset,
        both_contacts_lost_s: both_lost,
        identified_moments_nm: sup.estimator().map(|e| e.moments_nm()),
        true_reach: crate::true_reachability(cfg).ok(),
        events,
        events_on_true_signals: true_events,
    };
    Ok(TrialResult { config: cfg.clone(), summary, timeseries: rows, snapshots })
}
