//! The simulated leg and a limb description: the ragdoll as a
//! [`LimbDescription`] (what the true-body model is derived from) and a
//! world built from a description (any number of links and contacts).

use limb_model::{Contact, DistalLoad, JointDescription, LimbDescription, LinkDescription};

use limb_mpc::Preset;
use serde::{Deserialize, Serialize};

use crate::config::WorldConfig;
use crate::error::{SimError, config_err};
use crate::ragdoll::RagdollConfig;
use crate::trial::TrialConfig;

impl RagdollConfig {
    /// The ragdoll as a limb description: its thigh and shank (tapered
    /// outlines, centres of mass along and across), its hip and knee ranges
    /// (`hip_limits_rad`, `knee_limits_rad`), its foot as the distal load,
    /// its passive moments, the pads at `contact_distances_m`, and
    /// `gravity_mps2`.
    pub fn description(&self, contact_distances_m: [f64; 2], gravity_mps2: f64) -> LimbDescription {
        let link =
            |name: &str, length_m: f64, mass_kg: f64, fraction: f64, across: f64, radius_m: [f64; 2]| {
                LinkDescription {
                    name: name.into(),
                    length_m,
                    mass_kg,
                    com_m: fraction * length_m,
                    com_across_m: across,
                    radius_m,
                }
            };
        LimbDescription {
            name: "ragdoll leg".into(),
            links: vec![
                link(
                    "thigh",
                    self.thigh_length_m,
                    self.thigh_mass_kg,
                    self.thigh_com_fraction,
                    self.com_across_m[0],
                    self.thigh_radius_m,
                ),
                link(
                    "shank",
                    self.shank_length_m,
                    self.shank_mass_kg,
                    self.shank_com_fraction,
                    self.com_across_m[1],
                    self.shank_radius_m,
                ),
            ],
            joints: vec![
                JointDescription {
                    name: "hip".into(),
                    range_rad: self.hip_limits_rad,
                    damping_nms_per_rad: None,
                },
                JointDescription {
                    name: "knee".into(),
                    range_rad: self.knee_limits_rad,
                    damping_nms_per_rad: None,
                },
            ],
            contacts: vec![
                Contact { link: 0, distance_m: contact_distances_m[0] },
                Contact { link: 1, distance_m: contact_distances_m[1] },
            ],
            effectors: Vec::new(),
            base_height_m: None,
            platform_top_m: None,
            min_normal_force_n: None,
            distal_load: Some(DistalLoad { name: "foot".into(), mass_kg: self.foot_mass_kg }),
            gravity_mps2,
            passive: self.passive,
            passive_scale: self.passive_scale,
        }
    }
}

impl WorldConfig {
    /// The default world holding `limb` (`WorldConfig::limb`), at its
    /// gravity, and the pads' distances along their links (its contacts'):
    /// any number of links and contacts, one effector per contact.
    pub fn from_limb(limb: &LimbDescription) -> Result<(WorldConfig, Vec<f64>), SimError> {
        limb.validate()?;
        let cfg = WorldConfig {
            gravity_mps2: limb.gravity_mps2,
            limb: Some(limb.clone()),
            ..WorldConfig::default()
        };
        let distances: Vec<f64> = limb.contacts.iter().map(|c| c.distance_m).collect();
        cfg.validate()?;
        cfg.check_contact_distances(&distances)?;
        Ok((cfg, distances))
    }
}

/// A limb the simulator holds by name, with its world and poses: the
/// ragdoll's `leg` (the default; the paper's world, unchanged), the `arm`
/// (`LimbDescription::arm`, de Leva's reference male, on a bed) and `leg3`
/// (`crates/limb-sim/limbs/leg3.toml`: thigh, shank and foot on three pads).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum LimbPreset {
    /// The ragdoll leg of the paper's evaluation.
    #[default]
    Leg,
    /// The upper arm and the forearm with its hand, lying supine.
    Arm,
    /// Thigh, shank and foot, an effector under each.
    Leg3,
}

