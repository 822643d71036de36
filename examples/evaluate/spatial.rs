//! The report's section on the 3D studies: their headline counted from the
//! records `examples/study3d` writes, beside a link to their own page.

use std::fmt::Write as _;
use std::path::Path;

use limb::sim3d::study::{Headline, read_records};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// The 3D studies' section, from the records at `path` (none there: no
/// section).
pub fn spatial_section(path: &Path, md: &mut String) -> Res<()> {
    if !path.exists() {
        return Ok(());
    }
    let h = Headline::of(&read_records(path)?);
    md.push_str("\n## Three dimensions: the spatial leg in the 3D world\n\n");
    writeln!(
        md,
        "The paper's formulation in 3D (Eq. 11 and 12 on the sphere and the exact cones; `limb_mpc::spatial`) \
         on the spatial leg (hip flexion, abduction and rotation, the knee) in the Rapier 3D world \
         (`crates/limb-sim3d`), each pad a two-point patch, supervised by `SpatialSupervisor` (the 3D checks of `SpatialMonitor`, \
         the stall and time-out rules, the solver's failures; a hold, then the retreat along the commanded path). Counted \
         from the {} records in `{}` (`cargo run --release --example study3d -- --doc docs/results_3d.md`); \
         every trial, the setting and the criteria are on docs/results_3d.md.\n",
        h.trials,
        path.display()
    )?;
    md.push_str("| study | trials | succeeded | trials with harm |\n| --- | --- | --- | --- |\n");
    writeln!(
        md,
        "| goal grid (flexion x abduction x knee) | {} ({} holdable by the true leg, {} refused) | {}/{} of holdable ({}) | - |",
        h.goals,
        h.holdable,
        h.refused,
        h.succeeded_of_holdable,
        h.holdable,
        Headline::percent(h.succeeded_of_holdable, h.holdable)
    )?;
    writeln!(
        md,
        "| Table I's design (2 goals x 3 stiffnesses x mass -15/0/+15%) | {} | {}/{} ({}) | - |",
        h.table_trials,
        h.table_succeeded,
        h.table_trials,
        Headline::percent(h.table_succeeded, h.table_trials)
    )?;
    writeln!(md, "| both | {} | | {} |\n", h.trials, h.harmed)?;
    md.push_str("![3D goal grid](fig_3d_goals.png)\n");
    Ok(())
}
