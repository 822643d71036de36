//! The 3D monitor's checks of readings that cannot be true, as the planar
//! [`crate::safety::checks::sensors`] defines them: a channel (the joint
//! coordinates, the contact forces, the pads' positions) repeating the same
//! bits for [`SafetyParams::frozen_ticks`] ticks, the joint coordinates or
//! a pad jumping faster than a limb moves
//! ([`SafetyParams::max_joint_speed_rad_per_s`],
//! [`SafetyParams::max_contact_speed_m_per_s`]). The planar check's
//! derivation holds unchanged: a live sensor's noise never repeats a
//! floating-point reading bit for bit, and the speed limits are far above
//! the noise's. (A non-finite value is an error of
//! [`super::SpatialMonitor::check`], naming the field.)

use limb_model::spatial::DIM3;

use super::monitor::SpatialReading;
use crate::Vector;
use crate::safety::event::{SafetyEventKind, Sensor, SensorFault};
use crate::safety::params::SafetyParams;

/// The channels in the order the check reads them.
const CHANNELS: [Sensor; 3] = [Sensor::JointAngles, Sensor::Forces, Sensor::ContactPositions];

/// The last sane tick's readings the jumps are measured from.
#[derive(Debug, Clone)]
pub(super) struct LastSane {
    pub t_s: f64,
    pub q: Vector,
    pub pads_m: Vector,
}

/// The check's memory: each channel's last raw bits and how many ticks in
/// a row they have repeated.
#[derive(Debug, Clone, Default)]
pub(super) struct SpatialSensorCheck {
    raw: [Vec<u64>; 3],
    repeated: [usize; 3],
    has_raw: bool,
}

impl SpatialSensorCheck {
    /// Forget the history.
    pub(super) fn reset(&mut self) {
        *self = Self::default();
    }

    /// The sensor events of reading `r` (empty: it can be trusted), against
    /// the last sane tick `last`.
    pub(super) fn check(
        &mut self,
        r: &SpatialReading<'_>,
        last: Option<&LastSane>,
        p: &SafetyParams,
    ) -> Vec<SafetyEventKind> {
        let mut out = Vec::new();
        let channels = [r.q, r.forces_n, r.pads_m];
        for (k, v) in channels.iter().enumerate() {
            let same = self.raw[k].len() == v.len()
                && self.raw[k].iter().zip(v.iter()).all(|(a, b)| *a == b.to_bits());
            self.raw[k].clear();
            self.raw[k].extend(v.iter().map(|x| x.to_bits()));
            self.repeated[k] = if same && self.has_raw { self.repeated[k] + 1 } else { 0 };
            let ticks = self.repeated[k] + 1;
            if p.frozen_ticks > 1 && ticks >= p.frozen_ticks {
                out.push(SafetyEventKind::Sensor {
                    sensor: CHANNELS[k],
                    fault: SensorFault::Frozen { ticks },
                });
            }
        }
        self.has_raw = true;
        if let (true, Some(l)) = (out.is_empty(), last) {
            let dt = r.t_s - l.t_s;
            let dq = crate::distance::max_abs_diff(r.q.as_slice(), l.q.as_slice()) / dt;
            if dq > p.max_joint_speed_rad_per_s {
                let fault = SensorFault::Jump { rate: dq, limit: p.max_joint_speed_rad_per_s };
                out.push(SafetyEventKind::Sensor { sensor: Sensor::JointAngles, fault });
            }
            let dx = (0..r.pads_m.len() / DIM3)
                .map(|e| (r.pads_m.fixed_rows::<3>(DIM3 * e) - l.pads_m.fixed_rows::<3>(DIM3 * e)).norm())
                .fold(0.0, f64::max)
                / dt;
            if dx > p.max_contact_speed_m_per_s {
                let fault = SensorFault::Jump { rate: dx, limit: p.max_contact_speed_m_per_s };
                out.push(SafetyEventKind::Sensor { sensor: Sensor::ContactPositions, fault });
            }
        }
        out
    }
}
