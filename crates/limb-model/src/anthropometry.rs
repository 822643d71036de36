//! A leg from what a caregiver knows, body mass, height and sex, through
//! de Leva's (1996) adjustments of Zatsiorsky-Seluyanov's segment
//! parameters (de Leva 1996, Table 4: masses, lengths and centres of mass
//! of the thigh, shank and foot for women and men).
//!
//! Segment masses are fractions of body mass; segment lengths are the
//! reference subjects' lengths scaled by stature; centres of mass are
//! fractions of segment length from the proximal joint. The model's shank
//! carries the foot (the planar leg has no ankle): its mass is shank plus
//! foot, its centre of mass theirs together, the foot's mass taken at the
//! ankle.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::params::{LEG_SHANK_RADIUS_M, LEG_THIGH_RADIUS_M, LimbParams, LinkParams};

/// Sex, for the segment tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sex {
    /// de Leva's male table.
    Male,
    /// de Leva's female table.
    Female,
}

/// de Leva's (1996) reference subjects of `sex`: `(stature_m, body_mass_kg)`
/// (de Leva 1996, Table 4),
/// the people the leg's and the arm's tables describe.
pub fn reference_subject(sex: Sex) -> (f64, f64) {
    match sex {
        Sex::Male => (1.741, 73.0),
        Sex::Female => (1.735, 61.9),
    }
}

/// de Leva's (1996) table for one sex: the leg's segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentTable {
    /// Stature of the reference subjects, m.
    pub stature_m: f64,
    /// Body mass of the reference subjects, kg.
    pub body_mass_kg: f64,
    /// Thigh, shank and foot mass as fractions of body mass.
    pub mass_fraction: [f64; 3],
    /// Thigh and shank centre of mass from the proximal joint, fraction of
    /// the segment's length (the shank's to the lateral malleolus).
    pub com_fraction: [f64; 2],
    /// Thigh and shank length of the reference subjects, m.
    pub length_m: [f64; 2],
}

/// The tables (de Leva 1996, Table 4).
pub fn segment_table(sex: Sex) -> SegmentTable {
    let (stature_m, body_mass_kg) = reference_subject(sex);
    // Mass fractions of thigh, shank and foot; centre-of-mass fractions and
    // lengths of thigh and shank.
    let (mass_fraction, com_fraction, length_m) = match sex {
        Sex::Male => ([0.1416, 0.0433, 0.0137], [0.4095, 0.4459], [0.422, 0.434]),
        Sex::Female => ([0.1478, 0.0481, 0.0129], [0.3612, 0.4416], [0.369, 0.432]),
    };
    SegmentTable { stature_m, body_mass_kg, mass_fraction, com_fraction, length_m }
}

/// Accepted body masses, kg, and statures, m: the ranges over which the
/// tables are used (adults); outside them the call is an error.
pub const BODY_MASS_RANGE_KG: [f64; 2] = [30.0, 250.0];
/// See [`BODY_MASS_RANGE_KG`].
pub const HEIGHT_RANGE_M: [f64; 2] = [1.2, 2.3];

/// Check a person's body mass and stature against [`BODY_MASS_RANGE_KG`]
/// and [`HEIGHT_RANGE_M`]; the error names the field.
pub fn check_person(body_mass_kg: f64, height_m: f64) -> Result<(), ModelError> {
    for (field, v, [lo, hi]) in
        [("body_mass_kg", body_mass_kg, BODY_MASS_RANGE_KG), ("height_m", height_m, HEIGHT_RANGE_M)]
    {
        if !(v.is_finite() && (lo..=hi).contains(&v)) {
            return Err(ModelError::InvalidParameter {
                field: field.into(),
                reason: format!("must lie in [{lo}, {hi}], got {v}"),
            });
        }
    }
    Ok(())
}

impl LimbParams {
    /// The leg of a person of `body_mass_kg`, `height_m` and `sex`, for the
    /// controller's model. Surface radii scale from the paper's leg with the
    /// square root of (segment mass / segment length), a cylinder of the
    /// same density.
    pub fn leg_from_body(body_mass_kg: f64, height_m: f64, sex: Sex) -> Result<Self, ModelError> {
        check_person(body_mass_kg, height_m)?;
        let t = segment_table(sex);
        let scale = height_m / t.stature_m;
        let [lt, ls] = t.length_m.map(|l| l * scale);
        let [mt, ms, mf] = t.mass_fraction.map(|f| f * body_mass_kg);
        let com_t = t.com_fraction[0] * lt;
        let com_s = (ms * t.com_fraction[1] * ls + mf * ls) / (ms + mf);
        let paper = LimbParams::leg();
        let radius = |m: f64, l: f64, i: usize, r0: f64| {
            let (m0, l0) = (paper.links[i].mass_kg, paper.links[i].length_m);
            r0 * ((m / l) / (m0 / l0)).sqrt()
        };
        let p = LimbParams {
            links: vec![
                LinkParams {
                    length_m: lt,
                    mass_kg: mt,
                    com_m: com_t,
                    radius_m: radius(mt, lt, 0, LEG_THIGH_RADIUS_M),
                },
                LinkParams {
                    length_m: ls,
                    mass_kg: ms + mf,
                    com_m: com_s,
                    radius_m: radius(ms + mf, ls, 1, LEG_SHANK_RADIUS_M),
                },
            ],
            ..paper
        };
        p.validate()?;
        Ok(p)
    }
}
