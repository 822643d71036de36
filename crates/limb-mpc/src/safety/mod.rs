//! Safety on the measured state: the limits ([`SafetyParams`]), what can
//! trip ([`SafetyEvent`]) and the checks ([`SafetyMonitor`]). The
//! [`crate::Supervisor`] runs them every tick and responds.

pub mod event;
pub mod monitor;
pub mod params;

pub use event::{Response, SafetyEvent, SafetyEventKind, Sensor, SensorFault};
pub use monitor::{Measurement, Prediction, SafetyMonitor, SafetyReadings};
pub use params::{DEFAULT_MISMATCH_RAD, DEFAULT_SLIP_M, DEFAULT_STALL_S, ReachabilityPolicy, SafetyParams};
