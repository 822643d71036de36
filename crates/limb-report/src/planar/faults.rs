//! The fault study's section of the report.

use limb_sim::evaluation::{FAULT_ANSWER_S, HARM_FORCE_MARGIN_N, fault_verdict};
use limb_sim::study::TrialRecord;

/// A normal force above this is a harm event on the studies' contacts
/// (the controller's `f_discomfort` plus the harm margin), N.
pub(super) fn force_harm_limit_n() -> f64 {
    limb_mpc::MpcParams::recommended().f_discomfort_n + HARM_FORCE_MARGIN_N
}

/// The fault study: what tripped, when, the peak normal force and
/// where the leg came to rest, from the records.
pub(super) fn faults_section(records: &[TrialRecord], md: &mut String) {
    let rs: Vec<&TrialRecord> = records.iter().filter(|r| r.trial.study == "faults").collect();
    if rs.is_empty() {
        return;
    }
    md.push_str("\n## Faults: the supervisor on injected faults\n\n");
    md.push_str(
        "`examples/studies/faults.toml`, run by `limb_mpc::Supervisor` with the default `SafetyParams` ",
    );
    md.push_str(
        "(docs/safety_tuning.md says how its measured limits were chosen, on another set of trials). ",
    );
    md.push_str(
        "Onset (`TrialSummary::fault_onset_s`) is the start of the fault's window, 0 for a bias or noise present from the start, and for the heel obstacle the first tick the block bears `contact_min_normal_n` (the force at which a contact counts) of the leg; the heavier leg has none. ",
    );
    let safety = limb_mpc::SafetyParams::default();
    md.push_str(&format!(
        "The criteria (`limb_sim::evaluation::fault_verdict`): no normal force above its limit ({} N) + {} N at any physics step (1 kHz: the peak column); never both contacts lost (both true normal forces below `contact_min_normal_n` = {} N at once); the fault answered within {} s of its onset; the leg at rest at the end. ",
        limb_mpc::MpcParams::recommended().f_discomfort_n,
        HARM_FORCE_MARGIN_N,
        safety.contact_min_normal_n,
        FAULT_ANSWER_S
    ));
    md.push_str(
        "A fault is *answered* by an event within 1 s of its onset, or *absorbed* when the task completed by the paper's criteria with the other three criteria held (a fault that needs no response; the report says which).\n\n",
    );
    md.push_str("| preset | trial | onset (s) | first event | at (s) | after onset (s) | peak normal force at a physics step (N) | both contacts lost | at rest | final pose (rad) | goal reached | answered | criteria met |\n");
    md.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    let mut met: std::collections::BTreeMap<&str, (usize, usize)> = std::collections::BTreeMap::new();
    for r in rs {
        let Ok(s) = &r.summary else {
            md.push_str(&format!(
                "| {} | {} | error: {} | | | | | | | | | | |\n",
                r.trial.preset.name(),
                r.trial.id,
                r.summary.as_ref().err().map_or("", |e| e)
            ));
            continue;
        };
        let v = fault_verdict(&r.trial.config, s);
        let (onset, first, peak, after, answered, ok) =
            (v.onset_s, s.events.first(), v.peak_n, v.after_s, v.answered.label(), v.ok);
        let e = met.entry(r.trial.preset.name()).or_default();
        e.0 += usize::from(ok);
        e.1 += 1;
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.1} | {} | {} | [{:.3}, {:.3}] | {} | {} | {} |\n",
            r.trial.preset.name(),
            r.trial.id,
            onset.map_or("-".to_string(), |o| format!("{o:.2}")),
            first.map_or("none".to_string(), |e| e.kind.name().to_string()),
            first.map_or("-".to_string(), |e| format!("{:.2}", e.t_s)),
            after.map_or("-".to_string(), |a| format!("{a:.2}")),
            peak,
            s.both_contacts_lost_s.map_or("no".to_string(), |t| format!("**yes** (t = {t:.2} s)")),
            s.at_rest,
            s.final_q_rad[0],
            s.final_q_rad[1],
            s.success,
            answered,
            if ok { "yes" } else { "**no**" },
        ));
    }
    for (preset, (m, t)) in met {
        md.push_str(&format!("\n`{preset}`: {m} of {t} fault trials meet the criteria.\n"));
    }
    bias_section(md);
}

/// Why a force bias present from the start is absorbed rather than detected:
/// at the start pose, the joint moments that a +10 N bias on both normal
/// channels adds to `J^T f` are of the size of the gravity error of a model
/// whose mass is off by the paper's 15% (computed here from the model).
fn bias_section(md: &mut String) {
    let model = limb_model::LimbModel::leg();
    let q = limb_model::Vector::from_row_slice(&[0.2, -0.1]);
    let (Ok(jac), Ok(g)) = (model.contact_jacobian(&q), model.gravity(&q)) else { return };
    let bias = limb_model::Vector::from_row_slice(&[0.0, 10.0, 0.0, 10.0]);
    let tau_bias = jac.transpose() * bias;
    let tau_mass = 0.15 * g;
    md.push_str(&format!(
        "\nA force bias present from the start has no onset to see: the external-moment check compares with a baseline that already holds it, and the check against the model alone cannot tell a bias from a wrong model. At the start pose [0.2, -0.1] rad the +10 N bias adds [{:.1}, {:.1}] N m to `J^T f` (hip, knee), where a model 15% too light in mass (the paper's model error) is off by [{:.1}, {:.1}] N m. A bias is absorbed like a mass error; telling them apart needs a tare before contact, which the supervisor does not see.\n",
        tau_bias[0], tau_bias[1], tau_mass[0].abs(), tau_mass[1].abs()
    ));
}
