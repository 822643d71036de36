//! One description of a planar limb: its links, joints, the load
//! hanging from its distal end and its contacts, from which the model's
//! [`LimbParams`] and [`ContactSet`] (and, in the crates above, the
//! controller's joint-limit rows and the simulator's world) are derived, so
//! that they cannot disagree. Readable from TOML or JSON (unknown keys are
//! errors):
//!
//! ```
//! use limb_model::LimbDescription;
//!
//! let toml_text = r#"
//! name = "two-link arm"
//!
//! [[links]]
//! name = "upper arm"
//! length_m = 0.30
//! mass_kg = 2.0
//! com_m = 0.13
//! radius_m = [0.05, 0.04]
//!
//! [[links]]
//! name = "forearm"
//! length_m = 0.27
//! mass_kg = 1.6
//! com_m = 0.12
//! radius_m = [0.04, 0.03]
//!
//! [[joints]]
//! name = "shoulder"
//! range_rad = [0.0, 3.14]
//!
//! [[joints]]
//! name = "elbow"
//! range_rad = [0.01, 2.6]
//!
//! [[contacts]]
//! link = 0
//! distance_m = 0.18
//!
//! [[contacts]]
//! link = 1
//! distance_m = 0.13
//! "#;
//! let limb: LimbDescription = toml::from_str(toml_text).unwrap();
//! let model = limb.model().unwrap();
//! assert_eq!((model.num_links(), model.num_contacts()), (2, 2));
//! ```

use serde::{Deserialize, Serialize};

mod presets;

pub use presets::{
    ARM_ELBOW_RANGE_RAD, ARM_MIN_NORMAL_FORCE_N, ARM_SHOULDER_RANGE_RAD, LEG_HIP_RANGE_RAD,
    LEG_KNEE_RANGE_RAD,
};

use crate::STANDARD_GRAVITY_MPS2;
use crate::check;
use crate::contact::{Contact, ContactSet};
use crate::error::ModelError;
use crate::model::LimbModel;
use crate::params::{LimbParams, LinkParams};
use crate::passive::PassiveModel;

/// One rigid link of the chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkDescription {
    /// A name for reports (`"thigh"`).
    pub name: String,
    /// Proximal to distal joint, m.
    pub length_m: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass along the link from its proximal joint, m.
    pub com_m: f64,
    /// Centre of mass across the link, m (positive away from the pads).
    /// Default 0. The planar model has its centres of mass on the axis and
    /// ignores this; a simulated body uses it.
    #[serde(default)]
    pub com_across_m: f64,
    /// Half-thickness of the link's underside at its proximal and distal
    /// joints, m (a tapered outline; equal for a cylinder). A contact rests
    /// at the radius where it sits.
    pub radius_m: [f64; 2],
}

/// The joint at the proximal end of a link: joint 0 holds the base link to
/// the body, joint `i` link `i` to link `i - 1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointDescription {
    /// A name for reports (`"hip"`, `"knee"`).
    pub name: String,
    /// Range of the joint's angle, rad: for joint 0 the base link's absolute
    /// angle, for joint `i` the relative angle `q_i - q_{i-1}`.
    pub range_rad: [f64; 2],
    /// Viscous damping of the joint, N m s/rad (a simulated body's; the
    /// quasistatic model has none). Default none: the simulator's
    /// (`RagdollConfig::joint_damping_nms_per_rad`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_nms_per_rad: Option<f64>,
}

/// The robot's end effector at one contact (a simulated pad): its face and
/// its impedance law. Every field defaults to the simulator's or the
/// trial's; the model has none of them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectorDescription {
    /// Width of the pad's face along the link, m. Default: the world's
    /// (`EffectorConfig::face_width_m`, 0.15 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub face_width_m: Option<f64>,
    /// Stiffness of the pad's impedance law, `K_i = k I` (Eq. 3), N/m.
    /// Default: the trial's (`TrialConfig::stiffness_n_per_m`). The
    /// controller's model takes the same.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_n_per_m: Option<f64>,
    /// Damping of the impedance law, `D_i = d I`, N s/m. Default: the
    /// trial's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ns_per_m: Option<f64>,
}