/// The arm's start pose, rad: the upper arm 0.15 rad above the bed, the
/// elbow flexed 0.3 rad (its forearm 0.45 rad from the horizontal), clear of
/// the bed at the shoulder's height above it.
pub const ARM_START_RAD: [f64; 2] = [0.15, 0.45];
/// The arm's default goal (its goal study's first), rad: shoulder 0.45 rad,
/// elbow flexed 0.4 rad.
pub const ARM_GOAL_RAD: [f64; 2] = [0.45, 0.85];
/// leg3's start pose, rad: the leg's (thigh 0.2, shank -0.1) and the foot
/// 0.75 rad from the shank (near full plantarflexion, the ankle's range
/// starting at 0.698 rad): with the foot steeper the foot's pad is outside
/// the controller's friction cone at the start and the task is refused.
pub const LEG3_START_RAD: [f64; 3] = [0.2, -0.1, 0.65];
/// leg3's default goal, rad: thigh 0.4, shank 0.1 (a lower lift than Goal
/// 1), the ankle as at the start (the foot 0.75 rad from the shank).
pub const LEG3_GOAL_RAD: [f64; 3] = [0.4, 0.1, 0.85];
/// The arm's stability margin with a preset that keeps one
/// (`limb_mpc::MpcParams::min_stability_nm_per_rad`; the leg's 3 N m/rad,
/// `RECOMMENDED_MIN_STABILITY_NM_PER_RAD`, stalls the light arm), N m/rad.
/// Chosen on the arm's tuning set (`examples/studies/arm_tuning.toml`,
/// none of the arm's reported trials) by the leg's rule: the largest margin
/// within one trial of the most successes; `cargo run --release --example
/// tune_controller` measures it (docs/controller_tuning.md, "The light
/// limbs' stability margins").
pub const ARM_MIN_STABILITY_NM_PER_RAD: f64 = 0.5;
/// leg3's stability margin with a preset that keeps one, N m/rad: as
/// [`ARM_MIN_STABILITY_NM_PER_RAD`], on leg3's tuning set
/// (`examples/studies/leg3_tuning.toml`, none of leg3's reported trials).
pub const LEG3_MIN_STABILITY_NM_PER_RAD: f64 = 1.0;
/// The text of `crates/limb-sim/limbs/leg3.toml`, compiled in.
const LEG3_TOML: &str = include_str!("../limbs/leg3.toml");

impl LimbPreset {
    /// Every preset, in the order reports show them.
    pub const ALL: [LimbPreset; 3] = [LimbPreset::Leg, LimbPreset::Arm, LimbPreset::Leg3];

