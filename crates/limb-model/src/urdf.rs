//! A limb from a URDF file: the chain of joints between two named
//! links, projected onto the plane of motion, with masses and centres of
//! mass from the links' inertials (`urdf-rs`, the openrr parser).
//!
//! The plane is the `x`-`z` plane of the base link's frame (`x` along the
//! platform, `z` up, as the model's `x`-`y`), and every joint of the chain
//! must turn about `+y` or `-y` with an origin rotated about `y` only (a
//! pitch): the chain moves in that plane. The URDF's `y` offsets are out of
//! the plane and dropped.
//!
//! The chain `base_link -> ... -> tip_link` has one joint per model link:
//! link `i` is the child of the chain's joint `i` (revolute or continuous),
//! and it ends at the origin of joint `i + 1`; the last joint (of any type)
//! only locates the end of the last link, and the tip link's mass, if any,
//! is the description's distal load. A link's angle in the model is the
//! direction from its joint to the next, so a joint's range is its URDF
//! limits shifted by the zero-pose angle between the two links (and
//! mirrored when it turns about `+y`, which is clockwise in the plane).

use nalgebra::Vector2;

use crate::contact::Contact;
use crate::description::{DistalLoad, JointDescription, LimbDescription, LinkDescription};
use crate::error::ModelError;

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> ModelError {
    ModelError::InvalidParameter { field: field.into(), reason: reason.into() }
}

/// A vector in the plane from a URDF `[x, y, z]`.
fn planar(v: &[f64; 3]) -> Vector2<f64> {
    Vector2::new(v[0], v[2])
}

impl LimbDescription {
    /// The limb between `base_link` and `tip_link` of the URDF document
    /// `xml` (see the module docs for the plane and the chain), with the pads
    /// `contacts` and each link's surface radius from its collision cylinder
    /// or capsule, `radius_m` for a link without one.
    pub fn from_urdf(
        xml: &str,
        base_link: &str,
        tip_link: &str,
        contacts: Vec<Contact>,
        radius_m: f64,
    ) -> Result<Self, ModelError> {
        let robot = urdf_rs::read_from_string(xml).map_err(|e| invalid("urdf", e.to_string()))?;
        // The chain, from the tip up to the base.
        let mut chain = Vec::new();
        let mut link = tip_link.to_string();
        while link != base_link {
            let joint =
                robot.joints.iter().find(|j| j.child.link == link).ok_or_else(|| {
                    invalid("urdf", format!("no joint leads from `{base_link}` to `{link}`"))
                })?;
            if chain.len() > robot.joints.len() {
                return Err(invalid("urdf", "the joints form a loop"));
            }
            chain.push(joint);
            link = joint.parent.link.clone();
        }
        chain.reverse();
        if chain.len() < 2 {
            return Err(invalid(
                "urdf",
                format!(
                    "`{base_link}` to `{tip_link}` needs a joint per link and one at the end, got {}",
                    chain.len()
                ),
            ));
        }
        let find_link = |name: &str| {
            robot
                .links
                .iter()
                .find(|l| l.name == name)
                .ok_or_else(|| invalid("urdf", format!("no link `{name}`")))
        };
        for j in &chain {
            let [roll, _, yaw] = j.origin.rpy.0;
            if roll.abs() > 1e-9 || yaw.abs() > 1e-9 {
                return Err(invalid(
                    format!("urdf joint `{}`", j.name),
                    "its origin must turn about y only (the chain moves in the x-z plane)",
                ));
            }
        }
        let movable = &chain[..chain.len() - 1];
        let mut links = Vec::new();
        let mut joints = Vec::new();
        let mut previous_alpha = 0.0;
        for (i, j) in movable.iter().enumerate() {
            use urdf_rs::JointType as T;
            if !matches!(j.joint_type, T::Revolute | T::Continuous) {
                return Err(invalid(
                    format!("urdf joint `{}`", j.name),
                    "must be revolute or continuous (one per link; the chain's last joint locates the end)",
                ));
            }
            let [ax, ay, az] = j.axis.xyz.0;
            if ax.abs() > 1e-9 || az.abs() > 1e-9 || (ay.abs() - 1.0).abs() > 1e-9 {
                return Err(invalid(format!("urdf joint `{}`", j.name), "must turn about +y or -y"));
            }
            // Turning by theta about +y is clockwise in the x-z plane.
            let sign = -ay.signum();
            let child = find_link(&j.child.link)?;
            let next = planar(&chain[i + 1].origin.xyz.0);
            let length = next.norm();
            if !(length.is_finite() && length > 0.0) {
                return Err(invalid(
                    format!("urdf link `{}`", child.name),
                    "its next joint is at its own origin",
                ));
            }
            let u = next / length;
            let n = Vector2::new(-u.y, u.x);
            let com = planar(&child.inertial.origin.xyz.0);
            let radius = child
                .collision
                .iter()
                .find_map(|c| match c.geometry {
                    urdf_rs::Geometry::Cylinder { radius, .. }
                    | urdf_rs::Geometry::Capsule { radius, .. } => Some(radius),
                    _ => None,
                })
                .unwrap_or(radius_m);
            links.push(LinkDescription {
                name: child.name.clone(),
                length_m: length,
                mass_kg: child.inertial.mass.value,
                com_m: com.dot(&u),
                com_across_m: com.dot(&n),
                radius_m: [radius; 2],
            });
            // The link's angle at the zero pose, in its own frame.
            let alpha = u.y.atan2(u.x);
            // In the plane a pitch `p` turns the frame by `-p`.
            let offset = -j.origin.rpy.0[1] + alpha - previous_alpha;
            previous_alpha = alpha;
            let (lo, hi) = match j.joint_type {
                T::Revolute => (j.limit.lower, j.limit.upper),
                _ => (-std::f64::consts::PI, std::f64::consts::PI),
            };
            let (a, b) = (offset + sign * lo, offset + sign * hi);
            joints.push(JointDescription {
                name: j.name.clone(),
                range_rad: [a.min(b), a.max(b)],
                damping_nms_per_rad: j.dynamics.as_ref().map(|d| d.damping).filter(|d| *d > 0.0),
            });
        }
        let tip = find_link(tip_link)?;
        let tip_mass = tip.inertial.mass.value;
        let limb = LimbDescription {
            name: robot.name.clone(),
            links,
            joints,
            contacts,
            effectors: Vec::new(),
            base_height_m: None,
            platform_top_m: None,
            min_normal_force_n: None,
            distal_load: (tip_mass > 0.0).then(|| DistalLoad { name: tip.name.clone(), mass_kg: tip_mass }),
            gravity_mps2: crate::STANDARD_GRAVITY_MPS2,
            passive: crate::PassiveModel::None,
            passive_scale: 1.0,
        };
        limb.validate()?;
        Ok(limb)
    }
}
