//! The supervisor's measured limits, read off the tuning set
//! (`examples/studies/tuning.toml`): every check measuring and none tripping,
//! the largest reading over the ticks of the trials that succeed, and the rule
//! that turns a reading into a limit (twice it, rounded up). Used by
//! `tune_safety` (which writes the defaults' table) and `compare_rotation`
//! (which re-derives the limits for each effector world).

// Each example uses its own part of this module.
#![allow(dead_code)]

use limb_mpc::SafetyEventKind;
use limb_mpc::{ReachabilityPolicy, SafetyParams};
use limb_sim::study::StudyFile;
use limb_sim::{TickRow, TrialConfig, TrialResult, TrialStatus, run_trial};
use rayon::prelude::*;

/// What the successful trials of the tuning set read, every tick.
pub struct Readings {
    /// Trials run.
    pub trials: usize,
    /// Trials that succeeded by the paper's criteria.
    pub succeeded: usize,
    /// Largest mismatch statistic, rad.
    pub mismatch_rad: f64,
    /// Largest external-moment change beyond its band (the margin a lift
    /// needed), N m.
    pub moment_nm: f64,
    /// Longest time without progress in a move, s.
    pub stall_s: f64,
    /// Smallest normal force, N.
    pub min_normal_n: f64,
    /// Largest normal force, N.
    pub max_normal_n: f64,
    /// Largest normal-force rate, N/s.
    pub rate_n_per_s: f64,
    /// Smallest measured stability, N m/rad.
    pub stability_nm_per_rad: f64,
    /// Largest slip, m.
    pub slip_m: f64,
    /// Largest tangential-to-normal force ratio of a contact.
    pub friction_ratio: f64,
    /// Trials with a sensor event (those checks stay at their defaults).
    pub sensor_events: usize,
}

/// The external-moment margin while measuring: large enough never to trip,
/// small enough that `bound - margin` keeps the band's digits.
const MEASURING_MARGIN_NM: f64 = 1e6;

/// Every check measuring, none tripping (the sensor checks at their
/// defaults). Its `sensor_noise` is replaced by each trial's own.
pub fn measuring() -> SafetyParams {
    SafetyParams {
        max_slip_m: 10.0,
        contact_min_normal_n: 0.0,
        max_normal_force_n: vec![1e6, 1e6],
        max_force_rate_n_per_s: 1e9,
        joint_limit_tolerance_rad: 10.0,
        max_mismatch_rad: None,
        max_external_moment_change_nm: Some(MEASURING_MARGIN_NM),
        min_measured_stability_nm_per_rad: Some(-1e12),
        stall_s: 1e6,
        move_timeout_s: None,
        reachability: ReachabilityPolicy::Off,
        ..SafetyParams::default()
    }
}

/// Runs the tuning set with `world` applied to each trial's configuration.
pub fn measure(world: &(dyn Fn(&mut TrialConfig) + Sync)) -> Result<Readings, Box<dyn std::error::Error>> {
    measure_file(TUNING_SET, world, &|_, r| r.summary.success)
}

/// The tuning population (`examples/studies/population_tuning.toml`, seed 1;
/// the report's is seed 2), its successful trials that were also free of
/// harm (`limb_sim::evaluation::harms`): what bodies the controller was not
/// built for read when a lift goes well.
pub fn measure_population() -> Result<Readings, Box<dyn std::error::Error>> {
    measure_file(TUNING_POPULATION, &|_| {}, &|cfg, r| {
        r.summary.success && limb_sim::evaluation::harms(cfg, &r.summary).is_empty()
    })
}

/// Runs the study at `path` with `world` applied to each trial's
/// configuration; the trials that pass `counts` are read.
fn measure_file(
    path: &str,
    world: &(dyn Fn(&mut TrialConfig) + Sync),
    counts: &(dyn Fn(&TrialConfig, &TrialResult) -> bool + Sync),
) -> Result<Readings, Box<dyn std::error::Error>> {
    let study = StudyFile::from_toml(&std::fs::read_to_string(path)?)?;
    let measuring = measuring();
    let results: Vec<(TrialConfig, Result<TrialResult, String>)> = study
        .trials()
        .par_iter()
        .map(|t| {
            let mut cfg = t.config.clone();
            cfg.safety = SafetyParams { sensor_noise: cfg.safety.sensor_noise, ..measuring.clone() };
            world(&mut cfg);
            let run = run_trial(&cfg).map_err(|e| e.to_string());
            (cfg, run)
        })
        .collect();
    let ok: Vec<&TrialResult> =
        results.iter().filter_map(|(c, r)| r.as_ref().ok().filter(|r| counts(c, r))).collect();
    let fold = |g: &dyn Fn(&TickRow) -> Option<f64>, max: bool| {
        ok.iter().flat_map(|r| r.timeseries.iter().filter_map(g)).fold(
            if max { f64::NEG_INFINITY } else { f64::INFINITY },
            |a, b| if max { a.max(b) } else { a.min(b) },
        )
    };
    Ok(Readings {
        trials: results.len(),
        succeeded: ok.len(),
        mismatch_rad: fold(&|t| t.readings.mismatch_rad, true),
        moment_nm: fold(
            &|t| {
                Some(
                    t.readings.external_moment_change_nm?
                        - (t.readings.external_moment_bound_nm? - MEASURING_MARGIN_NM),
                )
            },
            true,
        ),
        stall_s: fold(&|t| t.readings.stalled_s, true),
        min_normal_n: fold(&|t| t.readings.normal_force_n.iter().copied().reduce(f64::min), false),
        max_normal_n: fold(&|t| t.readings.normal_force_n.iter().copied().reduce(f64::max), true),
        rate_n_per_s: fold(&|t| t.readings.force_rate_n_per_s.iter().map(|v| v.abs()).reduce(f64::max), true),
        stability_nm_per_rad: fold(&|t| t.readings.stability_nm_per_rad, false),
        slip_m: fold(&|t| t.readings.slip_m.iter().map(|v| v.abs()).reduce(f64::max), true),
        friction_ratio: fold(&|t| t.readings.friction_ratio.iter().copied().reduce(f64::max), true),
        sensor_events: results
            .iter()
            .filter_map(|(_, r)| r.as_ref().ok())
            .filter(|r| r.summary.events.iter().any(|e| e.kind.name() == "sensor"))
            .count(),
    })
}

