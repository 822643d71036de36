//! The controller lifting the leg on a quasistatic plant (the limb-model
//! equilibrium solver), from the start state to Goal 1 and to Goal 2 and
//! back, printing each step and a summary.
//!
//! The controller uses `MpcParams::recommended()`, whose exact linearisation
//! matters here: on
//! this plant, which has no damping, the paper's constant-Jacobian form
//! under-predicts the shank's motion near the lifted poses of Goal 1 (the
//! small eigenvalue of Eq. 16's matrix is 6.7 in the paper's form against
//! 4.7 exact at K = 1000 N/m) and the loop overshoots and oscillates until
//! the plant's equilibrium branch ends.
//!
//! `cargo run --release --example quasistatic_lift`

use limb::model::{LimbModel, Stiffness, Vector};
use limb::mpc::quasistatic::{QuasistaticPlant, lift_task, run_closed_loop};
use limb::mpc::{Controller, MpcParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let q_start = Vector::from_vec(vec![0.2, -0.1]);
    let mut all_ok = true;
    for (name, goal) in [("Goal 1", [0.628, 0.385]), ("Goal 2", [0.471, -0.443])] {
        let goal = Vector::from_column_slice(&goal);
        let k = Stiffness::isotropic(2, 1000.0)?;
        let mut plant = QuasistaticPlant::at_rest(LimbModel::leg(), k.clone(), &q_start)?;
        let params = MpcParams::recommended();
        let mut controller = Controller::new(LimbModel::leg(), k, params)?;
        let mut task = lift_task(&q_start, &goal, 5.0)?;
        println!(
            "\n{name}: [{:.3}, {:.3}] -> [{:.3}, {:.3}] -> start",
            q_start[0], q_start[1], goal[0], goal[1]
        );
        println!(
            "{:>6} {:>5} {:>8} {:>8} {:>8} {:>8} {:>5} status",
            "t_s", "phase", "q_t", "q_s", "fn_t_N", "fn_s_N", "iter"
        );
        let log = run_closed_loop(&mut controller, &mut plant, &mut task, 3.0, 2000, |t| {
            let q = &t.state.q;
            let n = LimbModel::leg().normals(q).unwrap_or_else(|_| Vector::zeros(4));
            let fn_t = -(n[0] * t.state.f[0] + n[1] * t.state.f[1]);
            let fn_s = -(n[2] * t.state.f[2] + n[3] * t.state.f[3]);
            println!(
                "{:6.2} {:5} {:8.4} {:8.4} {:8.2} {:8.2} {:5} {:?}",
                t.t_s, t.phase, q[0], q[1], fn_t, fn_s, t.step.iterations, t.step.status
            );
        })?;
        let done = task.is_done();
        let q_end = &plant.state().q;
        let solved = log.iter().filter(|t| t.step.status.is_solved()).count();
        println!(
            "{name}: {} ticks ({:.1} s), done {done}, final q [{:.4}, {:.4}], {solved}/{} steps solved, phase ends {:?} s",
            log.len(),
            log.len() as f64 / 3.0,
            q_end[0],
            q_end[1],
            log.len(),
            task.phase_end_times_s()
        );
        all_ok &= done;
    }
    if all_ok { Ok(()) } else { Err("a task did not finish".into()) }
}
