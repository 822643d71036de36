//! Configuration of the simulated world, with the paper's values.

use serde::{Deserialize, Serialize};

use crate::chain::Chain;
use crate::error::{SimError, config_err};
use crate::ragdoll::RagdollConfig;
use limb_model::check;

/// Which Rapier joints hold the ragdoll together. Impulse joints are the
/// default: they drift by micrometres and run twice as fast as multibody
/// joints, which cannot drift (measured: docs/world.md, "Joints").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Reduced-coordinate multibody joints (no drift by construction).
    Multibody,
    /// Impulse-based joints (constraints solved with the contacts).
    #[default]
    Impulse,
}

/// How an effector turns (Section IV-C).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EffectorRotation {
    /// Free to turn, against the rotational damper (Eq. 24).
    #[default]
    Passive,
    /// Actively rotated: each physics step the effector's angular velocity
    /// is set to `rate_per_s` times the angle between its face and the
    /// link's underside at the contact (a velocity servo; the damper is off).
    Servo {
        /// Servo gain, 1/s (the inverse of its time constant).
        rate_per_s: f64,
    },
}

/// Servo gain of [`EffectorRotation::Servo`] that the studies use, 1/s: a
/// 33 ms time constant, ten times faster than the 3 Hz controller (chosen
/// so, not tuned on outcomes).
pub const EFFECTOR_SERVO_RATE_PER_S: f64 = 30.0;

/// The shortest physics step a world accepts, s (100 kHz). A trial runs at
/// most [`crate::trial::config::MAX_TIMEOUT_S`] of simulated time, so this bounds it to
/// 3.6e8 physics steps: a step short enough to be taken for zero would
/// otherwise run for days before its time-out.
pub const MIN_DT_S: f64 = 1e-5;

/// The robot's end effectors (Section IV-C).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EffectorConfig {
    /// Mass of each effector box, kg.
    pub mass_kg: f64,
    /// Width of the contact face, m.
    pub face_width_m: f64,
    /// Height of the box, m (its other dimension, 0.104 m).
    pub height_m: f64,
    /// Translational stiffness `K = k I`, N/m.
    pub stiffness_n_per_m: f64,
    /// Translational damping `D = d I`, N s/m.
    pub damping_ns_per_m: f64,
    /// Rotational damping `tau = -d theta_dot`, N m s/rad (with
    /// [`EffectorRotation::Passive`]).
    pub rotational_damping_nms_per_rad: f64,
    /// How the effector turns: passively against the damper, or servoed to
    /// keep its face on the link as the paper's effectors "rotate to
    /// maintain contact" (Section IV-C).
    pub rotation: EffectorRotation,
    /// Effector-leg friction coefficient (Section IV-C: 0.5).
    pub friction: f64,
}

impl Default for EffectorConfig {
    fn default() -> Self {
        Self {
            mass_kg: 1.0,
            face_width_m: 0.15,
            height_m: 0.104,
            stiffness_n_per_m: 1000.0,
            damping_ns_per_m: 600.0,
            rotational_damping_nms_per_rad: 20.0,
            rotation: EffectorRotation::Passive,
            friction: 0.5,
        }
    }
}

/// The whole world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldConfig {
    /// The ragdoll.
    pub ragdoll: RagdollConfig,
    /// The effectors.
    pub effector: EffectorConfig,
    /// Impulse or multibody joints.
    pub joints: JointKind,
    /// Gravity, m/s^2.
    pub gravity_mps2: f64,
    /// Physics (and impedance-law) time step, s (1 kHz). Within
    /// [`MIN_DT_S`] and 0.01 s.
    pub dt_s: f64,
    /// Rapier solver iterations per step. Default 3: the fewest that leave
    /// the forces and the outcomes as with Rapier's default of 4, at less
    /// cost (docs/world.md, "Solver iterations").
    pub solver_iterations: usize,
    /// Rapier's contact recycling (a contact pair that moved less than 5 cm
    /// keeps its old contact points). Default `false`: with it the pads
    /// crept along the links (docs/world.md, "Contact recycling").
    pub contact_recycling: bool,
    /// Height of the platform's top under the leg, m (the hip is at 0). It
    /// blocks low shank goals, as in the paper (Section V-A).
    pub leg_platform_top_m: f64,
    /// Contact forces are averaged over this many physics steps before
    /// each control tick (the authors' code smoothed over 20 samples).
    pub force_smoothing_steps: usize,
    /// The limb the world holds, if not the ragdoll's leg: its links,
    /// joint ranges (the joints' limits), distal load and contacts (one
    /// effector each) replace the ragdoll's thigh, shank, foot and the
    /// leg's two effectors; the ragdoll's trunk and joint damping stay.
    /// Default none (the leg; omitted from the file when none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limb: Option<limb_model::LimbDescription>,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            ragdoll: RagdollConfig::default(),
            effector: EffectorConfig::default(),
            joints: JointKind::Impulse,
            gravity_mps2: 9.81,
            dt_s: 0.001,
            solver_iterations: 3,
            contact_recycling: false,
            leg_platform_top_m: -0.2,
            force_smoothing_steps: 20,
            limb: None,
        }
    }
}

