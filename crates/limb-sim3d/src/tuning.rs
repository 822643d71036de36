//! The 3D tuning runs ([`runs`]): the trials a change of the 3D
//! controller or supervisor is judged on, and a constant chosen by
//! measuring outcomes is chosen on, before the reported studies are run;
//! and the rule that chooses the angle observer's gain on them
//! ([`choose_angle_filter`]).
//!
//! The observer blends each measured angle with the controller's
//! prediction of it; a lower gain filters more noise and trusts the model
//! more. No sensor figure fixes it, so it is measured: the tuning set with
//! realistic sensing at each of [`ANGLE_FILTER_CANDIDATES`] (the planar
//! population's candidates; the planar rule chose 0.5 there). The rule:
//! among the candidates with no harm in any world that ran them, the one
//! with the most lifts that succeed where their twin with exact readings
//! succeeds, over all worlds; on a tie, the one nearest the raw reading
//! (off, then the largest gain), which trusts the model least. A trial
//! harmed at every candidate alike is left out of the harm
//! ([`crate::candidates`]).

use serde::Serialize;

use crate::candidates::{Sweep, alike_names, harmed_alike, harmed_unlike};
use crate::friction::mu_sweep;
use crate::recovery::recovery_sweep;
use crate::spec::FRICTION_RECOVERY;
use crate::study::{SpatialRecord, SpatialStudyKind, SpatialStudyTrial, tuning_set, with_realistic_sensing};
use crate::twins::SensingCounts;

/// The angle observer's candidate gains, the raw reading (None) first.
pub const ANGLE_FILTER_CANDIDATES: [Option<f64>; 4] = [None, Some(0.7), Some(0.5), Some(0.3)];

/// The tuning set ([`tuning_set`]) at each candidate friction coefficient
/// ([`mu_sweep`]) and, at the controller's own
/// ([`crate::trial::CONTROLLER_MU`]), again with realistic sensing
/// ([`with_realistic_sensing`]) at each candidate observer gain, where a
/// change meant for noisy sensors is judged; then both at each other
/// candidate friction recovery ([`recovery_sweep`]).
pub fn runs(stiffness: &[(&str, f64, f64)]) -> Vec<SpatialStudyTrial> {
    let mut out = mu_sweep(stiffness);
    let noisy = with_realistic_sensing(&tuning_set(stiffness));
    for gain in ANGLE_FILTER_CANDIDATES {
        out.extend(noisy.iter().cloned().map(|mut t| {
            t.config.angle_filter_gain = gain;
            t
        }));
    }
    out.extend(recovery_sweep(stiffness));
    out
}

/// One candidate gain's outcome in one world: the realistic-sensing
/// counts of its trials against their twins.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GainRow {
    /// The gain (None: off).
    pub gain: Option<f64>,
    /// Its trials' counts, `harmed` leaving out the trials harmed at every
    /// candidate alike ([`crate::candidates::harmed_alike`]).
    pub counts: SensingCounts,
}

/// The records of `records` at the controller's friction recovery whose
/// realistic-sensing trials ran with the observer at `gain` (the trials with
/// readings as they are, their twins, all kept).
pub fn at_gain(records: &[SpatialRecord], gain: Option<f64>) -> Vec<SpatialRecord> {
    records
        .iter()
        .filter(|r| {
            r.trial.config.qp.friction_recovery == FRICTION_RECOVERY
                && (r.trial.kind != SpatialStudyKind::Sensing || r.trial.config.angle_filter_gain == gain)
        })
        .cloned()
        .collect()
}

/// The realistic-sensing records of `rs`.
fn noisy(rs: &[SpatialRecord]) -> Vec<&SpatialRecord> {
    rs.iter().filter(|r| r.trial.kind == SpatialStudyKind::Sensing).collect()
}

