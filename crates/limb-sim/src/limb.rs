//! The simulated leg and a limb description (issue 17): the ragdoll as a
//! [`LimbDescription`] (what the true-body model is derived from) and a
//! world built from a description. The world holds a two-link limb with a
//! hanging distal segment (the leg with its foot) for now; other limbs are
//! a configuration error naming what is missing.

use limb_model::{Contact, DistalLoad, JointDescription, LimbDescription, LinkDescription};

use crate::config::{RagdollConfig, WorldConfig};
use crate::error::{SimError, config_err};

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
                JointDescription { name: "hip".into(), range_rad: self.hip_limits_rad },
                JointDescription { name: "knee".into(), range_rad: self.knee_limits_rad },
            ],
            contacts: vec![
                Contact { link: 0, distance_m: contact_distances_m[0] },
                Contact { link: 1, distance_m: contact_distances_m[1] },
            ],
            distal_load: Some(DistalLoad { name: "foot".into(), mass_kg: self.foot_mass_kg }),
            gravity_mps2,
            passive: self.passive,
            passive_scale: self.passive_scale,
        }
    }
}

impl WorldConfig {
    /// The default world with its ragdoll made from `limb`, and the pads'
    /// distances along the links: the inverse of
    /// [`RagdollConfig::description`]. The world holds a leg: two links,
    /// one contact on each in order, a distal load (the foot; its offset and
    /// the ankle are the default ragdoll's). Anything else is a
    /// [`SimError::Config`] naming the field.
    pub fn from_limb(limb: &LimbDescription) -> Result<(WorldConfig, [f64; 2]), SimError> {
        limb.validate()?;
        let [thigh, shank] = limb.links.as_slice() else {
            return Err(config_err(
                "links",
                format!(
                    "the simulator's world holds a two-link leg (issue 17), got {} links",
                    limb.links.len()
                ),
            ));
        };
        let [c0, c1] = limb.contacts.as_slice() else {
            return Err(config_err(
                "contacts",
                format!("the simulator's world has two effectors, got {} contacts", limb.contacts.len()),
            ));
        };
        if (c0.link, c1.link) != (0, 1) {
            return Err(config_err("contacts", "the world's effectors sit one under each link, in order"));
        }
        let Some(foot) = &limb.distal_load else {
            return Err(config_err("distal_load", "the world's leg has a foot hanging from its last link"));
        };
        let mut cfg = WorldConfig { gravity_mps2: limb.gravity_mps2, ..WorldConfig::default() };
        let r = &mut cfg.ragdoll;
        r.thigh_length_m = thigh.length_m;
        r.shank_length_m = shank.length_m;
        r.thigh_mass_kg = thigh.mass_kg;
        r.shank_mass_kg = shank.mass_kg;
        r.foot_mass_kg = foot.mass_kg;
        r.thigh_com_fraction = thigh.com_m / thigh.length_m;
        r.shank_com_fraction = shank.com_m / shank.length_m;
        r.com_across_m = [thigh.com_across_m, shank.com_across_m];
        r.thigh_radius_m = thigh.radius_m;
        r.shank_radius_m = shank.radius_m;
        r.hip_limits_rad = limb.joints[0].range_rad;
        r.knee_limits_rad = limb.joints[1].range_rad;
        r.passive = limb.passive;
        r.passive_scale = limb.passive_scale;
        let distances = [c0.distance_m, c1.distance_m];
        cfg.validate()?;
        cfg.check_contact_distances(distances)?;
        Ok((cfg, distances))
    }
}
