//! [`MpcState`]: what the controller measures at a control step.

use limb_model::{LimbModel, Stiffness};

use crate::Vector;
use crate::error::MpcError;

/// What the controller measures at a control step.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcState {
    /// Joint angles (absolute link angles), rad, `m`.
    pub q: Vector,
    /// Contact positions, stacked `nd`, m.
    pub x: Vector,
    /// Contact forces the robot applies to the limb, stacked `nd`, N.
    pub f: Vector,
    /// Current equilibrium positions of the effectors, stacked `nd`, m.
    pub x_eq: Vector,
}

impl MpcState {
    /// The limb at rest at `q`, held by the normal-only support forces of
    /// its contacts ([`LimbModel::support`]) with the effectors' equilibria
    /// where those forces put them: the start state of every trial
    /// (Section IV-D step (a): the limb resting on the pads).
    pub fn at_rest(model: &LimbModel, stiffness: &Stiffness, q: &Vector) -> Result<Self, MpcError> {
        let support = model.support(q, stiffness)?;
        Ok(Self { q: q.clone(), x: model.contact_positions(q)?, f: support.forces_n, x_eq: support.x_eq })
    }
}
