//! Reading the records: success, statistics, distinct configurations, the
//! studies' run files.

use limb_mpc::Preset;
use limb_sim::study::TrialRecord;

/// True if the trial succeeded by the paper's criteria.
pub fn ok(r: &TrialRecord) -> bool {
    r.summary.as_ref().is_ok_and(|s| s.success)
}

/// The records of `study` run with `preset`.
pub fn of<'a>(records: &'a [TrialRecord], study: &str, preset: Preset) -> Vec<&'a TrialRecord> {
    records.iter().filter(|r| r.trial.study == study && r.trial.preset == preset).collect()
}

/// The records of `study` run with `preset` at the goal labelled `label`.
pub fn of_goal<'a>(
    records: &'a [TrialRecord],
    study: &str,
    preset: Preset,
    label: &str,
) -> Vec<&'a TrialRecord> {
    of(records, study, preset).into_iter().filter(|r| r.trial.goal_label.as_deref() == Some(label)).collect()
}

/// One record per distinct trial configuration (the simulator is
/// deterministic, so a configuration repeated in a design is one run).
pub fn distinct<'a>(rs: &[&'a TrialRecord]) -> Vec<&'a TrialRecord> {
    let mut out: Vec<&'a TrialRecord> = Vec::new();
    for r in rs {
        if !out.iter().any(|o| o.trial.config == r.trial.config) {
            out.push(r);
        }
    }
    out
}

/// The presets that have records, in report order.
pub fn presets(records: &[TrialRecord]) -> Vec<Preset> {
    Preset::ALL.into_iter().filter(|p| records.iter().any(|r| r.trial.preset == *p)).collect()
}

/// Mean and sample standard deviation (NaN for an empty list).
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 { v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
}

/// Why a trial failed, from its summary.
pub fn failure_text(r: &TrialRecord) -> String {
    match &r.summary {
        Ok(s) if s.stability_limited_steps > 0 => format!(
            "{} ({} of its controller steps held at the stability limit)",
            s.failure.clone().unwrap_or_default(),
            s.stability_limited_steps
        ),
        Ok(s) => s.failure.clone().unwrap_or_default(),
        Err(e) => format!("error: {e}"),
    }
}

/// This machine, for the wall times.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let n = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{n} cores (`nproc` = {n}), {cpu}")
}

/// The run file at `path` (a study's whole run: its trials, wall time and
/// threads, as `evaluate` writes it), none when the file is not there.
pub fn run_file(path: &std::path::Path) -> Result<Option<serde_json::Value>, crate::ReportError> {
    optional_json(path, |path, source| crate::ReportError::RunFile { path, source })
}

/// The JSON file at `path` read as a `T`, none when the file is not there;
/// a file that cannot be read is `ReportError::Io`, one that is not a `T`
/// the error `not_json` makes of its path and the parser's error.
pub(crate) fn optional_json<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    not_json: fn(String, serde_json::Error) -> crate::ReportError,
) -> Result<Option<T>, crate::ReportError> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(crate::ReportError::Io { path: path.display().to_string(), source }),
    };
    serde_json::from_str(&text).map(Some).map_err(|source| not_json(path.display().to_string(), source))
}

/// This build's records in the study folder `folder` and their world's
/// fingerprint (`limb_sim::study::records_of_this_build`; a folder that
/// mixes builds or worlds is an error); none when it has no records file.
pub fn of_folder(folder: &std::path::Path) -> Result<(Vec<TrialRecord>, String), crate::ReportError> {
    let jsonl = folder.join("trials.jsonl");
    if !jsonl.exists() {
        return Ok((Vec::new(), String::new()));
    }
    Ok(limb_sim::study::records_of_this_build(&jsonl)?)
}

/// What the page reports of the records on file: this build's records of
/// the trials the study files define now, in the studies' order.
#[derive(Debug, Clone)]
pub struct Reported {
    /// This build's records of current trials, the `paper` preset's
    /// first, each preset's in the order `known` lists its trials (the
    /// file's order is the order the threads finished in, so the page does
    /// not change with scheduling).
    pub records: Vec<TrialRecord>,
    /// Records of trials no study file defines now (their configuration
    /// has changed since), left out.
    pub stale: usize,
    /// Current trials whose only records are of another build (a page of
    /// them would mix two builds' numbers), one record each.
    pub other_build_only: Vec<TrialRecord>,
}

/// The records of `all` the page reports ([`Reported`]), `known` being
/// every trial the study files define now (each study for every preset
/// its records may have, in report order).
pub fn reported(
    all: Vec<TrialRecord>,
    known: &[limb_sim::study::StudyTrial],
) -> Result<Reported, crate::ReportError> {
    let current: std::collections::HashSet<String> =
        known.iter().map(|t| t.key()).collect::<Result<_, _>>()?;
    let mut order: std::collections::HashMap<(&str, &str), usize> = std::collections::HashMap::new();
    for (k, t) in known.iter().enumerate() {
        order.entry((t.study.as_str(), t.id.as_str())).or_insert(k);
    }
    let stale = all.iter().filter(|r| !current.contains(&r.key)).count();
    let (ours, others): (Vec<_>, Vec<_>) = all
        .into_iter()
        .filter(|r| current.contains(&r.key))
        .partition(|r| r.fingerprint == limb_sim::study::FINGERPRINT);
    let covered: std::collections::HashSet<&str> = ours.iter().map(|r| r.key.as_str()).collect();
    let mut seen = std::collections::HashSet::new();
    let other_build_only: Vec<TrialRecord> = others
        .into_iter()
        .filter(|r| !covered.contains(r.key.as_str()) && seen.insert(r.key.clone()))
        .collect();
    let mut records = ours;
    records.sort_by_key(|r| {
        let k = order.get(&(r.trial.study.as_str(), r.trial.id.as_str())).copied().unwrap_or(usize::MAX);
        (r.trial.preset != Preset::Paper, k)
    });
    Ok(Reported { records, stale, other_build_only })
}