/// A mass hanging from the distal end of the last link on a free joint (the
/// foot from the ankle, the hand from the wrist). The quasistatic model
/// takes it at that end: it loads the last link there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistalLoad {
    /// A name for reports (`"foot"`).
    pub name: String,
    /// Mass, kg.
    pub mass_kg: f64,
}

/// A planar limb: the chain, its joints, its contacts and its physics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimbDescription {
    /// A name for reports (`"leg"`).
    pub name: String,
    /// Links from the base outwards (`m = links.len()`).
    pub links: Vec<LinkDescription>,
    /// One joint per link, in the same order.
    pub joints: Vec<JointDescription>,
    /// The contacts, one end effector each, in the order of the stacked
    /// vectors `x`, `f`, `x_eq`.
    pub contacts: Vec<Contact>,
    /// The end effectors at the contacts: none (every pad the simulator's
    /// and the trial's) or one per contact, in the same order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub effectors: Vec<EffectorDescription>,
    /// Height of the base joint (the hip, the shoulder) above the surface
    /// the body's trunk lies on, m. Default none: the base link's
    /// half-thickness at the joint plus the simulator's clearance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_height_m: Option<f64>,
    /// Height of the surface under the limb (a bed, a platform) relative to
    /// the base joint, m (negative: below it). Default none: the
    /// simulator's (`WorldConfig::leg_platform_top_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_top_m: Option<f64>,
    /// The smallest compressive normal force a pad is held with, N: the
    /// controller's `f_break` (Eq. 13) and the force below which a
    /// supervisor counts the contact as failing
    /// (`SafetyParams::contact_min_normal_n`), which a trial of this limb
    /// takes from here. Default none: the paper's 5 N, for a leg's thigh and
    /// shank. A light segment's pad (a forearm, a foot) may carry little
    /// more than 5 N where the limb rests, and a lift held at 5 N on it is
    /// stopped for a contact it still has.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_normal_force_n: Option<f64>,
    /// A mass hanging from the last link's distal end. Default none.
    #[serde(default)]
    pub distal_load: Option<DistalLoad>,
    /// Gravitational acceleration along `-y`, m/s^2. Default 9.81.
    #[serde(default = "default_gravity")]
    pub gravity_mps2: f64,
    /// Passive joint moments `h(q)`. Default none (the paper's).
    #[serde(default)]
    pub passive: PassiveModel,
    /// Factor on the passive moments. Default 1.
    #[serde(default = "default_one")]
    pub passive_scale: f64,
}

fn default_gravity() -> f64 {
    STANDARD_GRAVITY_MPS2
}

fn default_one() -> f64 {
    1.0
}

fn invalid(field: String, reason: String) -> ModelError {
    ModelError::InvalidParameter { field, reason }
}

impl LimbDescription {
    /// Number of links `m`.
    pub fn num_links(&self) -> usize {
        self.links.len()
    }

