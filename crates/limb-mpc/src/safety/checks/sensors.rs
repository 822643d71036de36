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

/// The sensor checks' memory: the last raw readings of the joint angles,
/// contact positions and forces (once there is one), and how long each has
/// repeated.
#[derive(Debug, Clone, Default)]
pub struct SensorCheck {
    last_raw: [Vec<u64>; 3],
    has_last: bool,
    frozen: [usize; 3],
}

/// Whether `v` repeats `last` bit for bit; `last` becomes `v`'s bits.
fn repeats(last: &mut Vec<u64>, v: &Vector) -> bool {
    let same = last.len() == v.len() && last.iter().zip(v.iter()).all(|(a, b)| *a == b.to_bits());
    last.clear();
    last.extend(v.iter().map(|x| x.to_bits()));
    same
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
        for (k, (_, v)) in channels.iter().enumerate() {
            let same = repeats(&mut self.last_raw[k], v);
            self.frozen[k] = if same && self.has_last { self.frozen[k] + 1 } else { 0 };
        }
        self.has_last = true;
        for (k, (sensor, _)) in channels.iter().enumerate() {
            let ticks = self.frozen[k] + 1;
            if ticks >= p.frozen_ticks && p.frozen_ticks > 1 {
                faults.push((*sensor, SensorFault::Frozen { ticks }));
            }
        }
        if faults.is_empty()
            && let Some(pr) = prev
        {
            let dt = m.t_s - pr.t_s;
            let dq = crate::distance::max_abs_diff(s.q.as_slice(), pr.q.as_slice()) / dt;
            if dq > p.max_joint_speed_rad_per_s {
                faults.push((
                    Sensor::JointAngles,
                    SensorFault::Jump { rate: dq, limit: p.max_joint_speed_rad_per_s },
                ));
            }
            let dx = (0..s.x.len() / 2)
                .map(|i| (limb_model::points::point(&s.x, i) - limb_model::points::point(&pr.x, i)).norm())
                .fold(0.0, f64::max)
                / dt;
            if dx > p.max_contact_speed_m_per_s {
                let jump = SensorFault::Jump { rate: dx, limit: p.max_contact_speed_m_per_s };
                faults.push((Sensor::ContactPositions, jump));
            }
        }
        let sane = faults.is_empty();
        for (sensor, fault) in faults {
            alarms.raise(sensor as usize, SafetyEventKind::Sensor { sensor, fault });
        }
        sane
    }
}
