//! Running a study's missing trials ([`run_missing`] and its variants): in
//! parallel (rayon), each record appended and synced as it finishes, one
//! run per record file, interruptible, with each finished trial and each
//! line set aside reported through a callback ([`RunEvent`]).

use std::collections::HashSet;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::error::{SimError, config_err};
use crate::study::spec::StudyTrial;
use crate::study::store::{Store, TrialRecord};
use crate::trial::{TrialConfig, run_trial_until};

/// What a run reports as it goes ([`run_missing`]'s callback).
#[derive(Debug, Clone, Copy)]
pub enum RunEvent<'a> {
    /// A trial finished and its record is on disk.
    Done(&'a TrialRecord),
    /// A line of the record file is not a record: set aside (into
    /// `trials.jsonl.rejected`) and its trial run again.
    SetAside {
        /// The line's number, from 1.
        line: usize,
        /// Why it could not be read.
        reason: &'a str,
    },
}

/// Most worker threads a study accepts: far more than any machine's cores
/// (each trial is one thread's work), few enough to start at once.
pub const MAX_THREADS: usize = 1024;

/// Run every trial of `trials` that has no record in `jsonl` yet, on
/// `threads` threads (1 to [`MAX_THREADS`]), appending each record to
/// `jsonl` as soon as it is finished (see the module docs for what the
/// folder guarantees). `on_event` is told of each finished trial and of
/// each torn or corrupt line set aside (with its line number); nothing is
/// printed. Returns the records of the trials run by this call.
pub fn run_missing(
    trials: &[StudyTrial],
    jsonl: &Path,
    threads: usize,
    on_event: impl Fn(RunEvent<'_>) + Sync,
) -> Result<Vec<TrialRecord>, SimError> {
    run_missing_until(trials, jsonl, threads, on_event, &AtomicBool::new(false))
}

/// As [`run_missing`], checking `stop` before each trial and at every tick
/// of the trials running: once it is set, no trial starts, the running ones
/// end without a record, the records already written stay, and the call
/// returns [`SimError::Interrupted`].
pub fn run_missing_until(
    trials: &[StudyTrial],
    jsonl: &Path,
    threads: usize,
    on_event: impl Fn(RunEvent<'_>) + Sync,
    stop: &AtomicBool,
) -> Result<Vec<TrialRecord>, SimError> {
    run_missing_with(trials, jsonl, threads, on_event, stop, "", run_trial_until)
}

/// As [`run_missing_until`], each trial run by `run` (for a study in
/// another world: `run` builds it and calls [`crate::run_trial_in_until`])
/// in a world whose fingerprint is `world` (see [`TrialRecord::world`]; a
/// record of another world's fingerprint runs again). The records are the
/// same; a folder holds the records of one world.
pub fn run_missing_with(
    trials: &[StudyTrial],
    jsonl: &Path,
    threads: usize,
    on_event: impl Fn(RunEvent<'_>) + Sync,
    stop: &AtomicBool,
    world: &str,
    run: impl Fn(&TrialConfig, &AtomicBool) -> Result<crate::TrialResult, SimError> + Sync,
) -> Result<Vec<TrialRecord>, SimError> {
    if !(1..=MAX_THREADS).contains(&threads) {
        return Err(config_err("threads", format!("must be 1 to {MAX_THREADS}, got {threads}")));
    }
    let mut seen = HashSet::new();
    for t in trials {
        if !seen.insert((t.study.clone(), t.preset, t.id.clone())) {
            return Err(config_err(
                format!("trial {}/{} ({})", t.study, t.id, t.preset.name()),
                "two trials have this id",
            ));
        }
    }
    let store = Store::open(jsonl, world, |line, reason| on_event(RunEvent::SetAside { line, reason }))?;
    let mut todo: Vec<(&StudyTrial, String)> = Vec::new();
    for t in trials {
        let key = t.key()?;
        if !store.has(&key) {
            todo.push((t, key));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimError::Threads { source: std::sync::Arc::new(e) })?;
    let results: Vec<Result<TrialRecord, SimError>> = pool.install(|| {
        todo.par_iter()
            .map(|(t, key)| {
                if stop.load(Ordering::Relaxed) {
                    return Err(SimError::Interrupted);
                }
                let start = std::time::Instant::now();
                let (summary, refused) = match run(&t.config, stop) {
                    Ok(r) => (Ok(r.summary), false),
                    Err(SimError::Interrupted) => return Err(SimError::Interrupted),
                    Err(e) => (Err(e.to_string()), e.is_refusal()),
                };
                let rec = TrialRecord::of_this_build(
                    (*t).clone(),
                    key.clone(),
                    summary,
                    refused,
                    start.elapsed().as_secs_f64(),
                    world,
                );
                store.append(&rec)?;
                on_event(RunEvent::Done(&rec));
                Ok(rec)
            })
            .collect()
    });
    drop(store);
    results.into_iter().collect()
}
