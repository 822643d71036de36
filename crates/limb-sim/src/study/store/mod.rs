//! The record file `trials.jsonl`: one [`TrialRecord`] per line, keyed by
//! [`StudyTrial::key`], tied to the build that wrote it ([`FINGERPRINT`]),
//! read back whatever older schema wrote it, repaired when a run was
//! killed mid-line, locked to one run at a time ([`lock_path`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

mod format;
mod repair;

use format::RecordLine;
pub use format::{RecordFile, read_record_file, read_records, records_of_this_build};
pub(crate) use repair::{repair, sync_folder};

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
