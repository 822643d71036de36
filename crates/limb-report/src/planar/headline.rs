//! The README's headline table, from the records.

use std::path::Path;

use minijinja::context;

use limb_sim::paper;
use limb_sim::study::TrialRecord;

use super::deviations::count;
use super::records::{of, presets};
use crate::ReportError;
use crate::templates::render;

type Res<T> = Result<T, ReportError>;

/// The marker before the headline table in the README.
pub const HEADLINE_BEGIN: &str = "<!-- results:begin -->";
/// The marker after it.
pub const HEADLINE_END: &str = "<!-- results:end -->";

/// Replace the headline table between its markers in the README at
/// `readme` with the one of `records` (Table I's and the goal study's
/// successes per preset beside the paper's, and the nominal Goal 1
/// trial's slip, R^2 and force); false (the file untouched) when it has no
/// markers, an error when it cannot be read or written.
pub fn refresh_headline(readme: &Path, records: &[TrialRecord]) -> Res<bool> {
    let io = |source: std::io::Error| ReportError::Io { path: readme.display().to_string(), source };
    let (begin, end) = (HEADLINE_BEGIN, HEADLINE_END);
    let ps = presets(records);
    let text = std::fs::read_to_string(readme).map_err(io)?;
    let (Some(a), Some(b)) = (text.find(begin), text.find(end)) else { return Ok(false) };
    if b < a {
        return Ok(false);
    }
    let g1 = paper::TABLE_I[0];
    let presets: Vec<_> = ps
        .iter()
        .map(|p| {
            let nominal = of(records, "robustness", *p).into_iter().find(|r| {
                r.trial.goal_label.as_deref() == Some(g1.label)
                    && r.trial.config.model_mass_factor == 1.0
                    && r.trial.config.model_length_factor == 1.0
                    && r.trial.stiffness == Some(limb_sim::Stiffness::Medium)
            });
            let cell = |f: &dyn Fn(&limb_sim::TrialSummary) -> String| {
                nominal.and_then(|r| r.summary.as_ref().ok()).map_or("-".to_string(), f)
            };
            context! {
                preset => p.name(),
                goals => count(records, "goals", *p),
                table => count(records, "robustness", *p),
                slip => cell(&|s| format!("{:.3}", s.mean_slip_cm)),
                r2 => cell(&|s| s.r2.map_or("-".into(), |v| format!("{v:.4}"))),
                force => cell(&|s| format!("{:.1}", s.max_force_n[0].max(s.max_force_n[1]))),
            }
        })
        .collect();
    let t = render(
        "planar/headline.md",
        context! {
            paper => context! {
                successes => paper::TABLE_I.iter().map(|r| r.successes).sum::<usize>(),
                rows => paper::TABLE_I.len() * paper::TABLE_I_TRIALS,
                slip => g1.slip_cm.0.to_string(),
                trials => paper::TABLE_I_TRIALS,
                r2 => g1.r2.0.to_string(),
                force => g1.mean_max_force_n.0.to_string(),
            },
            presets => presets,
        },
    )?;
    let out = format!("{}{begin}{t}{}", &text[..a], &text[b..]);
    std::fs::write(readme, out).map_err(io)?;
    Ok(true)
}
