//! The 3D studies in the 3D world: the goal grid over hip flexion,
//! abduction and the knee, and Table I's design (two goals x the paper's
//! three stiffnesses x the model's mass -15%, 0, +15%). Writes the records
//! (`--records`, JSON lines) and, from the records, the report
//! (`--doc`, docs/results_3d.md) with its plot.
//!
//! `cargo run --release --example study3d -- --doc docs/results_3d.md`
//! (`--report-only` writes the page from the records already there); the
//! 3D section of docs/results.md (`--results-page`) is refreshed with it.
//! `--tuning` runs the 3D tuning set instead (`limb_sim3d::study::tuning_set`:
//! trials of no reported study, where a change is judged first) at each
//! candidate friction coefficient of the controller
//! (`limb_sim3d::friction::mu_sweep`), its records by default in
//! `out/study3d/tuning.jsonl`, its page with `--doc` (docs/tuning_3d.md).

use std::path::PathBuf;

use clap::Parser;
use limb::report::spatial::{self as report, MUJOCO_RECORDS};
use limb::sim3d::records::{
    append_record, finished_records, partial_path, read_records, records_if_any, write_records,
};
use limb::sim3d::study::{self, SpatialRecord};
use limb_cli::say;
use rayon::prelude::*;

/// Run the 3D studies and write their report.
#[derive(Debug, Parser)]
#[command(name = "study3d", version)]
struct Args {
    /// The records' file (default `out/study3d/records.jsonl`, with
    /// `--tuning` `out/study3d/tuning.jsonl`).
    #[arg(long)]
    records: Option<PathBuf>,
    /// Run the 3D tuning set, not the reported studies.
    #[arg(long)]
    tuning: bool,
    /// Write the report here (its plot beside it).
    #[arg(long)]
    doc: Option<PathBuf>,
    /// Write the report from the records there, without running.
    #[arg(long)]
    report_only: bool,
    /// The results page whose 3D section (between its markers,
    /// `limb_report::spatial`) is refreshed from the reported studies'
    /// records when `--doc` writes their page.
    #[arg(long, default_value = "docs/results.md")]
    results_page: PathBuf,
    /// The same reported studies run in MuJoCo
    /// (`examples/python/study3d_mujoco.py`; default `mujoco-records.jsonl`
    /// beside the records): reported beside the Rapier world's when the
    /// file is there.
    #[arg(long)]
    mujoco_records: Option<PathBuf>,
    /// The tuning set run in MuJoCo (`examples/python/study3d_mujoco.py
    /// --tuning`): the friction rule reads it beside the Rapier world's
    /// when the file is there.
    #[arg(long, default_value = "out/study3d/mujoco-tuning.jsonl")]
    mujoco_tuning: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
}

fn main() -> std::process::ExitCode {
    limb_cli::exit_code(run().map(|()| true))
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let path = args.records.clone().unwrap_or_else(|| {
        PathBuf::from(if args.tuning { "out/study3d/tuning.jsonl" } else { "out/study3d/records.jsonl" })
    });
    let records = if args.report_only {
        read_records(&path)?
    } else {
        let stiffness = study::paper_stiffness();
        let trials: Vec<_> =
            if args.tuning { limb::sim3d::tuning::runs(&stiffness) } else { study::reported() };
        // Each record is appended to the partial file as its trial
        // finishes; a run stopped part way is resumed from there, running
        // only the trials it had not finished.
        let partial = partial_path(&path);
        let key = |t: &limb::sim3d::study::SpatialStudyTrial| serde_json::to_string(t);
        let mut done = std::collections::HashMap::new();
        for r in finished_records(&partial)? {
            done.insert(key(&r.trial)?, r);
        }
        let todo: Vec<_> =
            trials.iter().filter(|t| key(t).map_or(true, |k| !done.contains_key(&k))).collect();
        if !done.is_empty() {
            say!(
                "{} trials finished before, in {}: {} to run",
                trials.len() - todo.len(),
                partial.display(),
                todo.len()
            );
        }
        let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads.unwrap_or(0)).build()?;
        let wall = std::time::Instant::now();
        let append = std::sync::Mutex::new(());
        let ran: Vec<SpatialRecord> = pool.install(|| {
            todo.par_iter()
                .map(|t| {
                    let r = study::run(t)?;
                    let _one_writer = append.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                    append_record(&partial, &r)?;
                    Ok::<_, limb::sim3d::Sim3dError>(r)
                })
                .collect::<Result<_, _>>()
        })?;
        for r in ran {
            done.insert(key(&r.trial)?, r);
        }
        let mut records = Vec::with_capacity(trials.len());
        for t in &trials {
            records.push(done.remove(&key(t)?).ok_or_else(|| format!("{}: no record", t.name))?);
        }
        write_records(&path, &records)?;
        std::fs::remove_file(&partial)?;
        say!(
            "{} trials in {:.1} s; records in {}",
            records.len(),
            wall.elapsed().as_secs_f64(),
            path.display()
        );
        records
    };
    if let (Some(doc), true) = (&args.doc, args.tuning) {
        let mujoco = records_if_any(&args.mujoco_tuning)?;
        let other = mujoco.as_deref().map(|r| (r, args.mujoco_tuning.as_path()));
        std::fs::write(doc, report::tuning_page(&records, &path, other)?)?;
        say!("wrote {}", doc.display());
    } else if let Some(doc) = &args.doc {
        let plot = doc.with_file_name("fig_3d_goals.png");
        report::plot_goals(&records, &plot)?;
        let mujoco_path = args.mujoco_records.clone().unwrap_or_else(|| path.with_file_name(MUJOCO_RECORDS));
        let mujoco = records_if_any(&mujoco_path)?;
        let other = mujoco.as_deref().map(|r| (r, mujoco_path.as_path()));
        std::fs::write(doc, report::results_page(&records, &path, &plot, other)?)?;
        say!("wrote {} and {}", doc.display(), plot.display());
        if args.results_page.exists() {
            if report::refresh_section(&args.results_page, &records, &path, other)? {
                say!("refreshed the 3D section of {}", args.results_page.display());
            } else {
                say!("{} has no 3D section markers: left as it is", args.results_page.display());
            }
        }
    }
    Ok(())
}
