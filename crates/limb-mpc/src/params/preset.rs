//! [`Preset`]: a named set of controller, follower and supervisor
//! settings, and [`MpcParams::for_limb`], the fit of parameters to a limb.

use limb_model::{LimbDescription, Linearization};
use serde::{Deserialize, Serialize};

use super::{JointLimit, MpcParams, RECOMMENDED_FRICTION_RESERVE, RECOMMENDED_MIN_STABILITY_NM_PER_RAD};
use crate::error::MpcError;
use crate::reserve::ForceReserve;

/// A named set of controller and follower settings, the same name in Rust,
/// the CLIs, the study files and Python.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// The paper's controller: [`MpcParams::paper`] and
    /// [`crate::FollowerParams::paper`], unsupervised
    /// ([`Preset::safety`]: this project's supervisor observing only, no
    /// reachability check), with the paper's `f_break` on every limb (the
    /// simulator also gives it the paper's servoed effectors). Where it
    /// still differs from the paper: docs/results.md, "Deviations".
    Paper,
    /// This project's: [`MpcParams::recommended`] and the default
    /// [`crate::FollowerParams`] (skip-ahead advance, integral action).
    #[default]
    Recommended,
}

impl Preset {
    /// Both, in the order reports show them.
    pub const ALL: [Preset; 2] = [Preset::Paper, Preset::Recommended];

    /// The name used everywhere (`paper`, `recommended`).
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Recommended => "recommended",
        }
    }

    /// The preset of a name.
    pub fn from_name(name: &str) -> Result<Self, MpcError> {
        Self::ALL.into_iter().find(|p| p.name() == name).ok_or_else(|| MpcError::InvalidParameter {
            field: "preset".into(),
            reason: format!("must be \"paper\" or \"recommended\", got {name:?}"),
        })
    }

    /// The follower's settings.
    pub fn follower(self) -> crate::FollowerParams {
        match self {
            Preset::Paper => crate::FollowerParams::paper(),
            Preset::Recommended => crate::FollowerParams::default(),
        }
    }

    /// The supervisor's settings: the defaults for `recommended`;
    /// observing only ([`crate::SafetyParams::observing`]) for `paper`, whose
    /// trials end by the trial loop's own criteria alone, as the paper's.
    pub fn safety(self) -> crate::SafetyParams {
        match self {
            Preset::Paper => crate::SafetyParams::observing(),
            Preset::Recommended => crate::SafetyParams::default(),
        }
    }

    /// `mpc` fitted to `limb` as this preset fits it: [`MpcParams::for_limb`],
    /// except that `paper` keeps its own `f_break` (the paper's 5 N, Eq. 13)
    /// on every limb.
    pub fn fit(self, mpc: MpcParams, limb: &LimbDescription) -> MpcParams {
        let f_break_n = mpc.f_break_n;
        let fitted = mpc.for_limb(limb);
        match self {
            Preset::Paper => MpcParams { f_break_n, ..fitted },
            Preset::Recommended => fitted,
        }
    }

    /// The controller's settings.
    pub fn mpc(self) -> MpcParams {
        match self {
            Preset::Paper => MpcParams { relax_on_failure: false, ..MpcParams::default() },
            Preset::Recommended => MpcParams::recommended_settings(),
        }
    }
}

impl MpcParams {
    /// These parameters fitted to a limb: its joints' ranges as the joint
    /// limits (Eq. 10, [`JointLimit::of_limb`]), one force-balance weight
    /// per contact (`beta`, the first one's), and its pads' smallest normal
    /// force as `f_break` (Eq. 13) when the description has one
    /// (`LimbDescription::min_normal_force_n`). What a robot holding that
    /// limb runs (the simulator's trials of a limb take the same).
    ///
    /// ```
    /// use limb_model::LimbDescription;
    /// use limb_mpc::MpcParams;
    ///
    /// let arm = LimbDescription::arm();
    /// let p = MpcParams::recommended().for_limb(&arm);
    /// assert_eq!(p.joint_limits.len(), 2);
    /// assert_eq!(Some(p.f_break_n), arm.min_normal_force_n);
    /// ```
    pub fn for_limb(self, limb: &LimbDescription) -> Self {
        let beta = self.beta.first().copied().unwrap_or(0.0);
        Self {
            joint_limits: JointLimit::of_limb(limb),
            beta: vec![beta; limb.contacts.len()],
            f_break_n: limb.min_normal_force_n.unwrap_or(self.f_break_n),
            ..self
        }
    }

    fn recommended_settings() -> Self {
        Self {
            linearization: Linearization::Exact,
            rotate_contact_frames: true,
            predict_settling: true,
            min_stability_nm_per_rad: Some(RECOMMENDED_MIN_STABILITY_NM_PER_RAD),
            friction_reserve: RECOMMENDED_FRICTION_RESERVE,
            normal_force_reserve: ForceReserve::FromSensing,
            ..Self::default()
        }
    }
}
