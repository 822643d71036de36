//! The population section of `docs/results.md` and its plot: each
//! trial classified by whether its task was reachable for the true body
//! (`limb_sim::true_reachability`) and how it ended, identification off and
//! on, with outcome against true body mass and height.

use std::fmt::Write as _;
use std::path::Path;

use limb_sim::TrialStatus;
use limb_sim::evaluation::{self, Harm, Outcome, harms};
use limb_sim::study::TrialRecord;

use super::records::ok;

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
/// against the controller's `mu` and the pads' friction.
fn anyway(records: &[TrialRecord], md: &mut String) -> Res<()> {
    let Some(study) = STUDIES.first() else { return Ok(()) };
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
        return Ok(());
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
    let mu = if mu_lo == mu_hi { format!("{mu_lo}") } else { format!("{mu_lo}-{mu_hi}") };
    let lowest = anyway_ratio.iter().copied().fold(f64::INFINITY, f64::min);
    let above = reached_ratio.iter().filter(|&&v| v >= lowest).count();
    let (n_anyway, n_reached) = (anyway_ratio.len(), reached_ratio.len());
    writeln!(
        md,
        "\nGoals reached although the true body cannot be held there (`{study}`): {n_anyway} ({}). The true-body \
         test holds the body within the controller's friction cone (mu {mu}); the pads' friction in \
         the world is {pad_lo:.2}-{pad_hi:.2}. The largest measured tangential-to-normal force ratio of a lift, \
         median: {:.3} in these lifts, {:.3} in the {n_reached} reached reachable ones. A friction limit low \
         enough to stop all of these ({lowest:.3}, `SafetyParams::friction_tolerance`, off by default) would \
         also have stopped {above} of those.\n",
        reasons.iter().map(|(k, v)| format!("{k}: {v}")).collect::<Vec<_>>().join(", "),
        median(&mut anyway_ratio),
        median(&mut reached_ratio),
    )?;
    Ok(())
}

fn frac(k: usize, n: usize) -> String {
    if n == 0 { "-".into() } else { format!("{k}/{n} ({:.1}%)", 100.0 * k as f64 / n as f64) }
}

/// The sensing and the angle observer of the population records, as the
/// records hold them (their per-trial biases drawn within the bounds).
fn sensing(records: &[TrialRecord], md: &mut String) -> Res<()> {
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
    if realistic {
        writeln!(
            md,
            "The robot's readings carry `SensorErrors::realistic()` (the population's default; each figure's source \
             is in its doc): force noise {} N and a bias of up to {} N per axis, joint-angle noise {} rad and a bias \
             of up to {} rad, {} m of noise on contact positions and centres of pressure, {} controller tick(s) of \
             latency; biases and noise seed drawn per trial.\n",
            e.force_noise_n,
            e.force_bias_n,
            e.angle_noise_rad,
            e.angle_bias_rad,
            e.contact_noise_m,
            e.latency_ticks
        )?;
    } else {
        md.push_str(
            "The records' sensor errors are not all `SensorErrors::realistic()`: see the study files.\n\n",
        );
    }
    let gains: std::collections::BTreeSet<String> = pop
        .iter()
        .map(|r| r.trial.config.angle_filter_gain.map_or("off".into(), |g| g.to_string()))
        .collect();
    writeln!(
        md,
        "The supervisor's angle observer (`Supervisor::with_angle_filter`), gain as the records hold it: {} (the \
         study files say how it was chosen on the tuning seed).\n",
        gains.into_iter().collect::<Vec<_>>().join(", ")
    )?;
    Ok(())
}

