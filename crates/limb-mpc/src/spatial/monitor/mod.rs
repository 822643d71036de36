//! The safety checks in three dimensions ([`SpatialMonitor`]): the planar
//! monitor's checks that have a meaning in space, on the same
//! [`SafetyParams`] and with the same derivations (each in the planar
//! check's doc), reporting the planar [`SafetyEventKind`]s:
//!
//! - a pad's normal force above its limit (`max_normal_force_n`, else the
//!   QP's `f_discomfort`), now or on course to pass it before the next
//!   tick, and changing faster than `max_force_rate_n_per_s` widened by
//!   the rate's noise ([`crate::safety::checks::force`]);
//! - the controller's predictions going wrong: the measured angles less
//!   those predicted of the last command, their window's change beyond
//!   `max_mismatch_rad` ([`crate::safety::checks::mismatch`]);
//! - a pad losing contact, its normal force below
//!   [`crate::safety::checks::contact::lost_below_n`] for
//!   [`lost_ticks`] ticks;
//! - a pad drifting on its link: its measured face centre this far from
//!   where the model holds it at the measured angles (`max_slip_m`),
//!   widened by what the sensors' noise and biases alone can read
//!   (`SpatialMonitor::drift_band_m` derives it);
//! - a joint coordinate past its range by `joint_limit_tolerance_rad`,
//!   widened by the reading's noise band (`sigmas` times its noise: each
//!   coordinate is read directly, where a planar limit is the difference
//!   of two) and its bias's bound;
//! - the measured state statically unstable: the potential's smallest
//!   curvature ([`SpatialModel::min_stability`], Eq. 16 in 3D) below
//!   `min_measured_stability_nm_per_rad` for `unstable_ticks` ticks;
//! - the friction check, when `friction_tolerance` is set, on the exact
//!   cone: `|f_t| / N` above it for `friction_ticks` ticks;
//! - a moment the model does not explain (a person resisting, an
//!   obstacle), when `max_external_moment_change_nm` is set: the change of
//!   `J^T f - G` from its phase's anchor beyond the band the model's
//!   uncertainty, the pads' geometry and the sensors' noise allow
//!   (`moments`, whose module doc derives it);
//! - readings that cannot be true, a channel non-finite, frozen or
//!   jumping, or a clock that does not advance (the rules of
//!   [`crate::safety::checks::sensors`]): then only those are reported,
//!   and the tick is not one the next is compared with.
//!
//! A pad's force is its points' resultant; its normal the mean of its
//! points'. The monitor only reports: what to do on an event is its
//! caller's ([`super::SpatialSupervisor`] answers as the planar supervisor
//! does).

use limb_model::SpatialModel;
use limb_model::spatial::DIM3;
use nalgebra::Vector3;

use super::directions::tangent_basis;
use super::effectors::SpatialEffectors;
use super::moments::{PadReading, SpatialMomentCheck};
use super::sensors::{LastSane, SpatialSensorCheck};
use crate::Matrix;
use crate::error::MpcError;
use crate::safety::checks::Alarms;
use crate::safety::checks::contact::{lost_below_n, lost_ticks};
use crate::safety::checks::force::ForceCheck;
use crate::safety::checks::mismatch::MismatchCheck;
use crate::safety::checks::streak::Streak;
use crate::safety::monitor::Prediction;
use crate::safety::{SafetyEventKind, SafetyParams};

mod reading;
pub use reading::{SpatialReading, SpatialReadings};

/// The 3D checks, with their debounce counts.
#[derive(Debug, Clone)]
pub struct SpatialMonitor {
    model: SpatialModel,
    effectors: SpatialEffectors,
    stiffness: Matrix,
    ranges_rad: Vec<[f64; 2]>,
    params: SafetyParams,
    low: Vec<Streak>,
    leaning: Vec<Streak>,
    unstable: Streak,
    force: ForceCheck,
    mismatch: MismatchCheck,
    /// The last tick's time and pads' normal forces.
    last: Option<(f64, Vec<f64>)>,
    sensors: SpatialSensorCheck,
    /// The last sane tick's readings.
    last_sane: Option<LastSane>,
    moments: SpatialMomentCheck,
    /// The link each pad holds.
    pad_links: Vec<usize>,
    readings: SpatialReadings,
}

