//! [`JointLimit`]: a linear limit on the joint angles (Eq. 10).

use limb_model::LimbDescription;
use serde::{Deserialize, Serialize};

/// A linear limit on the joint angles, `min_rad <= a^T q <= max_rad` (Eq. 10
/// generalised: the knee limit of the evaluation is on `q_s - q_t`, a
/// relative angle, where the paper's Eq. 10 is written per coordinate). Applied to the *predicted* angles
/// `q + dq/dx_eq dx_eq`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimit {
    /// A name for reports (`"hip"`, `"knee"`).
    pub name: String,
    /// `a`, one coefficient per link angle.
    pub coefficients: Vec<f64>,
    /// Lower bound, rad.
    pub min_rad: f64,
    /// Upper bound, rad.
    pub max_rad: f64,
}

impl JointLimit {
    /// The rows of a limb's joints (`LimbDescription::joints`): joint 0 bounds
    /// the base link's absolute angle (`a = e_0`), joint `i` the relative
    /// angle `q_i - q_{i-1}` (`a = e_i - e_{i-1}`), each by its range.
    pub fn of_limb(limb: &LimbDescription) -> Vec<Self> {
        let m = limb.num_links();
        limb.joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let mut a = vec![0.0; m];
                a[i] = 1.0;
                if i > 0 {
                    a[i - 1] = -1.0;
                }
                Self {
                    name: j.name.clone(),
                    coefficients: a,
                    min_rad: j.range_rad[0],
                    max_rad: j.range_rad[1],
                }
            })
            .collect()
    }

    /// The leg's hip limit: absolute thigh angle in
    /// [`limb_model::description::LEG_HIP_RANGE_RAD`] (the authors' code).
    pub fn leg_hip() -> Self {
        Self::of_limb(&LimbDescription::leg()).swap_remove(0)
    }

    /// The leg's knee limit: `q_s - q_t` in
    /// [`limb_model::description::LEG_KNEE_RANGE_RAD`] (the authors' code;
    /// -0.01 rad keeps the knee from hyperextending).
    pub fn leg_knee() -> Self {
        Self::of_limb(&LimbDescription::leg()).swap_remove(1)
    }

    /// The arm's shoulder limit (`limb_model::arm`'s coordinates): the upper
    /// arm's absolute angle in
    /// [`limb_model::description::ARM_SHOULDER_RANGE_RAD`].
    pub fn arm_shoulder() -> Self {
        Self::of_limb(&LimbDescription::arm()).swap_remove(0)
    }

    /// The arm's elbow limit: `q_forearm - q_upper` in
    /// [`limb_model::description::ARM_ELBOW_RANGE_RAD`].
    pub fn arm_elbow() -> Self {
        Self::of_limb(&LimbDescription::arm()).swap_remove(1)
    }

    /// `a^T q`.
    pub fn value(&self, q: &[f64]) -> f64 {
        self.coefficients.iter().zip(q).map(|(a, q)| a * q).sum()
    }
}
