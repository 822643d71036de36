//! The planar supervisor's side of the shared modes ([`super::modes`]):
//! its transition on an event, and its controller's step limits (Eq. 11,
//! the sampled directions of [`crate::MpcParams::step_directions`]).

use super::Supervisor;
use super::modes::StepLimits;
use crate::Vector;
use crate::params::MpcParams;
use crate::safety::Response;

impl Supervisor {
    /// The transition on an event whose table response is `r`, at `t_s`
    /// ([`super::modes::Modes::transition`]).
    pub(super) fn transition(&mut self, r: Response, t_s: f64) -> Response {
        self.modes.transition(r, t_s, &self.params)
    }

    /// From `current` toward `target`, within the step limits.
    pub(super) fn toward(&self, current: &Vector, target: &Vector) -> Vector {
        super::modes::toward(current, target, self.controller.params())
    }
}

impl StepLimits for MpcParams {
    fn within(&self, d: &Vector) -> bool {
        self.within_step_limits(d)
    }

    fn clip(&self, d: &Vector) -> Vector {
        self.clip_step(d)
    }

    fn reaches(&self, d: &Vector, slack: f64) -> bool {
        self.within_step_limits(&(d / slack))
    }
}