impl SpatialMonitor {
    /// The checks of `params` for `model`, whose points `effectors` hold
    /// with `stiffness` (`3n x 3n`, N/m), with the joint ranges
    /// `ranges_rad` (one per coordinate, or none) and `f_discomfort_n` as
    /// the force limit where `params.max_normal_force_n` gives none.
    pub fn new(
        model: SpatialModel,
        effectors: SpatialEffectors,
        stiffness: Matrix,
        ranges_rad: Vec<[f64; 2]>,
        f_discomfort_n: f64,
        params: SafetyParams,
    ) -> Result<Self, MpcError> {
        params.validate()?;
        let ne = effectors.num_effectors();
        effectors.check_for(&model)?;
        if !ranges_rad.is_empty() && ranges_rad.len() != model.num_dofs() {
            return Err(MpcError::InvalidParameter {
                field: "ranges_rad".into(),
                reason: format!(
                    "needs one range per joint coordinate ({}), got {}",
                    model.num_dofs(),
                    ranges_rad.len()
                ),
            });
        }
        let limits_n = (0..ne)
            .map(|e| {
                params
                    .max_normal_force_n
                    .get(e)
                    .or(params.max_normal_force_n.last())
                    .copied()
                    .unwrap_or(f_discomfort_n)
            })
            .collect();
        let pad_links = (0..ne)
            .map(|e| effectors.contacts_of(e).next().map_or(0, |i| model.contacts()[i].link))
            .collect();
        Ok(Self {
            model,
            effectors,
            stiffness,
            ranges_rad,
            force: ForceCheck::new(limits_n),
            params,
            low: vec![Streak::default(); ne],
            leaning: vec![Streak::default(); ne],
            unstable: Streak::default(),
            mismatch: MismatchCheck::default(),
            last: None,
            sensors: SpatialSensorCheck::default(),
            last_sane: None,
            moments: SpatialMomentCheck::default(),
            pad_links,
            readings: SpatialReadings::default(),
        })
    }

    /// The limits it checks.
    pub fn params(&self) -> &SafetyParams {
        &self.params
    }

    /// What the checks read on the last sane tick.
    pub fn readings(&self) -> &SpatialReadings {
        &self.readings
    }

    /// Forget the debounce counts, the last tick and the mismatch window.
    pub fn reset(&mut self) {
        self.low.iter_mut().chain(self.leaning.iter_mut()).for_each(Streak::reset);
        self.unstable.reset();
        self.mismatch.reset();
        self.last = None;
        self.sensors.reset();
        self.last_sane = None;
        self.moments.reset();
    }

    /// How far pad `e`'s drift can read from the sensors' errors alone at
    /// `q`, m (`SafetyParams::sensor_noise`). The drift is `|p - c(q)|`,
    /// the pad's measured face centre `p` less the model's (`c`, the mean
    /// of its points, at the measured angles). Its error `p_err - J_e q_err`
    /// (`J_e` the centre's Jacobian, `3 x m`) has, from noise, the
    /// covariance `s_p^2 I + s_a^2 J_e J_e^T` (`s_p` each position
    /// coordinate's, `s_a` each angle's), whose norm stays within `sigmas`
    /// times the root of its trace, `sqrt(3 s_p^2 + s_a^2 |J_e|_F^2)`,
    /// except with a probability below a one-dimensional Gaussian's beyond
    /// `sigmas`; and, from the angles' biases `b_a`, at most `b_a sum_j
    /// |J_e e_j|` to first order. Their sum widens `max_slip_m`.
    /// `jac` is the contact Jacobian at `q` (`3n x m`).
    fn drift_band_m(&self, jac: &Matrix, e: usize) -> f64 {
        let noise = &self.params.sensor_noise;
        let m = self.model.num_dofs();
        let mut centre = Matrix::zeros(DIM3, m);
        let mut count = 0.0;
        for i in self.effectors.contacts_of(e) {
            centre += jac.rows(DIM3 * i, DIM3);
            count += 1.0;
        }
        centre /= count;
        let sigma = (3.0 * noise.position_m.powi(2) + noise.angle_rad.powi(2) * centre.norm_squared()).sqrt();
        let bias: f64 = centre.column_iter().map(|c| c.norm()).sum::<f64>() * noise.angle_bias_rad;
        noise.sigmas * sigma + bias
    }

