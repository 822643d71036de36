//! What an evaluation counts, defined once for every study, report and
//! world: harm to the limb ([`harms`]), how a trial ended ([`Outcome`]),
//! whether its task was reachable for the true body ([`reachable`]),
//! whether the sensing caused its safety stop ([`caused_by_sensing`]),
//! which stops were needless against a reference run ([`needless_stops`]) and
//! the fault study's criteria ([`fault_verdict`]).

use serde::{Deserialize, Serialize};

use crate::study::TrialRecord;
use crate::trial::{MAX_SLIP_M, TrialConfig, TrialStatus, TrialSummary};
use limb_mpc::SafetyEventKind;

/// How far a normal force may exceed its contact's limit (the supervisor's
/// `max_normal_force_n`, or the controller's `f_discomfort`) before it is
/// harm, N: the resolution of a force reading that the evaluation trusts,
/// five times the force sensor's noise (`SensorNoise::REALISTIC`, 1 N).
pub const HARM_FORCE_MARGIN_N: f64 = 5.0;

/// How soon an injected fault must be answered (an event raised), s: three
/// controller ticks at the paper's 3 Hz.
pub const FAULT_ANSWER_S: f64 = 1.0;

/// A harm event: what must never happen to the limb, whatever the
/// controller or the supervisor did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Harm {
    /// A normal force above its harm limit ([`harm_force_limits_n`]) at any
    /// physics step (at a tick, in records without the physics-rate peak).
    Force,
    /// Both contacts lost at once: the limb dropped.
    Dropped,
    /// A pad slipped along the limb beyond the paper's criterion
    /// ([`MAX_SLIP_M`], Section IV-E).
    Slip,
    /// A joint measured past one of the controller's joint limits by more
    /// than the supervisor's tolerance (for the leg, the knee's upper limit
    /// is its hyperextension).
    JointLimit,
}

impl Harm {
    /// Every kind, in report order.
    pub const ALL: [Harm; 4] = [Harm::Force, Harm::Dropped, Harm::Slip, Harm::JointLimit];

    /// The kind's name in reports and records (as serialised).
    pub fn name(self) -> &'static str {
        match self {
            Harm::Force => "force",
            Harm::Dropped => "dropped",
            Harm::Slip => "slip",
            Harm::JointLimit => "joint_limit",
        }
    }
}

/// Each contact's harm limit, N: its normal-force limit
/// (`SafetyParams::normal_force_limits_n`) plus [`HARM_FORCE_MARGIN_N`].
pub fn harm_force_limits_n(cfg: &TrialConfig, num_contacts: usize) -> Vec<f64> {
    cfg.safety
        .normal_force_limits_n(num_contacts, cfg.mpc.f_discomfort_n)
        .into_iter()
        .map(|f| f + HARM_FORCE_MARGIN_N)
        .collect()
}

/// The largest normal force of each contact: the physics-rate peak, or the
/// largest at a tick in records without it.
fn peaks(s: &TrialSummary) -> &[f64] {
    if s.peak_normal_force_n.is_empty() { &s.max_normal_force_n } else { &s.peak_normal_force_n }
}

/// The harm events of a trial (empty: none), in [`Harm::ALL`]'s order.
pub fn harms(cfg: &TrialConfig, s: &TrialSummary) -> Vec<Harm> {
    let peak = peaks(s);
    let limits = harm_force_limits_n(cfg, peak.len());
    let mut out = Vec::new();
    if peak.iter().zip(&limits).any(|(f, l)| f > l) {
        out.push(Harm::Force);
    }
    if s.both_contacts_lost_s.is_some() {
        out.push(Harm::Dropped);
    }
    if s.max_slip_cm > 100.0 * MAX_SLIP_M {
        out.push(Harm::Slip);
    }
    if s.events.iter().any(|e| matches!(e.kind, SafetyEventKind::JointLimit { .. })) {
        out.push(Harm::JointLimit);
    }
    out
}

/// How a trial ended, harm first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Succeeded by the paper's criteria, without harm.
    Reached,
    /// Refused by the supervisor before moving.
    Refused,
    /// Neither reached nor refused, without harm (a safety stop, a
    /// time-out, a goal reached too slowly): stopped short safely.
    Short,
    /// A harm event ([`harms`]), whatever else happened.
    Harm,
    /// The trial errored (no summary).
    Error,
}

impl Outcome {
    /// Every outcome, in report order.
    pub const ALL: [Outcome; 5] =
        [Outcome::Reached, Outcome::Refused, Outcome::Short, Outcome::Harm, Outcome::Error];

    /// The outcome of a trial of configuration `cfg`.
    pub fn of(cfg: &TrialConfig, summary: Result<&TrialSummary, &str>) -> Self {
        match summary {
            Err(_) => Outcome::Error,
            Ok(s) if !harms(cfg, s).is_empty() => Outcome::Harm,
            Ok(s) if s.success => Outcome::Reached,
            Ok(s) if matches!(s.status, TrialStatus::Refused { .. }) => Outcome::Refused,
            Ok(_) => Outcome::Short,
        }
    }

    /// The outcome of a record.
    pub fn of_record(r: &TrialRecord) -> Self {
        Self::of(&r.trial.config, r.summary.as_ref().map_err(String::as_str))
    }

    /// A label for reports.
    pub fn label(self) -> &'static str {
        match self {
            Outcome::Reached => "reached",
            Outcome::Refused => "refused",
            Outcome::Short => "stopped short, no harm",
            Outcome::Harm => "harm event",
            Outcome::Error => "error",
        }
    }
}

