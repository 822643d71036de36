//! A realistic-sensing trial against its twin, the same trial with the
//! world's readings as they are ([`sensing_twins`]), and the counts of a
//! set of them ([`SensingCounts`]): the stops and the harm the sensors'
//! errors cause.

use serde::Serialize;

use crate::study::{SENSING_PREFIX, SpatialRecord, SpatialStudyKind, harm};

/// Each realistic-sensing record of `records` with its twin's (the trial
/// of that name, friction coefficient and friction recovery with the world's readings as
/// they are), in `records`' order.
pub fn sensing_twins(records: &[SpatialRecord]) -> Vec<(&SpatialRecord, &SpatialRecord)> {
    records
        .iter()
        .filter(|r| r.trial.kind == SpatialStudyKind::Sensing)
        .filter_map(|r| {
            let name = r.trial.name.strip_prefix(SENSING_PREFIX)?;
            let twin = records.iter().find(|t| {
                t.trial.name == name
                    && t.trial.kind != SpatialStudyKind::Sensing
                    && t.trial.config.qp.mu == r.trial.config.qp.mu
                    && t.trial.config.qp.friction_recovery == r.trial.config.qp.friction_recovery
            })?;
            Some((twin, r))
        })
        .collect()
}

/// The realistic-sensing study's counts (`crate::study::with_realistic_sensing`),
/// each trial against its twin with the world's readings as they are
/// ([`sensing_twins`]).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
pub struct SensingCounts {
    /// Trials with realistic sensing (that have a twin).
    pub trials: usize,
    /// Of those, succeeded ([`SpatialRecord::succeeded`]).
    pub succeeded: usize,
    /// Their twins that succeeded.
    pub twins_succeeded: usize,
    /// Trials that succeeded where their twin did too.
    pub succeeded_with_twin: usize,
    /// Trials stopped by the supervisor whose twin succeeded: the stops
    /// the sensors' errors caused.
    pub stopped_where_twin_succeeded: usize,
    /// ... of them, by the event that stopped each: `(kind, trials)`, in
    /// order of the kind's name.
    pub stops_by_kind: Vec<(String, usize)>,
    /// Trials that succeeded whose twin did not.
    pub succeeded_where_twin_did_not: usize,
    /// Trials with harm ([`harm`]).
    pub harmed: usize,
}

impl SensingCounts {
    /// Count the realistic-sensing records of `records` against their twins.
    pub fn of(records: &[SpatialRecord]) -> Self {
        let twins = sensing_twins(records);
        let mut by_kind = std::collections::BTreeMap::<String, usize>::new();
        let mut c = Self { trials: twins.len(), ..Self::default() };
        for (perfect, noisy) in &twins {
            c.succeeded += usize::from(noisy.succeeded());
            c.twins_succeeded += usize::from(perfect.succeeded());
            c.succeeded_with_twin += usize::from(perfect.succeeded() && noisy.succeeded());
            c.harmed += usize::from(!harm(noisy).is_empty());
            if perfect.succeeded()
                && let Some(kind) = &noisy.summary.safety_stop
            {
                c.stopped_where_twin_succeeded += 1;
                *by_kind.entry(kind.name().to_string()).or_default() += 1;
            }
            c.succeeded_where_twin_did_not += usize::from(noisy.succeeded() && !perfect.succeeded());
        }
        c.stops_by_kind = by_kind.into_iter().collect();
        c
    }
}
