//! The population section of `docs/results.md` and its plot: each
//! trial classified by whether its task was reachable for the true body
//! (`limb_sim::true_reachability`) and how it ended, identification off and
//! on, with outcome against true body mass and height.

use std::collections::HashSet;
use std::path::Path;

use minijinja::context;

use limb_mpc::SafetyEventKind;
use limb_sim::TrialStatus;
use limb_sim::evaluation::{self, HARM_FORCE_MARGIN_N, Harm, Outcome, harms};
use limb_sim::study::TrialRecord;
use limb_sim::trial::MAX_SLIP_M;

use super::records::ok;
use crate::templates::render;

type Res<T> = Result<T, crate::ReportError>;

/// A trial's true-body reachability (if known) and outcome.
type Row = (Option<bool>, Outcome);

/// The population studies, identification off and on.
pub const STUDIES: [&str; 2] = ["population", "population_id"];

/// Whether a record's task was reachable for the true body
/// ([`limb_sim::evaluation::reachable`]).
pub fn reachable(r: &TrialRecord) -> Option<bool> {
    limb_sim::evaluation::reachable(&r.trial.config, r.summary.as_ref().ok())
}

/// Why goals the true body cannot hold were reached all the same: the
/// reasons the true-body test gave, and the friction the lifts leaned on
/// against the controller's `mu` and the pads' friction (none without such
/// goals).
fn anyway(records: &[TrialRecord]) -> Option<minijinja::Value> {
    let study = STUDIES.first()?;
    let rs: Vec<&TrialRecord> = records.iter().filter(|r| r.trial.study == *study).collect();
    let ratio = |r: &TrialRecord| {
        r.summary.as_ref().ok().map(|s| s.max_friction_ratio.iter().copied().fold(0.0, f64::max))
    };
    let mut reasons = std::collections::BTreeMap::<String, usize>::new();
    let (mut anyway_ratio, mut reached_ratio) = (Vec::new(), Vec::new());
    for r in &rs {
        let (Ok(s), Some(reach)) = (r.summary.as_ref(), reachable(r)) else { continue };
        if !s.success {
            continue;
        }
        if reach {
            reached_ratio.extend(ratio(r));
        } else {
            anyway_ratio.extend(ratio(r));
            if let Some(limb_sim::TrueReach::Unreachable(u)) = &s.true_reach {
                *reasons.entry(format!("{:?}", u.reason)).or_default() += 1;
            }
        }
    }
    if anyway_ratio.is_empty() {
        return None;
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let mu: Vec<f64> = rs.iter().map(|r| r.trial.config.mpc.mu).collect();
    let pads: Vec<f64> = rs.iter().map(|r| r.trial.config.world.effector.friction).collect();
    let span =
        |v: &[f64]| (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(0.0, f64::max));
    let ((mu_lo, mu_hi), (pad_lo, pad_hi)) = (span(&mu), span(&pads));
    let lowest = anyway_ratio.iter().copied().fold(f64::INFINITY, f64::min);
    Some(context! {
        study => study,
        count => anyway_ratio.len(),
        reasons => reasons.iter().map(|(k, v)| format!("{k}: {v}")).collect::<Vec<_>>().join(", "),
        mu => if mu_lo == mu_hi { format!("{mu_lo}") } else { format!("{mu_lo}-{mu_hi}") },
        pads => format!("{pad_lo:.2}-{pad_hi:.2}"),
        median => format!("{:.3}", median(&mut anyway_ratio)),
        reached_median => format!("{:.3}", median(&mut reached_ratio)),
        reached => reached_ratio.len(),
        lowest => format!("{lowest:.3}"),
        above => reached_ratio.iter().filter(|&&v| v >= lowest).count(),
    })
}

fn frac(k: usize, n: usize) -> String {
    if n == 0 { "-".into() } else { format!("{k}/{n} ({:.1}%)", 100.0 * k as f64 / n as f64) }
}

/// The sensing of the population records when it is
/// `SensorErrors::realistic()` throughout (their per-trial biases drawn
/// within its bounds; none otherwise), and the angle observer's gains as
/// the records hold them.
fn sensing(records: &[TrialRecord]) -> (Option<minijinja::Value>, String) {
    let pop: Vec<&TrialRecord> =
        records.iter().filter(|r| STUDIES.contains(&r.trial.study.as_str())).collect();
    let e = limb_sim::SensorErrors::realistic();
    let realistic = pop.iter().all(|r| {
        let f = &r.trial.config.faults;
        f.force_noise_n == [e.force_noise_n; 2]
            && f.angle_noise_rad == e.angle_noise_rad
            && f.contact_noise_m == e.contact_noise_m
            && f.latency_ticks == e.latency_ticks
            && f.force_bias_n.as_ref().is_some_and(|b| b.iter().all(|v| v.abs() <= e.force_bias_n))
            && f.angle_bias_rad.iter().all(|v| v.abs() <= e.angle_bias_rad)
    });
    let gains: std::collections::BTreeSet<String> = pop
        .iter()
        .map(|r| r.trial.config.angle_filter_gain.map_or("off".into(), |g| g.to_string()))
        .collect();
    let realistic = realistic.then(|| {
        context! {
            force_noise => e.force_noise_n.to_string(),
            force_bias => e.force_bias_n.to_string(),
            angle_noise => e.angle_noise_rad.to_string(),
            angle_bias => e.angle_bias_rad.to_string(),
            contact_noise => e.contact_noise_m.to_string(),
            latency => e.latency_ticks,
        }
    });
    (realistic, gains.into_iter().collect::<Vec<_>>().join(", "))
}

/// This build's records in `folder` that `keep`; empty without them.
fn reference(folder: &Path, keep: impl Fn(&TrialRecord) -> bool) -> Res<Vec<TrialRecord>> {
    let (rs, _) = super::records::of_folder(folder)?;
    Ok(rs.into_iter().filter(|r| keep(r)).collect())
}

/// `n (k of reachable goals)` of the stops `of`, `-` without a reference.
fn count_with_reachable(of: &[&TrialRecord], have_reference: bool) -> String {
    if !have_reference {
        return "-".into();
    }
    let reachable = of.iter().filter(|r| reachable(r) == Some(true)).count();
    format!("{} ({reachable} of reachable goals)", of.len())
}

/// The (study, id) of the runs among `reference` that `keep`.
fn ids_of(reference: &[TrialRecord], keep: impl Fn(&TrialRecord) -> bool) -> HashSet<(&str, &str)> {
    reference.iter().filter(|u| keep(u)).map(|u| (u.trial.study.as_str(), u.trial.id.as_str())).collect()
}

/// The trials among `of` whose id is in `ids`.
fn among<'a>(of: &[&'a TrialRecord], ids: &HashSet<(&str, &str)>) -> Vec<&'a TrialRecord> {
    of.iter().copied().filter(|r| ids.contains(&(r.trial.study.as_str(), r.trial.id.as_str()))).collect()
}

