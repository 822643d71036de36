//! Tuning the supervisor's measured limits: what its checks read on the
//! healthy lifts of a tuning study with every check measuring and none
//! tripping ([`measuring`], [`measure`], [`Readings`]), and what a study gives
//! with limits enforcing ([`enforced`], [`EnforcedOutcome`]); with the rules
//! that turn those into defaults ([`limb_mpc::safety::measured_limit`], and
//! [`largest_inward_limit`] for a harm limit). The tuning studies are never
//! the reported ones (`examples/tune_safety.rs` runs them and writes
//! docs/safety_tuning.md).

use std::collections::HashMap;
use std::path::Path;

use limb_mpc::safety::measured_limit;
use limb_mpc::{ReachabilityPolicy, SafetyEventKind, SafetyParams};

use crate::error::SimError;
use crate::study::{RunEvent, StudyTrial, records_of_this_build, run_missing};
use crate::trial::{TrialConfig, TrialStatus, TrialSummary};

/// The external-moment margin while measuring: large enough never to trip,
/// small enough that `bound - margin` keeps the band's digits.
pub const MEASURING_MARGIN_NM: f64 = 1e6;

/// Every check measuring, none tripping (the sensor checks at their
/// defaults). [`measure`] keeps each trial's own `sensor_noise`.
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

/// Which trials of a tuning study a limit must not stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Counted {
    /// Those that succeed by the paper's criteria (a tuning set of the
    /// paper's leg, whose successes are free of harm by those criteria).
    Succeeded,
    /// Those that succeed and are free of harm
    /// ([`crate::evaluation::harms`]): a population's, where a body the
    /// controller was not built for can succeed with a force or slip the
    /// evaluation counts as harm.
    SucceededWithoutHarm,
}

impl Counted {
    fn counts(self, cfg: &TrialConfig, s: &TrialSummary) -> bool {
        s.success && (self == Counted::Succeeded || crate::evaluation::harms(cfg, s).is_empty())
    }
}

/// What the counted trials of a tuning study read, every tick
/// ([`measure`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Readings {
    /// Trials run.
    pub trials: usize,
    /// Trials counted ([`Counted`]).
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
    /// Trials (of all run) with a sensor event: those checks stay at their
    /// defaults while measuring.
    pub sensor_events: usize,
}

