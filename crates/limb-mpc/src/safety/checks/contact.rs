//! A contact failing: its compressive normal force below
//! [`SafetyParams::contact_min_normal_n`] for
//! [`SafetyParams::contact_lost_ticks`] ticks in a row (the derivation of
//! why the noise needs no widening is on the field).

use crate::safety::checks::Alarms;
use crate::safety::checks::streak::Streak;
use crate::safety::event::SafetyEventKind;
use crate::safety::params::SafetyParams;

/// Each contact's count of ticks in a row below the smallest normal force.
#[derive(Debug, Clone)]
pub struct ContactCheck {
    low: Vec<Streak>,
}

impl ContactCheck {
    /// For `n` contacts.
    pub fn new(n: usize) -> Self {
        Self { low: vec![Streak::default(); n] }
    }

    /// Forget the history.
    pub fn reset(&mut self) {
        self.low.iter_mut().for_each(Streak::reset);
    }

    /// Contact `i`'s compressive normal force this tick, N.
    pub fn check(&mut self, i: usize, normal_n: f64, p: &SafetyParams, alarms: &mut Alarms<'_>) {
        if self.low[i].count(normal_n < p.contact_min_normal_n, p.contact_lost_ticks) {
            alarms.raise(i, SafetyEventKind::ContactLost { contact: i, normal_force_n: normal_n });
        }
    }
}
