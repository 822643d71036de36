//! [`SafetyMonitor`]: the checks on the measured state, tick by tick.
//!
//! It knows the controller's limb model (for the contact frames, the
//! kinematics and the stability of the measured state) and nothing of who
//! sends the commands, so it can watch a controller ([`crate::Supervisor`]),
//! a learned policy or a teleoperator alike.

use limb_model::{LimbModel, Pose, Stiffness};
use serde::{Deserialize, Serialize};

use crate::Vector;
use crate::controller::MpcState;
use crate::error::MpcError;
use crate::params::MpcParams;
use crate::safety::checks::contact::ContactCheck;
use crate::safety::checks::force::ForceCheck;
use crate::safety::checks::friction::{self, FrictionCheck};
use crate::safety::checks::mismatch::MismatchCheck;
use crate::safety::checks::sensors::SensorCheck;
use crate::safety::checks::slip::SlipCheck;
use crate::safety::checks::stability::StabilityCheck;
use crate::safety::checks::{Alarms, EventKey, Previous, joints};
use crate::safety::event::{EventFamily, SafetyEventKind};
use crate::safety::external_moment::ExternalMomentCheck;
use crate::safety::params::SafetyParams;

/// One tick's measurement. Its vectors must have the limb's sizes; their
/// values may be anything (NaN and infinities are sensor faults, not errors).
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// The caller's clock, s.
    pub t_s: f64,
    /// Joint angles, contact positions, contact forces (on the limb) and the
    /// effectors' current equilibrium positions.
    pub state: MpcState,
    /// Each contact's drift along its link since the task started, m, when
    /// the robot measures it (tactile pads, a camera). `None`: the monitor
    /// estimates it from the contact positions and its model's kinematics.
    pub slip_m: Option<Vector>,
    /// Where each contact's force acts on the limb, stacked `nd`, m: its
    /// centre of pressure, as a force-torque sensor at the pad gives it.
    /// `None`: at the contact positions, anywhere on the pad's face. The
    /// external-moment check and the gravity estimator use it (a pad that
    /// turns about an axis behind its face carries a tangential force there,
    /// whose moment moves the centre of pressure by centimetres); without
    /// it the external-moment check widens its band by half of each pad's
    /// width times its normal force.
    pub pressure_centers_m: Option<Vector>,
}

/// What the controller predicted of a measurement's joint angles, for the
/// model-mismatch check ([`SafetyParams::max_mismatch_rad`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Prediction<'a> {
    /// The angles the last command was predicted to give (`StepResult::predicted_q`).
    Angles(&'a Vector),
    /// The last command had a prediction the controller does not stand by (a
    /// step solved only with relaxed constraints, whose linear prediction
    /// lies outside them): the tick is left out of the mismatch window.
    Untrusted,
    /// No command was predicted (the task started, held or retreated): the
    /// mismatch window restarts.
    Restart,
}

impl Measurement {
    /// A measurement of `state` at `t_s` with no slip or centre-of-pressure
    /// readings (the monitor estimates the slip; forces act at `state.x`).
    pub fn new(t_s: f64, state: MpcState) -> Self {
        Self { t_s, state, slip_m: None, pressure_centers_m: None }
    }
}

/// What the monitor read from one measurement (for logs and for choosing
/// limits).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SafetyReadings {
    /// Compressive normal force of each contact, N.
    pub normal_force_n: Vec<f64>,
    /// Drift of each contact along its link since the start, m.
    pub slip_m: Vec<f64>,
    /// Each contact's measured tangential-to-normal force ratio `|c_i^T f_i|
    /// / (-n_i^T f_i)`, the friction it relies on (Eq. 12 holds when this is
    /// at most the controller's `mu`); 0 for a contact whose normal force is
    /// below [`SafetyParams::contact_min_normal_n`] (the contact check's
    /// business).
    #[serde(default)]
    pub friction_ratio: Vec<f64>,
    /// Rate of change of each normal force since the last tick, N/s.
    pub force_rate_n_per_s: Vec<f64>,
    /// The mismatch statistic (largest joint): the mean of `q - predicted_q`
    /// over the window less its mean over the baseline before it, rad.
    pub mismatch_rad: Option<f64>,
    /// The external-moment statistic at the joint nearest its bound: the
    /// latest window's mean of `J^T f - g - h` less the phase anchor's, N m
    /// (its magnitude).
    pub external_moment_change_nm: Option<f64>,
    /// The bound that change is compared with at that joint, N m
    /// (`safety::external_moment`).
    #[serde(default)]
    pub external_moment_bound_nm: Option<f64>,
    /// Stability of the measured state, N m/rad.
    pub stability_nm_per_rad: Option<f64>,
    /// Time without progress toward the active waypoint, s (filled by the
    /// supervisor during moves).
    pub stalled_s: Option<f64>,
    /// False when a sensor reading was not credible this tick (the other
    /// readings are then not computed).
    pub sane: bool,
}

