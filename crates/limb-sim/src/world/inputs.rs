//! What a [`SimWorld`] is told between steps: the effectors' equilibrium
//! positions (the controller's command), the fault study's loads and the
//! obstacles on the platform.

use nalgebra::Vector2;
use rapier2d_f64::prelude::*;

use super::{G_ENV, G_LEG, G_TRUNK, LimbLoads, SimWorld, V2, gl, na};
use crate::error::{SimError, config_err};

impl SimWorld {
    /// Set the effectors' equilibrium positions (of their contact faces) from
    /// their stacked vector `[x0, y0, x1, y1, ...]` (the controller's
    /// `x_eq`), m.
    pub fn set_equilibrium_stacked(&mut self, x_eq: &limb_model::Vector) -> Result<(), SimError> {
        self.set_equilibrium(&limb_model::points::unstack("x_eq", x_eq)?)
    }

    /// Set the effectors' equilibrium positions (of their contact faces), m:
    /// one per effector.
    pub fn set_equilibrium(&mut self, x_eq: &[Vector2<f64>]) -> Result<(), SimError> {
        if x_eq.len() != self.effectors.len() {
            return Err(config_err(
                "x_eq",
                format!("needs one point per effector ({}), got {}", self.effectors.len(), x_eq.len()),
            ));
        }
        if !x_eq.iter().all(|v| v.iter().all(|c| c.is_finite())) {
            return Err(SimError::Simulation("x_eq contains NaN or an infinity".into()));
        }
        for (e, &p) in self.effectors.iter_mut().zip(x_eq) {
            e.x_eq = gl(p);
        }
        Ok(())
    }

    /// The current equilibrium positions, m.
    pub fn equilibrium(&self) -> Vec<Vector2<f64>> {
        self.effectors.iter().map(|e| na(e.x_eq)).collect()
    }

    /// Put a raised block on the leg's platform (an obstacle): centred at
    /// world `x_m`, `width_m` wide, `height_m` above the platform's top.
    pub fn add_platform_block(&mut self, x_m: f64, width_m: f64, height_m: f64) -> Result<(), SimError> {
        if !(x_m.is_finite()
            && width_m.is_finite()
            && height_m.is_finite()
            && width_m > 0.0
            && height_m > 0.0)
        {
            return Err(config_err("block", "needs finite x_m and positive width_m, height_m"));
        }
        let env = InteractionGroups::new(G_ENV, G_LEG | G_TRUNK, InteractionTestMode::And);
        let handle = self.world.insert_collider(
            ColliderBuilder::cuboid(0.5 * width_m, 0.5 * height_m)
                .translation(V2::new(x_m, self.cfg.leg_platform_top_m + 0.5 * height_m))
                .collision_groups(env)
                .friction(0.5),
            None,
        );
        self.blocks.push(handle);
        Ok(())
    }

    /// The force the blocks of [`SimWorld::add_platform_block`] exert on the
    /// leg at the last step (the magnitude of the sum of the contact
    /// solver's impulses over `dt`), N; 0 without blocks.
    pub fn obstacle_force_n(&self) -> f64 {
        let mut total = V2::ZERO;
        for &b in &self.blocks {
            for &leg in &self.limb.colliders {
                let Some(pair) = self.world.narrow_phase.contact_pair(b, leg) else { continue };
                for m in pair.solver_manifolds() {
                    let n = m.data.normal;
                    let t = V2::new(-n.y, n.x);
                    for p in &m.points {
                        total += n * p.data.impulse + t * p.data.tangent_impulse[0];
                    }
                }
            }
        }
        total.length() / self.cfg.dt_s
    }

    /// Set the external loads on the leg (see [`LimbLoads`]).
    pub fn set_loads(&mut self, loads: LimbLoads) -> Result<(), SimError> {
        let m = self.limb.links.len();
        let finite = loads.knee_torque_nm.is_finite()
            && (loads.knee_torque_nm == 0.0 || m >= 2)
            && loads.push.is_none_or(|(l, d, f)| l < m && d.is_finite() && f.iter().all(|v| v.is_finite()));
        if !finite {
            return Err(config_err(
                "loads",
                format!(
                    "needs a link below {m}, a knee (joint 1) for a moment, and finite values, got {loads:?}"
                ),
            ));
        }
        self.loads = loads;
        Ok(())
    }
}
