//! Readings that cannot be true: a non-finite value in any channel, a
//! channel repeating the same bits ([`SafetyParams::frozen_ticks`]), a jump
//! faster than a limb moves ([`SafetyParams::max_joint_speed_rad_per_s`],
//! [`SafetyParams::max_contact_speed_m_per_s`]), a clock that does not
//! advance. A live sensor's noise never repeats a floating-point reading bit
//! for bit, and the speed limits are far above the noise's (a jump of
//! `k sigma` in one tick is `3 k sigma` per second at 3 Hz: 0.15 rad/s at
//! 0.01 rad and 5 sigmas, against 10 rad/s), so these need no widening.

use crate::Vector;
use crate::safety::checks::{Alarms, Previous};
use crate::safety::event::{SafetyEventKind, Sensor, SensorFault};
use crate::safety::monitor::Measurement;
use crate::safety::params::SafetyParams;

fn finite(v: &Vector) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Channels repeating their readings bit for bit: each channel's last raw
/// bits and how many ticks in a row they have repeated. Shared by the
/// planar and the 3D monitors (each with its own channels).
#[derive(Debug, Clone)]
pub struct Repeats<const N: usize> {
    raw: [Vec<u64>; N],
    repeated: [usize; N],
    has_raw: bool,
}

impl<const N: usize> Default for Repeats<N> {
    fn default() -> Self {
        Self { raw: std::array::from_fn(|_| Vec::new()), repeated: [0; N], has_raw: false }
    }
}

impl<const N: usize> Repeats<N> {
    /// Read this tick's channels: for each, the number of ticks in a row
    /// (this one included) its reading has been the same bits.
    pub fn update(&mut self, channels: [&[f64]; N]) -> [usize; N] {
        for (k, v) in channels.iter().enumerate() {
            let last = &mut self.raw[k];
            let same = last.len() == v.len() && last.iter().zip(v.iter()).all(|(a, b)| *a == b.to_bits());
            last.clear();
            last.extend(v.iter().map(|x| x.to_bits()));
            self.repeated[k] = if same && self.has_raw { self.repeated[k] + 1 } else { 0 };
        }
        self.has_raw = true;
        self.repeated.map(|r| r + 1)
    }
}

/// Whether a channel seen `ticks` ticks in a row is frozen
/// ([`SafetyParams::frozen_ticks`]; 0 or 1 turns the check off).
pub fn is_frozen(ticks: usize, p: &SafetyParams) -> bool {
    p.frozen_ticks > 1 && ticks >= p.frozen_ticks
}

/// The jumps between the last sane reading (`q_prev`, `x_prev`) and this
/// one, `dt_s` later: the joint angles changing faster than
/// [`SafetyParams::max_joint_speed_rad_per_s`], a contact point (stacked
/// `dim` coordinates each) moving faster than
/// [`SafetyParams::max_contact_speed_m_per_s`].
pub fn jumps(
    q: &[f64],
    q_prev: &[f64],
    x: &[f64],
    x_prev: &[f64],
    dim: usize,
    dt_s: f64,
    p: &SafetyParams,
) -> Vec<(Sensor, SensorFault)> {
    let mut out = Vec::new();
    let dq = crate::distance::max_abs_diff(q, q_prev) / dt_s;
    if dq > p.max_joint_speed_rad_per_s {
        out.push((Sensor::JointAngles, SensorFault::Jump { rate: dq, limit: p.max_joint_speed_rad_per_s }));
    }
    let dx = x
        .chunks(dim)
        .zip(x_prev.chunks(dim))
        .map(|(a, b)| a.iter().zip(b).map(|(u, v)| (u - v) * (u - v)).sum::<f64>().sqrt())
        .fold(0.0, f64::max)
        / dt_s;
    if dx > p.max_contact_speed_m_per_s {
        out.push((
            Sensor::ContactPositions,
            SensorFault::Jump { rate: dx, limit: p.max_contact_speed_m_per_s },
        ));
    }
    out
}

/// The sensor checks' memory: the joint angles', contact positions' and
/// forces' repeats.
#[derive(Debug, Clone, Default)]
pub struct SensorCheck {
    repeats: Repeats<3>,
}

impl SensorCheck {
    /// Forget the history.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Whether `m` can be trusted; raises an event for each channel that
    /// cannot (keyed by the channel, [`Sensor`]).
    pub fn check(
        &mut self,
        m: &Measurement,
        p: &SafetyParams,
        prev: Option<&Previous>,
        alarms: &mut Alarms<'_>,
    ) -> bool {
        let s = &m.state;
        let mut faults: Vec<(Sensor, SensorFault)> = Vec::new();
        let channels =
            [(Sensor::JointAngles, &s.q), (Sensor::ContactPositions, &s.x), (Sensor::Forces, &s.f)];
        for (sensor, v) in &channels {
            if !finite(v) {
                faults.push((*sensor, SensorFault::NonFinite));
            }
        }
        if !finite(&s.x_eq) {
            faults.push((Sensor::Equilibrium, SensorFault::NonFinite));
        }
        if m.slip_m.as_ref().is_some_and(|slip| !finite(slip)) {
            faults.push((Sensor::Slip, SensorFault::NonFinite));
        }
        if !m.t_s.is_finite() || prev.is_some_and(|pr| m.t_s <= pr.t_s) {
            faults.push((Sensor::Time, SensorFault::TimeNotAdvancing));
        }
        let ticks = self.repeats.update([s.q.as_slice(), s.x.as_slice(), s.f.as_slice()]);
        for ((sensor, _), ticks) in channels.iter().zip(ticks) {
            if is_frozen(ticks, p) {
                faults.push((*sensor, SensorFault::Frozen { ticks }));
            }
        }
        if faults.is_empty()
            && let Some(pr) = prev
        {
            let dt = m.t_s - pr.t_s;
            faults.extend(jumps(s.q.as_slice(), pr.q.as_slice(), s.x.as_slice(), pr.x.as_slice(), 2, dt, p));
        }
        let sane = faults.is_empty();
        for (sensor, fault) in faults {
            alarms.raise(sensor as usize, SafetyEventKind::Sensor { sensor, fault });
        }
        sane
    }
}
