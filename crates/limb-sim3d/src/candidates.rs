//! What the rules that choose a 3D constant among candidates on the tuning
//! set share ([`harmed_alike`]): a rule rules out a candidate whose trials
//! harm, but a trial harmed at every candidate alike (the same trial, run
//! at each, harmed each time) tells the candidates nothing apart: its harm
//! is the tuning set's own, shown beside the rule's rows, and each rule
//! judges the candidates on the rest. A rule's rows in one world come as
//! a [`Sweep`]: one row per candidate and, once, the trials harmed alike.

use std::collections::BTreeSet;

use serde::Serialize;

use crate::study::{SpatialRecord, SpatialStudyKind, harm};

/// A rule's rows in one world: one per candidate, in the rule's order, and
/// the trials harmed at every candidate alike (the tuning set's own harm,
/// left out of each row's), by name.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sweep<R> {
    /// One row per candidate.
    pub rows: Vec<R>,
    /// The trials harmed at every candidate alike ([`harmed_alike`]).
    pub harmed_alike: Vec<String>,
}

/// A trial across the candidates' runs: its study and its name.
pub type TrialId = (SpatialStudyKind, String);

/// The trial a record ran.
pub fn trial_id(r: &SpatialRecord) -> TrialId {
    (r.trial.kind, r.trial.name.clone())
}

/// The trials harmed in every one of `runs` (each candidate's records that
/// ran): harm no candidate avoids. Empty when fewer than two candidates
/// ran (one candidate's harm is its own).
pub fn harmed_alike(runs: &[Vec<&SpatialRecord>]) -> BTreeSet<TrialId> {
    let ran: Vec<&Vec<&SpatialRecord>> = runs.iter().filter(|r| !r.is_empty()).collect();
    if ran.len() < 2 {
        return BTreeSet::new();
    }
    let harmed = |run: &Vec<&SpatialRecord>| -> BTreeSet<TrialId> {
        run.iter().filter(|r| !harm(r).is_empty()).map(|r| trial_id(r)).collect()
    };
    let mut alike = harmed(ran[0]);
    for run in &ran[1..] {
        let other = harmed(run);
        alike.retain(|id| other.contains(id));
    }
    alike
}

/// Whether `r` harmed, not counting a trial of `alike`.
pub fn harmed_unlike(r: &SpatialRecord, alike: &BTreeSet<TrialId>) -> bool {
    !harm(r).is_empty() && !alike.contains(&trial_id(r))
}

/// The names of `alike`'s trials, in order.
pub fn alike_names(alike: &BTreeSet<TrialId>) -> Vec<String> {
    alike.iter().map(|(_, name)| name.clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::fixtures::tuning_record as rec;

    #[test]
    fn harm_at_every_candidate_is_alike_and_the_rest_is_each_candidates_own() {
        let a = [rec("t1", true), rec("t2", true), rec("t3", false)];
        let b = [rec("t1", true), rec("t2", false), rec("t3", false)];
        let runs = vec![a.iter().collect::<Vec<_>>(), b.iter().collect()];
        let alike = harmed_alike(&runs);
        assert_eq!(alike_names(&alike), vec!["t1".to_string()]);
        assert!(
            !harmed_unlike(&a[0], &alike) && harmed_unlike(&a[1], &alike) && !harmed_unlike(&a[2], &alike)
        );
        // One candidate alone: its harm is its own.
        assert!(harmed_alike(&runs[..1]).is_empty());
        // A candidate that did not run is not a witness.
        assert_eq!(harmed_alike(&[runs[0].clone(), Vec::new()]).len(), 0);
    }
}
