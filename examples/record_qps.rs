//! Record the controller's QP at every tick of the nominal Goal-1 and Goal-2
//! trials into `benches/fixtures/qp_trials.json` (the peer comparison's
//! fixture). Only ticks where the QP of Fig. 2 was solved are kept.
//!
//! `cargo run --release --example record_qps`

use std::path::PathBuf;

use clap::Parser;
use limb::sim::trial::{GOAL_1, GOAL_2};
use limb::sim::{QpRecord, TickStatus, TrialConfig, run_trial_recording_qps};

/// Record the nominal Goal-1 and Goal-2 trials' QPs.
#[derive(Parser)]
#[command(name = "record_qps", version)]
struct Args {
    /// The fixture written (default: the peer comparison's).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> std::process::ExitCode {
    limb_cli::exit_code(run().map(|()| true))
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let mut all: Vec<QpRecord> = Vec::new();
    for goal in [GOAL_1, GOAL_2] {
        let mut qps = Vec::new();
        let r = run_trial_recording_qps(&TrialConfig::to_goal(goal), &mut qps)?;
        let n = qps.len();
        all.extend(qps.into_iter().filter(|q| q.status == TickStatus::Solved));
        println!("goal {goal:?}: success {}, {n} ticks recorded", r.summary.success);
    }
    let path = args.out.unwrap_or_else(|| {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/fixtures/qp_trials.json")
    });
    std::fs::write(&path, serde_json::to_string(&all)?)?;
    println!("wrote {} QPs to {}", all.len(), path.display());
    Ok(())
}