    /// The name used everywhere (`leg`, `arm`, `leg3`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Leg => "leg",
            Self::Arm => "arm",
            Self::Leg3 => "leg3",
        }
    }

    /// The preset of a name.
    pub fn from_name(name: &str) -> Result<Self, SimError> {
        Self::ALL.into_iter().find(|p| p.name() == name).ok_or_else(|| {
            config_err("limb", format!("must be \"leg\", \"arm\" or \"leg3\" (or a limb file), got {name:?}"))
        })
    }

    /// The limb as the world holds it: the ragdoll's leg
    /// ([`RagdollConfig::description`] at the paper's contacts), the arm
    /// ([`LimbDescription::arm`]), or leg3's file.
    pub fn description(self) -> Result<LimbDescription, SimError> {
        match self {
            Self::Leg => Ok(RagdollConfig::default()
                .description(crate::trial::CONTACT_DISTANCES_M, limb_model::STANDARD_GRAVITY_MPS2)),
            Self::Arm => Ok(LimbDescription::arm()),
            Self::Leg3 => crate::parse::from_toml(LEG3_TOML),
        }
    }

    /// A trial of this limb with the controller preset `preset`, from its
    /// start pose to its default goal: for the leg the paper's trial
    /// ([`TrialConfig::for_preset`]: the ragdoll world, records as before),
    /// for the others [`TrialConfig::for_limb`] with the limb's own poses and,
    /// for the arm, the bed under it at the trunk's platform height (a flat
    /// bed; the leg's platform is 0.1 m lower, as in the paper's world).
    pub fn trial(self, preset: Preset) -> Result<TrialConfig, SimError> {
        match self {
            Self::Leg => Ok(TrialConfig::for_preset(preset)),
            Self::Arm => {
                let mut cfg =
                    TrialConfig::for_limb(&self.description()?, preset, &ARM_START_RAD, &ARM_GOAL_RAD)?;
                cfg.world.leg_platform_top_m = -cfg.world.base_height_m();
                if cfg.mpc.min_stability_nm_per_rad.is_some() {
                    cfg.mpc.min_stability_nm_per_rad = Some(ARM_MIN_STABILITY_NM_PER_RAD);
                }
                cfg.validate()?;
                Ok(cfg)
            }
            Self::Leg3 => {
                let mut cfg =
                    TrialConfig::for_limb(&self.description()?, preset, &LEG3_START_RAD, &LEG3_GOAL_RAD)?;
                if cfg.mpc.min_stability_nm_per_rad.is_some() {
                    cfg.mpc.min_stability_nm_per_rad = Some(LEG3_MIN_STABILITY_NM_PER_RAD);
                }
                Ok(cfg)
            }
        }
    }
}

impl TrialConfig {
    /// `overrides` (a TOML or JSON document as a value) on top of the
    /// trial of `limb` with the controller preset `preset`
    /// ([`LimbPreset::trial`]); [`TrialConfig::over_preset`] for the leg.
    pub fn over_limb_preset(
        limb: LimbPreset,
        preset: Preset,
        overrides: serde_json::Value,
    ) -> Result<Self, SimError> {
        limb.trial(preset)?.with_overrides(overrides)
    }
}

impl LimbPreset {
    /// The preset whose world holds `limb` (the description equal to its
    /// [`LimbPreset::description`]), if any.
    pub fn of_description(limb: &LimbDescription) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.description().is_ok_and(|d| d == *limb))
    }
}

impl TrialConfig {
    /// A trial of any limb with the controller preset `preset`: a preset's
    /// own ([`LimbPreset::trial`]) when `limb` is a preset's description,
    /// else [`TrialConfig::for_limb`] from [`default_start_rad`] to that pose
    /// lifted 0.3 rad at the base joint (every link turned with it, the lift
    /// kept inside the base joint's range).
    pub fn for_any_limb(limb: &LimbDescription, preset: Preset) -> Result<Self, SimError> {
        if let Some(p) = LimbPreset::of_description(limb) {
            return p.trial(preset);
        }
        limb.validate()?;
        let start = default_start_rad(limb);
        let [lo, hi] = limb.joints.first().map_or([0.0, 0.0], |j| j.range_rad);
        let lift = (start[0] + 0.3).clamp(lo, hi) - start[0];
        let goal: Vec<f64> = start.iter().map(|q| q + lift).collect();
        TrialConfig::for_limb(limb, preset, &start, &goal)
    }
}

/// A start pose for a limb without one: the base joint at 0.2 rad and every
/// other joint at 0 rad relative to its parent, each moved inside its range
/// by 0.05 rad where 0 is outside (absolute angles, rad). A heuristic for
/// limb files, not a clinical pose.
pub fn default_start_rad(limb: &LimbDescription) -> Vec<f64> {
    let mut q: Vec<f64> = Vec::with_capacity(limb.joints.len());
    for (j, joint) in limb.joints.iter().enumerate() {
        let [lo, hi] = joint.range_rad;
        let want: f64 = if j == 0 { 0.2 } else { 0.0 };
        let margin = (0.05_f64).min(0.25 * (hi - lo));
        let rel = want.clamp(lo + margin, hi - margin);
        q.push(if j == 0 { rel } else { q[j - 1] + rel });
    }
    q
}