/// Each candidate's row, in [`ANGLE_FILTER_CANDIDATES`]' order, of the
/// realistic-sensing records of `records` that ran with it at the
/// controller's friction recovery (with the twins they are counted
/// against), with the realistic-sensing trials harmed at every candidate
/// alike.
pub fn gain_rows(records: &[SpatialRecord]) -> Sweep<GainRow> {
    let of: Vec<Vec<SpatialRecord>> =
        ANGLE_FILTER_CANDIDATES.iter().map(|&gain| at_gain(records, gain)).collect();
    let alike = harmed_alike(&of.iter().map(|rs| noisy(rs)).collect::<Vec<_>>());
    let rows = ANGLE_FILTER_CANDIDATES
        .iter()
        .zip(&of)
        .map(|(&gain, rs)| {
            let mut counts = SensingCounts::of(rs);
            counts.harmed = noisy(rs).into_iter().filter(|r| harmed_unlike(r, &alike)).count();
            GainRow { gain, counts }
        })
        .collect();
    Sweep { rows, harmed_alike: alike_names(&alike) }
}

/// The rule (the module's doc) over each world's rows ([`gain_rows`]);
/// `None` inside: off. The outer `None`: no candidate ran without harm in
/// every world.
pub fn choose_angle_filter(worlds: &[&[GainRow]]) -> Option<Option<f64>> {
    let mut best: Option<(Option<f64>, usize)> = None;
    for gain in ANGLE_FILTER_CANDIDATES {
        let rows: Vec<&GainRow> =
            worlds.iter().filter_map(|w| w.iter().find(|r| r.gain == gain && r.counts.trials > 0)).collect();
        if rows.is_empty() || rows.iter().any(|r| r.counts.harmed > 0) {
            continue;
        }
        let kept: usize = rows.iter().map(|r| r.counts.succeeded_with_twin).sum();
        if best.is_none_or(|(_, b)| kept > b) {
            best = Some((gain, kept));
        }
    }
    best.map(|(g, _)| g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recovery::RECOVERY_CANDIDATES;

    fn row(gain: Option<f64>, kept: usize, harmed: usize) -> GainRow {
        GainRow {
            gain,
            counts: SensingCounts {
                trials: 10,
                succeeded_with_twin: kept,
                harmed,
                ..SensingCounts::default()
            },
        }
    }

    #[test]
    fn the_rule_keeps_the_most_lifts_without_harm_and_trusts_the_model_least_on_a_tie() {
        let w = [row(None, 5, 0), row(Some(0.7), 7, 0), row(Some(0.5), 7, 0), row(Some(0.3), 9, 1)];
        assert_eq!(choose_angle_filter(&[&w]), Some(Some(0.7)));
        // Harm in any world rules a candidate out.
        let other = [row(None, 0, 0), row(Some(0.7), 9, 1), row(Some(0.5), 2, 0), row(Some(0.3), 9, 0)];
        assert_eq!(choose_angle_filter(&[&w, &other]), Some(Some(0.5)));
        // A tie goes to the raw reading.
        let tie = [row(None, 7, 0), row(Some(0.7), 7, 0)];
        assert_eq!(choose_angle_filter(&[&tie]), Some(None));
        let all_harm = [row(None, 7, 1)];
        assert_eq!(choose_angle_filter(&[&all_harm]), None);
    }

    #[test]
    fn the_runs_are_the_sweep_and_the_sensing_trials_at_each_gain() {
        let stiffness = [("medium", 1000.0, 600.0)];
        let base = tuning_set(&stiffness);
        let r = runs(&stiffness);
        assert_eq!(
            r.len(),
            base.len()
                * (crate::friction::MU_CANDIDATES.len()
                    + ANGLE_FILTER_CANDIDATES.len()
                    + 2 * (RECOVERY_CANDIDATES.len() - 1))
        );
        for gain in ANGLE_FILTER_CANDIDATES {
            let of = r
                .iter()
                .filter(|t| t.kind == SpatialStudyKind::Sensing && t.config.angle_filter_gain == gain)
                .filter(|t| t.config.qp.friction_recovery == FRICTION_RECOVERY);
            assert_eq!(of.count(), base.len());
        }
    }
}