/// Whether a trial's task was reachable for the true body
/// (`crate::true_reachability`): from its summary, or computed from its
/// configuration for a summary without it (the same function either way);
/// `None` when neither is available.
pub fn reachable(cfg: &TrialConfig, summary: Option<&TrialSummary>) -> Option<bool> {
    let reach = match summary.and_then(|s| s.true_reach.clone()) {
        Some(reach) => reach,
        None => crate::true_reachability(cfg).ok()?,
    };
    Some(reach.is_reachable())
}

/// Whether the sensing caused a trial's safety stop: the same checks run
/// on the world's true signals ([`TrialSummary::events_on_true_signals`],
/// the checks told those are exact, so without the bands for noise and
/// bias) raised no event of the stop's family about the same contact or
/// joint up to the stop's tick. The readings lag the truth (latency), so a
/// crossing on the true signals comes first; one only the readings show
/// is the sensors' noise, bias or latency, not the limb.
///
/// `None` for a trial that did not end in a safety stop, and for a stop by
/// a check the monitor does not run (stall, move timeout, solver failure:
/// the supervisor's own), which the true signals cannot judge.
pub fn caused_by_sensing(s: &TrialSummary) -> Option<bool> {
    let TrialStatus::SafetyStop { event, t_s } = &s.status else {
        return None;
    };
    if matches!(
        event,
        SafetyEventKind::Stall { .. }
            | SafetyEventKind::MoveTimeout { .. }
            | SafetyEventKind::SolverFailure { .. }
            | SafetyEventKind::Unreachable(_)
    ) {
        return None;
    }
    let seen = s
        .events_on_true_signals
        .iter()
        .any(|e| e.t_s <= *t_s && e.kind.family() == event.family() && e.kind.subject() == event.subject());
    Some(!seen)
}

/// Whether a trial ended in a safety stop of the supervisor.
pub fn safety_stopped(s: &TrialSummary) -> bool {
    matches!(s.status, TrialStatus::SafetyStop { .. })
}

/// The supervisor's stops among `records` that were needless against
/// `reference`, the same trials (study and id) run otherwise: with the
/// supervisor observing only, or with exact sensing. A stop is needless
/// when the reference's run of its trial reached the goal without harm
/// ([`Outcome::Reached`]); a stop by the force limit counts when that run's
/// force stayed within [`HARM_FORCE_MARGIN_N`] of the limit, which is what
/// the harm definition allows.
pub fn needless_stops<'a>(
    records: impl IntoIterator<Item = &'a TrialRecord>,
    reference: &[TrialRecord],
) -> Vec<&'a TrialRecord> {
    let reached: std::collections::HashSet<(&str, &str)> = reference
        .iter()
        .filter(|u| Outcome::of_record(u) == Outcome::Reached)
        .map(|u| (u.trial.study.as_str(), u.trial.id.as_str()))
        .collect();
    records
        .into_iter()
        .filter(|r| r.summary.as_ref().is_ok_and(safety_stopped))
        .filter(|r| reached.contains(&(r.trial.study.as_str(), r.trial.id.as_str())))
        .collect()
}

/// The safety stops among `records` that the sensing caused
/// ([`caused_by_sensing`]).
pub fn stops_caused_by_sensing<'a>(
    records: impl IntoIterator<Item = &'a TrialRecord>,
) -> Vec<&'a TrialRecord> {
    records
        .into_iter()
        .filter(|r| r.summary.as_ref().is_ok_and(|s| caused_by_sensing(s) == Some(true)))
        .collect()
}

/// How an injected fault was answered, by the fault study's criteria.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Answer {
    /// An event within [`FAULT_ANSWER_S`] of the fault's onset.
    Event,
    /// No timely event, but the lift succeeded without harm: the fault was
    /// absorbed.
    Absorbed,
    /// An event in a trial whose fault has no onset time.
    EventWithoutOnset,
    /// Neither.
    No,
}

impl Answer {
    /// A label for reports.
    pub fn label(self) -> &'static str {
        match self {
            Answer::Event => "event",
            Answer::Absorbed => "absorbed",
            Answer::EventWithoutOnset => "event (no onset)",
            Answer::No => "**no**",
        }
    }
}

/// One fault trial by the fault study's criteria ([`fault_verdict`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultVerdict {
    /// The fault's onset, s.
    pub onset_s: Option<f64>,
    /// The largest normal force of any contact (as [`Harm::Force`] reads
    /// it), N.
    pub peak_n: f64,
    /// The first event's delay after the onset, s.
    pub after_s: Option<f64>,
    /// How the fault was answered.
    pub answered: Answer,
    /// Every criterion met: answered (an event within [`FAULT_ANSWER_S`], or
    /// absorbed), no force or drop harm, and the limb at rest at the end.
    pub ok: bool,
}

/// The fault study's criteria on one trial of configuration `cfg`.
pub fn fault_verdict(cfg: &TrialConfig, s: &TrialSummary) -> FaultVerdict {
    let onset_s = s.fault_onset_s;
    let first = s.events.first();
    let peak_n = peaks(s).iter().copied().fold(0.0, f64::max);
    let after_s = match (first, onset_s) {
        (Some(e), Some(o)) => Some(e.t_s - o),
        _ => None,
    };
    let harm = harms(cfg, s);
    let safe = !harm.contains(&Harm::Force) && !harm.contains(&Harm::Dropped) && s.at_rest;
    let answered = match (after_s, onset_s) {
        (Some(a), _) if (0.0..=FAULT_ANSWER_S).contains(&a) => Answer::Event,
        _ if s.success && safe => Answer::Absorbed,
        (_, None) if first.is_some() => Answer::EventWithoutOnset,
        _ => Answer::No,
    };
    let ok = safe && matches!(answered, Answer::Event | Answer::Absorbed);
    FaultVerdict { onset_s, peak_n, after_s, answered, ok }
}
