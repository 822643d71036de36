//! The task judged on the true body: the supervisor's static reachability
//! test ([`limb_mpc::Reachability`], Eq. 5-6 at rest with the controller's
//! constraints, Eq. 12-13) evaluated with the ragdoll's own parameters and
//! pad positions instead of the controller's model. Only the simulator can
//! do this (it knows the body); the report uses it to tell a goal the
//! controller should have reached from one it was right to refuse.

use limb_model::{LimbModel, LimbParams, Vector};
use limb_mpc::{Reachability, Unreachable};
use serde::{Deserialize, Serialize};

use crate::config::WorldConfig;
use crate::error::SimError;
use crate::trial::config::TrialConfig;
use crate::trial::record::TrialPhase;

/// Whether every waypoint of a trial's task could be held by the true body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrueReach {
    /// Every pose of the lift and the return can be held.
    Reachable,
    /// The first pose that cannot, why, and the last one before it that can.
    Unreachable(Unreachable),
}

impl TrueReach {
    /// True for [`TrueReach::Reachable`].
    pub fn is_reachable(&self) -> bool {
        matches!(self, TrueReach::Reachable)
    }
}

/// The ragdoll of `world` as the planar model sees a leg (Section IV-A):
/// its description ([`crate::RagdollConfig::description`]: the thigh and the
/// shank with their own masses and centres of mass along the link, the foot
/// hanging from a free ankle, so that it loads the shank there, each link's
/// surface radius that of the tapered underside at its pad, the world's
/// gravity and passive moments) turned into the model's parameters
/// (`LimbDescription::params`).
pub fn true_limb_params(world: &WorldConfig, contact_distances_m: &[f64]) -> Result<LimbParams, SimError> {
    Ok(world.limb_description(contact_distances_m)?.params()?)
}

/// The true body of `cfg` as a model: [`true_limb_params`] with the pads
/// where the world puts them.
pub fn true_limb(cfg: &TrialConfig) -> Result<LimbModel, SimError> {
    Ok(cfg.world.limb_description(&cfg.contact_distances_m)?.model()?)
}

/// Can the true body be held along the trial's task (start to goal and back,
/// at the follower's waypoints) within the controller's constraints and the
/// supervisor's limits and margins, as `Supervisor` would judge it if its
/// model were the truth?
pub fn true_reachability(cfg: &TrialConfig) -> Result<TrueReach, SimError> {
    let model = true_limb(cfg)?;
    let k = cfg.stiffness()?;
    let reach = Reachability::for_supervisor(model, k, &cfg.mpc, &cfg.safety)?;
    let (start, goal) = (Vector::from_column_slice(&cfg.start_rad), Vector::from_column_slice(&cfg.goal_rad));
    for (phase, (from, to)) in [(TrialPhase::Lift, (&start, &goal)), (TrialPhase::Return, (&goal, &start))] {
        let phase = phase.index();
        if let Some(u) = reach.first_unreachable(phase, from, to, cfg.follower.q_step_rad)? {
            return Ok(TrueReach::Unreachable(u));
        }
    }
    Ok(TrueReach::Reachable)
}
