//! The fault study's section of the report.

use limb_sim::evaluation::{FAULT_ANSWER_S, HARM_FORCE_MARGIN_N, fault_verdict};
use limb_sim::study::TrialRecord;
use minijinja::context;

use crate::ReportError;
use crate::templates::render;

/// A normal force above this is a harm event on the studies' contacts
/// (the controller's `f_discomfort` plus the harm margin), N.
pub(super) fn force_harm_limit_n() -> f64 {
    limb_mpc::MpcParams::recommended().f_discomfort_n + HARM_FORCE_MARGIN_N
}

/// The fault study: what tripped, when, the peak normal force and
/// where the leg came to rest, from the records (nothing without them).
pub(super) fn faults_section(records: &[TrialRecord]) -> Result<String, ReportError> {
    let rs: Vec<&TrialRecord> = records.iter().filter(|r| r.trial.study == "faults").collect();
    if rs.is_empty() {
        return Ok(String::new());
    }
    let safety = limb_mpc::SafetyParams::default();
    let mut met: std::collections::BTreeMap<&str, (usize, usize)> = std::collections::BTreeMap::new();
    let mut trials = Vec::new();
    for r in &rs {
        let Ok(s) = &r.summary else {
            trials.push(context! {
                preset => r.trial.preset.name(),
                id => r.trial.id,
                error => r.summary.as_ref().err().map_or("", |e| e),
            });
            continue;
        };
        let v = fault_verdict(&r.trial.config, s);
        let (onset, first, peak, after, answered, ok) =
            (v.onset_s, s.events.first(), v.peak_n, v.after_s, v.answered.label(), v.ok);
        let e = met.entry(r.trial.preset.name()).or_default();
        e.0 += usize::from(ok);
        e.1 += 1;
        trials.push(context! {
            preset => r.trial.preset.name(),
            id => r.trial.id,
            onset => onset.map_or("-".to_string(), |o| format!("{o:.2}")),
            first => first.map_or("none".to_string(), |e| e.kind.name().to_string()),
            at => first.map_or("-".to_string(), |e| format!("{:.2}", e.t_s)),
            after => after.map_or("-".to_string(), |a| format!("{a:.2}")),
            peak => format!("{peak:.1}"),
            lost => s.both_contacts_lost_s.map_or("no".to_string(), |t| format!("**yes** (t = {t:.2} s)")),
            at_rest => s.at_rest.to_string(),
            pose => format!("[{:.3}, {:.3}]", s.final_q_rad[0], s.final_q_rad[1]),
            reached => s.success.to_string(),
            answered => answered,
            met => if ok { "yes" } else { "**no**" },
        });
    }
    let met: Vec<_> = met
        .into_iter()
        .map(|(preset, (m, t))| context! { preset => preset, met => m, trials => t })
        .collect();
    render(
        "planar/faults.md",
        context! {
            force_limit => limb_mpc::MpcParams::recommended().f_discomfort_n.to_string(),
            force_margin => HARM_FORCE_MARGIN_N.to_string(),
            contact_min => safety.contact_min_normal_n.to_string(),
            answer => FAULT_ANSWER_S.to_string(),
            trials => trials,
            met => met,
            bias => bias(&rs),
        },
    )
}

/// Why a force bias present from the start is absorbed rather than
/// detected, for the first fault trial of `rs` with a force bias: at its
/// start pose, the joint moments its bias adds to `J^T f` are of the size
/// of the gravity error of a model whose mass is off by the paper's 15%
/// (computed here from the model; none without such a trial, or when the
/// model cannot be evaluated there).
fn bias(rs: &[&TrialRecord]) -> Option<minijinja::Value> {
    let (r, b) = rs
        .iter()
        .find_map(|r| Some((r, r.trial.config.faults.force_bias_n.as_ref().filter(|b| b.len() == 4)?)))?;
    let model = limb_model::LimbModel::leg();
    let start = &r.trial.config.start_rad;
    let q = limb_model::Vector::from_row_slice(start);
    let (Ok(jac), Ok(g)) = (model.contact_jacobian(&q), model.gravity(&q)) else { return None };
    let tau_bias = jac.transpose() * limb_model::Vector::from_row_slice(b);
    let tau_mass = PAPER_MASS_ERROR * g;
    Some(context! {
        start => format!("{start:?}"),
        bias => b[1].to_string(),
        tau_bias => format!("[{:.1}, {:.1}]", tau_bias[0], tau_bias[1]),
        percent => (100.0 * PAPER_MASS_ERROR).to_string(),
        tau_mass => format!("[{:.1}, {:.1}]", tau_mass[0].abs(), tau_mass[1].abs()),
    })
}

/// The paper's model error in mass (Table I's -15/0/+15%).
const PAPER_MASS_ERROR: f64 = 0.15;