/// Runs `trials` with the supervisor [`measuring`] (each trial keeps its
/// own `sensor_noise`) and `world` applied to each configuration, through
/// the study store at `jsonl` ([`summaries`]: resumable, on `threads`
/// threads), and reads the extremes of every tick of the trials `counted`
/// keeps, from each trial's summary (the largest or smallest of each
/// reading over its ticks).
pub fn measure(
    trials: &[StudyTrial],
    world: &(dyn Fn(&mut TrialConfig) + Sync),
    counted: Counted,
    jsonl: &Path,
    threads: usize,
    on_event: impl Fn(RunEvent<'_>) + Sync,
) -> Result<Readings, SimError> {
    let measuring = measuring();
    let set = |cfg: &mut TrialConfig| {
        cfg.safety = SafetyParams { sensor_noise: cfg.safety.sensor_noise, ..measuring.clone() };
        world(cfg);
    };
    let trials = configured(trials, &set);
    let ran = summaries_as_configured(&trials, jsonl, threads, on_event)?;
    let ok: Vec<&TrialSummary> = trials
        .iter()
        .zip(&ran)
        .filter_map(|(t, s)| s.as_ref().filter(|s| counted.counts(&t.config, s)))
        .collect();
    let fold = |g: &dyn Fn(&TrialSummary) -> Option<f64>, max: bool| {
        ok.iter().filter_map(|s| g(s)).fold(if max { f64::NEG_INFINITY } else { f64::INFINITY }, |a, b| {
            if max { a.max(b) } else { a.min(b) }
        })
    };
    Ok(Readings {
        trials: ran.len(),
        succeeded: ok.len(),
        mismatch_rad: fold(&|s| s.largest_mismatch_rad, true),
        moment_nm: fold(&|s| s.external_moment_beyond_band_nm, true),
        stall_s: fold(&|s| s.longest_stall_s, true),
        min_normal_n: fold(&|s| s.lowest_normal_reading_n, false),
        max_normal_n: fold(&|s| s.highest_normal_reading_n, true),
        rate_n_per_s: fold(&|s| s.largest_force_rate_n_per_s, true),
        stability_nm_per_rad: fold(&|s| s.lowest_measured_stability_nm_per_rad, false),
        slip_m: fold(&|s| s.largest_slip_reading_m, true),
        friction_ratio: fold(&|s| s.max_friction_ratio.iter().copied().reduce(f64::max), true),
        sensor_events: ran
            .iter()
            .flatten()
            .filter(|s| s.events.iter().any(|e| e.kind.name() == "sensor"))
            .count(),
    })
}

impl Readings {
    /// The measured limits applied to `SafetyParams::default()` by the
    /// measured limits' rule ([`measured_limit`]): mismatch (to 0.01 rad),
    /// external moment (0.5 N m), stall (1 s), slip (0.005 m).
    pub fn limits(&self) -> SafetyParams {
        SafetyParams {
            max_mismatch_rad: Some(measured_limit(self.mismatch_rad, 0.01)),
            max_external_moment_change_nm: Some(measured_limit(self.moment_nm, 0.5)),
            stall_s: measured_limit(self.stall_s, 1.0),
            max_slip_m: measured_limit(self.slip_m, 0.005),
            ..SafetyParams::default()
        }
    }
}

/// A tuning study run with the supervisor's limits enforcing
/// ([`enforced`]), or the sum of several.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnforcedOutcome {
    /// Trials run.
    pub trials: usize,
    /// Reached goals among the reachable ones (by
    /// [`crate::true_reachability`]).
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

    /// Adds one trial's summary, run with the slip limit `max_slip_m`.
    pub fn add_summary(&mut self, s: &TrialSummary, max_slip_m: f64) {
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

/// Runs `trials`, each configuration changed by `set`, through the study
/// store at `jsonl` (resumable: a trial with a record of this build there is
/// not run again; a folder per setting) on `threads` threads, and returns
/// each trial's summary in `trials`' order: `None` for a trial whose run
/// failed (a refusal, an error). What the tuning code reads of trials that
/// need no per-tick readings.
pub fn summaries(
    trials: &[StudyTrial],
    set: &(dyn Fn(&mut TrialConfig) + Sync),
    jsonl: &Path,
    threads: usize,
    on_event: impl Fn(RunEvent<'_>) + Sync,
) -> Result<Vec<Option<TrialSummary>>, SimError> {
    summaries_as_configured(&configured(trials, set), jsonl, threads, on_event)
}

/// `trials`, each configuration changed by `set`.
fn configured(trials: &[StudyTrial], set: &(dyn Fn(&mut TrialConfig) + Sync)) -> Vec<StudyTrial> {
    trials
        .iter()
        .map(|t| {
            let mut t = t.clone();
            set(&mut t.config);
            t
        })
        .collect()
}

/// [`summaries`] of trials already configured.
fn summaries_as_configured(
    trials: &[StudyTrial],
    jsonl: &Path,
    threads: usize,
    on_event: impl Fn(RunEvent<'_>) + Sync,
) -> Result<Vec<Option<TrialSummary>>, SimError> {
    run_missing(trials, jsonl, threads, on_event)?;
    let (records, _) = records_of_this_build(jsonl)?;
    let mut by_key: HashMap<String, Option<TrialSummary>> =
        records.into_iter().map(|r| (r.key, r.summary.ok())).collect();
    trials.iter().map(|t| Ok(by_key.remove(&t.key()?).flatten())).collect()
}

/// Runs `trials` with the supervisor's limits `safety` enforcing (each
/// trial keeps its own sensor noise) through the study store at `jsonl`
/// ([`summaries`]), and adds up their outcomes. A trial whose run failed
/// has no summary and is not counted.
pub fn enforced(
    trials: &[StudyTrial],
    safety: &SafetyParams,
    jsonl: &Path,
    threads: usize,
    on_event: impl Fn(RunEvent<'_>) + Sync,
) -> Result<EnforcedOutcome, SimError> {
    let set = |cfg: &mut TrialConfig| {
        cfg.safety = SafetyParams { sensor_noise: cfg.safety.sensor_noise, ..safety.clone() };
    };
    let mut out = EnforcedOutcome::default();
    for s in summaries(trials, &set, jsonl, threads, on_event)?.iter().flatten() {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inward_rule_takes_the_largest_limit_that_holds() {
        // 0.013 + 2 * 0.001 = 0.015 holds; 0.014 + 2 * 0.001 does not.
        assert_eq!(largest_inward_limit(0.015, (0.013, 0.001), (0.014, 0.001), 0.001), 0.013);
        assert_eq!(largest_inward_limit(0.015, (0.013, 0.0), (0.014, 0.0), 0.001), 0.014);
        assert_eq!(largest_inward_limit(0.015, (0.013, 0.002), (0.014, 0.002), 0.001), 0.012);
    }

    #[test]
    fn outcomes_add_up() {
        let mut a = EnforcedOutcome::default();
        a.add(true, true, None);
        a.add(true, false, Some(0.002));
        let mut b = EnforcedOutcome::default();
        b.add(false, true, Some(0.004));
        let sum = a.and(&b);
        assert_eq!((sum.trials, sum.reachable, sum.reached, sum.slip_stops), (3, 2, 1, 2));
        assert_eq!(sum.slip_overshoot_m, 0.004);
    }

    #[test]
    fn measuring_trips_nothing_the_limits_are_chosen_for() {
        let p = measuring();
        assert!(p.max_mismatch_rad.is_none());
        assert_eq!(p.reachability, ReachabilityPolicy::Off);
        assert!(p.validate().is_ok(), "{:?}", p.validate());
    }
}