fn limits(field: &str, l: [f64; 2]) -> Result<(), SimError> {
    if l.iter().all(|v| v.is_finite()) && l[0] < l[1] {
        Ok(())
    } else {
        Err(config_err(field, format!("needs finite [min, max] with min < max, got {l:?}")))
    }
}

/// An axis-aligned box of the world: its centre and half extents, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldBox {
    /// Centre `[x, y]`, m.
    pub center_m: [f64; 2],
    /// Half extents `[x, y]`, m.
    pub half_m: [f64; 2],
}

impl WorldBox {
    /// `[min, max]` along axis `k` (0: x, 1: y), m.
    pub fn range(&self, k: usize) -> [f64; 2] {
        [self.center_m[k] - self.half_m[k], self.center_m[k] + self.half_m[k]]
    }
}

impl WorldConfig {
    /// The platform under the leg as the world builds it: 1.6 m long from
    /// just behind the hip, 0.2 m thick, its top at `leg_platform_top_m`
    /// (the plots draw it from here).
    pub fn leg_platform(&self) -> WorldBox {
        WorldBox { center_m: [0.7, self.leg_platform_top_m - 0.1], half_m: [0.8, 0.1] }
    }

    /// The platform under the trunk as the world builds it: 1.2 m long
    /// behind the hip, 0.2 m thick, its top the ragdoll's hip height below
    /// the hip (the render draws it from here).
    pub fn trunk_platform(&self) -> WorldBox {
        WorldBox { center_m: [-0.5, -self.base_height_m() - 0.1], half_m: [0.6, 0.1] }
    }

    /// Height of the base joint (the hip, the shoulder) above the trunk's
    /// platform, m: the first link's half-thickness there plus
    /// [`crate::HIP_CLEARANCE_M`] ([`RagdollConfig::hip_height_m`] for the leg).
    pub fn base_height_m(&self) -> f64 {
        Chain::of(&self.ragdoll, self.limb.as_ref()).base_height_m
    }

    /// Number of links `m` of the world's limb.
    pub fn num_links(&self) -> usize {
        Chain::of(&self.ragdoll, self.limb.as_ref()).num_links()
    }

    /// Number of effectors `n` (one per contact of the world's limb).
    pub fn num_effectors(&self) -> usize {
        Chain::of(&self.ragdoll, self.limb.as_ref()).num_effectors()
    }

    /// The world's limb as a description, with its effectors at
    /// `contact_distances_m` along their links: `limb` if set, else the
    /// ragdoll's leg ([`RagdollConfig::description`]). What the true-body
    /// model is derived from.
    pub fn limb_description(
        &self,
        contact_distances_m: &[f64],
    ) -> Result<limb_model::LimbDescription, SimError> {
        self.check_contact_distances(contact_distances_m)?;
        Ok(match &self.limb {
            Some(limb) => {
                let mut limb = limb.clone();
                for (c, &d) in limb.contacts.iter_mut().zip(contact_distances_m) {
                    c.distance_m = d;
                }
                limb.gravity_mps2 = self.gravity_mps2;
                limb
            }
            None => {
                self.ragdoll.description([contact_distances_m[0], contact_distances_m[1]], self.gravity_mps2)
            }
        })
    }

