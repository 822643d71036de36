//! A quasistatic plant: the limb-model equilibrium solver standing in for a
//! real limb, to test the controller in closed loop without physics. The
//! plant's limb may differ from the controller's model (model error).

use limb_model::{EquilibriumOptions, LimbModel, Stiffness};

use crate::Vector;
use crate::controller::{Controller, MpcState, StepResult};
use crate::error::MpcError;
use crate::trajectory::{FollowerParams, Task, TaskCommand};

/// A limb that is always in quasistatic equilibrium with the effectors
/// (Eq. 6), its contacts fixed to the links (no slip).
#[derive(Debug, Clone)]
pub struct QuasistaticPlant {
    model: LimbModel,
    stiffness: Stiffness,
    state: MpcState,
}

impl QuasistaticPlant {
    /// The plant at rest at `q`, held by the normal-only support forces.
    pub fn at_rest(model: LimbModel, stiffness: Stiffness, q: &Vector) -> Result<Self, MpcError> {
        let state = MpcState::at_rest(&model, &stiffness, q)?;
        Ok(Self { model, stiffness, state })
    }

    /// The current state.
    pub fn state(&self) -> &MpcState {
        &self.state
    }

    /// The plant's (true) limb.
    pub fn model(&self) -> &LimbModel {
        &self.model
    }

    /// Move the equilibrium positions to `x_eq` and let the limb settle.
    /// The limb follows the equilibrium branch it is on: when Newton's method
    /// from the current pose fails, `x_eq` is moved there in up to 64 equal
    /// sub-steps (continuation), as a slowly moving effector would. An error
    /// means the branch ends (a fold: a real limb would fall or snap).
    pub fn command(&mut self, x_eq: &Vector) -> Result<&MpcState, MpcError> {
        let opts = EquilibriumOptions::default();
        let from = self.state.x_eq.clone();
        let mut last_err = None;
        for pieces in [1usize, 4, 16, 64] {
            let mut q = self.state.q.clone();
            let mut sol = None;
            for k in 1..=pieces {
                let target = &from + (x_eq - &from) * (k as f64 / pieces as f64);
                match self.model.equilibrium(&target, &self.stiffness, &q, &opts) {
                    Ok(s) => {
                        q = s.q.clone();
                        sol = Some(s);
                    }
                    Err(e) => {
                        last_err = Some(e);
                        sol = None;
                        break;
                    }
                }
            }
            if let Some(sol) = sol {
                self.state = MpcState {
                    x: self.model.contact_positions(&sol.q)?,
                    q: sol.q,
                    f: sol.forces_n,
                    x_eq: x_eq.clone(),
                };
                return Ok(&self.state);
            }
        }
        Err(last_err.map_or_else(
            || MpcError::InvalidState { what: "x_eq", reason: "no equilibrium".into() },
            MpcError::Model,
        ))
    }
}

/// One tick of a closed-loop run.
#[derive(Debug, Clone)]
pub struct LoopTick {
    /// Simulated time, s.
    pub t_s: f64,
    /// Task phase index.
    pub phase: usize,
    /// The controller's result.
    pub step: StepResult,
    /// The plant's state after the command.
    pub state: MpcState,
}

/// One tick at time `t_s`: the controller's step towards `cmd` from the
/// plant's state, and the plant settled under the command.
pub fn closed_loop_tick(
    controller: &mut Controller,
    plant: &mut QuasistaticPlant,
    cmd: &TaskCommand,
    t_s: f64,
) -> Result<LoopTick, MpcError> {
    let step = controller.step(plant.state(), &cmd.dq_des)?;
    let state = plant.command(&step.x_eq)?.clone();
    Ok(LoopTick { t_s, phase: cmd.phase, step, state })
}

/// Run `task` in closed loop on `plant` with `controller` at `rate_hz`
/// until the task is done or `max_ticks` ticks have passed.
pub fn run_closed_loop(
    controller: &mut Controller,
    plant: &mut QuasistaticPlant,
    task: &mut Task,
    rate_hz: f64,
    max_ticks: usize,
    mut on_tick: impl FnMut(&LoopTick),
) -> Result<Vec<LoopTick>, MpcError> {
    let mut log = Vec::new();
    for k in 0..max_ticks {
        let t_s = k as f64 / rate_hz;
        let cmd = task.update(&plant.state().q, t_s)?;
        if cmd.done {
            break;
        }
        let tick = closed_loop_tick(controller, plant, &cmd, t_s)?;
        on_tick(&tick);
        log.push(tick);
    }
    Ok(log)
}

/// The paper's lift task with the default follower: start -> goal, hold
/// `hold_s`, goal -> start.
pub fn lift_task(q_start: &Vector, q_goal: &Vector, hold_s: f64) -> Result<Task, MpcError> {
    Task::lift_and_return(q_start, q_goal, hold_s, FollowerParams::default())
}
