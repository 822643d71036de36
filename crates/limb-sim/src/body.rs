//! Bodies the controller has never seen: a
//! [`BodyDistribution`] draws a ragdoll from de Leva's (1996) tables for a
//! body mass, height and sex, with individual variation, seeded and
//! reproducible. Each draw is a [`Body`]: the world to simulate (a
//! [`WorldConfig`], saved and loaded as TOML or JSON), where the pads sit,
//! and what a caregiver would know of the person (mass, height, sex), from
//! which the controller's model is made (`LimbParams::leg_from_body`), never
//! from the true ragdoll.

use limb_model::Sex;
use limb_model::anthropometry::segment_table;
use serde::{Deserialize, Serialize};

use crate::config::WorldConfig;
use crate::error::{SimError, config_err};
use crate::ragdoll::RagdollConfig;

/// A closed range `[low, high]`.
pub type Range = [f64; 2];

/// Where bodies are drawn from. Defaults: adult ranges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyDistribution {
    /// Body mass, kg (uniform).
    pub body_mass_kg: Range,
    /// Stature, m (uniform).
    pub height_m: Range,
    /// Probability of drawing de Leva's female table.
    pub female_fraction: f64,
    /// Relative variation of each segment's mass (uniform in `[-v, v]`).
    pub segment_mass_variation: f64,
    /// Variation of each centre of mass along its segment, m (uniform).
    pub com_variation_m: f64,
    /// Relative variation of the links' half-thickness (uniform).
    pub radius_variation: f64,
    /// Joint damping, N m s/rad (uniform).
    pub joint_damping_nms_per_rad: Range,
    /// Pad friction coefficient (uniform).
    pub friction: Range,
    /// Each pad's placement along its link from the nominal trial's, m
    /// (uniform in `[-v, v]`).
    pub pad_placement_m: f64,
    /// Height of the platform's top, m (uniform).
    pub platform_top_m: Range,
    /// The passive joint moments in the ragdoll's hip and knee (default
    /// Riener & Edrich 1999).
    pub passive: limb_model::PassiveModel,
    /// Factor on them (uniform). Default `[0.5, 1.5]`: an assumption (the
    /// fit is a mean over its subjects and no spread is used here from the
    /// paper), not chosen on any outcome.
    pub passive_scale: Range,
    /// Each link's centre of mass across it, m (uniform in `[-v, v]`;
    /// a caregiver's +/-2 cm). The planar model has none: a drawn body's true
    /// model (`limb_sim::true_limb`) leaves it out.
    pub com_across_m: f64,
    /// Variation of the foot's centre of mass in each of its two directions
    /// about [`crate::ragdoll::FOOT_COM_M`], m (uniform in `[-v, v]`).
    pub foot_com_variation_m: f64,
}

impl Default for BodyDistribution {
    fn default() -> Self {
        Self {
            body_mass_kg: [45.0, 130.0],
            height_m: [1.45, 1.95],
            female_fraction: 0.5,
            segment_mass_variation: 0.10,
            com_variation_m: 0.02,
            radius_variation: 0.10,
            joint_damping_nms_per_rad: [0.5, 3.0],
            friction: [0.3, 0.8],
            pad_placement_m: 0.03,
            platform_top_m: [-0.22, -0.18],
            passive: limb_model::PassiveModel::RienerEdrich1999,
            passive_scale: [0.5, 1.5],
            com_across_m: 0.02,
            foot_com_variation_m: 0.02,
        }
    }
}

/// One drawn body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// The seed and index it was drawn with.
    pub seed: u64,
    /// Its index in the population.
    pub index: u64,
    /// What a caregiver knows: body mass, kg.
    pub body_mass_kg: f64,
    /// What a caregiver knows: stature, m.
    pub height_m: f64,
    /// What a caregiver knows: sex.
    pub sex: Sex,
    /// Where the pads sit along thigh and shank, m (the trial's
    /// `contact_distances_m`).
    pub contact_distances_m: [f64; 2],
    /// The world: this body's ragdoll, pads and platform.
    pub world: WorldConfig,
}

