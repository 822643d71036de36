//! Physical parameters of the limb: one [`LinkParams`] per rigid link.

use serde::{Deserialize, Serialize};

use crate::STANDARD_GRAVITY_MPS2;
use crate::check;
use crate::error::ModelError;
use crate::passive::PassiveModel;

/// One rigid link of the serial chain (a cylinder-like segment in the paper,
/// Section IV-A).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkParams {
    /// Distance from the proximal joint to the distal joint, m.
    pub length_m: f64,
    /// Mass of the link, kg.
    pub mass_kg: f64,
    /// Distance of the centre of mass from the proximal joint along the link
    /// axis, m. Must lie within `[0, length_m]`.
    pub com_m: f64,
    /// Offset from the link axis to the contact surface on its underside, m
    /// (`r_t`, `r_s` in Eq. 21-22).
    pub radius_m: f64,
}

/// Parameters of a planar serial-chain limb: its links from the base
/// outwards, gravity and the passive joint-torque model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimbParams {
    /// Links from the base (hip) outwards; `m = links.len()`.
    pub links: Vec<LinkParams>,
    /// Gravitational acceleration `g_a`, m/s^2, acting along `-y`.
    #[serde(default = "default_gravity")]
    pub gravity_mps2: f64,
    /// Passive joint torques `h(q)` (none by default).
    #[serde(default)]
    pub passive: PassiveModel,
    /// Factor on the passive model's torques (a person stiffer or looser
    /// than the model's mean); default 1.
    #[serde(default = "default_passive_scale")]
    pub passive_scale: f64,
}

fn default_gravity() -> f64 {
    STANDARD_GRAVITY_MPS2
}

fn default_passive_scale() -> f64 {
    1.0
}

/// Thigh length of the paper's leg model, m (Section IV-D, "≈ 0.43 m").
pub const LEG_THIGH_LENGTH_M: f64 = 0.43;
/// Thigh mass of the paper's leg model, kg (Section IV-D).
pub const LEG_THIGH_MASS_KG: f64 = 12.3;
/// Shank length of the paper's leg model, m (Section IV-D, "≈ 0.41 m").
pub const LEG_SHANK_LENGTH_M: f64 = 0.41;
/// Shank (shin plus foot) mass of the paper's leg model, kg (Section IV-D).
pub const LEG_SHANK_MASS_KG: f64 = 4.95;
/// Thigh surface radius, m: the value in the authors' published code
/// (gt-ros-pkg/hrl-haptic-manip, branch `lmpc`); the paper gives none.
pub const LEG_THIGH_RADIUS_M: f64 = 0.0619;
/// Shank surface radius, m: the value in the authors' published code.
pub const LEG_SHANK_RADIUS_M: f64 = 0.0476;

impl LimbParams {
    /// The controller's leg model of the paper (Section IV-A/D): thigh
    /// 0.43 m / 12.3 kg, shank 0.41 m / 4.95 kg, centres of mass at mid-link,
    /// surface radii 0.0619 m and 0.0476 m from the authors' code, no passive
    /// torques, g = 9.81 m/s^2.
    pub fn leg() -> Self {
        Self {
            links: vec![
                LinkParams {
                    length_m: LEG_THIGH_LENGTH_M,
                    mass_kg: LEG_THIGH_MASS_KG,
                    com_m: 0.5 * LEG_THIGH_LENGTH_M,
                    radius_m: LEG_THIGH_RADIUS_M,
                },
                LinkParams {
                    length_m: LEG_SHANK_LENGTH_M,
                    mass_kg: LEG_SHANK_MASS_KG,
                    com_m: 0.5 * LEG_SHANK_LENGTH_M,
                    radius_m: LEG_SHANK_RADIUS_M,
                },
            ],
            gravity_mps2: STANDARD_GRAVITY_MPS2,
            passive: PassiveModel::None,
            passive_scale: 1.0,
        }
    }

    /// Number of links `m`.
    pub fn num_links(&self) -> usize {
        self.links.len()
    }

    /// A copy with every mass multiplied by `mass_factor` and every length and
    /// centre-of-mass distance multiplied by `length_factor`: the paper's
    /// model error (Section V-B, factors 0.85 and 1.15). Surface radii are
    /// cross-section dimensions and are left unchanged.
    pub fn scaled(&self, mass_factor: f64, length_factor: f64) -> Result<Self, ModelError> {
        check::all_positive(&[("mass_factor", mass_factor), ("length_factor", length_factor)])?;
        let mut out = self.clone();
        for link in &mut out.links {
            link.mass_kg *= mass_factor;
            link.length_m *= length_factor;
            link.com_m *= length_factor;
        }
        out.validate()?;
        Ok(out)
    }

    /// A copy whose gravity moments `G_j = g_a (m_j c_j + L_j sum_{k>j} m_k)`
    /// (`LimbModel::gravity` at `q_j = 0`) are `moments_nm`, by changing the
    /// link masses (from the distal link inwards; lengths and centres of
    /// mass kept): how an identified model is made. Errors when a moment
    /// would need a non-positive mass.
    pub fn with_gravity_moments(&self, moments_nm: &[f64]) -> Result<Self, ModelError> {
        if moments_nm.len() != self.links.len() || !moments_nm.iter().all(|v| v.is_finite()) {
            return Err(ModelError::InvalidParameter {
                field: "moments_nm".into(),
                reason: format!("needs {} finite moments, got {moments_nm:?}", self.links.len()),
            });
        }
        let mut out = self.clone();
        let mut distal = 0.0;
        for j in (0..out.links.len()).rev() {
            let l = &mut out.links[j];
            let m = (moments_nm[j] / out.gravity_mps2 - l.length_m * distal) / l.com_m.max(f64::MIN_POSITIVE);
            if !(m.is_finite() && m > 0.0) {
                return Err(ModelError::InvalidParameter {
                    field: format!("moments_nm[{j}]"),
                    reason: format!("needs a link mass of {m} kg"),
                });
            }
            l.mass_kg = m;
            distal += m;
        }
        out.validate()?;
        Ok(out)
    }

    /// Check every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), ModelError> {
        let invalid = |field: String, reason: String| Err(ModelError::InvalidParameter { field, reason });
        if self.links.is_empty() {
            return invalid("links".into(), "at least one link is required".into());
        }
        for (k, l) in self.links.iter().enumerate() {
            check::positive(format!("links[{k}].length_m"), l.length_m)?;
            check::positive(format!("links[{k}].mass_kg"), l.mass_kg)?;
            if !(l.com_m.is_finite() && (0.0..=l.length_m).contains(&l.com_m)) {
                return invalid(
                    format!("links[{k}].com_m"),
                    format!("must lie within the link, [0, {}] m, got {}", l.length_m, l.com_m),
                );
            }
            check::non_negative(format!("links[{k}].radius_m"), l.radius_m)?;
        }
        check::all_non_negative(&[
            ("gravity_mps2", self.gravity_mps2),
            ("passive_scale", self.passive_scale),
        ])?;
        self.passive.validate_for(self.links.len())
    }
}
