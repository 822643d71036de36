//! [`TrialConfig`]: everything that defines a trial, and the paper's
//! constants of the success criterion (Section IV-D/E).

use limb_model::LimbParams;
use limb_mpc::{FollowerParams, MpcParams, Preset, SafetyParams};
use serde::{Deserialize, Serialize};

use crate::config::WorldConfig;
use crate::error::{SimError, config_err};
use crate::faults::Faults;
use limb_model::check;

/// The paper's three effector impedance settings (Section V-B).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stiffness {
    /// K = 500 N/m, D = 424 N s/m.
    Low,
    /// K = 1000 N/m, D = 600 N s/m (nominal).
    Medium,
    /// K = 2000 N/m, D = 849 N s/m.
    High,
}

impl Stiffness {
    /// `(K, D)` in N/m and N s/m.
    pub fn values(self) -> (f64, f64) {
        match self {
            Stiffness::Low => (500.0, 424.0),
            Stiffness::Medium => (1000.0, 600.0),
            Stiffness::High => (2000.0, 849.0),
        }
    }
}

/// Everything that defines a trial. Unknown keys are errors; missing keys
/// take the paper's values. Validated before any world is built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrialConfig {
    /// Goal link angles (the leg's `[q_t, q_s]`), rad: one per link of the
    /// world's limb.
    pub goal_rad: Vec<f64>,
    /// Start link angles, rad (Section IV-D: [0.2, -0.1]).
    pub start_rad: Vec<f64>,
    /// Effector stiffness `K = k I`, N/m.
    pub stiffness_n_per_m: f64,
    /// Effector damping `D = d I`, N s/m.
    pub damping_ns_per_m: f64,
    /// Modelled mass / true mass (model error, Section V-B: 0.85, 1, 1.15).
    pub model_mass_factor: f64,
    /// Modelled length / true length.
    pub model_length_factor: f64,
    /// Time the goal is held, s (the authors' code: 5 s).
    pub hold_s: f64,
    /// Time the leg is held at the start before the trial begins, s.
    pub settle_s: f64,
    /// Controller rate, Hz (Section IV-C: 3 Hz of simulated time).
    pub control_rate_hz: f64,
    /// A trial that is not over after this long ends as timed out, s.
    pub timeout_s: f64,
    /// Where the effectors start along their links (the leg's thigh and
    /// shank), m: one per effector.
    pub contact_distances_m: Vec<f64>,
    /// The controller's parameters.
    pub mpc: MpcParams,
    /// The waypoint follower's parameters.
    pub follower: FollowerParams,
    /// The world (ragdoll, effectors, physics). Its effector stiffness and
    /// damping are replaced by `stiffness_n_per_m` and `damping_ns_per_m`.
    pub world: WorldConfig,
    /// The supervisor's limits on the measured state (`limb_mpc::Supervisor`).
    /// Default `SafetyParams::default()` told that the readings are exact
    /// (`sensor_noise` [`limb_mpc::SensorNoise::NONE`]): the simulator's
    /// are, unless the trial's sensing adds noise, and a population's
    /// sensing ([`crate::SensorErrors`]) states its own.
    pub safety: SafetyParams,
    /// Injected faults (none by default).
    pub faults: Faults,
    /// Where the controller's leg model comes from before the model-error
    /// factors: `None`, the paper's leg (`LimbParams::leg`), or for a world
    /// with a `limb` that limb's description; or a body's
    /// mass, height and sex (`LimbParams::leg_from_body`), what a caregiver
    /// knows of a person.
    #[serde(default)]
    pub model: Option<ModelSource>,
    /// Online identification of the leg's gravity moments by the supervisor
    /// (`limb_mpc::Supervisor::with_identification`); `None`: off.
    #[serde(default)]
    pub identification: Option<limb_mpc::EstimatorParams>,
    /// Gain of the supervisor's angle observer
    /// (`limb_mpc::Supervisor::with_angle_filter`); `None`: off (omitted
    /// from the file when off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_filter_gain: Option<f64>,
}

