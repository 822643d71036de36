//! [`Chain`]: the simulated limb's bodies as [`crate::SimWorld`] builds
//! them, from either source of a limb: the ragdoll leg of
//! [`crate::RagdollConfig`] (thigh, shank and its foot on an ankle), or a
//! [`limb_model::LimbDescription`] (`WorldConfig::limb`: any number of links,
//! its distal load as a mass on a free joint at the last link's end).

use limb_model::{EffectorDescription, LimbDescription};

use crate::ragdoll::{HIP_CLEARANCE_M, RagdollConfig};

/// One link of the simulated chain.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LinkSpec {
    /// Proximal to distal joint, m.
    pub length_m: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass `[along, across]` in the link's frame, m.
    pub com_m: [f64; 2],
    /// Underside half-thickness at the proximal and distal joints, m.
    pub radius_m: [f64; 2],
    /// Limits of the link's joint, rad: link 0 relative to the trunk, link
    /// `i` relative to link `i - 1`.
    pub limits_rad: [f64; 2],
    /// Damping of the link's joint, N m s/rad.
    pub damping_nms_per_rad: f64,
}

/// The segment hanging from the last link's distal end (the foot).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DistalSpec {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in its own frame, m.
    pub com_m: [f64; 2],
    /// Moment of inertia about the centre of mass, kg m^2.
    pub inertia_kgm2: f64,
    /// Its collision outline in its own frame, m; `None`: no collider.
    pub outline_m: Option<Vec<[f64; 2]>>,
    /// Its frame's angle from the last link's at rest, rad (the supine
    /// foot's quarter turn).
    pub rest_rad: f64,
    /// Limits of its joint relative to the rest angle, rad; `None`: free.
    pub limits_rad: Option<[f64; 2]>,
    /// Damping of its joint, N m s/rad (the ragdoll's joint damping).
    pub damping_nms_per_rad: f64,
}

/// The simulated chain: the base's height above the trunk's platform, the
/// links from the base out, the distal segment, and the link each effector
/// holds.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Chain {
    /// Height of the base joint above the trunk's platform (the trunk's
    /// half-thickness), m.
    pub base_height_m: f64,
    /// The links.
    pub links: Vec<LinkSpec>,
    /// The distal segment.
    pub distal: Option<DistalSpec>,
    /// The link each effector holds, in the order of the stacked vectors.
    pub pad_links: Vec<usize>,
    /// Each effector's own face and impedance law, where it has one (the
    /// world's and the trial's otherwise).
    pub pads: Vec<EffectorDescription>,
    /// The joints' passive moments and the factor on them.
    pub passive: (limb_model::PassiveModel, f64),
}

/// The default foot's outline in its frame (toes up), m.
const FOOT_OUTLINE_M: [[f64; 2]; 4] = [[-0.03, -0.04], [0.2, -0.03], [0.2, 0.03], [-0.03, 0.05]];
/// The default foot's moment of inertia about its centre of mass, kg m^2.
const FOOT_INERTIA_KGM2: f64 = 0.006;
/// Radius of gyration of a description's distal load about its joint, m:
/// its centre of mass is on the joint (the model's point load), so this only
/// keeps the free body's inertia positive.
const DISTAL_GYRATION_M: f64 = 0.05;

impl Chain {
    /// The ragdoll's leg: thigh and shank on the hip and knee, the foot
    /// toes up on the ankle, an effector under each link.
    fn of_ragdoll(r: &RagdollConfig) -> Self {
        let link = |length_m: f64, mass_kg, fraction: f64, across, radius_m, limits_rad| LinkSpec {
            length_m,
            mass_kg,
            com_m: [fraction * length_m, across],
            radius_m,
            limits_rad,
            damping_nms_per_rad: r.joint_damping_nms_per_rad,
        };
        Self {
            base_height_m: r.hip_height_m(),
            links: vec![
                link(
                    r.thigh_length_m,
                    r.thigh_mass_kg,
                    r.thigh_com_fraction,
                    r.com_across_m[0],
                    r.thigh_radius_m,
                    r.hip_limits_rad,
                ),
                link(
                    r.shank_length_m,
                    r.shank_mass_kg,
                    r.shank_com_fraction,
                    r.com_across_m[1],
                    r.shank_radius_m,
                    r.knee_limits_rad,
                ),
            ],
            distal: Some(DistalSpec {
                mass_kg: r.foot_mass_kg,
                com_m: r.foot_com_m,
                inertia_kgm2: FOOT_INERTIA_KGM2,
                outline_m: Some(FOOT_OUTLINE_M.to_vec()),
                rest_rad: std::f64::consts::FRAC_PI_2,
                limits_rad: Some(r.ankle_limits_rad),
                damping_nms_per_rad: r.joint_damping_nms_per_rad,
            }),
            pad_links: vec![0, 1],
            pads: vec![EffectorDescription::default(); 2],
            passive: (r.passive, r.passive_scale),
        }
    }

    /// A description's limb: its links (centres of mass along and across),
    /// its joints' ranges as the joints' limits and their damping (the
    /// ragdoll's where it gives none), its distal load as a mass on a free
    /// joint at the last link's end, an effector at each contact (its own
    /// face and impedance law where it has one), its base height.
    fn of_description(limb: &LimbDescription, ragdoll: &RagdollConfig) -> Self {
        let base = limb.links.first().map_or(0.0, |l| l.radius_m[0]) + HIP_CLEARANCE_M;
        Self {
            base_height_m: limb.base_height_m.unwrap_or(base),
            links: limb
                .links
                .iter()
                .zip(&limb.joints)
                .map(|(l, j)| LinkSpec {
                    length_m: l.length_m,
                    mass_kg: l.mass_kg,
                    com_m: [l.com_m, l.com_across_m],
                    radius_m: l.radius_m,
                    limits_rad: j.range_rad,
                    damping_nms_per_rad: j.damping_nms_per_rad.unwrap_or(ragdoll.joint_damping_nms_per_rad),
                })
                .collect(),
            distal: limb.distal_load.as_ref().filter(|d| d.mass_kg > 0.0).map(|d| DistalSpec {
                mass_kg: d.mass_kg,
                com_m: [0.0, 0.0],
                inertia_kgm2: d.mass_kg * DISTAL_GYRATION_M * DISTAL_GYRATION_M,
                outline_m: None,
                rest_rad: 0.0,
                limits_rad: None,
                damping_nms_per_rad: ragdoll.joint_damping_nms_per_rad,
            }),
            pad_links: limb.contacts.iter().map(|c| c.link).collect(),
            pads: (0..limb.contacts.len())
                .map(|i| limb.effectors.get(i).copied().unwrap_or_default())
                .collect(),
            passive: (limb.passive, limb.passive_scale),
        }
    }

    /// The chain of a world configuration's limb: `limb` if it has one,
    /// else the ragdoll's leg (the ragdoll's joint damping for a joint of
    /// `limb` that gives none).
    pub fn of(ragdoll: &RagdollConfig, limb: Option<&LimbDescription>) -> Self {
        match limb {
            Some(limb) => Self::of_description(limb, ragdoll),
            None => Self::of_ragdoll(ragdoll),
        }
    }

    /// Number of links `m`.
    pub fn num_links(&self) -> usize {
        self.links.len()
    }

    /// Number of effectors `n`.
    pub fn num_effectors(&self) -> usize {
        self.pad_links.len()
    }
}
