//! The supervisors' modes and their responses, written once for the planar
//! [`crate::Supervisor`] and the 3D [`crate::spatial::SpatialSupervisor`]:
//! the state each mode carries, the one transition function (an event's
//! response against the present state), and the commands of the modes
//! that do not run the task (holding, the sensor hold, the retreat back
//! along the commanded path, done). Each supervisor runs its own task and
//! controller while [`State::Running`]; the step limits are its
//! controller's ([`StepLimits`]).

use super::{Command, Mode, Outcome};
use crate::Vector;
use crate::safety::{Response, SafetyParams};

/// A controller's step limit (Eq. 11) on a change of the equilibrium
/// positions.
pub(crate) trait StepLimits {
    /// `d` is within the limits.
    fn within(&self, d: &Vector) -> bool;
    /// `d` shrunk into the limits.
    fn clip(&self, d: &Vector) -> Vector;
    /// `d`, a difference of two commands recomputed (so off by rounding),
    /// is within the limits widened by the factor `slack`.
    fn reaches(&self, d: &Vector, slack: f64) -> bool;
}

/// A supervisor's state, with what each mode needs to know ([`Mode`] is
/// its name, as reported).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum State {
    /// Following the task with the controller.
    Running,
    /// Holding at the last safe equilibrium until `until_s`, then retreating.
    Holding { until_s: f64 },
    /// Holding still; `sane_ticks` sane readings in a row so far.
    SensorHold { sane_ticks: usize },
    /// Lowering the limb back along its path; `index` the path entry aimed
    /// at.
    Retreating { index: usize },
    /// Finished.
    Done,
}

impl State {
    pub(crate) fn mode(self) -> Mode {
        match self {
            State::Running => Mode::Running,
            State::Holding { .. } => Mode::Holding,
            State::SensorHold { .. } => Mode::SensorHold,
            State::Retreating { .. } => Mode::Retreating,
            State::Done => Mode::Done,
        }
    }
}

/// The state, the outcome and the commanded path of a supervisor.
#[derive(Debug, Clone)]
pub(crate) struct Modes {
    pub(crate) state: State,
    pub(crate) outcome: Outcome,
    /// Equilibrium positions commanded so far (the first: where the task
    /// began).
    pub(crate) path: Vec<Vector>,
}

impl Modes {
    /// Running, nothing commanded yet.
    pub(crate) fn new() -> Self {
        Self { state: State::Running, outcome: Outcome::Running, path: Vec::new() }
    }

    /// The transition on an event whose table response is `r`, at `t_s`:
    /// the response actually taken (none when observing only, when done,
    /// or when the present mode already answers it). A response taken
    /// stops the task.
    pub(crate) fn transition(&mut self, r: Response, t_s: f64, params: &SafetyParams) -> Response {
        if !params.enforce {
            return Response::None;
        }
        let taken = match (self.state, r) {
            (State::Done, _) => Response::None,
            (State::SensorHold { .. }, Response::HoldUntilSane) => r,
            (_, Response::HoldUntilSane) => {
                self.state = State::SensorHold { sane_ticks: 0 };
                r
            }
            (State::Running, Response::HoldThenRetreat) => {
                // Undo the command after which the event was measured.
                if self.path.len() > 1 {
                    self.path.pop();
                }
                self.state = State::Holding { until_s: t_s + params.hold_before_retreat_s };
                r
            }
            (State::Running | State::Holding { .. }, Response::Retreat) => {
                self.start_retreat();
                r
            }
            _ => Response::None,
        };
        if taken != Response::None && self.outcome == Outcome::Running {
            self.outcome = Outcome::Stopped;
        }
        taken
    }

    fn start_retreat(&mut self) {
        self.state = State::Retreating { index: self.path.len().saturating_sub(1) };
    }

    /// The command, from the equilibrium `current`, of the present mode
    /// when it is not [`State::Running`] (whose command is the task's):
    /// `None` while running. `sane`: this tick's readings are sane.
    pub(crate) fn respond(
        &mut self,
        t_s: f64,
        current: &Vector,
        sane: bool,
        params: &SafetyParams,
        limits: &impl StepLimits,
    ) -> Option<Command> {
        loop {
            match self.state {
                State::Running => return None,
                State::Done => return Some(Command::Done { x_eq: current.clone() }),
                State::SensorHold { sane_ticks } => {
                    let sane_ticks = if sane { sane_ticks + 1 } else { 0 };
                    self.state = State::SensorHold { sane_ticks };
                    if sane_ticks >= params.sensor_recovery_ticks {
                        self.start_retreat();
                    }
                    return Some(Command::Hold { x_eq: current.clone() });
                }
                State::Holding { until_s } => {
                    if t_s >= until_s {
                        self.start_retreat();
                        continue;
                    }
                    let target = self.path.last().unwrap_or(current);
                    return Some(Command::Hold { x_eq: toward(current, target, limits) });
                }
                State::Retreating { index } => {
                    let (next, index) = self.retreat_step(current, index, limits);
                    if index == 0 && next == *current {
                        self.state = State::Done;
                        if self.outcome == Outcome::Running {
                            self.outcome = Outcome::Stopped;
                        }
                        return Some(Command::Done { x_eq: current.clone() });
                    }
                    self.state = State::Retreating { index };
                    return Some(Command::Retreat { x_eq: next });
                }
            }
        }
    }

    /// The next equilibrium along the recorded path, backwards from entry
    /// `index`: as far back as one step from `current` reaches; returns it
    /// and the entry it aims at.
    fn retreat_step(&self, current: &Vector, index: usize, limits: &impl StepLimits) -> (Vector, usize) {
        // Consecutive commands were within the step limits; recomputed
        // differences may exceed them by rounding, hence the tolerance here
        // (the command itself is clipped exactly by `toward`).
        let slack = 1.0 + 1e-9;
        let mut k = index.min(self.path.len().saturating_sub(1));
        while k > 0 && limits.reaches(&(&self.path[k - 1] - current), slack) {
            k -= 1;
        }
        if k > 0 && self.path.get(k) == Some(current) {
            k -= 1;
        }
        let next = match self.path.get(k) {
            Some(target) => toward(current, target, limits),
            None => current.clone(),
        };
        (next, k)
    }
}

/// From `current` toward `target`, within the step limits.
pub(crate) fn toward(current: &Vector, target: &Vector, limits: &impl StepLimits) -> Vector {
    let d = target - current;
    if limits.within(&d) {
        return target.clone();
    }
    // `current + u` rounds; shrink `u` until the step as represented is
    // within the limits too.
    let mut u = limits.clip(&d);
    for _ in 0..8 {
        let next = current + &u;
        if limits.within(&(&next - current)) {
            return next;
        }
        u *= 1.0 - 1e-12;
    }
    current.clone()
}