/// Twice `reading`, rounded up to a multiple of `step`: the rule by which the
/// measured defaults of `SafetyParams` were chosen.
pub fn limit(reading: f64, step: f64) -> f64 {
    (2.0 * reading / step).ceil() * step
}

impl Readings {
    /// The measured limits applied to `SafetyParams::default()`: mismatch
    /// (0.01 rad), external moment (0.5 N m), stall (1 s), slip (0.005 m).
    pub fn limits(&self) -> SafetyParams {
        SafetyParams {
            max_mismatch_rad: Some(limit(self.mismatch_rad, 0.01)),
            max_external_moment_change_nm: Some(limit(self.moment_nm, 0.5)),
            stall_s: limit(self.stall_s, 1.0),
            max_slip_m: limit(self.slip_m, 0.005),
            ..SafetyParams::default()
        }
    }
}

/// A tuning study run with the supervisor's limits `safety` enforcing
/// ([`outcome`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct EnforcedOutcome {
    /// Trials run.
    pub trials: usize,
    /// Reached goals among the reachable ones (by
    /// [`limb_sim::true_reachability`]).
    pub reached: usize,
    /// Goals the true body can reach.
    pub reachable: usize,
    /// Trials stopped by the slip check.
    pub slip_stops: usize,
    /// Largest overshoot of a slip stop, m: how far the true slip went
    /// beyond the slip limit while the supervisor held and lowered the
    /// limb (0 without slip stops).
    pub slip_overshoot_m: f64,
}

impl EnforcedOutcome {
    /// Adds one trial's outcome: whether its goal is reachable for the
    /// true body, whether it succeeded, and its overshoot when the slip
    /// check stopped it.
    pub fn add(&mut self, reachable: bool, success: bool, slip_overshoot_m: Option<f64>) {
        self.trials += 1;
        self.reachable += usize::from(reachable);
        self.reached += usize::from(reachable && success);
        if let Some(o) = slip_overshoot_m {
            self.slip_stops += 1;
            self.slip_overshoot_m = self.slip_overshoot_m.max(o);
        }
    }

    /// One trial's summary, run with the slip limit `max_slip_m`.
    pub fn add_summary(&mut self, s: &limb_sim::TrialSummary, max_slip_m: f64) {
        let slip_stop =
            matches!(&s.status, TrialStatus::SafetyStop { event: SafetyEventKind::Slip { .. }, .. });
        let overshoot = slip_stop.then(|| (s.max_slip_cm / 100.0 - max_slip_m).max(0.0));
        self.add(s.true_reach.as_ref().is_some_and(|r| r.is_reachable()), s.success, overshoot);
    }

    /// Both outcomes together (the largest overshoot of either).
    pub fn and(mut self, other: &Self) -> Self {
        self.trials += other.trials;
        self.reached += other.reached;
        self.reachable += other.reachable;
        self.slip_stops += other.slip_stops;
        self.slip_overshoot_m = self.slip_overshoot_m.max(other.slip_overshoot_m);
        self
    }
}

/// The tuning population (`examples/studies/population_tuning.toml`).
pub const TUNING_POPULATION: &str = "examples/studies/population_tuning.toml";
/// The tuning set (`examples/studies/tuning.toml`).
pub const TUNING_SET: &str = "examples/studies/tuning.toml";

/// The study at `path` with the supervisor's limits `safety` enforcing
/// (each trial's own sensor noise), in the Rapier world.
pub fn outcome(path: &str, safety: &SafetyParams) -> Result<EnforcedOutcome, Box<dyn std::error::Error>> {
    let study = StudyFile::from_toml(&std::fs::read_to_string(path)?)?;
    let runs: Vec<limb_sim::TrialSummary> = study
        .trials()
        .par_iter()
        .filter_map(|t| {
            let mut cfg = t.config.clone();
            cfg.safety = SafetyParams { sensor_noise: cfg.safety.sensor_noise, ..safety.clone() };
            Some(run_trial(&cfg).ok()?.summary)
        })
        .collect();
    let mut out = EnforcedOutcome::default();
    for s in &runs {
        out.add_summary(s, safety.max_slip_m);
    }
    Ok(out)
}

/// A harm limit by the measured limits' rule turned inward: the largest
/// limit, in steps of `step`, whose overshoot past itself, doubled, keeps
/// it within `criterion`, judged from two runs, `(limit, overshoot)` at a
/// limit and one step above it. When the lower limit holds and the upper
/// does not, the lower one; when both hold, the upper one (the rule goes at
/// least that high); when the lower fails, one step below it.
pub fn largest_inward_limit(criterion: f64, at: (f64, f64), above: (f64, f64), step: f64) -> f64 {
    let holds = |(limit, overshoot): (f64, f64)| limit + 2.0 * overshoot <= criterion + 1e-12;
    let chosen = match (holds(at), holds(above)) {
        (true, false) => at.0,
        (true, true) => above.0,
        (false, _) => at.0 - step,
    };
    // In whole steps, printed as written (0.013, not 0.013000000000000001).
    let per_unit = (1.0 / step).round();
    (chosen * per_unit).round() / per_unit
}
