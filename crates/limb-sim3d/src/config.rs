//! The 3D world's configuration ([`SpatialWorldConfig`]), with the planar
//! world's defaults where the two share a quantity (the effectors' box,
//! stiffness, damping and friction; 1 kHz physics).

use serde::{Deserialize, Serialize};

use crate::error::{Sim3dError, config_err};

/// The effectors: a box pad each, held by a Cartesian impedance in
/// position (Eq. 23 in 3D) and turned to keep its face on the link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpatialEffectorConfig {
    /// Mass of each pad, kg.
    pub mass_kg: f64,
    /// The face's length along the link, m.
    pub face_length_m: f64,
    /// The face's width across the link, m.
    pub face_width_m: f64,
    /// The box's height, m.
    pub height_m: f64,
    /// Translational stiffness `K = k I`, N/m.
    pub stiffness_n_per_m: f64,
    /// Translational damping `D = d I`, N s/m.
    pub damping_ns_per_m: f64,
    /// The rotation servo's rate: the pad's angular velocity is this times
    /// its rotation error from the link's (the paper's effectors "rotate to
    /// maintain contact", Section IV-C), 1/s, about the link's axis and the
    /// normal; in pitch the pad turns freely against
    /// `rotational_damping_nms_per_rad`.
    pub rotation_rate_per_s: f64,
    /// The pad's damping in pitch, N m s/rad (the planar world's passive
    /// pads').
    pub rotational_damping_nms_per_rad: f64,
    /// Pad-leg friction coefficient (Section IV-C: 0.5).
    pub friction: f64,
}

impl Default for SpatialEffectorConfig {
    fn default() -> Self {
        Self {
            mass_kg: 1.0,
            face_length_m: 0.15,
            face_width_m: 0.15,
            height_m: 0.104,
            stiffness_n_per_m: 1000.0,
            damping_ns_per_m: 600.0,
            rotation_rate_per_s: 50.0,
            rotational_damping_nms_per_rad: 20.0,
            friction: 0.5,
        }
    }
}

/// The whole 3D world: the leg of `limb_model::SpatialModel::leg()` (its
/// links as capsules of the planar leg's radii, a spherical hip fixed in
/// space, a hinged knee), two pads under it where the model puts its
/// contacts, and a bed below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpatialWorldConfig {
    /// Physics step, s.
    pub dt_s: f64,
    /// Gravity, m/s^2 (along `-y`).
    pub gravity_mps2: f64,
    /// Rapier's solver iterations per step.
    pub solver_iterations: usize,
    /// The world's limb masses are the model's times this (Table I's model
    /// error: the controller keeps the nominal model).
    pub mass_scale: f64,
    /// The bed's top lies this far below the leg's lowest point at the
    /// start, m: it catches a dropped leg.
    pub bed_gap_m: f64,
    /// Contact forces are averaged over this many physics steps.
    pub force_smoothing_steps: usize,
    /// The width of the flat underside each link presents to a pad (the
    /// soft tissue a pad presses flat), m: what holds the limb's roll about
    /// its own axis, as the patch of the controller's model does.
    pub tissue_width_m: f64,
    /// The knee's mechanical range in the world, rad: the planar
    /// ragdoll's (`limb_sim::RagdollConfig`'s anatomical limits, a slight
    /// hyperextension allowed).
    pub knee_limits_rad: [f64; 2],
    /// The effectors.
    pub effector: SpatialEffectorConfig,
}

impl Default for SpatialWorldConfig {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            gravity_mps2: 9.81,
            solver_iterations: 4,
            mass_scale: 1.0,
            bed_gap_m: 0.05,
            force_smoothing_steps: 10,
            tissue_width_m: 0.15,
            knee_limits_rad: [-2.4, 0.05],
            effector: SpatialEffectorConfig::default(),
        }
    }
}

impl SpatialWorldConfig {
    /// Every field finite and in range.
    pub fn validate(&self) -> Result<(), Sim3dError> {
        let e = &self.effector;
        for (field, v) in [
            ("dt_s", self.dt_s),
            ("gravity_mps2", self.gravity_mps2),
            ("mass_scale", self.mass_scale),
            ("bed_gap_m", self.bed_gap_m),
            ("tissue_width_m", self.tissue_width_m),
            ("effector.mass_kg", e.mass_kg),
            ("effector.face_length_m", e.face_length_m),
            ("effector.face_width_m", e.face_width_m),
            ("effector.height_m", e.height_m),
            ("effector.stiffness_n_per_m", e.stiffness_n_per_m),
            ("effector.rotation_rate_per_s", e.rotation_rate_per_s),
            ("effector.friction", e.friction),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(config_err(field, format!("must be finite and positive, got {v}")));
            }
        }
        for (field, v) in [
            ("effector.damping_ns_per_m", e.damping_ns_per_m),
            ("effector.rotational_damping_nms_per_rad", e.rotational_damping_nms_per_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(config_err(field, "must be finite and non-negative"));
            }
        }
        if self.dt_s > 0.01 {
            return Err(config_err("dt_s", format!("must be at most 0.01 s, got {}", self.dt_s)));
        }
        // The planar world's bound on the step, and its reason.
        if self.dt_s < limb_sim::MIN_DT_S {
            return Err(config_err(
                "dt_s",
                format!(
                    "must be at least {} s (at most 100 kHz of physics), got {}",
                    limb_sim::MIN_DT_S,
                    self.dt_s
                ),
            ));
        }
        let [lo, hi] = self.knee_limits_rad;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(config_err(
                "knee_limits_rad",
                format!("needs min < max, got {:?}", self.knee_limits_rad),
            ));
        }
        for (field, v) in [
            ("solver_iterations", self.solver_iterations),
            ("force_smoothing_steps", self.force_smoothing_steps),
        ] {
            if v == 0 {
                return Err(config_err(field, "must be at least 1"));
            }
        }
        Ok(())
    }
}
