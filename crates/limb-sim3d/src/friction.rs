//! The 3D controller's friction coefficient (Eq. 12's `mu`), chosen by a
//! stated rule on the 3D tuning set of every 3D world that ran it
//! ([`choose_mu_across`]).
//!
//! The cone of Eq. 12 bounds the *predicted* pad forces; the world's pads
//! then lean further than predicted (each step's linear prediction of a
//! pad's force, Eq. 19, misses by a little, and on the lighter shank pad a
//! little is a lean past the cone the step kept: how far is measured, on
//! the tuning set's page, not predicted). A robot integrator knows the pads' friction coefficient
//! against the limb (the pad material's specification; the 3D world's
//! `SpatialEffectorConfig::friction`, the paper's 0.5) and keeps the lean
//! the pads actually reach within a safety factor of it
//! ([`FRICTION_SAFETY_FACTOR`]); the lean reached is measured (the 3D
//! monitor's friction ratio, `limb_mpc::spatial::SpatialReadings::friction_ratio`)
//! on the tuning set's lifts for each candidate `mu` ([`MU_CANDIDATES`]),
//! and the rule takes the largest candidate whose succeeded lifts all keep
//! within it, with no harm in the set (but a trial harmed at every
//! candidate alike, [`crate::candidates`]): the widest cone whose lifts
//! still leave the pads that factor from slipping.
//!
//! The lean is measured in every 3D world that ran the tuning set (the
//! Rapier world's records, and MuJoCo's, `limb_mpc.mujoco_world3d`, when
//! run): a candidate is admitted only where every world admits it
//! ([`choose_mu_across`]).

use serde::Serialize;

use crate::candidates::{Sweep, alike_names, harmed_alike, harmed_unlike};
use crate::spec::FRICTION_RECOVERY;
use crate::study::{SpatialRecord, SpatialStudyKind, SpatialStudyTrial, tuning_set};

/// The factor the pads' lean is kept below their friction coefficient by:
/// 2, the usual factor of safety against slip of a friction grip (a
/// measured coefficient of skin against a pad material varies by tens of
/// percent with moisture, hair and clothing).
pub const FRICTION_SAFETY_FACTOR: f64 = 2.0;

/// The controller's `mu` the rule chooses among: the paper's 0.15, wider
/// cones in steps of 0.025 to 0.25, then 0.3 and 0.35.
pub const MU_CANDIDATES: [f64; 7] = [0.15, 0.175, 0.2, 0.225, 0.25, 0.3, 0.35];

/// The tuning set ([`tuning_set`]) at each candidate `mu`: the trials the
/// rule reads.
pub fn mu_sweep(stiffness: &[(&str, f64, f64)]) -> Vec<SpatialStudyTrial> {
    let base = tuning_set(stiffness);
    MU_CANDIDATES
        .iter()
        .flat_map(|&mu| {
            base.iter().cloned().map(move |mut t| {
                t.config.qp.mu = mu;
                t
            })
        })
        .collect()
}

/// One candidate's outcome on the tuning set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MuRow {
    /// The controller's friction coefficient.
    pub mu: f64,
    /// Trials run with it.
    pub trials: usize,
    /// Of those, succeeded ([`SpatialRecord::succeeded`]).
    pub succeeded: usize,
    /// Trials with harm ([`crate::study::harm`]), but those harmed at every candidate
    /// alike ([`crate::candidates::harmed_alike`]).
    pub harmed: usize,
    /// The largest measured lean (tangential over normal force) of a
    /// succeeded trial; none when none succeeded.
    pub lean: Option<f64>,
}

impl MuRow {
    /// Whether the rule admits this candidate for pads of friction
    /// coefficient `friction`: no harm, something succeeded, and every
    /// succeeded lift's lean within `friction / FRICTION_SAFETY_FACTOR`.
    pub fn admitted(&self, friction: f64) -> bool {
        self.harmed == 0 && self.lean.is_some_and(|l| l <= friction / FRICTION_SAFETY_FACTOR)
    }
}

