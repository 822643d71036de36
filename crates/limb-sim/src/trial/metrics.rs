//! The paper's metrics (Section IV-E) from a trial's rows: R^2 of each
//! movement and the success criterion.

use crate::trial::config::MAX_SLIP_M;
use crate::trial::record::{TickRow, TrialPhase};
use crate::trial::status::TrialStatus;

/// R^2 of the least-squares line through `(t, y)`.
pub fn r_squared(t: &[f64], y: &[f64]) -> f64 {
    let n = t.len() as f64;
    if t.len() < 3 {
        return f64::NAN;
    }
    let (mt, my) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = t.iter().zip(y).map(|(a, b)| (a - mt) * (b - my)).sum();
    let sxx: f64 = t.iter().map(|a| (a - mt).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    if sxx == 0.0 || syy == 0.0 {
        return f64::NAN;
    }
    sxy * sxy / (sxx * syy)
}

/// R^2 per movement (lift, return) and joint, over the ticks of each move
/// phase.
pub(crate) fn r2_per_move(rows: &[TickRow]) -> [Vec<Option<f64>>; 2] {
    let m = rows.first().map_or(0, |r| r.q_rad.len());
    let mut r2_detail = [vec![None; m], vec![None; m]];
    for (m, phase) in [(0usize, TrialPhase::Lift), (1, TrialPhase::Return)] {
        let pts: Vec<&TickRow> = rows.iter().filter(|r| r.phase == phase).collect();
        let t: Vec<f64> = pts.iter().map(|r| r.t_s).collect();
        for (j, out) in r2_detail[m].iter_mut().enumerate() {
            let y: Vec<f64> = pts.iter().map(|r| r.q_rad[j]).collect();
            let r2 = r_squared(&t, &y);
            *out = r2.is_finite().then_some(r2);
        }
    }
    r2_detail
}

/// How long a movement took, for a failure's text.
fn took(t_s: Option<f64>) -> String {
    t_s.map_or_else(|| "did not end".into(), |t| format!("took {t:.2} s"))
}

/// Why a trial failed the paper's success criterion (Section IV-E), or
/// `None` if it succeeded: it completed, both movements within the time
/// budget, no slip above 1.5 cm.
pub(crate) fn failure(
    status: &TrialStatus,
    lift_time_s: Option<f64>,
    return_time_s: Option<f64>,
    budget: f64,
    max_slip_m: f64,
    rows: &[TickRow],
) -> Option<String> {
    if *status != TrialStatus::Completed {
        Some(format!(
            "trial ended early: {} at t = {:.2} s",
            status.describe(),
            rows.last().map_or(0.0, |r| r.t_s)
        ))
    } else if lift_time_s.is_none_or(|t| t >= budget) {
        Some(format!("lift {}, budget {budget:.2} s", took(lift_time_s)))
    } else if return_time_s.is_none_or(|t| t >= budget) {
        Some(format!("return {}, budget {budget:.2} s", took(return_time_s)))
    } else if max_slip_m > MAX_SLIP_M {
        let t = rows.iter().find(|r| r.slip_m.iter().any(|s| s.abs() > MAX_SLIP_M)).map_or(0.0, |r| r.t_s);
        Some(format!("slip {:.2} cm > 1.5 cm (first at t = {t:.2} s)", max_slip_m * 100.0))
    } else {
        None
    }
}
