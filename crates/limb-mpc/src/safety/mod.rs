//! Safety on the measured state: the limits ([`SafetyParams`]), what can
//! trip ([`SafetyEvent`]) and the checks ([`SafetyMonitor`]). The
//! [`crate::Supervisor`] runs them every tick and responds.

pub mod checks;
pub mod event;
pub mod external_moment;
pub mod monitor;
pub mod params;
pub mod progress;

/// What an integrator states about its readings and its model (defined in
/// [`crate::noise`], which the controller reads as well).
pub use crate::noise;

pub use event::{EventFamily, Response, SafetyEvent, SafetyEventKind, Sensor, SensorFault};
pub use monitor::{Measurement, Prediction, SafetyMonitor, SafetyReadings};
pub use noise::{ModelUncertainty, SensorNoise};
pub use params::{
    DEFAULT_EXTERNAL_MOMENT_NM, DEFAULT_MISMATCH_RAD, DEFAULT_PAD_FACE_WIDTH_M,
    DEFAULT_QUASI_STATIC_SPEED_RAD_PER_S, DEFAULT_SLIP_M, DEFAULT_STALL_S, MEASURED_LIMITS_RULE,
    ReachabilityPolicy, SafetyParams, measured_limit,
};
pub use progress::ProgressCheck;