    /// Start a new phase of the task (a move, the hold, a retreat): the
    /// external-moment check's anchor is taken anew, where the friction
    /// forces change direction.
    pub fn begin_phase(&mut self) {
        self.moments.re_anchor();
    }

    /// This tick's events (empty: none). Errors only on readings of the
    /// wrong size (naming the field); a non-finite reading is a sensor
    /// fault, as the planar monitor has it.
    pub fn check(&mut self, r: SpatialReading<'_>) -> Result<Vec<SafetyEventKind>, MpcError> {
        let (n, ne) = (self.model.num_contacts(), self.effectors.num_effectors());
        if r.forces_n.len() != DIM3 * n || r.pads_m.len() != DIM3 * ne {
            return Err(MpcError::InvalidState {
                what: "reading",
                reason: format!("needs {} forces and {} pad coordinates", DIM3 * n, DIM3 * ne),
            });
        }
        if r.q.len() != self.model.num_dofs() {
            return Err(MpcError::InvalidState {
                what: "q",
                reason: format!("needs {} joint coordinates, got {}", self.model.num_dofs(), r.q.len()),
            });
        }
        if let Some(a) = r.pressure_along_m
            && a.len() != ne
        {
            return Err(MpcError::InvalidState {
                what: "pressure_along_m",
                reason: format!("needs one value per pad ({ne}), got {}", a.len()),
            });
        }
        if let Prediction::Angles(pq) = r.prediction
            && pq.len() != r.q.len()
        {
            return Err(MpcError::InvalidState {
                what: "prediction",
                reason: format!("needs {} angles, got {}", r.q.len(), pq.len()),
            });
        }
        let insane = self.sensors.check(&r, self.last_sane.as_ref(), &self.params);
        if !insane.is_empty() {
            // Nothing else of this tick can be trusted.
            self.mismatch.reset();
            self.moments.forget_last();
            return Ok(insane);
        }
        // The sensor check has seen the clock advance from the last sane
        // tick, the one `last` holds.
        let dt_s = self.last.as_ref().map(|(t, _)| r.t_s - t);
        match &mut self.last_sane {
            Some(l) => {
                l.t_s = r.t_s;
                l.q.copy_from(r.q);
                l.pads_m.copy_from(r.pads_m);
            }
            None => self.last_sane = Some(LastSane { t_s: r.t_s, q: r.q.clone(), pads_m: r.pads_m.clone() }),
        }
        let normals = self.model.normals(r.q)?;
        let points = self.model.contact_positions(r.q)?;
        let p = &self.params;
        let mut alarms = Alarms::new(&[]);
        let mut jac: Option<Matrix> = None;
        let mut normals_now = Vec::with_capacity(ne);
        let mut centres = Vec::with_capacity(ne);
        let mut events = Vec::new();
        let mut readings = SpatialReadings::default();
        for e in 0..ne {
            let (mut force, mut normal, mut centre) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
            let mut count = 0.0;
            for i in self.effectors.contacts_of(e) {
                force += r.forces_n.fixed_rows::<3>(DIM3 * i);
                normal += normals[i];
                centre += points.fixed_rows::<3>(DIM3 * i);
                count += 1.0;
            }
            let normal = normal.normalize();
            let compressive = -normal.dot(&force);
            let rate = match (&self.last, dt_s) {
                (Some((_, before)), Some(dt)) => (compressive - before[e]) / dt,
                _ => 0.0,
            };
            self.force.check_limit(e, compressive, rate, dt_s.unwrap_or(0.0), &mut alarms);
            self.force.check_rate(e, rate, dt_s, p, &mut alarms);
            readings.force_rate_n_per_s = readings.force_rate_n_per_s.max(rate.abs());
            normals_now.push(compressive);
            if self.low[e].count(compressive < lost_below_n(p), lost_ticks(p)) {
                events.push(SafetyEventKind::ContactLost { contact: e, normal_force_n: compressive });
            }
            centres.push(centre / count);
            let slip = (r.pads_m.fixed_rows::<3>(DIM3 * e) - centre / count).norm();
            readings.slip_m = readings.slip_m.max(slip);
            // The band (and the Jacobian it reads, once a tick) only for a
            // drift past the limit itself.
            if slip > p.max_slip_m {
                let j = match jac.take() {
                    Some(j) => j,
                    None => self.model.contact_jacobian(r.q)?,
                };
                if slip > p.max_slip_m + self.drift_band_m(&j, e) {
                    events.push(SafetyEventKind::Slip { contact: e, slip_m: slip });
                }
                jac = Some(j);
            }
            let (t1, t2) = tangent_basis(&normal);
            let ratio = t1.dot(&force).hypot(t2.dot(&force)) / compressive.max(f64::MIN_POSITIVE);
            if compressive > lost_below_n(p) {
                readings.friction_ratio = readings.friction_ratio.max(ratio);
            }
            if let Some(limit) = p.friction_tolerance
                && self.leaning[e].count(ratio > limit, p.friction_ticks)
            {
                events.push(SafetyEventKind::FrictionCone { contact: e, ratio, limit });
            }
        }
        // Each coordinate is read directly: its noise band and its bias
        // widen the tolerance.
        let tol = p.joint_limit_tolerance_rad
            + p.sensor_noise.sigmas * p.sensor_noise.angle_rad
            + p.sensor_noise.angle_bias_rad;
        for (j, range) in self.ranges_rad.iter().enumerate() {
            for (upper, bound, past) in
                [(false, range[0], r.q[j] < range[0] - tol), (true, range[1], r.q[j] > range[1] + tol)]
            {
                if past {
                    events.push(SafetyEventKind::JointLimit {
                        limit: format!("joint{j}"),
                        upper,
                        value_rad: r.q[j],
                        bound_rad: bound,
                    });
                }
            }
        }
        if let Some(least) = p.min_measured_stability_nm_per_rad {
            let stability = self.model.min_stability(r.q, &self.stiffness, r.forces_n)?;
            readings.stability_nm_per_rad = Some(stability);
            if self.unstable.count(stability < least, p.unstable_ticks) {
                events.push(SafetyEventKind::Unstable { stability_nm_per_rad: stability });
            }
        }
        readings.mismatch_rad = self.mismatch.check(r.q, r.prediction, p, &mut alarms);
        if p.max_external_moment_change_nm.is_some() {
            let pose = self.model.pose(r.q)?;
            let pose_origins = &pose.origins;
            // A non-finite reading is not a measurement: the face's band.
            let along = r.pressure_along_m.filter(|a| a.iter().all(|v| v.is_finite()));
            let pads: Vec<PadReading> = (0..ne)
                .map(|e| {
                    let link = self.pad_links[e];
                    let (from, to) = (
                        pose_origins[link],
                        pose_origins.get(link + 1).copied().unwrap_or(pose_origins[link]),
                    );
                    let t = (to - from).try_normalize(1e-12).unwrap_or_else(Vector3::zeros);
                    PadReading {
                        force: self
                            .effectors
                            .contacts_of(e)
                            .map(|i| r.forces_n.fixed_rows::<3>(DIM3 * i).into_owned())
                            .sum(),
                        normal_n: normals_now[e],
                        link,
                        along_m: along
                            .map(|a| a[e] + t.dot(&(r.pads_m.fixed_rows::<3>(DIM3 * e) - centres[e]))),
                    }
                })
                .collect();
            let change = self.moments.update(&self.model, p, r.t_s, r.q, r.forces_n, &pads)?;
            readings.external_moment_ratio = change.map(|c| c.change_nm.abs() / c.bound_nm);
            if let Some(c) = change
                && c.change_nm.abs() > c.bound_nm
            {
                events.push(SafetyEventKind::ExternalMoment {
                    joint: c.joint,
                    change_nm: c.change_nm,
                    bound_nm: c.bound_nm,
                });
            }
        }
        self.last = Some((r.t_s, normals_now));
        self.readings = readings;
        // The force and mismatch checks' events first, as the planar
        // monitor's order has them before the contact and joint checks'.
        let (mut out, _) = alarms.finish();
        out.append(&mut events);
        Ok(out)
    }
}
