//! The 3D studies' records on disk: one [`SpatialRecord`] per line, each
//! stamped with the build that ran it ([`FINGERPRINT`]), appended as each
//! trial finishes ([`append_record`], read back after a stop by
//! [`finished_records`]), written whole at the end ([`write_records`]),
//! and read for a report only when every record is of this build
//! ([`read_records`]): a page's numbers are then of the code beside it,
//! and a change of the controller, the supervisor, the model or the world
//! (in Rapier or in MuJoCo, whose records the extension stamps from the
//! same sources) asks for the studies to be run again.

use std::io::{Read as _, Seek as _, Write as _};
use std::path::{Path, PathBuf};

use crate::error::Sim3dError;
use crate::fingerprint::FINGERPRINT;
use crate::study::SpatialRecord;

/// Write `records` to `path`, one JSON object per line, through a
/// temporary file renamed over it (a reader never sees half a file).
pub fn write_records(path: &Path, records: &[SpatialRecord]) -> Result<(), Sim3dError> {
    let io = |e: std::io::Error| Sim3dError::Simulation(format!("{}: {e}", path.display()));
    let mut text = String::new();
    for r in records {
        let line = serde_json::to_string(r)
            .map_err(|e| Sim3dError::Simulation(format!("record {}: {e}", r.trial.name)))?;
        text.push_str(&line);
        text.push('\n');
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let tmp = path.with_extension("jsonl.tmp");
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// The records of `path` when the file is there (a study not run yet:
/// none), [`read_records`] otherwise.
pub fn records_if_any(path: &Path) -> Result<Option<Vec<SpatialRecord>>, Sim3dError> {
    path.exists().then(|| read_records(path)).transpose()
}

/// The records of `path` ([`write_records`]'s format), every one of this
/// build; else [`Sim3dError::OtherBuild`] naming the file and the first
/// record of another build.
pub fn read_records(path: &Path) -> Result<Vec<SpatialRecord>, Sim3dError> {
    let records = read_any_build(path)?;
    match records.iter().find(|r| r.build != FINGERPRINT) {
        Some(r) => Err(Sim3dError::OtherBuild {
            path: path.display().to_string(),
            trial: r.trial.name.clone(),
            found: r.build.clone(),
            build: FINGERPRINT.to_string(),
        }),
        None => Ok(records),
    }
}

/// The records of `path` whatever build ran them (to compare two builds'
/// records; a report reads [`read_records`]).
pub fn read_any_build(path: &Path) -> Result<Vec<SpatialRecord>, Sim3dError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Sim3dError::Simulation(format!("{}: {e}", path.display())))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l)
                .map_err(|e| Sim3dError::Simulation(format!("{} line {}: {e}", path.display(), i + 1)))
        })
        .collect()
}

/// The file beside the records at `path` to which a run appends each
/// record as its trial finishes (`<path>.partial`), so that a run stopped
/// part way (killed, out of power) keeps every trial it finished: the next
/// run reads them back ([`finished_records`]) and runs only the others.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// Append `record` to the partial file at `partial` as one line, written
/// whole and synced to the disk before this returns (a kill after it
/// cannot take the record back; one during it leaves at most a line cut
/// short, which [`finished_records`] leaves out and after which the next
/// record starts a line of its own). One writer at a time.
pub fn append_record(partial: &Path, record: &SpatialRecord) -> Result<(), Sim3dError> {
    let io = |e: std::io::Error| Sim3dError::Simulation(format!("{}: {e}", partial.display()));
    let mut line = serde_json::to_string(record)
        .map_err(|e| Sim3dError::Simulation(format!("record {}: {e}", record.trial.name)))?;
    line.push('\n');
    if let Some(dir) = partial.parent() {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let mut file =
        std::fs::OpenOptions::new().create(true).read(true).append(true).open(partial).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    if len > 0 {
        let mut last = [0u8];
        file.seek(std::io::SeekFrom::Start(len - 1)).map_err(io)?;
        file.read_exact(&mut last).map_err(io)?;
        if last[0] != b'\n' {
            line.insert(0, '\n');
        }
    }
    file.write_all(line.as_bytes()).map_err(io)?;
    file.sync_data().map_err(io)
}

/// The records a stopped run left in the partial file at `partial`
/// ([`append_record`]) that this build ran: a record of another build (its
/// trial ran other code) and a line a kill cut short are left out, and no
/// file means none.
pub fn finished_records(partial: &Path) -> Result<Vec<SpatialRecord>, Sim3dError> {
    let text = match std::fs::read_to_string(partial) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Sim3dError::Simulation(format!("{}: {e}", partial.display()))),
    };
    Ok(text
        .lines()
        .filter_map(|l| serde_json::from_str::<SpatialRecord>(l).ok())
        .filter(|r| r.build == FINGERPRINT)
        .collect())
}
