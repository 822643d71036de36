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
