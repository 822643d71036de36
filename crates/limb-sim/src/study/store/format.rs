//! The record line on file: its shape by schema (older schemas read back,
//! a newer one set aside), and reading a record file whatever it holds.

use std::collections::HashSet;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{FINGERPRINT, RECORD_SCHEMA, TrialRecord};
use crate::error::{SimError, io_err};
use crate::study::spec::StudyTrial;
use crate::trial::TrialSummary;

/// [`TrialRecord`] as it is on file.
#[derive(Serialize, Deserialize)]
pub(super) struct RecordLine {
    #[serde(default = "schema_1")]
    schema: u32,
    #[serde(default)]
    fingerprint: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    world: String,
    #[serde(default)]
    key: String,
    #[serde(flatten)]
    trial: StudyTrial,
    summary: Option<SummaryField>,
    #[serde(default)]
    error: Option<String>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    refused: bool,
    wall_s: f64,
}

fn schema_1() -> u32 {
    1
}

/// A record's `summary`: the metrics, or (older files) serde's encoding of
/// a `Result`.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum SummaryField {
    Legacy(Result<Box<TrialSummary>, String>),
    Summary(Box<TrialSummary>),
}

impl From<TrialRecord> for RecordLine {
    fn from(r: TrialRecord) -> Self {
        let (summary, error) = match r.summary {
            Ok(s) => (Some(SummaryField::Summary(Box::new(s))), None),
            Err(e) => (None, Some(e)),
        };
        Self {
            schema: r.schema,
            fingerprint: r.fingerprint,
            world: r.world,
            key: r.key,
            trial: r.trial,
            summary,
            error,
            refused: r.refused,
            wall_s: r.wall_s,
        }
    }
}

impl TryFrom<RecordLine> for TrialRecord {
    type Error = String;
    fn try_from(l: RecordLine) -> Result<Self, String> {
        if l.schema > RECORD_SCHEMA {
            return Err(format!(
                "a record of schema {} (this build reads up to {RECORD_SCHEMA}): written by a newer version",
                l.schema
            ));
        }
        let summary = match (l.summary, l.error) {
            (Some(SummaryField::Summary(s)), None) => Ok(*s),
            (Some(SummaryField::Legacy(r)), None) => r.map(|s| *s),
            (None, Some(e)) => Err(e),
            (Some(_), Some(_)) => return Err("a record has both `summary` and `error`".into()),
            (None, None) => return Err("a record needs `summary` or `error`".into()),
        };
        Ok(Self {
            key: l.key,
            trial: l.trial,
            summary,
            wall_s: l.wall_s,
            schema: l.schema,
            fingerprint: l.fingerprint,
            world: l.world,
            refused: l.refused,
        })
    }
}

/// What reading a record file found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RecordFile {
    /// The records, each key once per build and world: the first of
    /// repeats, or the first with metrics or a refusal after an error that
    /// ran again.
    pub records: Vec<TrialRecord>,
    /// Lines that are not records: `(line number from 1, error)`.
    pub rejected: Vec<(usize, String)>,
    /// Records repeated (same key, build and world) after their first.
    pub repeats: usize,
    /// The file does not end with a newline (a run killed in its last write).
    pub torn_end: bool,
}

/// Read the records in `jsonl` (a missing file is empty), keeping what can
/// be read and reporting the rest.
pub fn read_record_file(jsonl: &Path) -> Result<RecordFile, SimError> {
    let io = io_err(jsonl);
    let text = match std::fs::read(jsonl) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(RecordFile::default()),
        Err(e) => return Err(io(e)),
    };
    let mut out =
        RecordFile { torn_end: !text.is_empty() && !text.ends_with(b"\n"), ..RecordFile::default() };
    let mut index: std::collections::HashMap<(String, String, String, String, String), usize> =
        std::collections::HashMap::new();
    for (k, line) in text.split(|&b| b == b'\n').enumerate() {
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let parsed = std::str::from_utf8(line)
            .map_err(|e| e.to_string())
            .and_then(|l| serde_json::from_str::<TrialRecord>(l).map_err(|e| e.to_string()));
        match parsed {
            Ok(r) => {
                let id = (
                    r.trial.study.clone(),
                    r.key.clone(),
                    r.trial.id.clone(),
                    r.fingerprint.clone(),
                    r.world.clone(),
                );
                match index.get(&id) {
                    None => {
                        index.insert(id, out.records.len());
                        out.records.push(r);
                    }
                    Some(&at) => {
                        // A trial that ended in an error other than a
                        // refusal was run again: its result replaces it.
                        let first = &out.records[at];
                        if first.summary.is_err() && !first.refused && (r.summary.is_ok() || r.refused) {
                            out.records[at] = r;
                        }
                        out.repeats += 1;
                    }
                }
            }
            Err(e) => out.rejected.push((k + 1, e)),
        }
    }
    Ok(out)
}

/// The records in `jsonl` (see [`read_record_file`]; unreadable lines are
/// left out).
pub fn read_records(jsonl: &Path) -> Result<Vec<TrialRecord>, SimError> {
    Ok(read_record_file(jsonl)?.records)
}

/// The records of `jsonl` that this build made (see [`FINGERPRINT`]), in
/// the world of the last of them (a folder's world is the one it was last
/// run in), for a report. A record of another build or world is left out
/// when one of this build and world stands for the same trial, and
/// otherwise refused, so that a report never mixes the numbers of two
/// builds or two worlds. Returns the records and their world's fingerprint.
pub fn records_of_this_build(jsonl: &Path) -> Result<(Vec<TrialRecord>, String), SimError> {
    let all = read_records(jsonl)?;
    let world =
        all.iter().rev().find(|r| r.fingerprint == FINGERPRINT).map_or(String::new(), |r| r.world.clone());
    let ours = |r: &TrialRecord| r.fingerprint == FINGERPRINT && r.world == world;
    let covered: HashSet<(String, String)> =
        all.iter().filter(|r| ours(r)).map(|r| (r.trial.study.clone(), r.trial.id.clone())).collect();
    if let Some(old) =
        all.iter().find(|r| !ours(r) && !covered.contains(&(r.trial.study.clone(), r.trial.id.clone())))
    {
        let made_by = if old.fingerprint.is_empty() { "(none: schema 1)" } else { old.fingerprint.as_str() };
        return Err(SimError::Config {
            field: jsonl.display().to_string(),
            reason: format!(
                "trial {}/{} has a record of build {made_by:?} in world {:?} only, not of this build \
                 {FINGERPRINT:?} in world {world:?}: run the study again before reporting it",
                old.trial.study, old.trial.id, old.world
            ),
        });
    }
    Ok((all.into_iter().filter(|r| ours(r)).collect(), world))
}