/// The checks of [`SafetyParams`] on measured states, one per family
/// (`safety::checks`), run in a fixed order each tick. Each condition is
/// reported once, on the tick it starts; it is reported again only after it
/// has cleared.
#[derive(Debug, Clone)]
pub struct SafetyMonitor {
    model: LimbModel,
    stiffness: Stiffness,
    mpc: MpcParams,
    params: SafetyParams,
    prev: Option<Previous>,
    sensors: SensorCheck,
    contact: ContactCheck,
    force: ForceCheck,
    friction: FrictionCheck,
    slip: SlipCheck,
    mismatch: MismatchCheck,
    moments: ExternalMomentCheck,
    stability: StabilityCheck,
    active: Vec<EventKey>,
    /// The measured angles' kinematics, shared by the checks of a tick
    /// (kept between ticks for its storage).
    pose: Pose,
}

impl SafetyMonitor {
    /// A monitor for the controller's `model`, effector `stiffness` and
    /// parameters `mpc` (joint limits, `f_discomfort`).
    pub fn new(
        model: LimbModel,
        stiffness: Stiffness,
        mpc: MpcParams,
        params: SafetyParams,
    ) -> Result<Self, MpcError> {
        params.validate_for(model.num_contacts())?;
        mpc.validate_for(model.num_links(), model.num_contacts())?;
        model.check_stiffness(&stiffness)?;
        let n = model.num_contacts();
        let limits_n = params.normal_force_limits_n(n, mpc.f_discomfort_n);
        let contact = ContactCheck::new(n, &params);
        Ok(Self {
            model,
            stiffness,
            mpc,
            params,
            prev: None,
            sensors: SensorCheck::default(),
            contact,
            force: ForceCheck::new(limits_n),
            friction: FrictionCheck::new(n),
            slip: SlipCheck::default(),
            mismatch: MismatchCheck::default(),
            moments: ExternalMomentCheck::default(),
            stability: StabilityCheck::default(),
            active: Vec::new(),
            pose: Pose::default(),
        })
    }

    /// A new monitor of the same limb model, stiffness, controller limits
    /// and safety limits, told that its readings are exact
    /// ([`crate::SensorNoise::NONE`], the band width kept): the checks as
    /// they judge a world's true signals (a simulator's, a motion-capture
    /// reference), without the bands for noise and bias those signals do
    /// not have.
    pub fn for_exact_readings(&self) -> Result<Self, MpcError> {
        let sensor_noise =
            crate::SensorNoise { sigmas: self.params.sensor_noise.sigmas, ..crate::SensorNoise::NONE };
        let params = SafetyParams { sensor_noise, ..self.params.clone() };
        Self::new(self.model.clone(), self.stiffness.clone(), self.mpc.clone(), params)
    }

    /// The limits.
    pub fn params(&self) -> &SafetyParams {
        &self.params
    }

    /// The normal-force limit of each contact, N.
    pub fn normal_force_limits_n(&self) -> &[f64] {
        self.force.limits_n()
    }

    /// Forget the history (a new task): slip is measured from the next tick.
    pub fn reset(&mut self) {
        self.prev = None;
        self.sensors.reset();
        self.contact.reset();
        self.friction.reset();
        self.stability.reset();
        self.mismatch.reset();
        self.moments.reset();
        self.slip.reset();
        self.active.clear();
    }

    /// A new phase starts (a move, a hold, a retreat): the external-moment
    /// check takes a new anchor from the next quasi-static ticks, since the
    /// friction forces change direction between phases.
    pub fn begin_phase(&mut self) {
        self.moments.re_anchor();
    }

    /// Errors only when a vector has the wrong length or `predicted_q` is not
    /// finite (a caller's mistake, not a sensor's).
    fn check_sizes(&self, m: &Measurement, predicted_q: Option<&Vector>) -> Result<(), MpcError> {
        let (l, nd) = (self.model.num_links(), 2 * self.model.num_contacts());
        let s = &m.state;
        for (what, v, len) in [("q", &s.q, l), ("x", &s.x, nd), ("f", &s.f, nd), ("x_eq", &s.x_eq, nd)] {
            if v.len() != len {
                return Err(MpcError::InvalidState {
                    what,
                    reason: format!("expected length {len}, got {}", v.len()),
                });
            }
        }
        if let Some(p) = &m.pressure_centers_m
            && p.len() != nd
        {
            return Err(MpcError::InvalidState {
                what: "pressure_centers_m",
                reason: format!("expected length {nd}, got {}", p.len()),
            });
        }
        if let Some(slip) = &m.slip_m
            && slip.len() != nd / 2
        {
            return Err(MpcError::InvalidState {
                what: "slip_m",
                reason: format!("expected length {}, got {}", nd / 2, slip.len()),
            });
        }
        if let Some(p) = predicted_q
            && (p.len() != l || !p.iter().all(|v| v.is_finite()))
        {
            return Err(MpcError::InvalidState {
                what: "predicted_q",
                reason: "must be finite, one per link".into(),
            });
        }
        Ok(())
    }

