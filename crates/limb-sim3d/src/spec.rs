//! What one 3D trial is ([`SpatialTrialConfig`]): the goal, the timing,
//! the controller's QP and pads, the supervisor's limits and the world,
//! with the checks that refuse a configuration by the field's name.

use limb_mpc::spatial::SpatialQpParams;
use limb_mpc::{FollowerParams, SafetyParams};
use serde::{Deserialize, Serialize};

use crate::config::SpatialWorldConfig;
use crate::error::{Sim3dError, config_err};
use crate::sensing::SimulatedSensing;

/// The 3D trial's stability margin, N m/rad: 0, the first-order boundary
/// of static stability itself (where the equilibrium folds and the leg
/// buckles), chosen from no outcome. The planar recommended margin (3 N
/// m/rad, `limb_mpc::RECOMMENDED_MIN_STABILITY_NM_PER_RAD`) was chosen on
/// the planar tuning set; the 3D leg's weakest mode, its roll on the
/// patches, is held by less than that at the start (2.5 N m/rad at K =
/// 1000 N/m), and with it the lifts stalled where the stability could not
/// rise. A positive 3D margin wants a 3D tuning set.
pub const STABILITY_MARGIN_NM_PER_RAD: f64 = 0.0;

/// The 3D controller's friction coefficient (Eq. 12's `mu`), where the
/// planar controller keeps the paper's 0.15: the largest of
/// [`crate::friction::MU_CANDIDATES`] at which, in the Rapier 3D world and
/// in MuJoCo's (`limb_mpc.mujoco_world3d`), the 3D tuning set's succeeded
/// lifts keep the pads' measured lean within half the pads' friction
/// coefficient, with no harm ([`crate::friction::choose_mu_across`], the
/// rule's derivation in [`crate::friction`]; docs/tuning_3d.md gives each
/// candidate's outcome in each world and the rule's choice from the
/// records). For the
/// 3D world's pads (friction 0.5, the paper's); pads of another friction
/// want the rule run again with theirs.
pub const CONTROLLER_MU: f64 = 0.2;

/// The 3D supervisor's angle observer's gain with realistic sensing
/// (`limb_mpc::spatial::SpatialSupervisor::with_angle_filter`; the
/// realistic-sensing trials of `crate::study::with_realistic_sensing` run
/// with it, as the planar population study runs its own): the candidate of
/// `crate::tuning::ANGLE_FILTER_CANDIDATES` that the rule of
/// `crate::tuning::choose_angle_filter` takes on the 3D tuning set's
/// realistic-sensing trials, in every world that ran them (docs/tuning_3d.md
/// gives each candidate's outcome and the choice from the records).
pub const ANGLE_FILTER_GAIN: Option<f64> = Some(0.5);

/// The share of a pad's lean beyond the cone one step of the 3D
/// controller must remove (`limb_mpc::spatial::SpatialQpParams::friction_recovery`;
/// 1 is Eq. 12 as written): the candidate of
/// [`crate::recovery::RECOVERY_CANDIDATES`] that the rule of
/// [`crate::recovery::choose_recovery`] takes on the 3D tuning set, with
/// readings as they are and with realistic sensing, in every world that
/// ran it (docs/tuning_3d.md gives each candidate's outcome and the choice
/// from the records).
pub const FRICTION_RECOVERY: f64 = 0.75;