impl Default for TrialConfig {
    fn default() -> Self {
        Self {
            goal_rad: GOAL_1.to_vec(),
            start_rad: START.to_vec(),
            stiffness_n_per_m: 1000.0,
            damping_ns_per_m: 600.0,
            model_mass_factor: 1.0,
            model_length_factor: 1.0,
            hold_s: 5.0,
            settle_s: 3.0,
            control_rate_hz: 3.0,
            timeout_s: 150.0,
            contact_distances_m: CONTACT_DISTANCES_M.to_vec(),
            mpc: MpcParams::recommended(),
            follower: FollowerParams::default(),
            world: WorldConfig::default(),
            safety: SafetyParams { sensor_noise: limb_mpc::SensorNoise::NONE, ..SafetyParams::default() },
            faults: Faults::default(),
            model: None,
            identification: None,
            angle_filter_gain: None,
        }
    }
}

/// What the controller's leg model is made from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ModelSource {
    /// A person's body mass, stature and sex, through de Leva's tables.
    Body {
        /// Body mass, kg.
        body_mass_kg: f64,
        /// Stature, m.
        height_m: f64,
        /// Sex.
        sex: limb_model::Sex,
        /// The passive joint moments the model assumes (a population's
        /// mean fit, not the person's); default none (omitted when none).
        #[serde(default, skip_serializing_if = "is_no_passive")]
        passive: limb_model::PassiveModel,
    },
}

fn is_no_passive(p: &limb_model::PassiveModel) -> bool {
    *p == limb_model::PassiveModel::None
}

/// The paper's start pose of the leg (Section IV-D), rad.
pub const START: [f64; 2] = [0.2, -0.1];
/// Where the effectors start along the ragdoll's thigh and shank, m (the
/// paper's contacts, `limb_model::ContactSet::leg`).
pub const CONTACT_DISTANCES_M: [f64; 2] = [0.2, 0.198];
/// Goal 1 of the paper (Fig. 4, 5), rad.
pub const GOAL_1: [f64; 2] = [0.628, 0.385];
/// Goal 2 of the paper, rad.
pub const GOAL_2: [f64; 2] = [0.471, -0.443];
/// The average angular speed of the success criterion, rad/s (Section IV-E).
pub const CRITERION_SPEED_RAD_PER_S: f64 = 0.017;
/// Largest slip along the leg for success, m (Section IV-E: 1.5 cm).
pub const MAX_SLIP_M: f64 = 0.015;
/// Longest controller tick a trial accepts, s (a control rate of 0.1 Hz):
/// thirty times the paper's 1/3 s, far beyond any use, and short enough
/// that one tick cannot run past a timeout unchecked for long.
pub const MAX_TICK_S: f64 = 10.0;
/// Longest trial a configuration accepts, s of simulated time: an hour, 24
/// times the 150 s default (a trial of Goal 1 takes about 60 s).
pub const MAX_TIMEOUT_S: f64 = 3600.0;
/// Goal threshold of the success criterion, rad (Section IV-E).
pub const GOAL_THRESHOLD_RAD: f64 = 0.01;

impl TrialConfig {
    /// A nominal trial to `goal_rad`.
    pub fn to_goal(goal_rad: impl Into<Vec<f64>>) -> Self {
        Self { goal_rad: goal_rad.into(), ..Self::default() }
    }

    /// With one of the paper's stiffness settings.
    pub fn with_stiffness(mut self, s: Stiffness) -> Self {
        (self.stiffness_n_per_m, self.damping_ns_per_m) = s.values();
        self
    }

    /// Read from TOML text (unknown keys are errors).
    pub fn from_toml(text: &str) -> Result<Self, SimError> {
        crate::parse::from_toml(text)
    }

    /// The controller's leg model: the source (`model`) scaled by the model
    /// error factors.
    pub fn model_params(&self) -> Result<LimbParams, SimError> {
        let base = match (self.model, &self.world.limb) {
            (None, None) => LimbParams::leg(),
            (None, Some(limb)) => limb.params()?,
            (Some(ModelSource::Body { body_mass_kg, height_m, sex, passive }), None) => {
                LimbParams { passive, ..LimbParams::leg_from_body(body_mass_kg, height_m, sex)? }
            }
            (Some(_), Some(_)) => {
                return Err(config_err(
                    "model",
                    "a body's model is the leg's (de Leva's leg tables); a world with a limb takes the limb's",
                ));
            }
        };
        Ok(base.scaled(self.model_mass_factor, self.model_length_factor)?)
    }

