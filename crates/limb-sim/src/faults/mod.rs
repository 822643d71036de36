//! Fault injection (the fault study): things that go wrong near a
//! person, as trial settings. The world faults (an obstacle, a push, a person
//! resisting) act on the physics; the sensor faults act on what the
//! supervisor is given, never on the world itself.

use serde::{Deserialize, Serialize};

mod measure;

pub(crate) use measure::Sensing;

use crate::error::{SimError, config_err};
use limb_model::check;

/// A time window of the trial proper, s (from the end of settling).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// Start, s.
    pub start_s: f64,
    /// Duration, s.
    pub duration_s: f64,
}

impl Window {
    /// True at trial time `t_s`.
    pub fn contains(&self, t_s: f64) -> bool {
        t_s >= self.start_s && t_s < self.start_s + self.duration_s
    }

    fn validate(&self, field: &str) -> Result<(), SimError> {
        if self.start_s.is_finite()
            && self.duration_s.is_finite()
            && self.start_s >= 0.0
            && self.duration_s >= 0.0
        {
            Ok(())
        } else {
            Err(config_err(field, format!("needs finite, non-negative start_s and duration_s, got {self:?}")))
        }
    }
}

/// A raised block on the leg's platform (an obstacle under the heel).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Centre of the block along the platform, m (world x; the hip is at 0).
    pub x_m: f64,
    /// Width, m.
    pub width_m: f64,
    /// Height above the platform's top, m.
    pub height_m: f64,
}

/// An external force on a leg link for a while.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// When.
    pub window: Window,
    /// 0 thigh, 1 shank.
    pub link: usize,
    /// Where along the link from its proximal joint, m.
    pub distance_m: f64,
    /// The force, world frame, N.
    pub force_n: [f64; 2],
}

/// A moment at the knee for a while (a person resisting): `+torque` on the
/// shank and `-torque` on the thigh, N m (positive counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KneeMoment {
    /// When.
    pub window: Window,
    /// The moment, N m.
    pub torque_nm: f64,
}

/// Every injected fault of a trial; the default injects none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Faults {
    /// A block on the platform.
    pub block: Option<Block>,
    /// An external push on a link.
    pub push: Option<Push>,
    /// A person resisting at the knee.
    pub knee_moment: Option<KneeMoment>,
    /// Added to every force reading `[fx0, fy0, fx1, fy1, ...]` (two per
    /// effector), N (sensor bias).
    pub force_bias_n: Option<Vec<f64>>,
    /// Force readings missing (NaN) in this window.
    pub force_dropout: Option<Window>,
    /// Force readings frozen at their last value in this window.
    pub force_frozen: Option<Window>,
    /// Standard deviation of Gaussian noise on each joint-angle reading, rad.
    pub angle_noise_rad: f64,
    /// Joint-angle readings frozen at their last value in this window.
    pub angle_frozen: Option<Window>,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Standard deviation of Gaussian noise on each force reading, per world
    /// axis `[x, y]`, N (a force sensor's noise; the population study's realistic
    /// sensing).
    pub force_noise_n: [f64; 2],
    /// Bias added to every joint-angle reading, rad (a pose estimate's
    /// systematic error): one per link, the links beyond the list unbiased
    /// (default two zeros).
    pub angle_bias_rad: Vec<f64>,
    /// Standard deviation of Gaussian noise on each contact-position
    /// coordinate, m.
    pub contact_noise_m: f64,
    /// The supervisor sees the measurement of this many controller ticks
    /// ago (sensing and communication latency; 0: the current one).
    pub latency_ticks: usize,
}

impl Default for Faults {
    /// No fault.
    fn default() -> Self {
        Self {
            block: None,
            push: None,
            knee_moment: None,
            force_bias_n: None,
            force_dropout: None,
            force_frozen: None,
            angle_noise_rad: 0.0,
            angle_frozen: None,
            seed: 0,
            force_noise_n: [0.0; 2],
            angle_bias_rad: vec![0.0; 2],
            contact_noise_m: 0.0,
            latency_ticks: 0,
        }
    }
}

/// Most ticks of latency a trial accepts (10 s at 3 Hz).
pub const MAX_LATENCY_TICKS: usize = 30;

