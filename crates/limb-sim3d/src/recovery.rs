//! How fast the 3D controller brings a pad that leans beyond its cone back
//! inside (`limb_mpc::spatial::SpatialQpParams::friction_recovery`), chosen
//! by a stated rule on the 3D tuning set of every 3D world that ran it
//! ([`choose_recovery`]).
//!
//! A pad's measured lean `|f_t| / N` leaves the controller's cone (Eq. 12 at
//! `mu`) when the world's forces differ from the linear prediction the last
//! step kept inside it, and when the sensors read it with noise. Eq. 12 as
//! written then asks the next step to bring the pad back inside at once;
//! where the step limit cannot, the QP is infeasible, the paper's answer is
//! no step (which leaves the lean where it is) and the supervisor stops the
//! lift after `SafetyParams::solver_failure_ticks` such ticks. Asking only
//! that the lean not grow is never worse than that no step, but lets the
//! prediction's error ratchet the lean up step by step towards the pads'
//! true friction. In between, a step must remove the share `r` of the
//! excess, which to first order shrinks it by `1 - r` a step, so the lean
//! settles within `e / r` of the cone for a per-step prediction error `e`.
//!
//! No sensor figure fixes `e`, so `r` is measured: the tuning set, with the
//! world's readings as they are and with realistic sensing, at each of
//! [`RECOVERY_CANDIDATES`]. The rule: a candidate is admitted in a world
//! when none of its trials there harms (but a trial harmed at every
//! candidate alike, [`crate::candidates`]) and its succeeded lifts keep the
//! pads' measured lean within the pads' friction over
//! [`FRICTION_SAFETY_FACTOR`] (the bound the friction coefficient's own rule
//! keeps, [`crate::friction`]); among the candidates admitted in every world
//! that ran them, the one with the most succeeded trials over all worlds,
//! a tie going to the largest share (nearest Eq. 12 as written).

use serde::Serialize;

use crate::candidates::{Sweep, alike_names, harmed_alike, harmed_unlike};
use crate::friction::FRICTION_SAFETY_FACTOR;
use crate::spec::{ANGLE_FILTER_GAIN, CONTROLLER_MU, FRICTION_RECOVERY};
use crate::study::{SpatialRecord, SpatialStudyKind, SpatialStudyTrial, tuning_set, with_realistic_sensing};
use crate::twins::SensingCounts;

/// The shares the rule chooses among, Eq. 12 as written (1) first.
pub const RECOVERY_CANDIDATES: [f64; 5] = [1.0, 0.75, 0.5, 0.25, 0.0];

/// The tuning set ([`tuning_set`]) and its realistic-sensing twins
/// ([`with_realistic_sensing`]) at each candidate but the controller's own
/// ([`FRICTION_RECOVERY`]), whose trials the friction coefficient's sweep
/// (at [`CONTROLLER_MU`]) and the observer's (at [`ANGLE_FILTER_GAIN`])
/// already run.
pub fn recovery_sweep(stiffness: &[(&str, f64, f64)]) -> Vec<SpatialStudyTrial> {
    let base = tuning_set(stiffness);
    let both: Vec<SpatialStudyTrial> = base.iter().cloned().chain(with_realistic_sensing(&base)).collect();
    RECOVERY_CANDIDATES
        .iter()
        .filter(|&&r| r != FRICTION_RECOVERY)
        .flat_map(|&r| {
            both.iter().cloned().map(move |mut t| {
                t.config.qp.friction_recovery = r;
                t
            })
        })
        .collect()
}

/// One candidate's outcome on the tuning set in one world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecoveryRow {
    /// The share.
    pub recovery: f64,
    /// Trials with the world's readings as they are.
    pub trials: usize,
    /// Of those, succeeded ([`SpatialRecord::succeeded`]).
    pub succeeded: usize,
    /// Of those, with harm ([`crate::study::harm`]), but those harmed at
    /// every candidate alike ([`crate::candidates::harmed_alike`]).
    pub harmed: usize,
    /// The largest measured lean of a succeeded one; none when none did.
    pub lean: Option<f64>,
    /// The realistic-sensing trials against those twins (`harmed` as
    /// above).
    pub sensing: SensingCounts,
}

impl RecoveryRow {
    /// Whether the rule admits this candidate for pads of friction
    /// coefficient `friction`: no harm with either sensing, something
    /// succeeded, and every succeeded lift's lean within `friction /
    /// FRICTION_SAFETY_FACTOR`.
    pub fn admitted(&self, friction: f64) -> bool {
        self.harmed == 0
            && self.sensing.harmed == 0
            && self.lean.is_some_and(|l| l <= friction / FRICTION_SAFETY_FACTOR)
    }

    /// Its succeeded trials with either sensing.
    pub fn succeeded_all(&self) -> usize {
        self.succeeded + self.sensing.succeeded
    }
}

