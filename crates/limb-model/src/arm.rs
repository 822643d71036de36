//! An arm: the upper arm and the forearm with its hand of a person lying
//! supine, from de Leva's (1996) tables (Table 4), in the leg's coordinates: the shoulder at the origin,
//! the arm lying along the body towards the feet at angle 0, positive
//! angles lifting it (shoulder flexion), the elbow flexing the forearm
//! upwards (`q_forearm - q_upper > 0`).
//!
//! The planar arm has no wrist: its forearm carries the hand, their mass
//! together and their centre of mass together, the hand's at de Leva's
//! fraction of its length beyond the wrist. The links' half-thickness is an
//! assumption, not from the tables: cylinders with adult circumferences of
//! about 0.30 m (mid upper arm) and 0.26 m (forearm) for the reference
//! male, scaled like the leg's with the square root of mass per length.

use crate::anthropometry::{Sex, check_person, reference_subject};
use crate::contact::{Contact, ContactSet};
use crate::error::ModelError;
use crate::params::{LimbParams, LinkParams};

/// de Leva's (1996) arm segments for one sex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmTable {
    /// Stature of the reference subjects, m.
    pub stature_m: f64,
    /// Body mass of the reference subjects, kg.
    pub body_mass_kg: f64,
    /// Upper arm, forearm and hand mass as fractions of body mass.
    pub mass_fraction: [f64; 3],
    /// Upper arm, forearm and hand centre of mass from the proximal joint,
    /// fraction of the segment's length.
    pub com_fraction: [f64; 3],
    /// Upper arm, forearm and hand length of the reference subjects, m.
    pub length_m: [f64; 3],
}

/// The tables (de Leva 1996, Table 4).
pub fn arm_table(sex: Sex) -> ArmTable {
    let (stature_m, body_mass_kg) = reference_subject(sex);
    // Mass fractions, centre-of-mass fractions and lengths of the upper arm,
    // forearm and hand.
    let (mass_fraction, com_fraction, length_m) = match sex {
        Sex::Male => ([0.0271, 0.0162, 0.0061], [0.5772, 0.4574, 0.7900], [0.282, 0.269, 0.086]),
        Sex::Female => ([0.0255, 0.0138, 0.0056], [0.5754, 0.4559, 0.7474], [0.275, 0.264, 0.078]),
    };
    ArmTable { stature_m, body_mass_kg, mass_fraction, com_fraction, length_m }
}

/// Half-thickness of the reference male's upper arm and forearm, m (see the
/// module docs: circumferences of about 0.30 m and 0.26 m).
pub const ARM_RADIUS_M: [f64; 2] = [0.30 / std::f64::consts::TAU, 0.26 / std::f64::consts::TAU];

/// Where the arm's pads sit, as fractions of each link's length: under the
/// upper arm at 60% from the shoulder (clear of the elbow), under the
/// forearm at its middle.
pub const ARM_CONTACT_FRACTION: [f64; 2] = [0.6, 0.5];

impl LimbParams {
    /// The arm of de Leva's reference male ([`reference_subject`]).
    pub fn arm() -> Self {
        let t = arm_table(Sex::Male);
        arm_params(t.body_mass_kg, t.stature_m, Sex::Male)
    }

    /// The arm of a person of `body_mass_kg`, `height_m` and `sex`.
    pub fn arm_from_body(body_mass_kg: f64, height_m: f64, sex: Sex) -> Result<Self, ModelError> {
        check_person(body_mass_kg, height_m)?;
        let p = arm_params(body_mass_kg, height_m, sex);
        p.validate()?;
        Ok(p)
    }
}

/// The arm of a person within the tables' range (checked by the caller).
fn arm_params(body_mass_kg: f64, height_m: f64, sex: Sex) -> LimbParams {
    let t = arm_table(sex);
    let male = arm_table(Sex::Male);
    let scale = height_m / t.stature_m;
    let [lu, lf, lh] = t.length_m.map(|l| l * scale);
    let [mu, mf, mh] = t.mass_fraction.map(|f| f * body_mass_kg);
    let com_u = t.com_fraction[0] * lu;
    let com_f = (mf * t.com_fraction[1] * lf + mh * (lf + t.com_fraction[2] * lh)) / (mf + mh);
    // The reference male's mass per length, for the radius scaling.
    let per_length = |i: usize, hand: f64| {
        let m0 = (male.mass_fraction[i] + hand) * male.body_mass_kg;
        m0 / male.length_m[i]
    };
    let radius =
        |m: f64, l: f64, i: usize, hand: f64| ARM_RADIUS_M[i] * ((m / l) / per_length(i, hand)).sqrt();
    LimbParams {
        links: vec![
            LinkParams { length_m: lu, mass_kg: mu, com_m: com_u, radius_m: radius(mu, lu, 0, 0.0) },
            LinkParams {
                length_m: lf,
                mass_kg: mf + mh,
                com_m: com_f,
                radius_m: radius(mf + mh, lf, 1, male.mass_fraction[2]),
            },
        ],
        ..LimbParams::leg()
    }
}

impl ContactSet {
    /// Two pads under an arm of `params`' links at [`ARM_CONTACT_FRACTION`].
    pub fn arm(params: &LimbParams) -> Self {
        Self {
            contacts: params
                .links
                .iter()
                .zip(ARM_CONTACT_FRACTION)
                .enumerate()
                .map(|(link, (l, f))| Contact { link, distance_m: f * l.length_m })
                .collect(),
        }
    }
}