/// Who a drawn body truly is: what a report plots outcomes against.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Person {
    /// Its index in the population.
    pub index: u64,
    /// True body mass, kg.
    pub body_mass_kg: f64,
    /// True stature, m.
    pub height_m: f64,
    /// Sex (the table drawn from).
    pub sex: Sex,
}

use crate::rng::{SimRng as Rng, Stream};

impl BodyDistribution {
    /// Check every field.
    pub fn validate(&self) -> Result<(), SimError> {
        for (field, [lo, hi]) in [
            ("body_mass_kg", self.body_mass_kg),
            ("height_m", self.height_m),
            ("joint_damping_nms_per_rad", self.joint_damping_nms_per_rad),
            ("friction", self.friction),
            ("platform_top_m", self.platform_top_m),
            ("passive_scale", self.passive_scale),
        ] {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(config_err(field, format!("needs finite low <= high, got [{lo}, {hi}]")));
            }
        }
        if self.passive_scale[0] < 0.0 {
            return Err(config_err("passive_scale", "must not be negative"));
        }
        let [m_lo, m_hi] = limb_model::anthropometry::BODY_MASS_RANGE_KG;
        let [h_lo, h_hi] = limb_model::anthropometry::HEIGHT_RANGE_M;
        if self.body_mass_kg[0] < m_lo || self.body_mass_kg[1] > m_hi {
            return Err(config_err("body_mass_kg", format!("must lie within [{m_lo}, {m_hi}]")));
        }
        if self.height_m[0] < h_lo || self.height_m[1] > h_hi {
            return Err(config_err("height_m", format!("must lie within [{h_lo}, {h_hi}]")));
        }
        for (field, v, max) in [
            ("female_fraction", self.female_fraction, 1.0),
            ("segment_mass_variation", self.segment_mass_variation, 0.5),
            ("com_variation_m", self.com_variation_m, 0.1),
            ("radius_variation", self.radius_variation, 0.5),
            ("pad_placement_m", self.pad_placement_m, 0.1),
            ("com_across_m", self.com_across_m, 0.05),
            ("foot_com_variation_m", self.foot_com_variation_m, 0.05),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(config_err(field, format!("must lie in [0, {max}], got {v}")));
            }
        }
        Ok(())
    }

    /// Body `index` of the population drawn with `seed`: the same seed and
    /// index give the same body on any machine. The world is validated, and
    /// the pads fit on their links.
    pub fn draw(&self, seed: u64, index: u64) -> Result<Body, SimError> {
        self.validate()?;
        let mut rng = Rng::new(seed, Stream::Body(index));
        let body_mass_kg = rng.uniform(self.body_mass_kg);
        let height_m = rng.uniform(self.height_m);
        let sex = if rng.unit() < self.female_fraction { Sex::Female } else { Sex::Male };
        let t = segment_table(sex);
        let scale = height_m / t.stature_m;
        let [lt, ls] = t.length_m.map(|l| l * scale);
        let mut vary = |m: f64| m * (1.0 + rng.spread(self.segment_mass_variation));
        let [mt, ms, mf] = t.mass_fraction.map(|f| vary(f * body_mass_kg));
        let nominal = RagdollConfig::default();
        let com = |rng: &mut Rng, f: f64, l: f64| {
            ((f * l + rng.spread(self.com_variation_m)) / l).clamp(0.05, 0.95)
        };
        let thigh_com_fraction = com(&mut rng, t.com_fraction[0], lt);
        let shank_com_fraction = com(&mut rng, t.com_fraction[1], ls);
        // Half-thickness: the default ragdoll's, for a cylinder of the same
        // density with this mass per length, then varied.
        let thick = |rng: &mut Rng, r: [f64; 2], m: f64, l: f64, m0: f64, l0: f64| {
            let k = ((m / l) / (m0 / l0)).sqrt() * (1.0 + rng.spread(self.radius_variation));
            r.map(|x| x * k)
        };
        let thigh_radius_m =
            thick(&mut rng, nominal.thigh_radius_m, mt, lt, nominal.thigh_mass_kg, nominal.thigh_length_m);
        let shank_radius_m =
            thick(&mut rng, nominal.shank_radius_m, ms, ls, nominal.shank_mass_kg, nominal.shank_length_m);
        let ragdoll = RagdollConfig {
            thigh_length_m: lt,
            shank_length_m: ls,
            thigh_mass_kg: mt,
            shank_mass_kg: ms,
            foot_mass_kg: mf,
            thigh_com_fraction,
            shank_com_fraction,
            thigh_radius_m,
            shank_radius_m,
            joint_damping_nms_per_rad: rng.uniform(self.joint_damping_nms_per_rad),
            ..nominal
        };
        let mut world = WorldConfig { ragdoll, ..WorldConfig::default() };
        world.effector.friction = rng.uniform(self.friction);
        world.leg_platform_top_m = rng.uniform(self.platform_top_m);
        // The nominal trial's pads (0.2 m, 0.198 m), moved with the leg's
        // size and then by the placement variation, kept on the links.
        let nominal_d = crate::TrialConfig::default().contact_distances_m;
        let half = 0.5 * world.effector.face_width_m;
        let place = |rng: &mut Rng, d: f64, l: f64, l0: f64| {
            (d * l / l0 + rng.spread(self.pad_placement_m)).clamp(half + 1e-3, l - half - 1e-3)
        };
        let contact_distances_m = [
            place(&mut rng, nominal_d[0], lt, nominal.thigh_length_m),
            place(&mut rng, nominal_d[1], ls, nominal.shank_length_m),
        ];
        // Drawn last, so that the draws before it are those of a population
        // without passive moments.
        world.ragdoll.passive = self.passive;
        world.ragdoll.passive_scale = rng.uniform(self.passive_scale);
        // Drawn after those, for the same reason.
        world.ragdoll.com_across_m = [rng.spread(self.com_across_m), rng.spread(self.com_across_m)];
        let foot = crate::ragdoll::FOOT_COM_M;
        world.ragdoll.foot_com_m = [
            foot[0] + rng.spread(self.foot_com_variation_m),
            foot[1] + rng.spread(self.foot_com_variation_m),
        ];
        world.validate()?;
        world.check_contact_distances(&contact_distances_m)?;
        Ok(Body { seed, index, body_mass_kg, height_m, sex, contact_distances_m, world })
    }
}

impl Body {
    /// Who this body is (index, true mass, height, sex).
    pub fn person(&self) -> Person {
        Person { index: self.index, body_mass_kg: self.body_mass_kg, height_m: self.height_m, sex: self.sex }
    }

    /// Read a saved body (TOML).
    pub fn from_toml(text: &str) -> Result<Self, SimError> {
        crate::parse::from_toml(text)
    }

    /// As TOML, to save.
    pub fn to_toml(&self) -> Result<String, SimError> {
        toml::to_string(self).map_err(crate::error::encode_err("a body"))
    }

    /// A trial of this body: its world and pads, the controller's model from
    /// what a caregiver knows (mass, height and sex, `LimbParams::leg_from_body`).
    pub fn trial(&self, base: &crate::TrialConfig) -> crate::TrialConfig {
        crate::TrialConfig {
            world: self.world.clone(),
            contact_distances_m: self.contact_distances_m.to_vec(),
            model: Some(crate::trial::config::ModelSource::Body {
                body_mass_kg: self.body_mass_kg,
                height_m: self.height_m,
                sex: self.sex,
                passive: limb_model::PassiveModel::None,
            }),
            ..base.clone()
        }
    }
}
