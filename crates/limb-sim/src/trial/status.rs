//! [`TrialStatus`]: how a trial ended.

use limb_mpc::{SafetyEventKind, Unreachable};
use serde::{Deserialize, Serialize};

/// How a trial ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrialStatus {
    /// Lifted, held and returned.
    Completed,
    /// Not over after `timeout_s`.
    TimedOut,
    /// The supervisor refused the task before moving the leg: its goal or
    /// path cannot be held statically.
    Refused {
        /// The pose, the reason and the last reachable pose.
        unreachable: Unreachable,
    },
    /// The supervisor stopped the task (its first event; every event is in
    /// [`crate::TrialSummary::events`]) and lowered the leg.
    SafetyStop {
        /// What tripped first.
        event: SafetyEventKind,
        /// When, s.
        t_s: f64,
    },
    /// The physics produced NaN or the controller failed.
    Failed {
        /// What happened.
        reason: String,
    },
}

impl TrialStatus {
    /// One line for reports.
    pub fn describe(&self) -> String {
        match self {
            TrialStatus::Completed => "completed".into(),
            TrialStatus::TimedOut => "timed out".into(),
            TrialStatus::Refused { unreachable } => {
                format!("refused: {:?} at {:?} rad", unreachable.reason, unreachable.pose_rad)
            }
            TrialStatus::SafetyStop { event, t_s } => format!("safety stop at t = {t_s:.2} s: {event:?}"),
            TrialStatus::Failed { reason } => format!("failed: {reason}"),
        }
    }
}
