//! [`Supervisor`]: the controller, its task and the safety checks in one
//! per-tick call — the way to run the controller on a robot.
//!
//! Each tick the measured state goes in and a [`Command`] comes out, with any
//! [`SafetyEvent`] raised that tick. The [`SafetyMonitor`] checks the
//! measured state ([`SafetyParams`]); the supervisor also watches the task
//! (stall, per-move timeout) and the solver, and before the first command it
//! checks that the task's goals and paths can be held at all
//! ([`Reachability`]).
//!
//! The principle: never let go of a held limb, never raise a normal force
//! above its limit, come to rest. The response table
//! ([`SafetyEventKind::response`]):
//!
//! | event | response |
//! | --- | --- |
//! | contact lost, slip, force above limit, force rate, joint limit, model mismatch, external moment, solver failure | hold at the last safe equilibrium for `hold_before_retreat_s`, then retreat |
//! | measured instability, stall, move timeout | retreat at once |
//! | sensor fault (non-finite, frozen, jump) | hold the effectors still until the sensors read sanely for `sensor_recovery_ticks`, then retreat |
//! | unreachable goal or path | refuse before moving (or, with [`crate::safety::ReachabilityPolicy::GoAsFarAsReachable`], shorten the move) |
//!
//! "Retreat" replays the effectors' equilibrium positions of the task so far
//! backwards, at most the step limit (Eq. 11) per tick, to where they were at
//! the first tick: it lowers the limb along the path it was lifted by,
//! without the model, the QP or the force sensor, any of which may be what
//! failed. "Last safe equilibrium" is the equilibrium before the command
//! after which the event was measured. Once a response has begun, later
//! events are recorded with [`Response::None`] (sensor faults still hold the
//! retreat until the sensors recover). Every command is within the step
//! limits of the one before it.

use crate::Vector;
use crate::controller::Controller;
use crate::error::MpcError;
use crate::identification::{EstimatorParams, GravityEstimator};
use crate::reachability::Reachability;
use crate::safety::{
    Measurement, Prediction, Response, SafetyEvent, SafetyEventKind, SafetyMonitor, SafetyParams,
};
use crate::trajectory::Task;

mod command;
mod reach;
mod response;
mod task;

pub use command::{Command, Mode, Outcome, SupervisorTick};

/// Stall bookkeeping: progress toward the active waypoint.
#[derive(Debug, Clone, Default)]
struct Stall {
    key: Option<(usize, usize)>,
    best_rad: f64,
    since_s: f64,
}

/// The supervisor's state, with what each mode needs to know ([`Mode`] is
/// its name, as reported).
#[derive(Debug, Clone, Copy, PartialEq)]
enum State {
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
    fn mode(self) -> Mode {
        match self {
            State::Running => Mode::Running,
            State::Holding { .. } => Mode::Holding,
            State::SensorHold { .. } => Mode::SensorHold,
            State::Retreating { .. } => Mode::Retreating,
            State::Done => Mode::Done,
        }
    }
}

/// The controller, a task and the safety checks (see the module docs).
#[derive(Debug)]
pub struct Supervisor {
    controller: Controller,
    task: Task,
    monitor: SafetyMonitor,
    params: SafetyParams,
    state: State,
    outcome: Outcome,
    /// Equilibrium positions commanded so far (the first: where the task began).
    path: Vec<Vector>,
    commanded: Option<Vector>,
    predicted_q: Option<Vector>,
    /// The last step's prediction was left out (a relaxed step).
    prediction_untrusted: bool,
    solver_failures: usize,
    stall: Stall,
    stalled_now: Option<f64>,
    /// When not enforcing: the move phase whose stall or timeout has been
    /// recorded (once per phase).
    progress_reported: Option<usize>,
    pending: Vec<(SafetyEventKind, Response)>,
    events: Vec<SafetyEvent>,
    /// Online identification of the gravity moments, with the prior model's
    /// parameters it corrects (the monitor keeps the prior model).
    identification: Option<(GravityEstimator, limb_model::LimbModel)>,
    /// Gain of the angle observer, when on ([`Supervisor::with_angle_filter`]).
    angle_filter_gain: Option<f64>,
    /// The mode and task phase of the last tick: a change starts a new
    /// phase of the monitor ([`SafetyMonitor::begin_phase`]).
    phase: Option<(Mode, usize)>,
}

