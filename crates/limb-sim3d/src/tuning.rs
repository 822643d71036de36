//! The 3D tuning runs ([`runs`]): the trials a change of the 3D
//! controller or supervisor is judged on, and a constant chosen by
//! measuring outcomes is chosen on, before the reported studies are run.

use crate::friction::mu_sweep;
use crate::study::{SpatialStudyTrial, tuning_set, with_realistic_sensing};

/// The tuning set ([`tuning_set`]) at each candidate friction coefficient
/// ([`mu_sweep`]) and, at the controller's own
/// ([`crate::trial::CONTROLLER_MU`]), again with realistic sensing
/// ([`with_realistic_sensing`]), where a change meant for noisy sensors is
/// judged.
pub fn runs(stiffness: &[(&str, f64, f64)]) -> Vec<SpatialStudyTrial> {
    let mut out = mu_sweep(stiffness);
    out.extend(with_realistic_sensing(&tuning_set(stiffness)));
    out
}
