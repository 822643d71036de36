//! The task judged on the true body: the supervisor's static reachability
//! test ([`limb_mpc::Reachability`], Eq. 5-6 at rest with the controller's
//! constraints, Eq. 12-13) evaluated with the ragdoll's own parameters and
//! pad positions instead of the controller's model. Only the simulator can
//! do this (it knows the body); the report uses it to tell a goal the
//! controller should have reached from one it was right to refuse.

use limb_model::{Contact, ContactSet, LimbModel, LimbParams, LinkParams, Stiffness, Vector};
use limb_mpc::{Reachability, Unreachable};
use serde::{Deserialize, Serialize};

use crate::config::WorldConfig;
use crate::error::SimError;
use crate::trial::config::TrialConfig;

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

/// The ragdoll of `world` as the planar model sees a leg (Section IV-A): the
/// thigh and the shank with their own masses and centres of mass along the
/// link, the foot's mass taken at the ankle (the foot hangs from a free
/// ankle, so it loads the shank there), each link's surface radius that of
/// the ragdoll's tapered underside at the pad (`contact_distances_m`), the
/// world's gravity and the ragdoll's passive moments.
pub fn true_limb_params(world: &WorldConfig, contact_distances_m: [f64; 2]) -> LimbParams {
    let r = &world.ragdoll;
    let radius = |[r0, r1]: [f64; 2], d: f64, l: f64| r0 + (r1 - r0) * (d / l).clamp(0.0, 1.0);
    let shank_mass = r.shank_mass_kg + r.foot_mass_kg;
    let shank_com = (r.shank_mass_kg * r.shank_com_fraction * r.shank_length_m
        + r.foot_mass_kg * r.shank_length_m)
        / shank_mass;
    LimbParams {
        links: vec![
            LinkParams {
                length_m: r.thigh_length_m,
                mass_kg: r.thigh_mass_kg,
                com_m: r.thigh_com_fraction * r.thigh_length_m,
                radius_m: radius(r.thigh_radius_m, contact_distances_m[0], r.thigh_length_m),
            },
            LinkParams {
                length_m: r.shank_length_m,
                mass_kg: shank_mass,
                com_m: shank_com,
                radius_m: radius(r.shank_radius_m, contact_distances_m[1], r.shank_length_m),
            },
        ],
        gravity_mps2: world.gravity_mps2,
        passive: r.passive,
        passive_scale: r.passive_scale,
    }
}

/// The true body of `cfg` as a model: [`true_limb_params`] with the pads
/// where the world puts them.
pub fn true_limb(cfg: &TrialConfig) -> Result<LimbModel, SimError> {
    let d = cfg.contact_distances_m;
    let contacts = ContactSet {
        contacts: vec![Contact { link: 0, distance_m: d[0] }, Contact { link: 1, distance_m: d[1] }],
    };
    Ok(LimbModel::new(true_limb_params(&cfg.world, d), contacts)?)
}

/// Can the true body be held along the trial's task (start to goal and back,
/// at the follower's waypoints) within the controller's constraints and the
/// supervisor's limits and margins, as `Supervisor` would judge it if its
/// model were the truth?
pub fn true_reachability(cfg: &TrialConfig) -> Result<TrueReach, SimError> {
    let model = true_limb(cfg)?;
    let k = Stiffness::isotropic(2, cfg.stiffness_n_per_m)?;
    let reach = Reachability::for_supervisor(model, k, &cfg.mpc, &cfg.safety)?;
    let (start, goal) = (Vector::from_column_slice(&cfg.start_rad), Vector::from_column_slice(&cfg.goal_rad));
    for (phase, (from, to)) in [(0, (&start, &goal)), (2, (&goal, &start))] {
        if let Some(u) = reach.first_unreachable(phase, from, to, cfg.follower.q_step_rad)? {
            return Ok(TrueReach::Unreachable(u));
        }
    }
    Ok(TrueReach::Reachable)
}