impl Supervisor {
    /// Give the task and the controller the measured joint angles blended
    /// with the controller's own prediction of them, `q_hat = p + gain (q -
    /// p)` with `p` the last step's `predicted_q` (a fixed-gain observer:
    /// with readings as noisy as a vision pose estimate, 0.01 rad, the
    /// controller otherwise chases noise as large as the follower's 0.01 rad
    /// steps). `gain` in (0, 1]; 1 is the raw measurement. Without a
    /// trusted prediction (the first tick, after a relaxed step or a mode
    /// change) the raw angles are used. The safety checks and the
    /// identification always read the raw measurement.
    pub fn with_angle_filter(mut self, gain: f64) -> Result<Self, MpcError> {
        if !(gain > 0.0 && gain <= 1.0) {
            return Err(MpcError::InvalidParameter {
                field: "angle_filter_gain".into(),
                reason: format!("must be in (0, 1], got {gain}"),
            });
        }
        self.angle_filter_gain = Some(gain);
        Ok(self)
    }

    /// Learn the limb's gravity moments from the measured state
    /// ([`GravityEstimator`]) and give the controller the corrected model
    /// on every accepted tick while the task runs. The safety checks keep
    /// the prior model (a model that moves would move their baselines).
    pub fn with_identification(mut self, params: EstimatorParams) -> Result<Self, MpcError> {
        let prior = self.controller.model().clone();
        self.identification = Some((GravityEstimator::new(&prior, params)?, prior));
        Ok(self)
    }

    /// The gravity estimator, when identification is on.
    pub fn estimator(&self) -> Option<&GravityEstimator> {
        self.identification.as_ref().map(|(e, _)| e)
    }

    /// Supervise `controller` running `task` with the limits `params`. The
    /// task's goals and paths are checked for static holdability here
    /// ([`SafetyParams::reachability`]); a refusal is reported, and the task
    /// ended, on the first tick.
    ///
    /// The controller's normal-force reserve is resolved for the sensing
    /// `params` state ([`Controller::set_sensing`]), so that its QP keeps
    /// the forces it holds clear of the contact and force limits by what
    /// the readings' noise and bias need ([`crate::NormalForceReserve`]).
    pub fn new(mut controller: Controller, task: Task, params: SafetyParams) -> Result<Self, MpcError> {
        params.sensor_noise.validate()?;
        controller.set_sensing(&params.sensor_noise, params.contact_lost_ticks)?;
        let monitor = SafetyMonitor::new(
            controller.model().clone(),
            controller.stiffness().clone(),
            controller.params().clone(),
            params.clone(),
        )?;
        let mut s = Self {
            controller,
            task,
            monitor,
            params,
            state: State::Running,
            outcome: Outcome::Running,
            path: Vec::new(),
            commanded: None,
            predicted_q: None,
            prediction_untrusted: false,
            solver_failures: 0,
            stall: Stall::default(),
            stalled_now: None,
            progress_reported: None,
            pending: Vec::new(),
            events: Vec::new(),
            identification: None,
            angle_filter_gain: None,
            phase: None,
        };
        s.check_reachability()?;
        Ok(s)
    }

    /// The reachability test of this supervisor's controller and limits
    /// ([`Reachability::for_supervisor`] of its model).
    pub fn reachability(&self) -> Result<Reachability, MpcError> {
        Reachability::for_supervisor(
            self.controller.model().clone(),
            self.controller.stiffness().clone(),
            self.controller.params(),
            &self.params,
        )
    }

