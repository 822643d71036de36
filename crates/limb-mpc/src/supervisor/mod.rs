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
use crate::observer::AngleObserver;
use crate::reachability::Reachability;
use crate::safety::{
    Prediction, ProgressCheck, Response, SafetyEvent, SafetyEventKind, SafetyMonitor, SafetyParams,
};
use crate::trajectory::Task;

mod command;
pub(crate) mod modes;
mod reach;
mod response;
mod task;
mod tick;

pub use command::{Command, Mode, Outcome, SupervisorTick};
use modes::{Modes, State};

/// The controller, a task and the safety checks (see the module docs).
#[derive(Debug)]
pub struct Supervisor {
    controller: Controller,
    task: Task,
    monitor: SafetyMonitor,
    params: SafetyParams,
    /// The mode, the outcome and the commanded path.
    modes: Modes,
    commanded: Option<Vector>,
    predicted_q: Option<Vector>,
    /// The last step's prediction was left out (a relaxed step).
    prediction_untrusted: bool,
    solver_failures: usize,
    progress: ProgressCheck,
    stalled_now: Option<f64>,
    /// When not enforcing: the move phase whose stall or timeout has been
    /// recorded (once per phase).
    progress_reported: Option<usize>,
    pending: Vec<(SafetyEventKind, Response)>,
    events: Vec<SafetyEvent>,
    /// Online identification of the gravity moments, with the prior model's
    /// parameters it corrects (the monitor keeps the prior model).
    identification: Option<(GravityEstimator, limb_model::LimbModel)>,
    /// The angle observer, when on ([`Supervisor::with_angle_filter`]).
    observer: Option<AngleObserver>,
    /// The mode and task phase of the last tick: a change starts a new
    /// phase of the monitor ([`SafetyMonitor::begin_phase`]).
    phase: Option<(Mode, usize)>,
}

impl Supervisor {
    /// Give the task and the controller the measured joint angles blended
    /// with the controller's own prediction of them, `q_hat = p + gain (q -
    /// p)` with `p` the last step's `predicted_q` ([`AngleObserver`], whose
    /// doc says why). `gain` in (0, 1]; 1 is the raw measurement. Without a
    /// trusted prediction (the first tick, after a relaxed step or a mode
    /// change) the raw angles are used. The safety checks and the
    /// identification always read the raw measurement.
    pub fn with_angle_filter(mut self, gain: f64) -> Result<Self, MpcError> {
        self.observer = Some(AngleObserver::new(gain)?);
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
        controller.set_sensing(&params.sensor_noise, crate::safety::checks::contact::lost_ticks(&params))?;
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
            modes: Modes::new(),
            commanded: None,
            predicted_q: None,
            prediction_untrusted: false,
            solver_failures: 0,
            progress: ProgressCheck::default(),
            stalled_now: None,
            progress_reported: None,
            pending: Vec::new(),
            events: Vec::new(),
            identification: None,
            observer: None,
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
        let running = self.modes.state == State::Running;
        prediction_of(self.predicted_q.as_ref().filter(|_| running), self.prediction_untrusted && running)
    }

    /// The limits.
    pub fn params(&self) -> &SafetyParams {
        &self.params
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.modes.state.mode()
    }

    /// How the task ended, or [`Outcome::Running`].
    pub fn outcome(&self) -> &Outcome {
        &self.modes.outcome
    }

    /// Every event so far, in order.
    pub fn events(&self) -> &[SafetyEvent] {
        &self.events
    }

    /// True once the supervisor has nothing more to do.
    pub fn is_done(&self) -> bool {
        self.modes.state == State::Done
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
