//! Friction: a contact whose measured tangential-to-normal force ratio
//! exceeds the controller's `mu` (Eq. 12) by more than
//! [`SafetyParams::friction_tolerance`] for [`SafetyParams::friction_ticks`]
//! ticks (the pads lean on friction the controller was not told to trust).
//! The ratio's noise, `sigma_f sqrt(1 + ratio^2) / f_n`, is large exactly
//! when the normal force is small, which is why it is not computed below
//! [`SafetyParams::contact_min_normal_n`].

use crate::safety::checks::Alarms;
use crate::safety::checks::streak::Streak;
use crate::safety::event::SafetyEventKind;
use crate::safety::params::SafetyParams;

/// Each contact's measured tangential-to-normal force ratio: 0 below the
/// smallest normal force (the contact check's business).
pub fn ratio(normal_n: f64, tangential_n: f64, p: &SafetyParams) -> f64 {
    if normal_n < p.contact_min_normal_n.max(f64::MIN_POSITIVE) { 0.0 } else { tangential_n.abs() / normal_n }
}

/// Each contact's count of ticks in a row above the friction limit.
#[derive(Debug, Clone)]
pub struct FrictionCheck {
    high: Vec<Streak>,
}

impl FrictionCheck {
    /// For `n` contacts.
    pub fn new(n: usize) -> Self {
        Self { high: vec![Streak::default(); n] }
    }

    /// Forget the history.
    pub fn reset(&mut self) {
        self.high.iter_mut().for_each(Streak::reset);
    }

    /// Contact `i`'s ratio ([`ratio`]) for a controller of friction
    /// coefficient `mu`.
    pub fn check(&mut self, i: usize, ratio: f64, mu: f64, p: &SafetyParams, alarms: &mut Alarms<'_>) {
        if let Some(limit) = p.max_friction_ratio(mu)
            && self.high[i].count(ratio > limit, p.friction_ticks)
        {
            alarms.raise(i, SafetyEventKind::FrictionCone { contact: i, ratio, limit });
        }
    }
}