    /// The controller (unsupervised use: [`Controller::step`]).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// The monitor that checks each measurement (a copy, fed other
    /// measurements, checks them as this supervisor would: a simulator
    /// runs one on the world's true signals).
    pub fn monitor(&self) -> &SafetyMonitor {
        &self.monitor
    }

    /// What the next measurement's angles are checked against: the
    /// prediction of the last command while the task runs.
    pub fn prediction(&self) -> Prediction<'_> {
        let running = self.state == State::Running;
        prediction_of(self.predicted_q.as_ref().filter(|_| running), self.prediction_untrusted && running)
    }

    /// The limits.
    pub fn params(&self) -> &SafetyParams {
        &self.params
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.state.mode()
    }

    /// How the task ended, or [`Outcome::Running`].
    pub fn outcome(&self) -> &Outcome {
        &self.outcome
    }

    /// Every event so far, in order.
    pub fn events(&self) -> &[SafetyEvent] {
        &self.events
    }

    /// True once the supervisor has nothing more to do.
    pub fn is_done(&self) -> bool {
        self.state == State::Done
    }

    /// One control tick: check `m`, respond, and return the command. Errors
    /// only on vectors of the wrong length, or when no finite equilibrium
    /// position has ever been known (the first measurement's `x_eq` is not
    /// finite), since then there is nothing safe to command.
    ///
    /// # Examples
    ///
    /// A contact that loses its force is answered within two ticks (the
    /// quasistatic plant stands in for the limb; the shank's force is
    /// zeroed before the supervisor sees it):
    ///
    /// ```
    /// use limb_model::{LimbModel, Stiffness, Vector};
    /// use limb_mpc::quasistatic::QuasistaticPlant;
    /// use limb_mpc::{
    ///     Controller, FollowerParams, Measurement, MpcParams, Response, SafetyEventKind, SafetyParams, Supervisor, Task,
    /// };
    ///
    /// let (model, k) = (LimbModel::leg(), Stiffness::isotropic(2, 1000.0)?);
    /// let start = Vector::from_row_slice(&[0.2, -0.1]);
    /// let mut plant = QuasistaticPlant::at_rest(model.clone(), k.clone(), &start)?;
    /// let controller = Controller::new(model, k, MpcParams::recommended())?;
    /// let task = Task::lift_and_return(&start, &Vector::from_row_slice(&[0.5, 0.2]), 1.0, FollowerParams::default())?;
    /// let mut sup = Supervisor::new(controller, task, SafetyParams::default())?;
    /// let mut events = Vec::new();
    /// for tick in 0..6 {
    ///     let mut m = Measurement::new(tick as f64 / 3.0, plant.state().clone());
    ///     m.state.f[2] = 0.0;
    ///     m.state.f[3] = 0.0;
    ///     let out = sup.tick(&m)?;
    ///     events.extend(out.events);
    ///     plant.command(out.command.x_eq())?;
    /// }
    /// let first = &events[0];
    /// assert!(matches!(first.kind, SafetyEventKind::ContactLost { contact: 1, .. }));
    /// assert_eq!(first.response, Response::HoldThenRetreat);
    /// # Ok::<(), limb_mpc::MpcError>(())
    /// ```
    pub fn tick(&mut self, m: &Measurement) -> Result<SupervisorTick, MpcError> {
        let running = self.state == State::Running;
        let predicted = if running { self.predicted_q.take() } else { None };
        self.predicted_q = None;
        let prediction = prediction_of(predicted.as_ref(), self.prediction_untrusted && running);
        self.prediction_untrusted = false;
        let (kinds, mut readings) = self.monitor.check(m, prediction)?;
        if readings.sane
            && running
            && let Some((est, prior)) = self.identification.as_mut()
            && est.update(prior, m)?
        {
            // A moment the prior's masses cannot reach keeps the model.
            if let Ok(mut p) = prior.params().with_gravity_moments(&est.moments_nm()) {
                if let Some((shape, scale)) = est.passive() {
                    p.passive = shape;
                    p.passive_scale = scale;
                }
                self.controller.set_model_params(p)?;
            }
        }
        // What the task and the controller are given: the raw measurement,
        // or its angles blended with the prediction (`with_angle_filter`).
        let observed = match (self.angle_filter_gain, &predicted) {
            (Some(g), Some(p)) if readings.sane => {
                let mut o = m.clone();
                o.state.q = p + (&m.state.q - p) * g;
                std::borrow::Cow::Owned(o)
            }
            _ => std::borrow::Cow::Borrowed(m),
        };
        self.stalled_now = None;
        let current = match &self.commanded {
            Some(c) => c.clone(),
            None if m.state.x_eq.iter().all(|v| v.is_finite()) => m.state.x_eq.clone(),
            None => {
                return Err(MpcError::InvalidState {
                    what: "x_eq",
                    reason: "no finite equilibrium position known".into(),
                });
            }
        };
        if self.path.is_empty() {
            self.path.push(current.clone());
        }
        let mut events = Vec::new();
        for (kind, response) in std::mem::take(&mut self.pending) {
            events.push(SafetyEvent { t_s: m.t_s, kind, response });
        }
        for kind in kinds {
            let response = self.transition(kind.response(), m.t_s);
            events.push(SafetyEvent { t_s: m.t_s, kind, response });
        }
        let mut task_cmd = None;
        let mut step = None;
        let command = loop {
            match self.state {
                State::Done => break Command::Done { x_eq: current.clone() },
                State::SensorHold { sane_ticks } => {
                    let sane_ticks = if readings.sane { sane_ticks + 1 } else { 0 };
                    self.state = State::SensorHold { sane_ticks };
                    if sane_ticks >= self.params.sensor_recovery_ticks {
                        self.start_retreat();
                    }
                    break Command::Hold { x_eq: current.clone() };
                }
                State::Holding { until_s } => {
                    if m.t_s >= until_s {
                        self.start_retreat();
                        continue;
                    }
                    let target = self.path.last().cloned().unwrap_or_else(|| current.clone());
                    let next = self.toward(&current, &target);
                    break Command::Hold { x_eq: next };
                }
                State::Retreating { index } => {
                    let (next, index) = self.retreat_step(&current, index);
                    if index == 0 && next == current {
                        self.state = State::Done;
                        if self.outcome == Outcome::Running {
                            self.outcome = Outcome::Stopped;
                        }
                        break Command::Done { x_eq: current.clone() };
                    }
                    self.state = State::Retreating { index };
                    break Command::Retreat { x_eq: next };
                }
                State::Running => match self.run_task(&observed, &current, &mut events)? {
                    Some((cmd, tc, st)) => {
                        task_cmd = tc;
                        step = st;
                        break cmd;
                    }
                    None => continue,
                },
            }
        };
        readings.stalled_s = self.stalled_now;
        let phase = (self.state.mode(), task_cmd.as_ref().map_or(0, |c| c.phase));
        if self.phase.is_some_and(|p| p != phase) {
            self.monitor.begin_phase();
        }
        self.phase = Some(phase);
        match &mut self.commanded {
            // The storage is reused (its size is the limb's).
            Some(c) if c.len() == command.x_eq().len() => c.copy_from(command.x_eq()),
            c => *c = Some(command.x_eq().clone()),
        }
        self.events.extend(events.iter().cloned());
        Ok(SupervisorTick { command, events, mode: self.state.mode(), task: task_cmd, step, readings })
    }
}

/// The prediction a tick is checked against: the predicted angles, else
/// untrusted (a relaxed step's) or a restart of the mismatch window.
fn prediction_of(predicted_q: Option<&Vector>, untrusted: bool) -> Prediction<'_> {
    match (predicted_q, untrusted) {
        (Some(q), _) => Prediction::Angles(q),
        (None, true) => Prediction::Untrusted,
        (None, false) => Prediction::Restart,
    }
}
