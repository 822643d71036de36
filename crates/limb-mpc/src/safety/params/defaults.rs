//! The defaults of [`SafetyParams`] that no stated quantity fixes, each
//! with the rule it was chosen by and the set it was measured on.

#[allow(unused_imports)] // for the doc links
use super::SafetyParams;

/// Default of [`SafetyParams::max_slip_m`], m. Slip beyond the paper's
/// success criterion (Section IV-E: 1.5 cm) is harm, and the pads go on
/// slipping while the supervisor holds and then lowers the limb, so the
/// limit sits below the criterion by what slips during that response: the
/// measured limits' rule turned inward ([`MEASURED_LIMITS_RULE`]), the
/// largest limit, in steps of 1 mm, that plus twice the largest overshoot
/// past it of its slip stops stays within the criterion, with these
/// defaults enforcing on the tuning sets of both worlds (the tuning set in
/// Rapier and in MuJoCo with its contact physics drawn, the tuning
/// population in Rapier); one step above, a failure in one world settles
/// it (docs/safety_tuning.md, "Chosen").
pub const DEFAULT_SLIP_M: f64 = 0.013;

/// Default of [`SafetyParams::friction_tolerance`]: `None`, off. Measured
/// forces lean on more friction than the controller's `mu` in trials that
/// succeed without harm (docs/safety_tuning.md): no tolerance stops the
/// goals the true body cannot hold within `mu` without stopping many it can.
pub const DEFAULT_FRICTION_TOLERANCE: Option<f64> = None;

/// The measured limits' rule, for the limits no stated quantity fixes
/// ([`DEFAULT_MISMATCH_RAD`], [`DEFAULT_STALL_S`]; turned inward for the
/// harm limit [`DEFAULT_SLIP_M`]): twice the largest
/// reading over every tick of the healthy lifts of every tuning set, rounded
/// up to the limit's step, with every check measuring and none tripping. The
/// tuning sets share no goal with a reported study: `tuning.toml` (goals
/// between the paper's grid points, three stiffnesses, model mass and
/// length +/-15%, one factor at a time) in the Rapier world and in MuJoCo
/// with each trial's contact physics drawn (`examples/python/cross_world.py`),
/// and the tuning population (`population_tuning.toml`, seed 1; the
/// reported one is seed 2). `cargo run --release --example tune_safety`
/// applies it and writes docs/safety_tuning.md; a test checks that each
/// default is what it printed.
pub const MEASURED_LIMITS_RULE: &str =
    "twice the largest reading of the healthy lifts of every tuning set, rounded up";

/// The measured limits' rule ([`MEASURED_LIMITS_RULE`]) applied to the
/// largest reading over every tuning set: twice it, rounded up to a
/// multiple of `step` (the limit's resolution: 0.01 rad, 1 s, ...).
///
/// ```
/// use limb_mpc::safety::measured_limit;
/// assert_eq!(measured_limit(0.0661, 0.01), 0.14);
/// assert_eq!(measured_limit(10.656, 1.0), 22.0);
/// ```
pub fn measured_limit(largest_reading: f64, step: f64) -> f64 {
    (2.0 * largest_reading / step).ceil() * step
}

/// Default of [`SafetyParams::max_mismatch_rad`], rad: the measured limits'
/// rule ([`MEASURED_LIMITS_RULE`]), rounded up to 0.01 rad.
///
/// Measured because no stated quantity fixes it. The statistic is the
/// change over a move of the one-tick prediction error of Eq. 17's linear
/// model, and on a healthy lift that error is set by how far the limb gets
/// towards the predicted quasi-static equilibrium within one tick: the
/// settling rate of the joints' damping against the contacts' and pads'
/// compliance, which differ from world to world and are not what an
/// integrator is given (the model's declared uncertainty bounds the
/// *equilibrium's* error, which the baseline removes). What the stated
/// quantities do fix is the statistic's noise, and the threshold is widened
/// by it ([`SafetyParams::max_mismatch_rad`]).
pub const DEFAULT_MISMATCH_RAD: f64 = 0.28;

/// Default of [`SafetyParams::stall_s`], s: the measured limits' rule
/// ([`MEASURED_LIMITS_RULE`]), rounded up to 1 s. A stall holds the limb
/// where it is, quasi-statically: the other checks watch it meanwhile.
///
/// Measured because no stated quantity fixes it: on a healthy lift the
/// distance to a waypoint stops shrinking while the controller works
/// against an active constraint (a friction cone, a force bound, the
/// stability margin) and the follower's integral term or the limb's
/// settling frees it, a time set by the body and the task rather than by a
/// sensor or the model's uncertainty. Noise cannot cause a stall (the
/// statistic is the smallest distance read), so the limit needs no
/// widening.
pub const DEFAULT_STALL_S: f64 = 26.0;

/// Default of [`SafetyParams::max_external_moment_change_nm`], N m: an
/// external force as large as the smallest contact force the controller
/// resolves (the paper's `f_break`, 5 N, Eq. 13) acting at 0.4 m, a
/// segment's length (the paper's thigh 0.43 m, shank 0.41 m), on top of the
/// band the model's uncertainty and the sensors' noise allow. Set by that
/// principle, not measured.
pub const DEFAULT_EXTERNAL_MOMENT_NM: f64 = 2.0;

/// Default of [`SafetyParams::quasi_static_speed_rad_per_s`], rad/s: the
/// fastest joint speed a controller tick commands on a quasi-static lift.
/// The step limit moves a contact at most 0.01 m per axis per tick (Eq.
/// 11), `0.01 sqrt(2) * 3 Hz = 0.042 m/s`, which turns a link held 0.2 m
/// from its joint (the paper's contact distances) at 0.21 rad/s; rounded up
/// to 0.25 rad/s.
pub const DEFAULT_QUASI_STATIC_SPEED_RAD_PER_S: f64 = 0.25;

/// Default pad face width, m, when [`SafetyParams::pad_face_width_m`] is
/// empty: the simulator's effectors (`limb_sim::EffectorConfig`), 0.15 m.
pub const DEFAULT_PAD_FACE_WIDTH_M: f64 = 0.15;