impl Faults {
    /// When the first fault starts, s of the trial proper: the earliest
    /// window; 0 for the faults present from the start (a force bias, angle
    /// noise). `None` for a block, whose onset is when it starts to bear
    /// the leg (the world knows: `SimWorld::obstacle_force_n`), and for no
    /// fault.
    pub fn onset_s(&self) -> Option<f64> {
        let from_start = (self.force_bias_n.is_some()
            || self.angle_noise_rad > 0.0
            || self.force_noise_n.iter().any(|v| *v > 0.0)
            || self.angle_bias_rad.iter().any(|v| *v != 0.0)
            || self.contact_noise_m > 0.0
            || self.latency_ticks > 0)
            .then_some(0.0);
        [
            from_start,
            self.push.map(|p| p.window.start_s),
            self.knee_moment.map(|k| k.window.start_s),
            self.force_dropout.map(|w| w.start_s),
            self.force_frozen.map(|w| w.start_s),
            self.angle_frozen.map(|w| w.start_s),
        ]
        .into_iter()
        .flatten()
        .reduce(f64::min)
    }

    /// [`Faults::validate`], and that the faults fit a limb of `num_links`
    /// links and `num_effectors` effectors: a push on one of its links, a
    /// knee moment only with a knee (joint 1), one angle bias per link
    /// (zeros beyond), two force biases per effector.
    pub fn validate_for(&self, num_links: usize, num_effectors: usize) -> Result<(), SimError> {
        self.validate()?;
        if let Some(p) = self.push
            && p.link >= num_links
        {
            return Err(config_err(
                "faults.push.link",
                format!("must be a link of the limb (below {num_links}), got {}", p.link),
            ));
        }
        if self.knee_moment.is_some() && num_links < 2 {
            return Err(config_err("faults.knee_moment", "needs a knee (joint 1): the limb has one link"));
        }
        if self.angle_bias_rad.iter().skip(num_links).any(|b| *b != 0.0) {
            return Err(config_err(
                "faults.angle_bias_rad",
                format!("holds one bias per link ({num_links}; zeros beyond), got {:?}", self.angle_bias_rad),
            ));
        }
        if let Some(b) = &self.force_bias_n
            && b.len() != 2 * num_effectors
        {
            return Err(config_err(
                "faults.force_bias_n",
                format!("needs two biases per effector ({}), got {}", 2 * num_effectors, b.len()),
            ));
        }
        Ok(())
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), SimError> {
        for (f, w) in [
            ("faults.force_dropout", self.force_dropout),
            ("faults.force_frozen", self.force_frozen),
            ("faults.angle_frozen", self.angle_frozen),
            ("faults.push.window", self.push.map(|p| p.window)),
            ("faults.knee_moment.window", self.knee_moment.map(|k| k.window)),
        ] {
            if let Some(w) = w {
                w.validate(f)?;
            }
        }
        if let Some(b) = self.block
            && !(b.x_m.is_finite()
                && b.width_m.is_finite()
                && b.height_m.is_finite()
                && b.width_m > 0.0
                && b.height_m > 0.0)
        {
            return Err(config_err(
                "faults.block",
                format!("needs finite x_m and positive width_m, height_m, got {b:?}"),
            ));
        }
        if let Some(p) = self.push
            && (!p.distance_m.is_finite() || !p.force_n.iter().all(|v| v.is_finite()))
        {
            return Err(config_err("faults.push", format!("needs finite values, got {p:?}")));
        }
        if let Some(k) = self.knee_moment
            && !k.torque_nm.is_finite()
        {
            return Err(config_err("faults.knee_moment.torque_nm", "must be finite"));
        }
        if let Some(b) = &self.force_bias_n
            && !b.iter().all(|v| v.is_finite())
        {
            return Err(config_err("faults.force_bias_n", "must be finite"));
        }
        check::non_negative("faults.angle_noise_rad", self.angle_noise_rad)?;
        for (i, &v) in self.force_noise_n.iter().enumerate() {
            check::non_negative(format!("faults.force_noise_n[{i}]"), v)?;
        }
        if !self.angle_bias_rad.iter().all(|v| v.is_finite()) {
            return Err(config_err("faults.angle_bias_rad", "must be finite"));
        }
        check::non_negative("faults.contact_noise_m", self.contact_noise_m)?;
        if self.latency_ticks > MAX_LATENCY_TICKS {
            return Err(config_err(
                "faults.latency_ticks",
                format!("must be at most {MAX_LATENCY_TICKS}, got {}", self.latency_ticks),
            ));
        }
        Ok(())
    }
}
