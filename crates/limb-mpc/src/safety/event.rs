//! [`SafetyEvent`]: what the supervisor saw, when, where, and what it did.

use serde::{Deserialize, Serialize};

use crate::reachability::Unreachable;

/// A sensor channel of the measured state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sensor {
    /// Joint angles `q`.
    JointAngles,
    /// Contact positions `x`.
    ContactPositions,
    /// Contact forces `f`.
    Forces,
    /// The effectors' equilibrium positions `x_eq`.
    Equilibrium,
    /// The per-contact slip measurement.
    Slip,
    /// The clock.
    Time,
}

/// What is wrong with a sensor's reading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorFault {
    /// NaN or an infinity.
    NonFinite,
    /// The same reading, bit for bit, for `ticks` ticks.
    Frozen {
        /// Ticks the reading has not changed.
        ticks: usize,
    },
    /// A change faster than the limb can move.
    Jump {
        /// The implied rate (rad/s or m/s).
        rate: f64,
        /// The limit it exceeds.
        limit: f64,
    },
    /// Time did not advance.
    TimeNotAdvancing,
}

/// What tripped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SafetyEventKind {
    /// A contact's normal force stayed below the contact threshold.
    ContactLost {
        /// Contact index.
        contact: usize,
        /// Its measured compressive normal force, N.
        normal_force_n: f64,
    },
    /// A contact drifted along its link beyond the slip limit.
    Slip {
        /// Contact index.
        contact: usize,
        /// The drift since the task started, m.
        slip_m: f64,
    },
    /// A contact's forces needed more friction than the controller's cone
    /// (Eq. 12 with `mu`) allows, beyond [`crate::SafetyParams::friction_tolerance`],
    /// for [`crate::SafetyParams::friction_ticks`] ticks.
    FrictionCone {
        /// Contact index.
        contact: usize,
        /// The measured tangential-to-normal force ratio.
        ratio: f64,
        /// The limit it exceeds (`mu` plus the tolerance).
        limit: f64,
    },
    /// A normal force above its contact's limit.
    ForceAboveLimit {
        /// Contact index.
        contact: usize,
        /// The measured compressive normal force, N.
        normal_force_n: f64,
        /// The limit, N.
        limit_n: f64,
    },
    /// A normal force changing faster than the rate limit.
    ForceRate {
        /// Contact index.
        contact: usize,
        /// The measured rate, N/s.
        rate_n_per_s: f64,
    },
    /// A measured joint angle beyond a joint limit.
    JointLimit {
        /// The limit's name (`"hip"`, `"knee"`).
        limit: String,
        /// True for the upper bound (the knee's upper bound is hyperextension).
        upper: bool,
        /// The measured value `a^T q`, rad.
        value_rad: f64,
        /// The bound, rad.
        bound_rad: f64,
    },
    /// The measured joint motion disagrees with the controller's prediction.
    ModelMismatch {
        /// The joint with the largest mean error.
        joint: usize,
        /// Its mean error over the window, rad.
        error_rad: f64,
    },
    /// The measured forces exert joint moments beyond the model's gravity
    /// and passive moments that changed from their recent baseline
    /// (someone or something else pushing on the limb).
    ExternalMoment {
        /// The joint (0 = the base joint).
        joint: usize,
        /// The change of `J^T f - g - h` at that joint, N m.
        change_nm: f64,
        /// The bound it exceeded: the band the model's uncertainty, the
        /// pads' geometry and the sensors' noise allow, plus the margin,
        /// N m (0 in records made before the band existed).
        #[serde(default)]
        bound_nm: f64,
    },
    /// The measured state is statically unstable.
    Unstable {
        /// The smallest eigenvalue of the potential's Hessian, N m/rad.
        stability_nm_per_rad: f64,
    },
    /// No progress toward the active waypoint.
    Stall {
        /// Task phase.
        phase: usize,
        /// Active waypoint.
        waypoint: usize,
        /// Time without progress, s.
        stalled_s: f64,
    },
    /// A move took longer than the per-move timeout.
    MoveTimeout {
        /// Task phase.
        phase: usize,
        /// Time in the move, s.
        elapsed_s: f64,
    },
    /// A sensor reading is not credible.
    Sensor {
        /// Which channel.
        sensor: Sensor,
        /// What is wrong with it.
        fault: SensorFault,
    },
    /// The QP was relaxed or gave a zero step several ticks in a row, or the
    /// controller rejected the state.
    SolverFailure {
        /// Failing ticks in a row.
        ticks: usize,
        /// The last step's status or error.
        status: String,
    },
    /// The task's goal or path cannot be held statically.
    Unreachable(Unreachable),
}

/// What the supervisor does after an event (the response table of
/// [`crate::Supervisor`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Response {
    /// Hold at the last safe equilibrium, then lower the limb back along its
    /// path at the step limit.
    HoldThenRetreat,
    /// Lower the limb back along its path at once.
    Retreat,
    /// Hold the effectors still until the sensor reads sanely again, then
    /// lower the limb.
    HoldUntilSane,
    /// The task is refused before the limb is moved.
    Refuse,
    /// The move is shortened to its last reachable pose.
    Shorten,
    /// Already responding to an earlier event: recorded only.
    None,
}