    /// Check every field; the error names the first bad one
    /// (`links[1].mass_kg`).
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.links.is_empty() {
            return Err(invalid("links".into(), "must hold at least one link".into()));
        }
        if self.joints.len() != self.links.len() {
            return Err(invalid(
                "joints".into(),
                format!("must hold one joint per link ({}), got {}", self.links.len(), self.joints.len()),
            ));
        }
        for (i, l) in self.links.iter().enumerate() {
            check::positive(format!("links[{i}].length_m"), l.length_m)?;
            check::positive(format!("links[{i}].mass_kg"), l.mass_kg)?;
            if !(l.com_m.is_finite() && (0.0..=l.length_m).contains(&l.com_m)) {
                return Err(invalid(
                    format!("links[{i}].com_m"),
                    format!("must lie on the link, in [0, {}], got {}", l.length_m, l.com_m),
                ));
            }
            if !l.com_across_m.is_finite() {
                return Err(invalid(format!("links[{i}].com_across_m"), "must be finite".into()));
            }
            for (k, &r) in l.radius_m.iter().enumerate() {
                check::positive(format!("links[{i}].radius_m[{k}]"), r)?;
            }
        }
        for (i, j) in self.joints.iter().enumerate() {
            let [lo, hi] = j.range_rad;
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(invalid(
                    format!("joints[{i}].range_rad"),
                    format!("must be finite with min < max, got [{lo}, {hi}]"),
                ));
            }
            if let Some(d) = j.damping_nms_per_rad {
                check::non_negative(format!("joints[{i}].damping_nms_per_rad"), d)?;
            }
        }
        if !(self.effectors.is_empty() || self.effectors.len() == self.contacts.len()) {
            return Err(invalid(
                "effectors".into(),
                format!(
                    "must be empty or hold one effector per contact ({}), got {}",
                    self.contacts.len(),
                    self.effectors.len()
                ),
            ));
        }
        for (i, e) in self.effectors.iter().enumerate() {
            if let Some(v) = e.face_width_m {
                check::positive(format!("effectors[{i}].face_width_m"), v)?;
            }
            if let Some(v) = e.stiffness_n_per_m {
                check::positive(format!("effectors[{i}].stiffness_n_per_m"), v)?;
            }
            if let Some(v) = e.damping_ns_per_m {
                check::non_negative(format!("effectors[{i}].damping_ns_per_m"), v)?;
            }
        }
        for (what, v) in [("base_height_m", self.base_height_m), ("platform_top_m", self.platform_top_m)] {
            if let Some(v) = v
                && !(v.is_finite() && (what != "base_height_m" || v > 0.0))
            {
                return Err(invalid(what.into(), format!("must be finite (a height: positive), got {v}")));
            }
        }
        if let Some(f) = self.min_normal_force_n {
            check::positive("min_normal_force_n", f)?;
        }
        if let Some(load) = &self.distal_load {
            check::non_negative("distal_load.mass_kg", load.mass_kg)?;
        }
        let params = self.params_unchecked();
        params.validate()?;
        self.contact_set().validate(&params)
    }

    /// The model's parameters (Section III): each link's length, mass and
    /// centre of mass along it, the distal load folded into the last link at
    /// its end, each link's surface radius where its first contact sits (the
    /// outline's mean for a link without one).
    pub fn params(&self) -> Result<LimbParams, ModelError> {
        self.validate()?;
        Ok(self.params_unchecked())
    }

    fn params_unchecked(&self) -> LimbParams {
        let last = self.links.len().saturating_sub(1);
        let links = self
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let radius = match self.contacts.iter().find(|c| c.link == i) {
                    Some(c) => taper(l.radius_m, c.distance_m, l.length_m),
                    None => 0.5 * (l.radius_m[0] + l.radius_m[1]),
                };
                let load = self.distal_load.as_ref().filter(|_| i == last).map_or(0.0, |d| d.mass_kg);
                let mass = l.mass_kg + load;
                LinkParams {
                    length_m: l.length_m,
                    mass_kg: mass,
                    com_m: if load == 0.0 {
                        l.com_m
                    } else {
                        (l.mass_kg * l.com_m + load * l.length_m) / mass
                    },
                    radius_m: radius,
                }
            })
            .collect();
        LimbParams {
            links,
            gravity_mps2: self.gravity_mps2,
            passive: self.passive,
            passive_scale: self.passive_scale,
        }
    }

    /// The contacts.
    pub fn contact_set(&self) -> ContactSet {
        ContactSet { contacts: self.contacts.clone() }
    }

    /// The model of the limb.
    pub fn model(&self) -> Result<LimbModel, ModelError> {
        LimbModel::new(self.params()?, self.contact_set())
    }
}

/// The radius of an outline tapering linearly from `r[0]` at the proximal
/// joint to `r[1]` at the distal one, `d` along a link of `length`.
pub fn taper(r: [f64; 2], d: f64, length: f64) -> f64 {
    r[0] + (r[1] - r[0]) * (d / length).clamp(0.0, 1.0)
}
