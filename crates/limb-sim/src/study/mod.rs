//! Studies: many trials from a TOML file, run in parallel (rayon), each
//! finished trial appended at once to a JSON-lines file so that a killed run
//! loses nothing and a re-run does only what is missing.
//!
//! What an output folder guarantees ([`run_missing`]):
//! - **Nothing finished is lost.** Each record is one `write` of its line
//!   and newline, handed to the disk (`fsync`) before its trial is reported
//!   done; a killed process or a power loss leaves at most one torn last
//!   line. A repaired file is written to a temporary file, synced, renamed
//!   over the old one and the folder synced, so that either survives.
//! - **Tied to the code that made it.** Each record carries the schema of
//!   its line ([`RECORD_SCHEMA`]) and the [`FINGERPRINT`] of the code and
//!   data that ran it (and of the world, for a study in another world).
//! - **Resumable.** A record is keyed by [`StudyTrial::key`], a hash of the
//!   study, the trial's id and its whole configuration: a re-run does the
//!   trials without a current record, and an edited configuration runs
//!   again (its old record stays in the file but no longer counts). A
//!   record is current when its fingerprints are this build's and it holds
//!   metrics or a refusal of its configuration; any other error (a world
//!   that failed, an interrupted write) runs again.
//! - **Never wedged.** A torn or corrupt line is reported with its line
//!   number, moved to `trials.jsonl.rejected` and its trial re-run; a record
//!   repeated (two runs of old) counts once.
//! - **One run at a time.** A run holds an exclusive lock on
//!   `trials.jsonl.lock`; a second run on the same file is refused at once
//!   (the lock dies with its process, so a killed run never leaves it).
//!
//! Four parts, one job each: [`spec`] (the study file's schema, checked),
//! [`expand`] (its trials), [`store`] (the record file: format, key, lock,
//! repair, files of older schemas) and [`runner`] (the trials run in
//! parallel, each record appended as it finishes, with progress and
//! warnings through a callback).

pub mod expand;
pub mod runner;
pub mod spec;
pub mod store;

pub use runner::{MAX_THREADS, RunEvent, run_missing, run_missing_until, run_missing_with};
pub use spec::{Design, Factor, Population, StudyFile, StudyTrial, Variant};
pub use store::{
    FINGERPRINT, RECORD_SCHEMA, RecordFile, Store, TrialRecord, lock_path, read_record_file, read_records,
    records_of_this_build,
};