impl SafetyEventKind {
    /// The response of the table for this kind of event.
    pub fn response(&self) -> Response {
        match self {
            SafetyEventKind::ContactLost { .. }
            | SafetyEventKind::Slip { .. }
            | SafetyEventKind::FrictionCone { .. }
            | SafetyEventKind::ForceAboveLimit { .. }
            | SafetyEventKind::ForceRate { .. }
            | SafetyEventKind::JointLimit { .. }
            | SafetyEventKind::ModelMismatch { .. }
            | SafetyEventKind::ExternalMoment { .. }
            | SafetyEventKind::SolverFailure { .. } => Response::HoldThenRetreat,
            SafetyEventKind::Unstable { .. }
            | SafetyEventKind::Stall { .. }
            | SafetyEventKind::MoveTimeout { .. } => Response::Retreat,
            SafetyEventKind::Sensor { .. } => Response::HoldUntilSane,
            SafetyEventKind::Unreachable(_) => Response::Refuse,
        }
    }

    /// The event's family: its kind without the values.
    pub fn family(&self) -> EventFamily {
        match self {
            SafetyEventKind::ContactLost { .. } => EventFamily::ContactLost,
            SafetyEventKind::Slip { .. } => EventFamily::Slip,
            SafetyEventKind::FrictionCone { .. } => EventFamily::FrictionCone,
            SafetyEventKind::ForceAboveLimit { .. } => EventFamily::ForceAboveLimit,
            SafetyEventKind::ForceRate { .. } => EventFamily::ForceRate,
            SafetyEventKind::JointLimit { .. } => EventFamily::JointLimit,
            SafetyEventKind::ModelMismatch { .. } => EventFamily::ModelMismatch,
            SafetyEventKind::ExternalMoment { .. } => EventFamily::ExternalMoment,
            SafetyEventKind::Unstable { .. } => EventFamily::Unstable,
            SafetyEventKind::Stall { .. } => EventFamily::Stall,
            SafetyEventKind::MoveTimeout { .. } => EventFamily::MoveTimeout,
            SafetyEventKind::Sensor { .. } => EventFamily::Sensor,
            SafetyEventKind::SolverFailure { .. } => EventFamily::SolverFailure,
            SafetyEventKind::Unreachable(_) => EventFamily::Unreachable,
        }
    }

    /// The contact or joint the event is about, where it is about one.
    pub fn subject(&self) -> Option<usize> {
        match self {
            SafetyEventKind::ContactLost { contact, .. }
            | SafetyEventKind::Slip { contact, .. }
            | SafetyEventKind::FrictionCone { contact, .. }
            | SafetyEventKind::ForceAboveLimit { contact, .. }
            | SafetyEventKind::ForceRate { contact, .. } => Some(*contact),
            SafetyEventKind::ModelMismatch { joint, .. } | SafetyEventKind::ExternalMoment { joint, .. } => {
                Some(*joint)
            }
            _ => None,
        }
    }

    /// A short stable name (`"contact_lost"`, `"force_above_limit"`, ...):
    /// its family's.
    pub fn name(&self) -> &'static str {
        self.family().name()
    }
}

/// The kinds of [`SafetyEventKind`] without their values: what an event
/// is keyed by, and compared by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventFamily {
    /// [`SafetyEventKind::ContactLost`].
    ContactLost,
    /// [`SafetyEventKind::Slip`].
    Slip,
    /// [`SafetyEventKind::FrictionCone`].
    FrictionCone,
    /// [`SafetyEventKind::ForceAboveLimit`].
    ForceAboveLimit,
    /// [`SafetyEventKind::ForceRate`].
    ForceRate,
    /// [`SafetyEventKind::JointLimit`].
    JointLimit,
    /// [`SafetyEventKind::ModelMismatch`].
    ModelMismatch,
    /// [`SafetyEventKind::ExternalMoment`].
    ExternalMoment,
    /// [`SafetyEventKind::Unstable`].
    Unstable,
    /// [`SafetyEventKind::Stall`].
    Stall,
    /// [`SafetyEventKind::MoveTimeout`].
    MoveTimeout,
    /// [`SafetyEventKind::Sensor`].
    Sensor,
    /// [`SafetyEventKind::SolverFailure`].
    SolverFailure,
    /// [`SafetyEventKind::Unreachable`].
    Unreachable,
}

impl EventFamily {
    /// A short stable name (as serialised).
    pub fn name(self) -> &'static str {
        match self {
            EventFamily::ContactLost => "contact_lost",
            EventFamily::Slip => "slip",
            EventFamily::FrictionCone => "friction_cone",
            EventFamily::ForceAboveLimit => "force_above_limit",
            EventFamily::ForceRate => "force_rate",
            EventFamily::JointLimit => "joint_limit",
            EventFamily::ModelMismatch => "model_mismatch",
            EventFamily::ExternalMoment => "external_moment",
            EventFamily::Unstable => "unstable",
            EventFamily::Stall => "stall",
            EventFamily::MoveTimeout => "move_timeout",
            EventFamily::Sensor => "sensor",
            EventFamily::SolverFailure => "solver_failure",
            EventFamily::Unreachable => "unreachable",
        }
    }
}

/// One event: when, what, and the response taken.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SafetyEvent {
    /// The time of the tick that raised it, s (the caller's clock).
    pub t_s: f64,
    /// What tripped, with the contact or joint and the measured values.
    pub kind: SafetyEventKind,
    /// What the supervisor did about it.
    pub response: Response,
}
