//! The report's section on the 3D studies: `limb_report::spatial::section`
//! of the records `examples/study3d` writes (the 3D study refreshes the
//! same section in place when its records change).

use std::path::Path;

use limb::report::spatial as report;
use limb::sim3d::records::{read_records, records_if_any};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// The 3D studies' section, from the records at `path` (none there: no
/// section).
pub fn spatial_section(path: &Path, md: &mut String) -> Res<()> {
    if !path.exists() {
        return Ok(());
    }
    // The same studies in MuJoCo, beside them when run.
    let mujoco = path.with_file_name(report::MUJOCO_RECORDS);
    let other = records_if_any(&mujoco)?;
    md.push('\n');
    md.push_str(&report::section(
        &read_records(path)?,
        path,
        other.as_deref().map(|o| (o, mujoco.as_path())),
    )?);
    Ok(())
}
