//! The record file `trials.jsonl`: one [`TrialRecord`] per line, keyed by
//! [`StudyTrial::key`], tied to the build that wrote it ([`FINGERPRINT`]),
//! read back whatever older schema wrote it, repaired when a run was
//! killed mid-line, locked to one run at a time ([`lock_path`]).

use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{SimError, encode_err, io_err};
use crate::study::spec::StudyTrial;
use crate::trial::TrialSummary;

/// The version of a record line's shape. Lines without one are of
/// schema 1 (before records carried fingerprints); a line of a newer schema
/// than this build's is set aside as unreadable.
pub const RECORD_SCHEMA: u32 = 2;

/// What made a record: the crate's version and a hash of the sources that
/// define a trial (the model, the controller, the simulator, the limb files
/// compiled in, `Cargo.lock`; computed by `build.rs`).
pub const FINGERPRINT: &str = concat!(env!("CARGO_PKG_VERSION"), "+", env!("LIMB_SIM_SOURCE_HASH"));

impl StudyTrial {
    /// The record key: SHA-256 of the study's name, the id and the whole
    /// configuration in canonical JSON (every object's keys sorted, numbers
    /// as serde_json writes them, which round-trips them exactly), its first
    /// 16 bytes in hex. Any edit of the configuration changes it; a
    /// configuration that cannot be written as JSON is an error, never an
    /// empty key.
    pub fn key(&self) -> Result<String, SimError> {
        // A `serde_json::Value`'s objects are sorted maps (the crate's
        // `preserve_order` feature is off), so its text is canonical.
        let value = serde_json::to_value(&self.config).map_err(encode_err("a trial's configuration"))?;
        let mut h = Sha256::new();
        for part in [self.study.as_bytes(), self.id.as_bytes(), value.to_string().as_bytes()] {
            h.update((part.len() as u64).to_le_bytes());
            h.update(part);
        }
        Ok(h.finalize()[..16].iter().map(|b| format!("{b:02x}")).collect())
    }
}

/// One line of `trials.jsonl`. On file it is one shape for every reader
/// (`limb_mpc.sweep`'s records too): the trial's fields (`id`, `config`,
/// ...) at the top level, `summary` (the metrics, or `null`) and `error`
/// (the reason a trial could not run, or `null`). Lines written before that
/// shape, `"summary": {"Ok": ...}` / `{"Err": ...}`, still read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "RecordLine", try_from = "RecordLine")]
pub struct TrialRecord {
    /// [`StudyTrial::key`] of the trial when it ran (empty in records
    /// written before keys existed: those trials run again).
    pub key: String,
    /// The trial (its fields appear at the top level of the JSON line).
    pub trial: StudyTrial,
    /// The metrics (or the error).
    pub summary: Result<TrialSummary, String>,
    /// Wall time of the trial, s.
    pub wall_s: f64,
    /// The schema of its line ([`RECORD_SCHEMA`]; 1 for lines without one).
    pub schema: u32,
    /// [`FINGERPRINT`] of the build that ran it (empty in schema 1).
    pub fingerprint: String,
    /// The fingerprint of the world it ran in, when not this crate's
    /// Rapier world (whose code [`FINGERPRINT`] covers): a Python world's
    /// `fingerprint` (its source and engine version). Empty otherwise.
    pub world: String,
    /// Whether the error is a refusal of the trial's configuration (a
    /// value out of range, a model or controller parameter rejected), which
    /// a re-run would repeat; other errors run again on resume.
    pub refused: bool,
}

impl TrialRecord {
    /// Whether this record stands for its trial (the one of its key) in a
    /// run of this build in the world `world` (see the module doc): this
    /// build's fingerprints, and metrics or a refusal.
    pub fn is_current(&self, world: &str) -> bool {
        self.fingerprint == FINGERPRINT && self.world == world && (self.summary.is_ok() || self.refused)
    }
}

/// [`TrialRecord`] as it is on file.
#[derive(Serialize, Deserialize)]
struct RecordLine {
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

/// A record file opened to add records (the store of [`crate::study::runner`]
/// and of Python's `sweep`): while it is open no other run may write the
/// file (an exclusive lock on [`lock_path`], released when it is dropped or
/// its process dies); opening it sets torn and unreadable lines aside
/// (reported to the caller) and drops repeats; each record added is one
/// write of its line, synced before [`Store::append`] returns.
#[derive(Debug)]
pub struct Store {
    jsonl: PathBuf,
    file: std::sync::Mutex<std::fs::File>,
    current: std::collections::HashMap<String, TrialRecord>,
    _lock: std::fs::File,
}

impl Store {
    /// Open `jsonl` (created with its folder if missing) to add the records
    /// of a run in the world `world` ([`TrialRecord::world`]). `on_set_aside`
    /// is told each line that is not a record (its number from 1 and why),
    /// before the file is repaired. A second open of the same file, from
    /// this process or another, is [`SimError::Locked`].
    pub fn open(jsonl: &Path, world: &str, on_set_aside: impl Fn(usize, &str)) -> Result<Self, SimError> {
        let io = io_err(jsonl);
        if let Some(dir) = jsonl.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        }
        let lock = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(lock_path(jsonl))
            .map_err(io)?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(SimError::Locked { path: jsonl.to_path_buf(), lock: lock_path(jsonl) });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        let found = read_record_file(jsonl)?;
        for (line, reason) in &found.rejected {
            on_set_aside(*line, reason);
        }
        if !found.rejected.is_empty() || found.repeats > 0 || found.torn_end {
            repair(jsonl, &found)?;
        }
        let current =
            found.records.into_iter().filter(|r| r.is_current(world)).map(|r| (r.key.clone(), r)).collect();
        let existed = jsonl.exists();
        let file = std::fs::OpenOptions::new().create(true).append(true).open(jsonl).map_err(io)?;
        if !existed {
            sync_folder(jsonl)?;
        }
        Ok(Self { jsonl: jsonl.to_path_buf(), file: std::sync::Mutex::new(file), current, _lock: lock })
    }

