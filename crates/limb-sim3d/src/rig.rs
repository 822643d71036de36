//! The robot's side of a 3D trial ([`SpatialRig`]): the controller's
//! model of the leg on its pads, the effectors that hold them and their
//! stiffness, built once from a [`SpatialTrialConfig`], and from them the
//! controller, the holding test and the supervisor the trial runs (and
//! Python's `SpatialSupervisor`), with the effectors' equilibrium that
//! holds the leg at the start ([`holding_equilibrium`]).

use limb_model::spatial::DIM3;
use limb_model::{Matrix, SpatialModel, Vector};
use limb_mpc::Task;
use limb_mpc::spatial::{
    SpatialController, SpatialEffectors, SpatialMethod, SpatialMonitor, SpatialQpParams, SpatialSupervisor,
};

use crate::error::Sim3dError;
use crate::spec::SpatialTrialConfig;

/// The effectors' equilibrium positions that hold the nominal leg at `q`
/// with normal forces alone (`J^T f = G` in least squares, each pad pushing
/// along its normal), stiffness `k_n_per_m`.
pub fn holding_equilibrium(model: &SpatialModel, q: &Vector, k_n_per_m: f64) -> Result<Vector, Sim3dError> {
    let (jac, g) = (model.contact_jacobian(q)?, model.gravity(q)?);
    let normals = model.normals(q)?;
    let (m, n) = (model.num_dofs(), model.num_contacts());
    let a = Matrix::from_fn(m, n, |r, i| -(jac.view((DIM3 * i, 0), (DIM3, m)).transpose() * normals[i])[r]);
    let normal = a
        .svd(true, true)
        .solve(&g, 1e-12)
        .map_err(|e| Sim3dError::Simulation(format!("no normal forces hold the start: {e}")))?;
    let x = model.contact_positions(q)?;
    Ok(Vector::from_fn(DIM3 * n, |r, _| x[r] - normal[r / DIM3] * normals[r / DIM3][r % DIM3] / k_n_per_m))
}

/// The controller's model of the pads of `model` and the effectors that
/// hold them: each a patch of two points `h` either side of its centre
/// line, or the model's own points for `h = 0`.
pub fn controller_pads(model: &SpatialModel, h: f64) -> Result<(SpatialModel, SpatialEffectors), Sim3dError> {
    let n = model.num_contacts();
    Ok(if h > 0.0 {
        (model.with_patches(h)?, SpatialEffectors::patches(n, 2)?)
    } else {
        (model.clone(), SpatialEffectors::one_per_contact(n))
    })
}

/// The controller's view of a trial's leg and pads.
#[derive(Debug, Clone)]
pub struct SpatialRig {
    /// The controller's model: the spatial leg with each pad a patch.
    pub patches: SpatialModel,
    /// Which points each effector holds.
    pub effectors: SpatialEffectors,
    /// The points' stiffness (`3n x 3n`, N/m): each effector's impedance
    /// shared among its points.
    pub stiffness: Matrix,
}

impl SpatialRig {
    /// The rig of `cfg`: the spatial leg, its pads as patches of
    /// `patch_half_width_m`, each effector's impedance of the world's
    /// stiffness; an error naming the field `cfg` has out of its range.
    pub fn of(cfg: &SpatialTrialConfig) -> Result<Self, Sim3dError> {
        crate::spec::check(cfg)?;
        let model = SpatialModel::leg();
        let (patches, effectors) = controller_pads(&model, cfg.patch_half_width_m)?;
        let k = cfg.world.effector.stiffness_n_per_m;
        let stiffness = effectors.shared_stiffness(&vec![k; effectors.num_effectors()])?;
        Ok(Self { patches, effectors, stiffness })
    }

    /// A controller of the rig with `qp` (the warm active set).
    pub fn controller(&self, qp: SpatialQpParams) -> Result<SpatialController, Sim3dError> {
        Ok(SpatialController::new(
            self.patches.clone(),
            self.effectors.clone(),
            self.stiffness.clone(),
            qp,
            SpatialMethod::WarmActiveSet,
        )?)
    }

    /// The supervisor of `cfg`'s lift and return (its controller, checks,
    /// task and angle observer), the effectors' equilibrium positions at `x_eq_m` when it
    /// begins.
    pub fn supervisor(
        &self,
        cfg: &SpatialTrialConfig,
        x_eq_m: Vector,
    ) -> Result<SpatialSupervisor, Sim3dError> {
        let monitor = SpatialMonitor::new(
            self.patches.clone(),
            self.effectors.clone(),
            self.stiffness.clone(),
            cfg.qp.joint_limits_rad.clone(),
            cfg.qp.f_discomfort_n,
            cfg.safety.clone(),
        )?;
        let start = Vector::from_column_slice(&cfg.q_start_rad);
        let goal = Vector::from_column_slice(&cfg.q_goal_rad);
        let task = Task::lift_and_return(&start, &goal, cfg.hold_s, cfg.follower)?;
        let supervisor = SpatialSupervisor::new(self.controller(cfg.qp.clone())?, monitor, task, x_eq_m)?;
        Ok(match cfg.angle_filter_gain {
            Some(g) => supervisor.with_angle_filter(g)?,
            None => supervisor,
        })
    }
}