/// Each candidate's row, in [`MU_CANDIDATES`]' order, of the tuning
/// set's records of `records` that ran with it at the controller's friction
/// recovery ([`FRICTION_RECOVERY`]; other records, those of realistic
/// sensing among them, are left out), with the trials harmed at every
/// candidate alike.
pub fn mu_rows(records: &[SpatialRecord]) -> Sweep<MuRow> {
    let runs: Vec<Vec<&SpatialRecord>> = MU_CANDIDATES
        .iter()
        .map(|&mu| {
            records
                .iter()
                .filter(|r| r.trial.kind == SpatialStudyKind::Tuning && r.trial.config.qp.mu == mu)
                .filter(|r| r.trial.config.qp.friction_recovery == FRICTION_RECOVERY)
                .collect()
        })
        .collect();
    let alike = harmed_alike(&runs);
    let rows = MU_CANDIDATES
        .iter()
        .zip(&runs)
        .map(|(&mu, of)| {
            let ok: Vec<&&SpatialRecord> = of.iter().filter(|r| r.succeeded()).collect();
            MuRow {
                mu,
                trials: of.len(),
                succeeded: ok.len(),
                harmed: of.iter().filter(|r| harmed_unlike(r, &alike)).count(),
                lean: ok.iter().map(|r| r.summary.extremes.friction_ratio).reduce(f64::max),
            }
        })
        .collect();
    Sweep { rows, harmed_alike: alike_names(&alike) }
}

/// The rule's choice among `rows` for pads of friction coefficient
/// `friction`: the largest admitted candidate ([`MuRow::admitted`]); none
/// when no candidate is admitted.
pub fn choose_mu(rows: &[MuRow], friction: f64) -> Option<f64> {
    choose_mu_across(&[rows], friction)
}

/// The rule over several worlds (each world's rows, [`mu_rows`] of its
/// records, `Sweep::rows`): the largest candidate admitted in every world that ran it;
/// none when no candidate is.
pub fn choose_mu_across(worlds: &[&[MuRow]], friction: f64) -> Option<f64> {
    MU_CANDIDATES
        .iter()
        .copied()
        .filter(|&mu| {
            let rows: Vec<&MuRow> = worlds.iter().filter_map(|w| w.iter().find(|r| r.mu == mu)).collect();
            !rows.is_empty() && rows.iter().all(|r| r.admitted(friction))
        })
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(mu: f64, harmed: usize, lean: Option<f64>) -> MuRow {
        MuRow { mu, trials: 10, succeeded: usize::from(lean.is_some()) * 5, harmed, lean }
    }

    #[test]
    fn the_rule_takes_the_widest_cone_whose_lifts_keep_the_safety_factor() {
        let friction = 0.5;
        let rows = [
            row(0.15, 0, Some(0.21)),
            row(0.2, 0, Some(0.249)),
            row(0.25, 0, Some(0.251)),
            row(0.3, 0, Some(0.24)),
        ];
        // 0.3 is admitted too (its lifts lean less): the largest wins.
        assert_eq!(choose_mu(&rows, friction), Some(0.3));
        assert_eq!(choose_mu(&rows[..3], friction), Some(0.2));
        // Harm rules a candidate out, whatever its lean.
        let harmed = [row(0.15, 0, Some(0.2)), row(0.2, 1, Some(0.2))];
        assert_eq!(choose_mu(&harmed, friction), Some(0.15));
        // Nothing succeeded: no lean read, not admitted.
        assert_eq!(choose_mu(&[row(0.15, 0, None)], friction), None);
        // Slipperier pads admit less.
        assert_eq!(choose_mu(&rows, 0.4), None);
        // Across worlds: admitted in every one.
        let other = [row(0.15, 0, Some(0.2)), row(0.2, 0, Some(0.26)), row(0.3, 0, Some(0.2))];
        assert_eq!(choose_mu_across(&[&rows, &other], friction), Some(0.3));
        let strict = [row(0.15, 0, Some(0.2)), row(0.2, 0, Some(0.26)), row(0.3, 0, Some(0.3))];
        assert_eq!(choose_mu_across(&[&rows, &strict], friction), Some(0.15));
    }

    #[test]
    fn the_sweep_is_the_tuning_set_at_each_candidate() {
        let stiffness = [("medium", 1000.0, 600.0)];
        let base = tuning_set(&stiffness);
        let sweep = mu_sweep(&stiffness);
        assert_eq!(sweep.len(), base.len() * MU_CANDIDATES.len());
        for (k, &mu) in MU_CANDIDATES.iter().enumerate() {
            let part = &sweep[k * base.len()..(k + 1) * base.len()];
            assert!(part.iter().all(|t| t.config.qp.mu == mu));
            assert!(part.iter().zip(&base).all(|(t, b)| t.name == b.name));
        }
    }
}
