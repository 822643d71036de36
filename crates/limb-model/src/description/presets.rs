//! The limbs of the paper and of this project as descriptions: the paper's
//! leg and de Leva's arm, with their joint ranges and where they come from.

use super::{JointDescription, LimbDescription, LinkDescription};
use crate::contact::ContactSet;
use crate::params::LimbParams;

/// The leg's hip range (the thigh's absolute angle), rad: the authors' code.
pub const LEG_HIP_RANGE_RAD: [f64; 2] = [-0.785, 2.051];
/// The leg's knee range (`q_s - q_t`), rad: the authors' code; -0.01 rad keeps
/// the knee from hyperextending.
pub const LEG_KNEE_RANGE_RAD: [f64; 2] = [-1.824, -0.01];
/// The arm's shoulder range (the upper arm's absolute angle), rad: flexion
/// 0-180 deg (the clinical norm of ranges of motion, e.g. the AAOS's); the bed stops it below 0.
pub const ARM_SHOULDER_RANGE_RAD: [f64; 2] = [0.0, std::f64::consts::PI];
/// The arm's elbow range (`q_forearm - q_upper`), rad: flexion 0-150 deg (the
/// same norm), 0.01 rad short of straight as the leg's knee, so that the QP
/// never asks for hyperextension.
pub const ARM_ELBOW_RANGE_RAD: [f64; 2] = [0.01, 150.0 * (std::f64::consts::PI / 180.0)];

/// The smallest normal force of the arm's pads, N
/// ([`LimbDescription::min_normal_force_n`]; the paper's 5 N stops lifts on
/// the light forearm for a contact it still has). Chosen on the arm's
/// tuning set (`examples/studies/arm_tuning.toml`, none of the arm's
/// reported trials): the largest force within one trial of the most
/// successes; `cargo run --release --example tune_controller` measures it
/// (docs/controller_tuning.md, "Light pads").
pub const ARM_MIN_NORMAL_FORCE_N: f64 = 4.0;

impl LimbDescription {
    /// The controller's leg of the paper ([`LimbParams::leg`], cylinders of
    /// the authors' radii) at the paper's contacts ([`ContactSet::leg`]),
    /// with the hip and knee ranges of the authors' code.
    pub fn leg() -> Self {
        let p = LimbParams::leg();
        let c = ContactSet::leg();
        Self::from_parts(
            "leg",
            &p,
            &c,
            &["thigh", "shank"],
            [("hip", LEG_HIP_RANGE_RAD), ("knee", LEG_KNEE_RANGE_RAD)],
        )
    }

    /// The arm of de Leva's reference male ([`LimbParams::arm`], the hand
    /// carried by the forearm) on its pads ([`ContactSet::arm`]), with the
    /// shoulder and elbow ranges of a clinical norm and its pads held with
    /// at least [`ARM_MIN_NORMAL_FORCE_N`].
    pub fn arm() -> Self {
        let p = LimbParams::arm();
        let c = ContactSet::arm(&p);
        let arm = Self::from_parts(
            "arm",
            &p,
            &c,
            &["upper arm", "forearm"],
            [("shoulder", ARM_SHOULDER_RANGE_RAD), ("elbow", ARM_ELBOW_RANGE_RAD)],
        );
        Self { min_normal_force_n: Some(ARM_MIN_NORMAL_FORCE_N), ..arm }
    }

    /// A description of a model's parameters and contacts (cylindrical
    /// links of the parameters' radii), with joint names and ranges.
    fn from_parts(
        name: &str,
        p: &LimbParams,
        c: &ContactSet,
        links: &[&str],
        joints: [(&str, [f64; 2]); 2],
    ) -> Self {
        Self {
            name: name.into(),
            links: p
                .links
                .iter()
                .zip(links)
                .map(|(l, n)| LinkDescription {
                    name: (*n).into(),
                    length_m: l.length_m,
                    mass_kg: l.mass_kg,
                    com_m: l.com_m,
                    com_across_m: 0.0,
                    radius_m: [l.radius_m; 2],
                })
                .collect(),
            joints: joints
                .iter()
                .map(|(n, r)| JointDescription {
                    name: (*n).into(),
                    range_rad: *r,
                    damping_nms_per_rad: None,
                })
                .collect(),
            contacts: c.contacts.clone(),
            effectors: Vec::new(),
            base_height_m: None,
            platform_top_m: None,
            min_normal_force_n: None,
            distal_load: None,
            gravity_mps2: p.gravity_mps2,
            passive: p.passive,
            passive_scale: p.passive_scale,
        }
    }
}
