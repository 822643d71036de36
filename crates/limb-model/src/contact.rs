//! Contact points between the robot's end effectors and the limb.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::Vector;
use crate::error::ModelError;
use crate::params::LimbParams;

/// A point contact on the underside surface of a link (paper Eq. 21-22):
/// at `distance_m` along the link from its proximal joint and at the link's
/// surface radius below its axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Index of the link the contact is on (0 = the base link).
    pub link: usize,
    /// Distance along the link from its proximal joint, m (`d_t`, `d_s`).
    pub distance_m: f64,
}

/// The `n` contacts of the model, one end effector per contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSet {
    /// The contacts, in the order of the stacked vectors `x`, `f`, `x_eq`.
    pub contacts: Vec<Contact>,
}

/// The contacts' surface frames at one pose
/// ([`crate::LimbModel::contact_frames`]): what the controller's friction
/// cones and normal-force bounds (Eq. 12-13) are written in.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactFrames {
    /// Outward surface normals `n_i = [sin q_l, -cos q_l]`, stacked `nd`.
    pub normals: Vector,
    /// Surface tangents `c_i = [cos q_l, sin q_l]` (distal direction),
    /// stacked `nd`.
    pub tangents: Vector,
    /// The link each contact is on.
    pub links: Vec<usize>,
}

/// A force `f` on a link whose absolute angle is `q_rad`, as the link
/// feels it from a pad under it: its compressive normal component
/// (positive pressing into the underside, along `-n` with the outward
/// normal `n = [sin q, -cos q]`) and its tangential component (along
/// `c = [cos q, sin q]`, distal positive), N.
pub fn compressive_and_tangential(q_rad: f64, f: &Vector2<f64>) -> (f64, f64) {
    let n = Vector2::new(q_rad.sin(), -q_rad.cos());
    let c = Vector2::new(q_rad.cos(), q_rad.sin());
    (-n.dot(f), c.dot(f))
}

impl ContactFrames {
    /// Contact `i`'s normal `n_i` (panics when `i` is not a contact).
    pub fn normal(&self, i: usize) -> Vector2<f64> {
        crate::points::point(&self.normals, i)
    }

    /// Contact `i`'s tangent `c_i` (panics when `i` is not a contact).
    pub fn tangent(&self, i: usize) -> Vector2<f64> {
        crate::points::point(&self.tangents, i)
    }
}

/// Distance of the thigh effector from the hip at the start of every trial, m
/// (Section IV-D).
pub const LEG_THIGH_CONTACT_M: f64 = 0.2;
/// Distance of the shank effector from the knee at the start of every trial, m
/// (Section IV-D).
pub const LEG_SHANK_CONTACT_M: f64 = 0.198;

impl ContactSet {
    /// The paper's two contacts: 0.2 m along the thigh and 0.198 m along the
    /// shank.
    pub fn leg() -> Self {
        Self {
            contacts: vec![
                Contact { link: 0, distance_m: LEG_THIGH_CONTACT_M },
                Contact { link: 1, distance_m: LEG_SHANK_CONTACT_M },
            ],
        }
    }

    /// Number of contacts `n`.
    pub fn len(&self) -> usize {
        self.contacts.len()
    }

    /// True when there is no contact.
    pub fn is_empty(&self) -> bool {
        self.contacts.is_empty()
    }

    /// Check every contact against the limb it is on.
    pub fn validate(&self, params: &LimbParams) -> Result<(), ModelError> {
        if self.contacts.is_empty() {
            return Err(ModelError::InvalidParameter {
                field: "contacts".into(),
                reason: "at least one contact is required".into(),
            });
        }
        for (i, c) in self.contacts.iter().enumerate() {
            let Some(link) = params.links.get(c.link) else {
                return Err(ModelError::InvalidParameter {
                    field: format!("contacts[{i}].link"),
                    reason: format!("link {} does not exist (the limb has {})", c.link, params.links.len()),
                });
            };
            if !(c.distance_m.is_finite() && (0.0..=link.length_m).contains(&c.distance_m)) {
                return Err(ModelError::InvalidParameter {
                    field: format!("contacts[{i}].distance_m"),
                    reason: format!("must lie on the link, [0, {}] m, got {}", link.length_m, c.distance_m),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod force_components {
    use super::compressive_and_tangential;
    use approx::abs_diff_eq;
    use nalgebra::Vector2;

    #[test]
    fn a_pad_pushing_up_under_a_level_link_presses_it_and_a_turned_link_sees_the_same_force_turned() {
        assert_eq!(compressive_and_tangential(0.0, &Vector2::new(0.0, 10.0)), (10.0, 0.0));
        assert_eq!(compressive_and_tangential(0.0, &Vector2::new(3.0, 0.0)), (0.0, 3.0));
        // The same force in the link's frame, rotated with the link.
        let q: f64 = 0.7;
        let f = Vector2::new(-10.0 * q.sin() + 3.0 * q.cos(), 10.0 * q.cos() + 3.0 * q.sin());
        let (n, t) = compressive_and_tangential(q, &f);
        assert!(abs_diff_eq!(n, 10.0, epsilon = 1e-12) && abs_diff_eq!(t, 3.0, epsilon = 1e-12), "{n} {t}");
    }
}