/// Whether a run's contact check on the world's true signals fired
/// ([`limb_sim::TrialSummary::events_on_true_signals`] holds a
/// `ContactLost`): a pad's true normal force below `f_break` for the
/// check's ticks, in a run that may still have completed.
fn lost_contact(r: &TrialRecord) -> bool {
    r.summary.as_ref().is_ok_and(|s| {
        s.events_on_true_signals.iter().any(|e| matches!(e.kind, SafetyEventKind::ContactLost { .. }))
    })
}

/// The bounds of the mass and height columns: the tertiles of the drawn
/// population's range (`BodyDistribution::default()`), rounded to the kg
/// and the cm.
fn tertiles() -> ([f64; 2], [f64; 2]) {
    let d = limb_sim::BodyDistribution::default();
    let third = |[lo, hi]: [f64; 2], k: f64, scale: f64| ((lo + (hi - lo) * k / 3.0) * scale).round() / scale;
    (
        [third(d.body_mass_kg, 1.0, 1.0), third(d.body_mass_kg, 2.0, 1.0)],
        [third(d.height_m, 1.0, 100.0), third(d.height_m, 2.0, 100.0)],
    )
}

/// The section (nothing without population records), its plot drawn
/// into `docs`; the wall time of the last whole run of the two studies
/// from `sources.runs`; the needless stops and the stops the sensing
/// changes against the reference runs `sources` names.
pub(super) fn population(records: &[TrialRecord], sources: &super::Sources<'_>, docs: &Path) -> Res<String> {
    // The section is about this project's controller and supervisor: the
    // `recommended` preset's records only (another preset's would double
    // every count).
    let records: Vec<TrialRecord> =
        records.iter().filter(|r| r.trial.preset == limb_mpc::Preset::Recommended).cloned().collect();
    let records = records.as_slice();
    if !records.iter().any(|r| STUDIES.contains(&r.trial.study.as_str())) {
        return Ok(String::new());
    }
    let dist = limb_sim::BodyDistribution::default();
    let (realistic, gains) = sensing(records);
    let run = sources.runs.join(format!("run-recommended-{}.json", STUDIES.join("+")));
    let wall = super::records::run_file(&run)?.map(|v| {
        let (n, wall) = (v["trials"].as_u64().unwrap_or(0), v["wall_s"].as_f64().unwrap_or(f64::NAN));
        context! {
            total => format!("{wall:.1}"),
            trials => n,
            threads => format!("{} thread{}", v["threads"], if v["threads"].as_u64() == Some(1) { "" } else { "s" }),
            per_study => format!("{:.1}", wall / STUDIES.len() as f64),
            per_study_trials => n / STUDIES.len() as u64,
        }
    });
    let of_study =
        |study: &str| -> Vec<&TrialRecord> { records.iter().filter(|r| r.trial.study == study).collect() };
    let mut outcomes = Vec::new();
    for study in STUDIES {
        let rs = of_study(study);
        if rs.is_empty() {
            continue;
        }
        let bodies: std::collections::BTreeSet<&str> =
            rs.iter().filter_map(|r| r.trial.id.split('-').next()).collect();
        let rows: Vec<Row> = rs.iter().map(|r| (reachable(r), Outcome::of_record(r))).collect();
        let n = |f: &dyn Fn(&Row) -> bool| rows.iter().filter(|x| f(x)).count();
        let reach = n(&|x| x.0 == Some(true));
        let unreach = n(&|x| x.0 == Some(false));
        outcomes.push(context! {
            study => study,
            trials => rs.len(),
            bodies => bodies.len(),
            reachable => reach,
            reached => frac(n(&|x| x.0 == Some(true) && x.1 == Outcome::Reached), reach),
            refused => n(&|x| x.0 == Some(true) && x.1 == Outcome::Refused),
            unreachable => unreach,
            safe => frac(n(&|x| x.0 == Some(false) && matches!(x.1, Outcome::Refused | Outcome::Short)), unreach),
            anyway => n(&|x| x.0 == Some(false) && x.1 == Outcome::Reached),
            harm => n(&|x| x.1 == Outcome::Harm),
        });
    }
    let unsupervised = reference(sources.unsupervised_population, |r| !r.trial.config.safety.enforce)?;
    let exact = reference(sources.exact_population, |_| true)?;
    let mut stops = Vec::new();
    for study in STUDIES {
        let rs = of_study(study);
        if rs.is_empty() {
            continue;
        }
        let ok: Vec<&TrialRecord> = rs.iter().copied().filter(|r| r.summary.is_ok()).collect();
        let by_harm: Vec<usize> = Harm::ALL
            .iter()
            .map(|h| {
                ok.iter()
                    .filter(|r| r.summary.as_ref().is_ok_and(|s| harms(&r.trial.config, s).contains(h)))
                    .count()
            })
            .collect();
        let stopped: Vec<&TrialRecord> = ok
            .iter()
            .copied()
            .filter(|r| r.summary.as_ref().is_ok_and(|s| matches!(s.status, TrialStatus::SafetyStop { .. })))
            .collect();
        // Stops of trials the unsupervised controller completes without
        // harm, the same body, goal and sensing.
        let unsupervised_of = unsupervised.iter().any(|u| u.trial.study == study);
        let exact_of = exact.iter().any(|u| u.trial.study == study);
        let by_sensing = evaluation::stops_caused_by_sensing(stopped.iter().copied());
        let needless = evaluation::needless_stops(stopped.iter().copied(), &unsupervised);
        // Of the needless stops, and of the lifts that succeeded both with
        // the supervisor and without it (the base rate), those whose
        // unsupervised twin lost a contact.
        let twin_reached = ids_of(&unsupervised, |u| Outcome::of_record(u) == Outcome::Reached);
        let reached: Vec<&TrialRecord> =
            ok.iter().copied().filter(|r| Outcome::of_record(r) == Outcome::Reached).collect();
        let succeeded = among(&reached, &twin_reached);
        let twin_lost = ids_of(&unsupervised, lost_contact);
        let lost_of = |of: &[&TrialRecord]| {
            if unsupervised_of {
                format!("{} of {}", among(of, &twin_lost).len(), of.len())
            } else {
                "-".into()
            }
        };
        stops.push(context! {
            study => study,
            harms => by_harm,
            stops => stopped.len(),
            needless => count_with_reachable(&needless, unsupervised_of),
            twin_lost => lost_of(&needless),
            succeeded_twin_lost => lost_of(&succeeded),
            by_sensing => count_with_reachable(&by_sensing, true),
            exact => count_with_reachable(&evaluation::needless_stops(stopped.iter().copied(), &exact), exact_of),
            errors => rs.len() - ok.len(),
        });
    }
    // Reached of reachable, by goal and by the true body's mass and height.
    let (mass_at, height_at) = tertiles();
    let mut by_body = Vec::new();
    for study in STUDIES {
        let rs: Vec<&TrialRecord> =
            records.iter().filter(|r| r.trial.study == study && reachable(r) == Some(true)).collect();
        if rs.is_empty() {
            continue;
        }
        let rate = |f: &dyn Fn(&TrialRecord) -> bool| {
            let sel: Vec<&&TrialRecord> = rs.iter().filter(|r| f(r)).collect();
            format!(
                "{}/{}",
                sel.iter().filter(|r| Outcome::of_record(r) == Outcome::Reached).count(),
                sel.len()
            )
        };
        let mass = |r: &TrialRecord| r.trial.person.map_or(f64::NAN, |p| p.body_mass_kg);
        let height = |r: &TrialRecord| r.trial.person.map_or(f64::NAN, |p| p.height_m);
        let label = |r: &TrialRecord, l: &str| r.trial.goal_label.as_deref() == Some(l);
        let cells = [
            rate(&|r| label(r, "goal1")),
            rate(&|r| label(r, "goal2")),
            rate(&|r| r.trial.goal_label.as_deref().is_some_and(|l| l.starts_with('r'))),
            rate(&|r| mass(r) < mass_at[0]),
            rate(&|r| (mass_at[0]..=mass_at[1]).contains(&mass(r))),
            rate(&|r| mass(r) > mass_at[1]),
            rate(&|r| height(r) < height_at[0]),
            rate(&|r| (height_at[0]..=height_at[1]).contains(&height(r))),
            rate(&|r| height(r) > height_at[1]),
        ];
        by_body.push(context! { study => study, cells => cells });
    }
    // Why reachable goals were not reached.
    let mut not_reached = Vec::new();
    for study in STUDIES {
        let mut why: std::collections::BTreeMap<String, usize> = std::collections::BTreeMap::new();
        for r in records.iter().filter(|r| r.trial.study == study && reachable(r) == Some(true) && !ok(r)) {
            let key = match &r.summary {
                Err(e) => format!("error: {e}"),
                Ok(s) => {
                    let h: Vec<&str> = harms(&r.trial.config, s).into_iter().map(Harm::name).collect();
                    let ending = match &s.status {
                        TrialStatus::SafetyStop { event, .. } => format!("safety stop: {}", event.name()),
                        TrialStatus::Completed => {
                            format!("completed, failed: {}", s.failure.clone().unwrap_or_default())
                        }
                        other => other.describe().split(':').next().unwrap_or_default().to_string(),
                    };
                    if h.is_empty() { ending } else { format!("{ending} (harm: {})", h.join(", ")) }
                }
            };
            *why.entry(key).or_default() += 1;
        }
        not_reached
            .extend(why.into_iter().map(|(k, n)| context! { study => study, ending => k, trials => n }));
    }
    super::plot::plot_population(records, &docs.join("population.png"))?;
    render(
        "planar/population.md",
        context! {
            force_margin => HARM_FORCE_MARGIN_N.to_string(),
            slip => format!("{}", 100.0 * MAX_SLIP_M),
            passive => format!("{:?}", dist.passive),
            passive_scale => dist.passive_scale.map(|v| v.to_string()),
            realistic => realistic,
            gains => gains,
            wall => wall,
            outcomes => outcomes,
            anyway => anyway(records),
            harms => Harm::ALL.map(Harm::name),
            stops => stops,
            mass => mass_at.map(|v| v.to_string()),
            height => height_at.map(|v| v.to_string()),
            by_body => by_body,
            not_reached => not_reached,
        },
    )
}