    /// The contacts the controller's model assumes: the paper's leg's
    /// (`ContactSet::leg`), or the world's limb's.
    pub fn model_contacts(&self) -> limb_model::ContactSet {
        self.world.limb.as_ref().map_or_else(limb_model::ContactSet::leg, |l| l.contact_set())
    }

    /// Each effector's stiffness, N/m: its own (the world's limb's
    /// `effectors`) or `stiffness_n_per_m`.
    pub fn pad_stiffness_n_per_m(&self) -> Vec<f64> {
        let pads = self.world.limb.as_ref().map_or(&[][..], |l| l.effectors.as_slice());
        (0..self.world.num_effectors())
            .map(|i| pads.get(i).and_then(|p| p.stiffness_n_per_m).unwrap_or(self.stiffness_n_per_m))
            .collect()
    }

    /// The effectors' stiffness as the controller's model takes it
    /// (`K_i = k_i I`, Eq. 3; [`TrialConfig::pad_stiffness_n_per_m`]).
    pub fn stiffness(&self) -> Result<limb_model::Stiffness, SimError> {
        let blocks =
            self.pad_stiffness_n_per_m().iter().map(|&k| nalgebra::Matrix2::identity() * k).collect();
        let k = limb_model::Stiffness { blocks };
        k.validate()?;
        Ok(k)
    }

    /// The controller's model of the limb: [`TrialConfig::model_params`] at
    /// [`TrialConfig::model_contacts`].
    pub fn model(&self) -> Result<limb_model::LimbModel, SimError> {
        Ok(limb_model::LimbModel::new(self.model_params()?, self.model_contacts())?)
    }

    /// A trial of the limb `limb` in the default world, from `start_rad` to
    /// `goal_rad`, with a preset's controller and follower: the world holds
    /// the limb, the effectors sit at its contacts, and the controller and
    /// the supervisor are fitted to it (`limb_mpc::MpcParams::for_limb`,
    /// `limb_mpc::SafetyParams::for_limb`: joint limits, one `beta` per
    /// contact, the pads' smallest normal force).
    pub fn for_limb(
        limb: &limb_model::LimbDescription,
        preset: Preset,
        start_rad: &[f64],
        goal_rad: &[f64],
    ) -> Result<Self, SimError> {
        limb.validate()?;
        let mut cfg = Self::for_preset(preset);
        cfg.world.limb = Some(limb.clone());
        cfg.world.gravity_mps2 = limb.gravity_mps2;
        if let Some(top) = limb.platform_top_m {
            cfg.world.leg_platform_top_m = top;
        }
        cfg.contact_distances_m = limb.contacts.iter().map(|c| c.distance_m).collect();
        cfg.mpc = preset.fit(cfg.mpc, limb);
        cfg.safety = cfg.safety.for_limb(limb);
        cfg.start_rad = start_rad.to_vec();
        cfg.goal_rad = goal_rad.to_vec();
        cfg.validate()?;
        Ok(cfg)
    }

    /// The defaults with a preset's controller, follower and supervision
    /// ([`Preset::mpc`], [`Preset::follower`], [`Preset::safety`] told that
    /// the readings are exact); `paper` also turns the effectors as the
    /// paper's did ([`crate::EffectorRotation::Servo`] at
    /// [`crate::config::EFFECTOR_SERVO_RATE_PER_S`]).
    pub fn for_preset(preset: Preset) -> Self {
        let base = Self::default();
        let safety = SafetyParams { sensor_noise: base.safety.sensor_noise, ..preset.safety() };
        let mut world = base.world.clone();
        if preset == Preset::Paper {
            world.effector.rotation =
                crate::EffectorRotation::Servo { rate_per_s: crate::config::EFFECTOR_SERVO_RATE_PER_S };
        }
        Self { mpc: preset.mpc(), follower: preset.follower(), safety, world, ..base }
    }

    /// `overrides` (a TOML or JSON document as a value, only the keys it
    /// sets) on top of the preset's configuration: how `lift_leg --preset`,
    /// the study files and Python's `preset=` combine a preset with a file.
    pub fn over_preset(preset: Preset, overrides: serde_json::Value) -> Result<Self, SimError> {
        Self::for_preset(preset).with_overrides(overrides)
    }

    /// This configuration with `overrides` (a TOML or JSON document as a
    /// value, only the keys it sets) read on top of it, checked as a whole
    /// (unknown keys are errors naming the field).
    pub fn with_overrides(self, overrides: serde_json::Value) -> Result<Self, SimError> {
        let mut base = serde_json::to_value(self).map_err(crate::error::encode_err("a trial"))?;
        crate::parse::merge(&mut base, overrides);
        crate::parse::from_value(base)
    }

