//! Trials (Section IV-D/E): place the leg, lift it to a goal, hold it,
//! return it; log a time series and compute the paper's metrics.
//!
//! - [`config`]: [`TrialConfig`], the effector [`Stiffness`] presets and the
//!   success criterion's constants.
//! - [`status`]: [`TrialStatus`], how a trial ended.
//! - [`record`]: [`TickRow`], [`TrialSummary`], [`TrialResult`] and the files
//!   they are written to.
//! - `episode`: the world after placement, one tick at a time (shared by
//!   [`run_trial`] and [`crate::LiftEnv`]).
//! - [`metrics`]: R^2 and the success criterion.
//! - [`run`]: [`run_trial`] and its variants.
//! - [`truth`]: the task judged on the true body ([`true_reachability`]).

pub mod config;
pub(crate) mod episode;
pub mod metrics;
pub mod record;
pub mod run;
pub mod status;
pub mod truth;

pub use config::{
    CONTACT_DISTANCES_M, CRITERION_SPEED_RAD_PER_S, GOAL_1, GOAL_2, GOAL_THRESHOLD_RAD, MAX_SLIP_M,
    ModelSource, START, Stiffness, TrialConfig,
};
pub use metrics::r_squared;
pub use record::{TickRow, TickStatus, TrialPhase, TrialResult, TrialSummary};
pub use run::{
    QpRecord, run_trial, run_trial_in, run_trial_in_until, run_trial_recording_qps, run_trial_until,
    run_trial_with_progress,
};
pub use status::TrialStatus;
pub use truth::{TrueReach, true_limb, true_limb_params, true_reachability};
