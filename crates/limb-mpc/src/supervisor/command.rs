//! What the supervisor tells the robot each tick ([`Command`],
//! [`SupervisorTick`]), the mode it is in ([`Mode`]) and how its task ended
//! ([`Outcome`]).

use serde::{Deserialize, Serialize};

use crate::Vector;
use crate::controller::StepResult;
use crate::safety::{SafetyEvent, SafetyReadings};
use crate::trajectory::TaskCommand;

/// What the robot should do with its effectors this tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Command {
    /// Follow the task: move the equilibrium positions here (stacked, m).
    Move {
        /// The new equilibrium positions, m.
        x_eq: Vector,
    },
    /// Hold the equilibrium positions here.
    Hold {
        /// The equilibrium positions, m.
        x_eq: Vector,
    },
    /// Lowering the limb back along its path: move the equilibrium positions here.
    Retreat {
        /// The new equilibrium positions, m.
        x_eq: Vector,
    },
    /// Finished (the task is complete, refused, or the retreat has ended):
    /// keep the equilibrium positions here.
    Done {
        /// The equilibrium positions, m.
        x_eq: Vector,
    },
}

impl Command {
    /// The equilibrium positions to command, m.
    pub fn x_eq(&self) -> &Vector {
        match self {
            Command::Move { x_eq }
            | Command::Hold { x_eq }
            | Command::Retreat { x_eq }
            | Command::Done { x_eq } => x_eq,
        }
    }

    /// True for [`Command::Done`].
    pub fn is_done(&self) -> bool {
        matches!(self, Command::Done { .. })
    }
}

/// The supervisor's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Following the task with the controller.
    Running,
    /// Holding at the last safe equilibrium before retreating.
    Holding,
    /// Holding still until the sensors read sanely again.
    SensorHold,
    /// Lowering the limb back along its path.
    Retreating,
    /// Finished.
    Done,
}

/// How a supervised task ended (or is ending).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Still running.
    Running,
    /// Every phase of the task completed, no event.
    Completed,
    /// Refused before the first command: a goal or path cannot be held.
    Refused,
    /// Stopped by a safety event (the first one is in [`super::Supervisor::events`]).
    Stopped,
}

/// The result of one [`super::Supervisor::tick`].
#[derive(Debug, Clone, PartialEq)]
pub struct SupervisorTick {
    /// What to do.
    pub command: Command,
    /// Events raised this tick.
    pub events: Vec<SafetyEvent>,
    /// The mode after this tick.
    pub mode: Mode,
    /// The task's request this tick, when the task ran.
    pub task: Option<TaskCommand>,
    /// The controller's step this tick, when it ran.
    pub step: Option<StepResult>,
    /// What the monitor read.
    pub readings: SafetyReadings,
}
