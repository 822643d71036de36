//! [`Supervisor::tick`]: one control tick, from the measurement to the
//! command: the monitor's checks, the responses to their events, then the
//! command of the mode the supervisor is in.

use super::{State, Supervisor, SupervisorTick, prediction_of};
use crate::error::MpcError;
use crate::safety::{Measurement, SafetyEvent};

impl Supervisor {
    /// One control tick: check `m`, respond, and return the command. Errors
    /// only on vectors of the wrong length, or when no finite equilibrium
    /// position has ever been known (the first measurement's `x_eq` is not
    /// finite), since then there is nothing safe to command.
    ///
    /// # Examples
    ///
    /// A contact that loses its force is answered within two ticks (the
    /// quasistatic plant stands in for the limb, read exactly and the
    /// supervisor told so; the shank's force is zeroed before the supervisor
    /// sees it; noisy sensing takes the count of ticks its noise needs,
    /// [`crate::safety::checks::contact::lost_ticks`]):
    ///
    /// ```
    /// use limb_model::{LimbModel, Stiffness, Vector};
    /// use limb_mpc::quasistatic::QuasistaticPlant;
    /// use limb_mpc::{
    ///     Controller, FollowerParams, Measurement, MpcParams, Response, SafetyEventKind, SafetyParams, SensorNoise,
    ///     Supervisor, Task,
    /// };
    ///
    /// let (model, k) = (LimbModel::leg(), Stiffness::isotropic(2, 1000.0)?);
    /// let start = Vector::from_row_slice(&[0.2, -0.1]);
    /// let mut plant = QuasistaticPlant::at_rest(model.clone(), k.clone(), &start)?;
    /// let controller = Controller::new(model, k, MpcParams::recommended())?;
    /// let task = Task::lift_and_return(&start, &Vector::from_row_slice(&[0.5, 0.2]), 1.0, FollowerParams::default())?;
    /// let exact = SafetyParams { sensor_noise: SensorNoise::NONE, ..SafetyParams::default() };
    /// let mut sup = Supervisor::new(controller, task, exact)?;
    /// let mut events = Vec::new();
    /// for tick in 0..2 {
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
        let running = self.modes.state == State::Running;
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
        let observed = match (&self.observer, &predicted) {
            (Some(o), Some(p)) if readings.sane => {
                let mut blended = m.clone();
                blended.state.q = o.blend(p, &m.state.q);
                std::borrow::Cow::Owned(blended)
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
        if self.modes.path.is_empty() {
            self.modes.path.push(current.clone());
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
            let limits = self.controller.params();
            if let Some(c) = self.modes.respond(m.t_s, &current, readings.sane, &self.params, limits) {
                break c;
            }
            match self.run_task(&observed, &current, &mut events)? {
                Some((cmd, tc, st)) => {
                    task_cmd = tc;
                    step = st;
                    break cmd;
                }
                None => continue,
            }
        };
        readings.stalled_s = self.stalled_now;
        let phase = (self.modes.state.mode(), task_cmd.as_ref().map_or(0, |c| c.phase));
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
        Ok(SupervisorTick { command, events, mode: self.modes.state.mode(), task: task_cmd, step, readings })
    }
}
