//! The 3D supervisor's side of the shared modes
//! ([`crate::supervisor::modes`]): its transition on an event, and its
//! controller's step limit, each effector's move within the ball of radius
//! `step_limit_m` (Eq. 11: a move within the ball is within the sampled
//! polytope too, which contains the ball).

use limb_model::spatial::DIM3;

use super::SpatialSupervisor;
use crate::Vector;
use crate::safety::Response;
use crate::supervisor::modes::StepLimits;

impl SpatialSupervisor {
    /// The transition on an event whose table response is `r`, at `t_s`
    /// ([`crate::supervisor::modes::Modes::transition`]).
    pub(super) fn transition(&mut self, r: Response, t_s: f64) -> Response {
        self.modes.transition(r, t_s, &self.params)
    }
}

/// Each effector's move at most `.0` m.
pub(super) struct BallLimit(pub(super) f64);

/// The largest of the effectors' displacements in `d`, m.
fn largest_move_m(d: &Vector) -> f64 {
    d.as_slice().chunks(DIM3).map(|u| u.iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max)
}

impl StepLimits for BallLimit {
    fn within(&self, d: &Vector) -> bool {
        largest_move_m(d) <= self.0
    }

    fn clip(&self, d: &Vector) -> Vector {
        d * (self.0 / largest_move_m(d))
    }

    fn reaches(&self, d: &Vector, slack: f64) -> bool {
        largest_move_m(d) <= self.0 * slack
    }
}
