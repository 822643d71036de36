//! The controller lifting the leg on a quasistatic plant (the limb-model
//! equilibrium solver), from the start state to Goal 1 and to Goal 2 and
//! back, printing each step and a summary.
//!
//! The controller uses `MpcParams::recommended()`, whose exact linearisation
//! matters here: on this plant, which has no damping, the paper's
//! constant-Jacobian form under-predicts the shank's motion near the lifted
//! poses of Goal 1 (the small eigenvalue of Eq. 16's matrix is 6.7 in the
//! paper's form against 4.7 exact at K = 1000 N/m) and the loop overshoots
//! and oscillates until the plant's equilibrium branch ends.
//!
//! `cargo run --release --example quasistatic_lift [-- STIFFNESS_N_PER_M]`
//!
//! With a stiffness of 500 N/m Goal 1 cannot be held inside the friction
//! cone (docs/controller.md, "Static stability"): the lift stops at the
//! stability limit, and after the paper's 60 s timeout the leg is taken back
//! to the start; the example then exits with an error.

use limb::model::{LimbModel, Stiffness, Vector};
use limb::mpc::quasistatic::{LoopTick, QuasistaticPlant, closed_loop_tick, lift_task};
use limb::mpc::{Controller, MpcParams};

/// The paper's trial timeout for a lift, s (the authors' released code's).
const LIFT_TIMEOUT_S: f64 = 60.0;
/// Control rate, Hz (Section IV-C).
const RATE_HZ: f64 = 3.0;
/// Safety cap on the ticks of one task.
const MAX_TICKS: usize = 2000;

fn print_tick(t: &LoopTick) {
    let q = &t.state.q;
    let n = LimbModel::leg().normals(q).unwrap_or_else(|_| Vector::zeros(4));
    let fn_t = -(n[0] * t.state.f[0] + n[1] * t.state.f[1]);
    let fn_s = -(n[2] * t.state.f[2] + n[3] * t.state.f[3]);
    let limit = if t.step.at_stability_limit() { " at stability limit" } else { "" };
    println!(
        "{:6.2} {:5} {:8.4} {:8.4} {:8.2} {:8.2} {:5} {:?}{limit}",
        t.t_s, t.phase, q[0], q[1], fn_t, fn_s, t.step.iterations, t.step.status
    );
}

fn main() -> std::process::ExitCode {
    limb_cli::exit_code(run().map(|()| true))
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let k_n_per_m: f64 = match std::env::args().nth(1) {
        Some(a) => a.parse().map_err(|e| format!("stiffness {a:?}: {e}"))?,
        None => 1000.0,
    };
    let q_start = Vector::from_vec(vec![0.2, -0.1]);
    let mut all_ok = true;
    for (name, goal) in [("Goal 1", [0.628, 0.385]), ("Goal 2", [0.471, -0.443])] {
        let goal = Vector::from_column_slice(&goal);
        let k = Stiffness::isotropic(2, k_n_per_m)?;
        let mut plant = QuasistaticPlant::at_rest(LimbModel::leg(), k.clone(), &q_start)?;
        let mut controller = Controller::new(LimbModel::leg(), k, MpcParams::recommended())?;
        let mut task = lift_task(&q_start, &goal, 5.0)?;
        println!(
            "\n{name}: [{:.3}, {:.3}] -> [{:.3}, {:.3}] -> start, K = {k_n_per_m} N/m",
            q_start[0], q_start[1], goal[0], goal[1]
        );
        println!(
            "{:>6} {:>5} {:>8} {:>8} {:>8} {:>8} {:>5} status",
            "t_s", "phase", "q_t", "q_s", "fn_t_N", "fn_s_N", "iter"
        );
        // The task, each movement given the paper's timeout: a lift that
        // times out is abandoned and the leg sent back to the start.
        let mut log: Vec<LoopTick> = Vec::new();
        for tick in 0..MAX_TICKS {
            let t_s = tick as f64 / RATE_HZ;
            if task.current_phase() == 0 && task.phase_elapsed_s(t_s) >= LIFT_TIMEOUT_S {
                let q = &plant.state().q;
                let at_limit = log.last().is_some_and(|t| t.step.at_stability_limit());
                println!(
                    "{name}: not reached in {LIFT_TIMEOUT_S} s; stopped at [{:.4}, {:.4}]{}; returning to the start",
                    q[0],
                    q[1],
                    if at_limit { " at the stability limit" } else { "" }
                );
                task.abort_to(&q_start, t_s)?;
            }
            let cmd = task.update(&plant.state().q, t_s)?;
            if cmd.done {
                break;
            }
            let t = closed_loop_tick(&mut controller, &mut plant, &cmd, t_s)?;
            print_tick(&t);
            log.push(t);
        }
        let lifted = task.aborted_phase().is_none();
        if !lifted {
            println!("{name}: lift abandoned; back at the start: {}", task.is_done());
        }
        let done = lifted && task.is_done();
        let q_end = &plant.state().q;
        let solved = log.iter().filter(|t| t.step.status.is_solved()).count();
        println!(
            "{name}: {} ticks ({:.1} s), done {done}, final q [{:.4}, {:.4}], {solved}/{} steps solved, phase ends {:?} s",
            log.len(),
            log.len() as f64 / RATE_HZ,
            q_end[0],
            q_end[1],
            log.len(),
            task.phase_end_times_s()
        );
        all_ok &= done;
    }
    if all_ok { Ok(()) } else { Err("a task did not finish".into()) }
}
