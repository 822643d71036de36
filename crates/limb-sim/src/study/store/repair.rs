//! Repairing a record file a run was killed in: torn and unreadable lines
//! set aside, repeats dropped, the file replaced through a rename.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::RecordFile;
use crate::error::{SimError, encode_err, io_err};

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