    /// Read from JSON text (unknown keys are errors).
    pub fn from_json(text: &str) -> Result<Self, SimError> {
        crate::parse::from_json(text)
    }

    /// The success criterion's time budget for each movement,
    /// `T = max_j |q_goal,j - q_start,j| / 0.017 rad/s`, s.
    pub fn time_budget_s(&self) -> f64 {
        self.goal_rad.iter().zip(&self.start_rad).map(|(g, s)| (g - s).abs()).fold(0.0, f64::max)
            / CRITERION_SPEED_RAD_PER_S
    }

    /// Check everything before a world is built.
    pub fn validate(&self) -> Result<(), SimError> {
        let finite = |f: &str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite()) { Ok(()) } else { Err(config_err(f, "must be finite")) }
        };
        let m = self.world.num_links();
        for (what, q) in [("goal_rad", &self.goal_rad), ("start_rad", &self.start_rad)] {
            if q.len() != m {
                return Err(config_err(what, format!("needs one angle per link ({m}), got {}", q.len())));
            }
        }
        finite("goal_rad", &self.goal_rad)?;
        finite("start_rad", &self.start_rad)?;
        if let Some(g) = self.angle_filter_gain
            && !(g > 0.0 && g <= 1.0)
        {
            return Err(config_err("angle_filter_gain", format!("must be in (0, 1], got {g}")));
        }
        check::all_positive(&[
            ("stiffness_n_per_m", self.stiffness_n_per_m),
            ("model_mass_factor", self.model_mass_factor),
            ("model_length_factor", self.model_length_factor),
            ("control_rate_hz", self.control_rate_hz),
            ("timeout_s", self.timeout_s),
        ])?;
        check::all_non_negative(&[
            ("damping_ns_per_m", self.damping_ns_per_m),
            ("hold_s", self.hold_s),
            ("settle_s", self.settle_s),
        ])?;
        // One controller tick is whole physics steps, at least one, and at
        // most MAX_TICK_S: a rate like 1e-9 Hz would be one tick of 1e12
        // steps, past any timeout before it is checked.
        if self.control_rate_hz * self.world.dt_s > 1.0 || self.control_rate_hz < 1.0 / MAX_TICK_S {
            return Err(config_err(
                "control_rate_hz",
                format!(
                    "must lie between {} Hz (a tick of {MAX_TICK_S} s) and the physics rate {} Hz, got {}",
                    1.0 / MAX_TICK_S,
                    1.0 / self.world.dt_s,
                    self.control_rate_hz
                ),
            ));
        }
        if self.timeout_s > MAX_TIMEOUT_S {
            return Err(config_err(
                "timeout_s",
                format!("must be at most {MAX_TIMEOUT_S} s of simulated time, got {}", self.timeout_s),
            ));
        }
        if self.settle_s >= self.timeout_s {
            return Err(config_err(
                "settle_s",
                format!(
                    "the leg is placed within timeout_s ({} s), so settle_s must be shorter, got {}",
                    self.timeout_s, self.settle_s
                ),
            ));
        }
        self.world.validate()?;
        self.world.check_contact_distances(&self.contact_distances_m)?;
        let n = self.world.num_effectors();
        self.mpc.validate_for(m, n).map_err(|e| config_err("mpc", e.to_string()))?;
        self.follower.validate().map_err(|e| config_err("follower", e.to_string()))?;
        self.safety.validate_for(n).map_err(|e| config_err("safety", e.to_string()))?;
        self.faults.validate_for(m, n)?;
        // Goals and start must satisfy the controller's joint limits.
        for (what, q) in [("goal_rad", &self.goal_rad), ("start_rad", &self.start_rad)] {
            for lim in &self.mpc.joint_limits {
                let v = lim.value(q);
                if v < lim.min_rad || v > lim.max_rad {
                    return Err(config_err(
                        what,
                        format!(
                            "{q:?} is beyond the {} limit: {v:.3} rad not in [{}, {}]",
                            lim.name, lim.min_rad, lim.max_rad
                        ),
                    ));
                }
            }
        }
        self.model_params()?;
        Ok(())
    }
}
