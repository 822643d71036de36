//! The 3D monitor's checks of readings that cannot be true, as the planar
//! [`crate::safety::checks::sensors`] defines them: a channel (the joint
//! coordinates, the contact forces, the pads' positions) not finite or
//! repeating the same bits for [`SafetyParams::frozen_ticks`] ticks, the
//! joint coordinates or a pad jumping faster than a limb moves
//! ([`SafetyParams::max_joint_speed_rad_per_s`],
//! [`SafetyParams::max_contact_speed_m_per_s`]), a clock that does not
//! advance from the last sane tick. The planar check's derivation holds
//! unchanged: a live sensor's noise never repeats a floating-point reading
//! bit for bit, and the speed limits are far above the noise's.

use limb_model::spatial::DIM3;

use super::monitor::SpatialReading;
use crate::Vector;
use crate::safety::checks::sensors::{Repeats, is_frozen, jumps};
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

/// The check's memory: each channel's repeats.
#[derive(Debug, Clone, Default)]
pub(super) struct SpatialSensorCheck {
    repeats: Repeats<3>,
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
        let channels = [r.q.as_slice(), r.forces_n.as_slice(), r.pads_m.as_slice()];
        let mut out: Vec<SafetyEventKind> = CHANNELS
            .iter()
            .zip(channels)
            .filter(|(_, v)| !v.iter().all(|x| x.is_finite()))
            .map(|(sensor, _)| SafetyEventKind::Sensor { sensor: *sensor, fault: SensorFault::NonFinite })
            .collect();
        if !r.t_s.is_finite() || last.is_some_and(|l| r.t_s <= l.t_s) {
            out.push(SafetyEventKind::Sensor { sensor: Sensor::Time, fault: SensorFault::TimeNotAdvancing });
        }
        let ticks = self.repeats.update(channels);
        out.extend(CHANNELS.iter().zip(ticks).filter(|(_, ticks)| is_frozen(*ticks, p)).map(
            |(sensor, ticks)| SafetyEventKind::Sensor {
                sensor: *sensor,
                fault: SensorFault::Frozen { ticks },
            },
        ));
        if let (true, Some(l)) = (out.is_empty(), last) {
            let dt = r.t_s - l.t_s;
            let faults =
                jumps(r.q.as_slice(), l.q.as_slice(), r.pads_m.as_slice(), l.pads_m.as_slice(), DIM3, dt, p);
            out.extend(faults.into_iter().map(|(sensor, fault)| SafetyEventKind::Sensor { sensor, fault }));
        }
        out
    }
}