    /// Check that there is one distance per effector and that effectors at
    /// `contact_distances_m` along their links fit on them (the whole face
    /// on the link).
    pub fn check_contact_distances(&self, contact_distances_m: &[f64]) -> Result<(), SimError> {
        let chain = Chain::of(&self.ragdoll, self.limb.as_ref());
        if contact_distances_m.len() != chain.num_effectors() {
            return Err(config_err(
                "contact_distances_m",
                format!(
                    "needs one distance per effector ({}), got {}",
                    chain.num_effectors(),
                    contact_distances_m.len()
                ),
            ));
        }
        for (i, ((&d, &link), pad)) in
            contact_distances_m.iter().zip(&chain.pad_links).zip(&chain.pads).enumerate()
        {
            let w = pad.face_width_m.unwrap_or(self.effector.face_width_m);
            let len = chain.links.get(link).map_or(0.0, |l| l.length_m);
            if !(d.is_finite() && d - 0.5 * w >= 0.0 && d + 0.5 * w <= len) {
                return Err(config_err(
                    format!("contact_distances_m[{i}]"),
                    format!(
                        "the effector face ({w} m wide) must fit on the link, got {d} m on a {len} m link"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Check every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), SimError> {
        if let Some(limb) = &self.limb {
            limb.validate().map_err(|e| match e {
                limb_model::ModelError::InvalidParameter { field, reason } => {
                    config_err(format!("limb.{field}"), reason)
                }
                other => SimError::Model(other),
            })?;
            if limb.contacts.is_empty() {
                return Err(config_err("limb.contacts", "the world needs at least one effector"));
            }
        }
        let r = &self.ragdoll;
        check::all_positive(&[
            ("ragdoll.thigh_length_m", r.thigh_length_m),
            ("ragdoll.shank_length_m", r.shank_length_m),
            ("ragdoll.thigh_mass_kg", r.thigh_mass_kg),
            ("ragdoll.shank_mass_kg", r.shank_mass_kg),
            ("ragdoll.foot_mass_kg", r.foot_mass_kg),
            ("ragdoll.trunk_mass_kg", r.trunk_mass_kg),
            ("ragdoll.thigh_radius_m[0]", r.thigh_radius_m[0]),
            ("ragdoll.thigh_radius_m[1]", r.thigh_radius_m[1]),
            ("ragdoll.shank_radius_m[0]", r.shank_radius_m[0]),
            ("ragdoll.shank_radius_m[1]", r.shank_radius_m[1]),
            ("effector.mass_kg", self.effector.mass_kg),
            ("effector.face_width_m", self.effector.face_width_m),
            ("effector.height_m", self.effector.height_m),
            ("effector.stiffness_n_per_m", self.effector.stiffness_n_per_m),
            ("dt_s", self.dt_s),
        ])?;
        check::all_non_negative(&[
            ("ragdoll.joint_damping_nms_per_rad", r.joint_damping_nms_per_rad),
            ("ragdoll.passive_scale", r.passive_scale),
            ("effector.damping_ns_per_m", self.effector.damping_ns_per_m),
            ("effector.rotational_damping_nms_per_rad", self.effector.rotational_damping_nms_per_rad),
            (
                "effector.rotation.rate_per_s",
                match self.effector.rotation {
                    EffectorRotation::Servo { rate_per_s } => rate_per_s,
                    EffectorRotation::Passive => 1.0,
                },
            ),
            ("effector.friction", self.effector.friction),
            ("gravity_mps2", self.gravity_mps2),
        ])?;
        for (f, v) in [
            ("ragdoll.thigh_com_fraction", r.thigh_com_fraction),
            ("ragdoll.shank_com_fraction", r.shank_com_fraction),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(config_err(f, format!("must lie in [0, 1], got {v}")));
            }
        }
        for (f, v) in [
            ("ragdoll.com_across_m[0]", r.com_across_m[0]),
            ("ragdoll.com_across_m[1]", r.com_across_m[1]),
            ("ragdoll.foot_com_m[0]", r.foot_com_m[0]),
            ("ragdoll.foot_com_m[1]", r.foot_com_m[1]),
        ] {
            if !(v.is_finite() && v.abs() <= 0.2) {
                return Err(config_err(f, format!("must be finite and within 0.2 m, got {v}")));
            }
        }
        limits("ragdoll.hip_limits_rad", r.hip_limits_rad)?;
        limits("ragdoll.knee_limits_rad", r.knee_limits_rad)?;
        limits("ragdoll.ankle_limits_rad", r.ankle_limits_rad)?;
        if self.dt_s > 0.01 {
            return Err(config_err(
                "dt_s",
                format!("must be at most 0.01 s for the 1 kHz impedance law, got {}", self.dt_s),
            ));
        }
        if self.dt_s < MIN_DT_S {
            return Err(config_err(
                "dt_s",
                format!("must be at least {MIN_DT_S} s (at most 100 kHz of physics), got {}", self.dt_s),
            ));
        }
        if self.solver_iterations == 0 || self.solver_iterations > 100 {
            return Err(config_err(
                "solver_iterations",
                format!("must be in 1..=100, got {}", self.solver_iterations),
            ));
        }
        if self.force_smoothing_steps == 0 {
            return Err(config_err("force_smoothing_steps", "must be at least 1"));
        }
        if !self.leg_platform_top_m.is_finite() {
            return Err(config_err("leg_platform_top_m", "must be finite"));
        }
        Ok(())
    }
}
