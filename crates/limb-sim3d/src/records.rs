//! The 3D studies' records on disk: one [`SpatialRecord`] per line, each
//! stamped with the build that ran it ([`FINGERPRINT`]), written whole
//! ([`write_records`]) and read for a report only when every record is of
//! this build ([`read_records`]): a page's numbers are then of the code
//! beside it, and a change of the controller, the supervisor, the model or
//! the world (in Rapier or in MuJoCo, whose records the extension stamps
//! from the same sources) asks for the studies to be run again.

use std::path::Path;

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
