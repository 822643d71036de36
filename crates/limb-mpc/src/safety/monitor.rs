//! [`SafetyMonitor`]: the checks on the measured state, tick by tick.
//!
//! It knows the controller's limb model (for the contact frames, the
//! kinematics and the stability of the measured state) and nothing of who
//! sends the commands, so it can watch a controller ([`crate::Supervisor`]),
//! a learned policy or a teleoperator alike.

use std::collections::VecDeque;

use limb_model::{LimbModel, Stiffness};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::Vector;
use crate::controller::MpcState;
use crate::error::MpcError;
use crate::params::MpcParams;
use crate::safety::event::{SafetyEventKind, Sensor, SensorFault};
use crate::safety::external_moment::ExternalMomentCheck;
use crate::safety::noise::SensorNoise;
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

/// The conditions active this tick, by event name and contact or joint
/// index (a handful at most, so a list rather than a set).
type Latches = Vec<(&'static str, usize)>;

/// The previous sane reading.
#[derive(Debug, Clone)]
struct Previous {
    t_s: f64,
    q: Vector,
    x: Vector,
    normal: Vec<f64>,
}

/// The checks of [`SafetyParams`] on measured states. Each condition is
/// reported once, on the tick it starts; it is reported again only after it
/// has cleared.
#[derive(Debug, Clone)]
pub struct SafetyMonitor {
    model: LimbModel,
    stiffness: Stiffness,
    mpc: MpcParams,
    params: SafetyParams,
    limits_n: Vec<f64>,
    prev: Option<Previous>,
    last_raw: Option<[Vec<u64>; 3]>,
    frozen: [usize; 3],
    low_force: Vec<usize>,
    high_friction: Vec<usize>,
    unstable: usize,
    mismatch: VecDeque<Vector>,
    moments: ExternalMomentCheck,
    baseline: Option<Vec<f64>>,
    active: Latches,
}

fn bits(v: &Vector) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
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
        Ok(Self {
            model,
            stiffness,
            mpc,
            params,
            limits_n,
            prev: None,
            last_raw: None,
            frozen: [0; 3],
            low_force: vec![0; n],
            high_friction: vec![0; n],
            unstable: 0,
            mismatch: VecDeque::new(),
            moments: ExternalMomentCheck::default(),
            baseline: None,
            active: Latches::new(),
        })
    }

    /// The limits.
    pub fn params(&self) -> &SafetyParams {
        &self.params
    }

    /// The normal-force limit of each contact, N.
    pub fn normal_force_limits_n(&self) -> &[f64] {
        &self.limits_n
    }

    /// Forget the history (a new task): slip is measured from the next tick.
    pub fn reset(&mut self) {
        let n = self.model.num_contacts();
        self.prev = None;
        self.last_raw = None;
        self.frozen = [0; 3];
        self.low_force = vec![0; n];
        self.high_friction = vec![0; n];
        self.unstable = 0;
        self.mismatch.clear();
        self.moments.reset();
        self.baseline = None;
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

    /// Report `kind` under `key` only on the tick its condition starts.
    fn raise(
        active: &Latches,
        now: &mut Latches,
        out: &mut Vec<SafetyEventKind>,
        index: usize,
        kind: SafetyEventKind,
    ) {
        let key = (kind.name(), index);
        if !active.contains(&key) {
            out.push(kind);
        }
        if !now.contains(&key) {
            now.push(key);
        }
    }

    /// Each contact's position along its link, m, from the model's kinematics.
    fn along_links(&self, q: &Vector, x: &Vector) -> Result<Vec<f64>, MpcError> {
        let joints = self.model.joint_positions(q)?;
        Ok(self
            .model
            .contacts()
            .contacts
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let a = q[c.link];
                (limb_model::points::point(x, i) - joints[c.link]).dot(&Vector2::new(a.cos(), a.sin()))
            })
            .collect())
    }

    /// The noise of the slip the monitor estimates, m, per contact: the
    /// contact's position along its link is `(x_i - o_l) . u_l`, so it reads
    /// the position's noise, the link's angle through the contact's offset
    /// from the axis (its radius) and the proximal angles through their
    /// lengths; a drift is the difference of two such readings (`sqrt 2`).
    fn estimated_slip_sigma(&self) -> Vec<f64> {
        let noise = &self.params.sensor_noise;
        let links = &self.model.params().links;
        self.model
            .contacts()
            .contacts
            .iter()
            .map(|c| {
                let lever2 = links[c.link].radius_m.powi(2)
                    + links.iter().take(c.link).map(|l| l.length_m.powi(2)).sum::<f64>();
                (2.0 * (noise.position_m.powi(2) + noise.angle_rad.powi(2) * lever2)).sqrt()
            })
            .collect()
    }

    /// The noise of the mismatch statistic, rad: each error `q - predicted_q`
    /// reads two noisy angle readings (the prediction starts from the last
    /// one), and the statistic is a mean over the window less a mean over
    /// the baseline: `sqrt(2) sigma_q sqrt(1/w + 1/b)`.
    fn mismatch_sigma(&self) -> f64 {
        let p = &self.params;
        let widen = (1.0 / p.mismatch_ticks as f64 + 1.0 / p.mismatch_baseline_ticks as f64).sqrt();
        std::f64::consts::SQRT_2 * p.sensor_noise.angle_rad * widen
    }

    /// The noise of the measured stability `l` at `(q, f)`, N m/rad, to
    /// first order: its change for a one-sigma change of each angle and each
    /// force axis (forward differences), added in quadrature.
    fn stability_sigma(&self, q: &Vector, f: &Vector, l: f64) -> f64 {
        let noise = &self.params.sensor_noise;
        let mut var = 0.0;
        let mut add = |qq: &Vector, ff: &Vector, sigma: f64| {
            if sigma > 0.0
                && let Ok(v) = self.model.min_stability(qq, &self.stiffness, ff)
            {
                var += (v - l).powi(2);
            }
        };
        for k in 0..q.len() {
            let mut qq = q.clone();
            qq[k] += noise.angle_rad;
            add(&qq, f, noise.angle_rad);
        }
        for k in 0..f.len() {
            let mut ff = f.clone();
            ff[k] += noise.force_n;
            add(q, &ff, noise.force_n);
        }
        var.sqrt()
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
        let mut out = Vec::new();
        let mut now = Latches::new();
        let mut readings = SafetyReadings::default();
        let finite = |v: &Vector| v.iter().all(|x| x.is_finite());

        // Sensor sanity: non-finite values, frozen channels, impossible jumps.
        let mut sane = true;
        let channels =
            [(Sensor::JointAngles, &s.q), (Sensor::ContactPositions, &s.x), (Sensor::Forces, &s.f)];
        for (k, (sensor, v)) in channels.iter().enumerate() {
            if !finite(v) {
                sane = false;
                Self::raise(
                    &self.active,
                    &mut now,
                    &mut out,
                    k,
                    SafetyEventKind::Sensor { sensor: *sensor, fault: SensorFault::NonFinite },
                );
            }
        }
        if !finite(&s.x_eq) {
            sane = false;
            Self::raise(
                &self.active,
                &mut now,
                &mut out,
                3,
                SafetyEventKind::Sensor { sensor: Sensor::Equilibrium, fault: SensorFault::NonFinite },
            );
        }
        if let Some(slip) = &m.slip_m
            && !finite(slip)
        {
            sane = false;
            Self::raise(
                &self.active,
                &mut now,
                &mut out,
                4,
                SafetyEventKind::Sensor { sensor: Sensor::Slip, fault: SensorFault::NonFinite },
            );
        }
        if !m.t_s.is_finite() || self.prev.as_ref().is_some_and(|pr| m.t_s <= pr.t_s) {
            sane = false;
            Self::raise(
                &self.active,
                &mut now,
                &mut out,
                5,
                SafetyEventKind::Sensor { sensor: Sensor::Time, fault: SensorFault::TimeNotAdvancing },
            );
        }
        let raw = [bits(&s.q), bits(&s.x), bits(&s.f)];
        if let Some(last) = &self.last_raw {
            for k in 0..3 {
                self.frozen[k] = if last[k] == raw[k] { self.frozen[k] + 1 } else { 0 };
            }
        }
        self.last_raw = Some(raw);
        for (k, (sensor, _)) in channels.iter().enumerate() {
            let ticks = self.frozen[k] + 1;
            if ticks >= p.frozen_ticks && p.frozen_ticks > 1 {
                sane = false;
                Self::raise(
                    &self.active,
                    &mut now,
                    &mut out,
                    k,
                    SafetyEventKind::Sensor { sensor: *sensor, fault: SensorFault::Frozen { ticks } },
                );
            }
        }
        if sane && let Some(pr) = &self.prev {
            let dt = m.t_s - pr.t_s;
            let dq = (&s.q - &pr.q).amax() / dt;
            if dq > p.max_joint_speed_rad_per_s {
                sane = false;
                let fault = SensorFault::Jump { rate: dq, limit: p.max_joint_speed_rad_per_s };
                Self::raise(
                    &self.active,
                    &mut now,
                    &mut out,
                    0,
                    SafetyEventKind::Sensor { sensor: Sensor::JointAngles, fault },
                );
            }
            let dx = (0..s.x.len() / 2)
                .map(|i| (limb_model::points::point(&s.x, i) - limb_model::points::point(&pr.x, i)).norm())
                .fold(0.0, f64::max)
                / dt;
            if dx > p.max_contact_speed_m_per_s {
                sane = false;
                let fault = SensorFault::Jump { rate: dx, limit: p.max_contact_speed_m_per_s };
                Self::raise(
                    &self.active,
                    &mut now,
                    &mut out,
                    1,
                    SafetyEventKind::Sensor { sensor: Sensor::ContactPositions, fault },
                );
            }
        }
        readings.sane = sane;
        if !sane {
            // Nothing else can be trusted this tick; keep the sensor
            // conditions latched and the others as they were.
            for key in self.active.iter().filter(|k| k.0 != "sensor") {
                if !now.contains(key) {
                    now.push(*key);
                }
            }
            self.active = now;
            self.mismatch.clear();
            self.moments.forget_last();
            return Ok((out, readings));
        }

        // Forces.
        let normals = self.model.normals(&s.q)?;
        let n = self.model.num_contacts();
        let normal: Vec<f64> =
            (0..n).map(|i| -(normals[2 * i] * s.f[2 * i] + normals[2 * i + 1] * s.f[2 * i + 1])).collect();
        // The tangent `c_i = [cos q, sin q]` is the normal `[-sin q, cos q]`
        // turned by -90 degrees.
        let friction: Vec<f64> = (0..n)
            .map(|i| {
                let t = normals[2 * i + 1] * s.f[2 * i] - normals[2 * i] * s.f[2 * i + 1];
                if normal[i] < p.contact_min_normal_n.max(f64::MIN_POSITIVE) {
                    0.0
                } else {
                    t.abs() / normal[i]
                }
            })
            .collect();
        let rates: Vec<f64> = match &self.prev {
            Some(pr) => (0..n).map(|i| (normal[i] - pr.normal[i]) / (m.t_s - pr.t_s)).collect(),
            None => vec![0.0; n],
        };
        for i in 0..n {
            self.low_force[i] = if normal[i] < p.contact_min_normal_n { self.low_force[i] + 1 } else { 0 };
            if self.low_force[i] >= p.contact_lost_ticks {
                Self::raise(
                    &self.active,
                    &mut now,
                    &mut out,
                    i,
                    SafetyEventKind::ContactLost { contact: i, normal_force_n: normal[i] },
                );
            }
            // Above the limit now, or on course to pass it before the next
            // tick at the present rate.
            let dt = self.prev.as_ref().map_or(0.0, |pr| m.t_s - pr.t_s);
            if normal[i] > self.limits_n[i] || normal[i] + rates[i].max(0.0) * dt > self.limits_n[i] {
                let kind = SafetyEventKind::ForceAboveLimit {
                    contact: i,
                    normal_force_n: normal[i],
                    limit_n: self.limits_n[i],
                };
                Self::raise(&self.active, &mut now, &mut out, i, kind);
            }
            // Friction: the forces lean on more friction than the controller's
            // cone (Eq. 12) allows, for `friction_ticks` ticks.
            if let Some(limit) = p.max_friction_ratio(self.mpc.mu) {
                self.high_friction[i] = if friction[i] > limit { self.high_friction[i] + 1 } else { 0 };
                if self.high_friction[i] >= p.friction_ticks {
                    let kind = SafetyEventKind::FrictionCone { contact: i, ratio: friction[i], limit };
                    Self::raise(&self.active, &mut now, &mut out, i, kind);
                }
            }
            // A rate of two noisy readings has sqrt(2) sigma_f / dt of noise.
            let rate_noise = self.prev.as_ref().map_or(0.0, |pr| {
                p.sensor_noise.sigmas * SensorNoise::rate_sigma(p.sensor_noise.force_n, m.t_s - pr.t_s)
            });
            if rates[i].abs() > p.max_force_rate_n_per_s + rate_noise {
                Self::raise(
                    &self.active,
                    &mut now,
                    &mut out,
                    i,
                    SafetyEventKind::ForceRate { contact: i, rate_n_per_s: rates[i] },
                );
            }
        }

        // Slip.
        let slip_noise = match &m.slip_m {
            Some(_) => vec![0.0; n],
            None => self.estimated_slip_sigma(),
        };
        let slip: Vec<f64> = match &m.slip_m {
            Some(v) => v.iter().copied().collect(),
            None => {
                let along = self.along_links(&s.q, &s.x)?;
                let base = self.baseline.get_or_insert_with(|| along.clone());
                along.iter().zip(base.iter()).map(|(a, b)| a - b).collect()
            }
        };
        for (i, &d) in slip.iter().enumerate() {
            if d.abs() > p.max_slip_m + p.sensor_noise.sigmas * slip_noise[i] {
                Self::raise(
                    &self.active,
                    &mut now,
                    &mut out,
                    i,
                    SafetyEventKind::Slip { contact: i, slip_m: d },
                );
            }
        }

        // Joint limits (measured), with the tolerance.
        let q: Vec<f64> = s.q.iter().copied().collect();
        for (k, lim) in self.mpc.joint_limits.iter().enumerate() {
            let v = lim.value(&q);
            // The limit's value is a difference of at most two angles.
            let tol = p.joint_limit_tolerance_rad
                + p.sensor_noise.sigmas * std::f64::consts::SQRT_2 * p.sensor_noise.angle_rad;
            let hit = if v > lim.max_rad + tol {
                Some((true, lim.max_rad))
            } else if v < lim.min_rad - tol {
                Some((false, lim.min_rad))
            } else {
                None
            };
            if let Some((upper, bound_rad)) = hit {
                let kind =
                    SafetyEventKind::JointLimit { limit: lim.name.clone(), upper, value_rad: v, bound_rad };
                Self::raise(&self.active, &mut now, &mut out, k, kind);
            }
        }

        // Model mismatch over the window.
        match prediction {
            Prediction::Angles(pq) => {
                self.mismatch.push_back(&s.q - pq);
                while self.mismatch.len() > p.mismatch_ticks + p.mismatch_baseline_ticks {
                    self.mismatch.pop_front();
                }
            }
            Prediction::Untrusted => {}
            Prediction::Restart => self.mismatch.clear(),
        }
        if let Some((joint, diff)) =
            window_change(&self.mismatch, p.mismatch_ticks, p.mismatch_baseline_ticks)
        {
            let err = diff.abs();
            readings.mismatch_rad = Some(err);
            if let Some(bound) = p.max_mismatch_rad
                && err > bound + p.sensor_noise.sigmas * self.mismatch_sigma()
            {
                let kind = SafetyEventKind::ModelMismatch { joint, error_rad: diff };
                Self::raise(&self.active, &mut now, &mut out, joint, kind);
            }
        }

        // External moments (`safety::external_moment`): the residual of
        // Eq. 6 at rest on the measured state, against its phase anchor.
        if p.max_external_moment_change_nm.is_some() {
            let points = m.pressure_centers_m.as_ref().filter(|c| finite(c));
            let at = points.unwrap_or(&s.x);
            if let Some(c) =
                self.moments.update(&self.model, p, m.t_s, &s.q, at, &s.f, &normal, points.is_some())?
            {
                readings.external_moment_change_nm = Some(c.change_nm.abs());
                readings.external_moment_bound_nm = Some(c.bound_nm);
                if c.change_nm.abs() > c.bound_nm {
                    let kind = SafetyEventKind::ExternalMoment {
                        joint: c.joint,
                        change_nm: c.change_nm,
                        bound_nm: c.bound_nm,
                    };
                    Self::raise(&self.active, &mut now, &mut out, c.joint, kind);
                }
            }
        }

        // Static stability of the measured state.
        if let Some(min) = p.min_measured_stability_nm_per_rad {
            match self.model.min_stability(&s.q, &self.stiffness, &s.f) {
                Ok(l) => {
                    readings.stability_nm_per_rad = Some(l);
                    // Below the margin by more than the reading's noise
                    // (computed only then: it costs a few eigenvalues).
                    let below =
                        l < min && l < min - p.sensor_noise.sigmas * self.stability_sigma(&s.q, &s.f, l);
                    self.unstable = if below { self.unstable + 1 } else { 0 };
                    if self.unstable >= p.unstable_ticks {
                        Self::raise(
                            &self.active,
                            &mut now,
                            &mut out,
                            0,
                            SafetyEventKind::Unstable { stability_nm_per_rad: l },
                        );
                    }
                }
                Err(_) => self.unstable = 0,
            }
        }

        readings.normal_force_n = normal.clone();
        readings.slip_m = slip;
        readings.friction_ratio = friction;
        readings.force_rate_n_per_s = rates;
        self.prev = Some(Previous { t_s: m.t_s, q: s.q.clone(), x: s.x.clone(), normal });
        self.active = now;
        Ok((out, readings))
    }
}

/// The change of a windowed statistic: the mean of the last `window`
/// entries less the mean of the `baseline` entries before them (so that a
/// steady offset, such as a wrong model's, cancels and a change does not),
/// at the component where it is largest: `(index, signed change)`. `None`
/// until `history` holds `window + baseline` entries.
fn window_change(history: &VecDeque<Vector>, window: usize, baseline: usize) -> Option<(usize, f64)> {
    if history.len() != window + baseline {
        return None;
    }
    let dim = history.front()?.len();
    let mut base = Vector::zeros(dim);
    let mut recent = Vector::zeros(dim);
    for (k, e) in history.iter().enumerate() {
        if k < baseline {
            base += e / baseline as f64;
        } else {
            recent += e / window as f64;
        }
    }
    let diff = recent - base;
    let (j, _) =
        diff.iter().enumerate().fold((0, 0.0f64), |a, (j, v)| if v.abs() > a.1 { (j, v.abs()) } else { a });
    Some((j, diff[j]))
}