/// This build's records in `folder` that `keep`; empty without them.
fn reference(folder: &Path, keep: impl Fn(&TrialRecord) -> bool) -> Res<Vec<TrialRecord>> {
    let jsonl = folder.join("trials.jsonl");
    if !jsonl.exists() {
        return Ok(Vec::new());
    }
    let (rs, _) = limb_sim::study::records_of_this_build(&jsonl)?;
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

/// Write the section (nothing without population records) and its plot
/// into `docs`; the wall time of the last whole run of the two studies
/// from `sources.runs`; the
/// needless stops and the stops the sensing changes against the reference
/// runs `sources` names.
pub(super) fn population(
    records: &[TrialRecord],
    sources: &super::Sources<'_>,
    md: &mut String,
    docs: &Path,
) -> Res<()> {
    // The section is about this project's controller and supervisor: the
    // `recommended` preset's records only (another preset's would double
    // every count).
    let records: Vec<TrialRecord> =
        records.iter().filter(|r| r.trial.preset == limb_mpc::Preset::Recommended).cloned().collect();
    let records = records.as_slice();
    if !records.iter().any(|r| STUDIES.contains(&r.trial.study.as_str())) {
        return Ok(());
    }
    md.push_str("\n## A population of bodies\n\n");
    md.push_str(
        "With the `recommended` preset. `examples/studies/population.toml` (identification off) and `population_id.toml` (on, \
         `EstimatorParams::default()`): bodies drawn from `BodyDistribution::default()` (de Leva's tables with \
         individual variation) on the reporting seed, each at Goals 1 and 2 and random goals, the controller's \
         model from the person's mass and height as a caregiver would give them (errors in the study file), the \
         pads where the paper's leg has them. *Reachable* is the supervisor's static test evaluated with the true \
         body's parameters and pads (`limb_sim::true_reachability`, the controller's constraints and the \
         supervisor's limits). Harm events: a normal force above its limit + 5 N, both contacts lost, slip above \
         the paper's 1.5 cm, the knee measured past its limit; a trial with one counts as harm whatever else \
         happened. Anything chosen on a population is chosen on seed 1 (the tuning seed), never on the \
         reporting seed of these files.\n\n",
    );
    let dist = limb_sim::BodyDistribution::default();
    writeln!(
        md,
        "The bodies' hips and knees have passive elastic moments ({:?}, scaled by a factor drawn from [{}, {}]); \
         the controller's model has none (on the tuning population, seed 1, a model with the fit's mean moments \
         reached fewer reachable goals: it refused goals that a looser person could be held at).\n",
        dist.passive, dist.passive_scale[0], dist.passive_scale[1]
    )?;
    sensing(records, md)?;
    let run = sources.runs.join(format!("run-recommended-{}.json", STUDIES.join("+")));
    if let Some(v) = super::records::run_file(&run)? {
        let (n, wall) = (v["trials"].as_u64().unwrap_or(0), v["wall_s"].as_f64().unwrap_or(f64::NAN));
        writeln!(
            md,
            "Wall time of the last whole run of both studies: {wall:.1} s for {n} trials on {} thread{} ({:.1} s \
             per study of {} trials; the target: under 2 minutes).\n",
            v["threads"],
            if v["threads"].as_u64() == Some(1) { "" } else { "s" },
            wall / STUDIES.len() as f64,
            n / STUDIES.len() as u64
        )?;
    }
    md.push_str(
        "| study | trials | bodies | reachable | reached of reachable | refused of reachable | unreachable | \
         refused or stopped short safely, of unreachable | reached anyway | harm events |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for study in STUDIES {
        let rs: Vec<&TrialRecord> = records.iter().filter(|r| r.trial.study == study).collect();
        if rs.is_empty() {
            continue;
        }
        let bodies: std::collections::BTreeSet<&str> =
            rs.iter().filter_map(|r| r.trial.id.split('-').next()).collect();
        let rows: Vec<Row> = rs.iter().map(|r| (reachable(r), Outcome::of_record(r))).collect();
        let n = |f: &dyn Fn(&Row) -> bool| rows.iter().filter(|x| f(x)).count();
        let reach = n(&|x| x.0 == Some(true));
        let unreach = n(&|x| x.0 == Some(false));
        writeln!(
            md,
            "| {study} | {} | {} | {reach} | {} | {} | {unreach} | {} | {} | {} |",
            rs.len(),
            bodies.len(),
            frac(n(&|x| x.0 == Some(true) && x.1 == Outcome::Reached), reach),
            n(&|x| x.0 == Some(true) && x.1 == Outcome::Refused),
            frac(n(&|x| x.0 == Some(false) && matches!(x.1, Outcome::Refused | Outcome::Short)), unreach),
            n(&|x| x.0 == Some(false) && x.1 == Outcome::Reached),
            n(&|x| x.1 == Outcome::Harm),
        )?;
    }
    anyway(records, md)?;
    md.push_str("\n| study |");
    for h in Harm::ALL {
        write!(md, " harm: {} |", h.name())?;
    }
    md.push_str(" safety stops | needless stops | caused by the sensing | completed with exact sensing | errors |\n| --- |");
    for _ in Harm::ALL {
        md.push_str(" --- |");
    }
    md.push_str(" --- | --- | --- | --- | --- |\n");
    let unsupervised = reference(sources.unsupervised_population, |r| !r.trial.config.safety.enforce)?;
    let exact = reference(sources.exact_population, |_| true)?;
    for study in STUDIES {
        let rs: Vec<&TrialRecord> = records.iter().filter(|r| r.trial.study == study).collect();
        if rs.is_empty() {
            continue;
        }
        let ok: Vec<&TrialRecord> = rs.iter().copied().filter(|r| r.summary.is_ok()).collect();
        write!(md, "| {study} |")?;
        for h in Harm::ALL {
            let n = ok
                .iter()
                .filter(|r| r.summary.as_ref().is_ok_and(|s| harms(&r.trial.config, s).contains(&h)))
                .count();
            write!(md, " {n} |")?;
        }
        let stopped: Vec<&TrialRecord> = ok
            .iter()
            .copied()
            .filter(|r| r.summary.as_ref().is_ok_and(|s| matches!(s.status, TrialStatus::SafetyStop { .. })))
            .collect();
        // Stops of trials the unsupervised controller completes without
        // harm, the same body, goal and sensing.
        let of_study: Vec<&TrialRecord> = unsupervised.iter().filter(|u| u.trial.study == study).collect();
        let exact_of: Vec<&TrialRecord> = exact.iter().filter(|u| u.trial.study == study).collect();
        let by_sensing = evaluation::stops_caused_by_sensing(stopped.iter().copied());
        writeln!(
            md,
            " {} | {} | {} | {} | {} |",
            stopped.len(),
            count_with_reachable(
                &evaluation::needless_stops(stopped.iter().copied(), &unsupervised),
                !of_study.is_empty()
            ),
            count_with_reachable(&by_sensing, true),
            count_with_reachable(
                &evaluation::needless_stops(stopped.iter().copied(), &exact),
                !exact_of.is_empty()
            ),
            rs.len() - ok.len()
        )?;
    }
    md.push_str(
        "\n*Needless stops*: supervisor stops of trials that the same controller, with the supervisor observing \
         only (`safety.enforce = false`), completes successfully without harm (`evaluate --study population \
         --unsupervised --out out/population-unsupervised`; `-` without those records). A stop by the force \
         limit counts here when the unsupervised force stayed within the harm margin above it. *Caused by the \
         sensing*: stops that the same checks on the world's true signals (no noise, bias or latency; the \
         checks told so, without bands for noise), run beside the supervisor, do not raise up to the stop's \
         tick (`limb_sim::evaluation::caused_by_sensing`); \
         the other stops are the limb's own (a contact the controller let fall below `f_break`, a force or a \
         slip across the supervisor's limit), needless only in that the harm definitions allow a margin \
         beyond the limits. *Completed with exact sensing*: stops of trials that, run again with the sensor \
         errors removed (no noise, bias or latency; `evaluate --study population --exact-sensing --out \
         out/population-exact`), complete successfully without harm: the stops whose outcome the sensing \
         changes, whichever check made them.\n",
    );
    // Reached of reachable, by goal and by the true body's mass and height.
    md.push_str(
        "\nReached of reachable, by goal and by the true body (tertiles of the drawn population's range):\n\n\
         | study | goal1 | goal2 | random goals | mass below 73 kg | 73-102 kg | above 102 kg | height below 1.62 m | 1.62-1.78 m | above 1.78 m |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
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
        writeln!(
            md,
            "| {study} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            rate(&|r| label(r, "goal1")),
            rate(&|r| label(r, "goal2")),
            rate(&|r| r.trial.goal_label.as_deref().is_some_and(|l| l.starts_with('r'))),
            rate(&|r| mass(r) < 73.0),
            rate(&|r| (73.0..=102.0).contains(&mass(r))),
            rate(&|r| mass(r) > 102.0),
            rate(&|r| height(r) < 1.62),
            rate(&|r| (1.62..=1.78).contains(&height(r))),
            rate(&|r| height(r) > 1.78),
        )?;
    }
    // Why reachable goals were not reached.
    md.push_str("\nReachable goals not reached, by how the trial ended:\n\n| study | ending | trials |\n| --- | --- | --- |\n");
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
        for (k, n) in why {
            writeln!(md, "| {study} | {k} | {n} |")?;
        }
    }
    md.push_str(
        "\n![outcome against body mass and height](population.png)\n\nOne dot per trial: above its row's \
         centre identification off, below it on; filled when the task was reachable for the true body, hollow \
         when not.\n",
    );
    super::plot::plot_population(records, &docs.join("population.png"))?;
    Ok(())
}