/// Each candidate's row, in [`RECOVERY_CANDIDATES`]' order, of the records
/// of `records` that ran the tuning set with it at the controller's
/// friction coefficient (and their realistic-sensing twins at the
/// observer's gain); other records are left out. The trials harmed at
/// every candidate alike are those harmed so with either sensing.
pub fn recovery_rows(records: &[SpatialRecord]) -> Sweep<RecoveryRow> {
    let of: Vec<Vec<SpatialRecord>> = RECOVERY_CANDIDATES
        .iter()
        .map(|&recovery| {
            records
                .iter()
                .filter(|r| {
                    let c = &r.trial.config;
                    c.qp.mu == CONTROLLER_MU
                        && c.qp.friction_recovery == recovery
                        && match r.trial.kind {
                            SpatialStudyKind::Tuning => true,
                            SpatialStudyKind::Sensing => c.angle_filter_gain == ANGLE_FILTER_GAIN,
                            _ => false,
                        }
                })
                .cloned()
                .collect()
        })
        .collect();
    let alike = harmed_alike(&of.iter().map(|rs| rs.iter().collect()).collect::<Vec<_>>());
    let rows = RECOVERY_CANDIDATES
        .iter()
        .zip(&of)
        .map(|(&recovery, rs)| {
            let exact: Vec<&SpatialRecord> =
                rs.iter().filter(|r| r.trial.kind == SpatialStudyKind::Tuning).collect();
            let ok: Vec<&&SpatialRecord> = exact.iter().filter(|r| r.succeeded()).collect();
            let mut sensing = SensingCounts::of(rs);
            sensing.harmed = rs
                .iter()
                .filter(|r| r.trial.kind == SpatialStudyKind::Sensing && harmed_unlike(r, &alike))
                .count();
            RecoveryRow {
                recovery,
                trials: exact.len(),
                succeeded: ok.len(),
                harmed: exact.iter().filter(|r| harmed_unlike(r, &alike)).count(),
                lean: ok.iter().map(|r| r.summary.extremes.friction_ratio).reduce(f64::max),
                sensing,
            }
        })
        .collect();
    Sweep { rows, harmed_alike: alike_names(&alike) }
}

/// The rule (the module's doc) over each world's rows ([`recovery_rows`])
/// for pads of friction coefficient `friction`; none when no candidate is
/// admitted in every world that ran it.
pub fn choose_recovery(worlds: &[&[RecoveryRow]], friction: f64) -> Option<f64> {
    let mut best: Option<(f64, usize)> = None;
    for recovery in RECOVERY_CANDIDATES {
        let rows: Vec<&RecoveryRow> =
            worlds.iter().filter_map(|w| w.iter().find(|r| r.recovery == recovery && r.trials > 0)).collect();
        if rows.is_empty() || !rows.iter().all(|r| r.admitted(friction)) {
            continue;
        }
        let succeeded: usize = rows.iter().map(|r| r.succeeded_all()).sum();
        if best.is_none_or(|(_, b)| succeeded > b) {
            best = Some((recovery, succeeded));
        }
    }
    best.map(|(r, _)| r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(recovery: f64, succeeded: usize, harmed: usize, lean: Option<f64>) -> RecoveryRow {
        RecoveryRow {
            recovery,
            trials: 10,
            succeeded,
            harmed,
            lean,
            sensing: SensingCounts { trials: 10, succeeded, ..SensingCounts::default() },
        }
    }

    #[test]
    fn the_rule_takes_the_most_lifts_within_the_safety_factor_and_ties_to_eq_12() {
        let f = 0.5;
        let w = [
            row(1.0, 5, 0, Some(0.2)),
            row(0.75, 7, 0, Some(0.22)),
            row(0.5, 7, 0, Some(0.24)),
            row(0.25, 9, 0, Some(0.3)),
            row(0.0, 9, 1, Some(0.2)),
        ];
        // 0.25 leans past 0.25, 0 harms; 0.75 and 0.5 tie: the larger share.
        assert_eq!(choose_recovery(&[&w], f), Some(0.75));
        // A world where 0.75 harms under sensing rules it out everywhere.
        let mut other = w.clone();
        other[1].sensing.harmed = 1;
        assert_eq!(choose_recovery(&[&w, &other], f), Some(0.5));
        // Nothing succeeded: no lean, not admitted.
        assert_eq!(choose_recovery(&[&[row(1.0, 0, 0, None)]], f), None);
        // Slipperier pads admit less.
        assert_eq!(choose_recovery(&[&w], 0.42), Some(1.0));
    }

    #[test]
    fn the_sweep_is_the_tuning_set_and_its_sensing_twins_at_each_other_candidate() {
        let stiffness = [("medium", 1000.0, 600.0)];
        let base = tuning_set(&stiffness);
        let sweep = recovery_sweep(&stiffness);
        assert_eq!(sweep.len(), 2 * base.len() * (RECOVERY_CANDIDATES.len() - 1));
        for r in RECOVERY_CANDIDATES {
            let of: Vec<_> = sweep.iter().filter(|t| t.config.qp.friction_recovery == r).collect();
            let expected = if r == FRICTION_RECOVERY { 0 } else { 2 * base.len() };
            assert_eq!(of.len(), expected, "{r}");
            assert!(of.iter().all(|t| t.config.qp.mu == CONTROLLER_MU));
        }
    }
}