    /// Check one measurement against what the controller predicted of its
    /// angles when it sent the last command.
    pub fn check(
        &mut self,
        m: &Measurement,
        prediction: Prediction<'_>,
    ) -> Result<(Vec<SafetyEventKind>, SafetyReadings), MpcError> {
        let predicted_q = match prediction {
            Prediction::Angles(q) => Some(q),
            Prediction::Untrusted | Prediction::Restart => None,
        };
        self.check_sizes(m, predicted_q)?;
        let p = &self.params;
        let s = &m.state;
        let mut alarms = Alarms::new(&self.active);
        let mut readings = SafetyReadings::default();
        let finite = |v: &Vector| v.iter().all(|x| x.is_finite());

        readings.sane = self.sensors.check(m, p, self.prev.as_ref(), &mut alarms);
        if !readings.sane {
            // Nothing else can be trusted this tick; keep the sensor
            // conditions latched and the others as they were.
            alarms.keep_all_but(EventFamily::Sensor);
            let (out, now) = alarms.finish();
            self.active = now;
            self.mismatch.reset();
            self.moments.forget_last();
            return Ok((out, readings));
        }

        // The contact forces: each contact's normal and tangential parts.
        self.model.pose_into(&s.q, &mut self.pose)?;
        let pose = &self.pose;
        let n = self.model.num_contacts();
        let mut normal = Vec::with_capacity(n);
        let mut ratios = Vec::with_capacity(n);
        for (i, c) in self.model.contacts().contacts.iter().enumerate() {
            let (nv, f) = (pose.normal(c.link), limb_model::points::point(&s.f, i));
            normal.push(-(nv.x * f.x + nv.y * f.y));
            // The tangential part along `[-cos q, -sin q]`, the outward
            // normal `[sin q, -cos q]` turned by -90 degrees (the ratio
            // reads its magnitude).
            ratios.push(friction::ratio(normal[i], nv.y * f.x - nv.x * f.y, p));
        }
        let dt = self.prev.as_ref().map(|pr| m.t_s - pr.t_s);
        let rates: Vec<f64> = match &self.prev {
            Some(pr) => (0..n).map(|i| (normal[i] - pr.normal[i]) / (m.t_s - pr.t_s)).collect(),
            None => vec![0.0; n],
        };
        for i in 0..n {
            self.contact.check(i, normal[i], &mut alarms);
            self.force.check_limit(i, normal[i], rates[i], dt.unwrap_or(0.0), &mut alarms);
            self.friction.check(i, ratios[i], self.mpc.mu, p, &mut alarms);
            self.force.check_rate(i, rates[i], dt, p, &mut alarms);
        }
        let slip = self.slip.check(&self.model, m.slip_m.as_ref(), pose, &s.x, p, &mut alarms);
        joints::check(&self.mpc.joint_limits, &s.q, p, &mut alarms);
        readings.mismatch_rad = self.mismatch.check(&s.q, prediction, p, &mut alarms);

        // External moments (`safety::external_moment`): the residual of
        // Eq. 6 at rest on the measured state, against its phase anchor.
        if p.max_external_moment_change_nm.is_some() {
            let points = m.pressure_centers_m.as_ref().filter(|c| finite(c));
            let at = points.unwrap_or(&s.x);
            if let Some(c) =
                self.moments.update(&self.model, p, m.t_s, pose, at, &s.f, &normal, points.is_some())?
            {
                readings.external_moment_change_nm = Some(c.change_nm.abs());
                readings.external_moment_bound_nm = Some(c.bound_nm);
                if c.change_nm.abs() > c.bound_nm {
                    let kind = SafetyEventKind::ExternalMoment {
                        joint: c.joint,
                        change_nm: c.change_nm,
                        bound_nm: c.bound_nm,
                    };
                    alarms.raise(c.joint, kind);
                }
            }
        }
        readings.stability_nm_per_rad =
            self.stability.check(&self.model, &self.stiffness, pose, &s.f, p, &mut alarms);

        match &mut self.prev {
            // The last reading's storage is reused (the sizes are the limb's).
            Some(pr) => {
                pr.t_s = m.t_s;
                pr.q.copy_from(&s.q);
                pr.x.copy_from(&s.x);
                pr.normal.copy_from_slice(&normal);
            }
            None => {
                self.prev =
                    Some(Previous { t_s: m.t_s, q: s.q.clone(), x: s.x.clone(), normal: normal.clone() })
            }
        }
        readings.normal_force_n = normal;
        readings.slip_m = slip;
        readings.friction_ratio = ratios;
        readings.force_rate_n_per_s = rates;
        let (out, now) = alarms.finish();
        self.active = now;
        Ok((out, readings))
    }
}
