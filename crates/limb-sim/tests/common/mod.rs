//! Building blocks of limb descriptions for the tests of any limb.

#![allow(dead_code)] // each test file uses some of them

use limb_model::{Contact, JointDescription, LinkDescription};

/// A link of `length_m` and `mass_kg`, its centre of mass at 45% of its
/// length on the axis, its outline tapering over `radius_m`.
pub fn link(name: &str, length_m: f64, mass_kg: f64, radius_m: [f64; 2]) -> LinkDescription {
    LinkDescription {
        name: name.into(),
        length_m,
        mass_kg,
        com_m: 0.45 * length_m,
        com_across_m: 0.0,
        radius_m,
    }
}

/// A joint of range `[lo, hi]`, rad, with the simulator's damping.
pub fn joint(lo: f64, hi: f64) -> JointDescription {
    JointDescription { name: "j".into(), range_rad: [lo, hi], damping_nms_per_rad: None }
}

/// A contact `distance_m` along `link`.
pub fn contact(link: usize, distance_m: f64) -> Contact {
    Contact { link, distance_m }
}
