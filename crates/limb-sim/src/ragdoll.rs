//! [`RagdollConfig`]: the paper's ragdoll leg (thigh, shank, a foot on an
//! ankle) and the trunk it hangs from, with the authors' masses and de
//! Leva's centres of mass; the leg of the default world.

use serde::{Deserialize, Serialize};

/// The ragdoll leg and the trunk it hangs from. The shapes are tapered
/// convex polygons, not the model's rectangles; the centres of mass are
/// off mid-link (de Leva 1996) and the masses are those of the authors'
/// ragdoll, so the controller's model (`limb_model::LimbParams::leg`) is
/// wrong the way the paper's was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RagdollConfig {
    /// Hip to knee, m (Section IV-D, "≈ 0.43 m").
    pub thigh_length_m: f64,
    /// Knee to ankle, m ("≈ 0.41 m").
    pub shank_length_m: f64,
    /// Thigh mass, kg (the authors' ragdoll).
    pub thigh_mass_kg: f64,
    /// Shin mass, kg (default [`SHIN_MASS_KG`]: with the foot, the model's shank).
    pub shank_mass_kg: f64,
    /// Foot mass, kg.
    pub foot_mass_kg: f64,
    /// Thigh centre of mass from the hip, fraction of its length (default de Leva 1996, male).
    pub thigh_com_fraction: f64,
    /// Shank centre of mass from the knee, fraction of its length (default de Leva 1996, male).
    pub shank_com_fraction: f64,
    /// Thigh half-thickness at the hip and at the knee, m. At the thigh
    /// effector (0.2 m) this gives 0.063 m against the model's 0.0619 m.
    pub thigh_radius_m: [f64; 2],
    /// Shank half-thickness at the knee and at the ankle, m. At the shank
    /// effector (0.198 m) this gives 0.045 m against the model's 0.0476 m.
    pub shank_radius_m: [f64; 2],
    /// Damping of the hip, knee and ankle, N m s/rad (Section IV-D).
    pub joint_damping_nms_per_rad: f64,
    /// Hip limits on the thigh angle relative to the trunk, rad (anatomical).
    pub hip_limits_rad: [f64; 2],
    /// Knee limits on `q_s - q_t`, rad (anatomical: slight hyperextension allowed).
    pub knee_limits_rad: [f64; 2],
    /// Ankle limits on the foot relative to the shank, rad.
    pub ankle_limits_rad: [f64; 2],
    /// Trunk mass, kg (the body's upper half resting on the platform).
    pub trunk_mass_kg: f64,
    /// Passive elastic moments in the hip and knee (the model of
    /// `limb_model::PassiveModel`, applied by the world at every physics
    /// step on the angles relative to the trunk). Default none, as the
    /// paper's ragdoll (omitted from the file when none).
    #[serde(skip_serializing_if = "is_no_passive")]
    pub passive: limb_model::PassiveModel,
    /// Factor on those moments (a person stiffer or looser than the fit's
    /// mean). Default 1 (omitted from the file when 1).
    #[serde(skip_serializing_if = "is_one")]
    pub passive_scale: f64,
    /// Thigh and shank centres of mass across the link, m (positive toward
    /// the link's upper side, away from the pads). Default 0: on the axis,
    /// as the planar model has them (omitted from the file when 0).
    #[serde(skip_serializing_if = "is_zero_pair")]
    pub com_across_m: [f64; 2],
    /// The foot's centre of mass in its own frame `[along the foot from the
    /// ankle, across]`, m. Default `[0.06, 0.0]` (omitted from the file when
    /// so).
    #[serde(skip_serializing_if = "is_default_foot")]
    pub foot_com_m: [f64; 2],
}

/// The default foot's centre of mass, m (see [`RagdollConfig::foot_com_m`]).
pub const FOOT_COM_M: [f64; 2] = [0.06, 0.0];

/// The default ragdoll's shin mass, kg: the authors' ragdoll, whose shin and
/// foot ([`FOOT_MASS_KG`]) make the model's shank
/// ([`limb_model::params::LEG_SHANK_MASS_KG`], 4.95 kg).
pub const SHIN_MASS_KG: f64 = 3.76;
/// The default ragdoll's foot mass, kg (the authors' ragdoll).
pub const FOOT_MASS_KG: f64 = 1.19;

fn is_zero_pair(v: &[f64; 2]) -> bool {
    *v == [0.0, 0.0]
}

fn is_default_foot(v: &[f64; 2]) -> bool {
    *v == FOOT_COM_M
}

fn is_no_passive(p: &limb_model::PassiveModel) -> bool {
    *p == limb_model::PassiveModel::None
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

impl Default for RagdollConfig {
    /// The paper's leg (its lengths and thigh mass from
    /// `limb_model::params`), the authors' shin and foot, de Leva's (1996)
    /// male centres of mass, anatomical joint limits.
    fn default() -> Self {
        use limb_model::params::{LEG_SHANK_LENGTH_M, LEG_THIGH_LENGTH_M, LEG_THIGH_MASS_KG};
        let [thigh_com_fraction, shank_com_fraction] =
            limb_model::anthropometry::segment_table(limb_model::Sex::Male).com_fraction;
        Self {
            thigh_length_m: LEG_THIGH_LENGTH_M,
            shank_length_m: LEG_SHANK_LENGTH_M,
            thigh_mass_kg: LEG_THIGH_MASS_KG,
            shank_mass_kg: SHIN_MASS_KG,
            foot_mass_kg: FOOT_MASS_KG,
            thigh_com_fraction,
            shank_com_fraction,
            thigh_radius_m: [0.075, 0.05],
            shank_radius_m: [0.055, 0.035],
            joint_damping_nms_per_rad: 1.0,
            hip_limits_rad: [-0.5, 2.3],
            knee_limits_rad: [-2.4, 0.05],
            ankle_limits_rad: [-0.5, 0.5],
            trunk_mass_kg: 35.0,
            passive: limb_model::PassiveModel::None,
            passive_scale: 1.0,
            com_across_m: [0.0, 0.0],
            foot_com_m: FOOT_COM_M,
        }
    }
}

/// Height of the hip above the bed less the thigh's half-thickness at the
/// hip, m: the default ragdoll's (trunk half-thickness 0.1 m, thigh 0.075 m
/// at the hip). A drawn body keeps it, so that a thick thigh does not rest on
/// the edge of the trunk's platform (found on the tuning population, seed 1:
/// the heavy bodies' thighs carried part of the leg there, and the lift
/// unloaded it as an external moment).
pub const HIP_CLEARANCE_M: f64 = 0.025;

impl RagdollConfig {
    /// Height of the hip above the trunk's platform (the trunk's
    /// half-thickness), m: the thigh's half-thickness at the hip plus
    /// [`HIP_CLEARANCE_M`] (0.1 m for the default ragdoll).
    pub fn hip_height_m(&self) -> f64 {
        self.thigh_radius_m[0] + HIP_CLEARANCE_M
    }
}