    /// Whether the file holds a current record of the trial of `key`
    /// ([`TrialRecord::is_current`] in this store's world) from before it
    /// was opened.
    pub fn has(&self, key: &str) -> bool {
        self.current.contains_key(key)
    }

    /// The current record of the trial of `key` from before the store was
    /// opened, if the file holds one.
    pub fn get(&self, key: &str) -> Option<&TrialRecord> {
        self.current.get(key)
    }

    /// Append `record` as one line and hand it to the disk. Safe to call
    /// from several threads at once (one line at a time).
    pub fn append(&self, record: &TrialRecord) -> Result<(), SimError> {
        let mut line = serde_json::to_string(record).map_err(encode_err("a record"))?;
        line.push('\n');
        let mut f = self
            .file
            .lock()
            .map_err(|_| SimError::Simulation("a worker failed while writing a record".into()))?;
        f.write_all(line.as_bytes()).and_then(|_| f.sync_data()).map_err(io_err(&self.jsonl))
    }
}

impl TrialRecord {
    /// The record of `trial` (whose key is `key`, [`StudyTrial::key`]) run
    /// by this build in the world `world` for `wall_s` seconds: its metrics,
    /// or the error it ended in (a refusal of its configuration when
    /// `refused`).
    pub fn of_this_build(
        trial: StudyTrial,
        key: String,
        summary: Result<TrialSummary, String>,
        refused: bool,
        wall_s: f64,
        world: &str,
    ) -> Self {
        Self {
            key,
            trial,
            summary,
            wall_s,
            schema: RECORD_SCHEMA,
            fingerprint: FINGERPRINT.to_string(),
            world: world.to_string(),
            refused,
        }
    }
}

/// The lock file of a record file.
pub fn lock_path(jsonl: &Path) -> PathBuf {
    let mut p = jsonl.as_os_str().to_owned();
    p.push(".lock");
    PathBuf::from(p)
}

/// Rewrite `jsonl` with only its readable records, each once, and move the
/// rest to `<jsonl>.rejected` (appended, with their line numbers), through a
/// temporary file and a rename so that a kill leaves the old or the new
/// file, never half of one.
pub(crate) fn repair(jsonl: &Path, found: &RecordFile) -> Result<(), SimError> {
    let io = io_err(jsonl);
    let text = std::fs::read(jsonl).map_err(io)?;
    if !found.rejected.is_empty() {
        let mut rej = jsonl.as_os_str().to_owned();
        rej.push(".rejected");
        let mut f =
            std::fs::OpenOptions::new().create(true).append(true).open(PathBuf::from(rej)).map_err(io)?;
        let lines: Vec<&[u8]> = text.split(|&b| b == b'\n').collect();
        for (n, err) in &found.rejected {
            let mut entry = format!("# line {n}: {err}\n").into_bytes();
            entry.extend_from_slice(lines.get(n - 1).copied().unwrap_or_default());
            entry.push(b'\n');
            f.write_all(&entry).map_err(io)?;
        }
        f.sync_all().map_err(io)?;
    }
    let mut body = String::new();
    for r in &found.records {
        body.push_str(&serde_json::to_string(r).map_err(encode_err("a record"))?);
        body.push('\n');
    }
    let mut tmp = jsonl.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let mut f = std::fs::File::create(&tmp).map_err(io)?;
    f.write_all(body.as_bytes()).and_then(|_| f.sync_all()).map_err(io)?;
    std::fs::rename(&tmp, jsonl).map_err(io)?;
    sync_folder(jsonl)
}

/// Sync the folder holding `path`, so that a rename in it survives a power
/// loss (on systems where a folder cannot be opened for that, a no-op).
pub(crate) fn sync_folder(path: &Path) -> Result<(), SimError> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    match std::fs::File::open(dir) {
        Ok(d) => match d.sync_all() {
            // Some systems refuse to sync a folder handle: nothing more
            // can be done there.
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::InvalidInput
                ) =>
            {
                Ok(())
            }
            r => r.map_err(io_err(dir)),
        },
        Err(_) => Ok(()),
    }
}