/// One 3D trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpatialTrialConfig {
    /// The world.
    pub world: SpatialWorldConfig,
    /// The start: hip flexion, abduction, rotation, knee, rad.
    pub q_start_rad: Vec<f64>,
    /// The goal, rad.
    pub q_goal_rad: Vec<f64>,
    /// Held at the goal, s.
    pub hold_s: f64,
    /// The pads settle under the leg for this long before the lift, s.
    pub settle_s: f64,
    /// The controller's rate, Hz (the paper's 3 Hz).
    pub control_rate_hz: f64,
    /// A move that has not reached its goal after this long ends the trial, s.
    pub move_timeout_s: f64,
    /// The 3D QP (by default with the leg's joint ranges,
    /// `limb_model::spatial::LEG3D_RANGES_RAD`, as Eq. 10's limits, the
    /// stability row at [`STABILITY_MARGIN_NM_PER_RAD`] and `mu` at
    /// [`CONTROLLER_MU`], the lean beyond it recovered at
    /// [`FRICTION_RECOVERY`]).
    pub qp: SpatialQpParams,
    /// The waypoint follower.
    pub follower: FollowerParams,
    /// The supervisor's limits (the planar `SafetyParams`, of which the 3D
    /// checks read theirs: `limb_mpc::spatial::SpatialMonitor`). On an
    /// event `limb_mpc::spatial::SpatialSupervisor` responds (a hold, the
    /// retreat along the path); when it is done the effectors hold where it
    /// left them for `hold_after_stop_s` and the trial ends.
    pub safety: SafetyParams,
    /// How long the effectors hold after a safety stop before the trial
    /// ends, s: long enough to see what the stop leaves (a limb that keeps
    /// falling is harm).
    pub hold_after_stop_s: f64,
    /// The controller's model of each pad: a patch of two contact points
    /// this far either side of the pad's centre line, m (half the pad's
    /// face width: the tissue pressed flat under it); 0: one point.
    pub patch_half_width_m: f64,
    /// Also solve every step with Eq. 12 as the paper's pyramid of this
    /// many facets (the same state, its own warm-started controller) and
    /// measure the two side by side ([`crate::SpatialTrialSummary::pyramid`]); the
    /// step commanded is still `qp`'s. None: no comparison.
    pub compare_pyramid_facets: Option<usize>,
    /// Build each step around the state the limb settles to under the
    /// present equilibrium positions (`SpatialController::step_settling`,
    /// the planar `recommended()` preset's `predict_settling`): the pads'
    /// impedances lag their equilibrium by `D / K` (0.6 s at the defaults),
    /// longer than a control period. Default true.
    pub predict_settling: bool,
    /// The robot's sensors as the trial simulates them
    /// ([`crate::sensing::WithSensorErrors`] around the world, from the lift
    /// on): noise, biases and latency of every reading. None: the world's
    /// readings as they are. The supervisor is told the sensors' spread
    /// through `safety.sensor_noise`, separately (what it is told need not
    /// be what they do).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensing: Option<SimulatedSensing>,
    /// The supervisor's angle observer's gain
    /// (`limb_mpc::spatial::SpatialSupervisor::with_angle_filter`), in (0,
    /// 1]; None: off, the raw angles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_filter_gain: Option<f64>,
}

impl Default for SpatialTrialConfig {
    fn default() -> Self {
        Self {
            world: SpatialWorldConfig::default(),
            q_start_rad: vec![0.15, 0.0, 0.0, -0.15],
            q_goal_rad: vec![0.45, 0.15, 0.0, -0.3],
            hold_s: 2.0,
            settle_s: 1.0,
            control_rate_hz: 3.0,
            move_timeout_s: 60.0,
            qp: SpatialQpParams {
                joint_limits_rad: limb_model::spatial::LEG3D_RANGES_RAD.to_vec(),
                min_stability_nm_per_rad: Some(STABILITY_MARGIN_NM_PER_RAD),
                mu: CONTROLLER_MU,
                friction_recovery: FRICTION_RECOVERY,
                ..SpatialQpParams::default()
            },
            follower: FollowerParams::default(),
            patch_half_width_m: 0.075,
            compare_pyramid_facets: None,
            predict_settling: true,
            sensing: None,
            angle_filter_gain: None,
            safety: SafetyParams::default(),
            hold_after_stop_s: 2.0,
        }
    }
}

/// Every field of `cfg` within its range, or the error naming it.
pub(crate) fn check(cfg: &SpatialTrialConfig) -> Result<(), Sim3dError> {
    cfg.world.validate()?;
    cfg.safety.validate()?;
    if let Some(s) = &cfg.sensing {
        s.validate()?;
    }
    // The observer's own check, as a configuration error.
    if let Some(g) = cfg.angle_filter_gain
        && let Err(e) = limb_mpc::AngleObserver::new(g)
    {
        return Err(match e {
            limb_mpc::MpcError::InvalidParameter { field, reason } => config_err(&field, reason),
            other => other.into(),
        });
    }
    for (field, v) in [
        ("hold_s", cfg.hold_s),
        ("settle_s", cfg.settle_s),
        ("patch_half_width_m", cfg.patch_half_width_m),
        ("hold_after_stop_s", cfg.hold_after_stop_s),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(config_err(field, format!("must be finite and non-negative, got {v}")));
        }
    }
    for (field, v) in [("control_rate_hz", cfg.control_rate_hz), ("move_timeout_s", cfg.move_timeout_s)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(config_err(field, format!("must be finite and positive, got {v}")));
        }
    }
    if 1.0 / cfg.control_rate_hz < cfg.world.dt_s {
        return Err(config_err("control_rate_hz", "must be below the physics rate"));
    }
    for (field, q) in [("q_start_rad", &cfg.q_start_rad), ("q_goal_rad", &cfg.q_goal_rad)] {
        if q.len() != 4 || !q.iter().all(|v| v.is_finite()) {
            return Err(config_err(field, format!("needs 4 finite angles (hip z, y, x; knee), got {q:?}")));
        }
    }
    Ok(())
}
