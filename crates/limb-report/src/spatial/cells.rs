//! The pages' cells and lists: how a trial's forces, an observer gain, a
//! set of values and Table I's goals are written.

use limb_sim3d::study::SpatialRecord;

/// A trial's peak normal force (N) and largest slip (cm) as two table
/// cells; none for a refused trial, whose limb was never taken.
pub(crate) fn measured(s: &limb_sim3d::SpatialTrialSummary) -> String {
    if s.refused {
        "- | -".to_string()
    } else {
        format!("{:.1} | {:.2}", s.max_normal_force_n, 100.0 * s.max_slip_m)
    }
}

/// An observer gain as the pages write it.
pub(crate) fn gain_name(g: Option<f64>) -> String {
    g.map_or("off".to_string(), |g| g.to_string())
}

/// The distinct values, ascending, as "a, b, c".
pub(crate) fn listed(values: impl Iterator<Item = f64>) -> String {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", ")
}

/// Table I's goals as "g1 [..], g2 [..]", by the trials' names' prefix.
pub(crate) fn table_goals(table: &[&SpatialRecord]) -> String {
    let mut seen: Vec<(String, Vec<f64>)> = Vec::new();
    for r in table {
        let label = r.trial.name.split("-k").next().unwrap_or(&r.trial.name).to_string();
        if !seen.iter().any(|(l, _)| *l == label) {
            seen.push((label, r.trial.config.q_goal_rad.clone()));
        }
    }
    seen.iter().map(|(l, g)| format!("{l} {g:?}")).collect::<Vec<_>>().join(", ")
}
