//! [`SafetyParams`]: the limits the [`crate::Supervisor`] watches on the
//! *measured* state, with where each default comes from.
//!
//! - `defaults`: the defaults measured on the tuning sets, each with its
//!   rule;
//! - `validate`: [`SafetyParams::validate`] and
//!   [`SafetyParams::validate_for`].

mod defaults;
mod validate;

pub use defaults::{
    DEFAULT_EXTERNAL_MOMENT_NM, DEFAULT_FRICTION_TOLERANCE, DEFAULT_MISMATCH_RAD, DEFAULT_PAD_FACE_WIDTH_M,
    DEFAULT_QUASI_STATIC_SPEED_RAD_PER_S, DEFAULT_SLIP_M, DEFAULT_STALL_S, MEASURED_LIMITS_RULE,
    measured_limit,
};

use serde::{Deserialize, Serialize};

use crate::noise::{ModelUncertainty, SensorNoise};

/// What the supervisor does when a task's goal, or a pose on its path,
/// cannot be held statically ([`crate::Reachability`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReachabilityPolicy {
    /// Refuse the task before the first command: the limb is not moved.
    #[default]
    Refuse,
    /// Go as far along the path as is reachable: each move stops at the last
    /// reachable pose on its path, the rest of the task follows from there.
    GoAsFarAsReachable,
    /// Do not check (the controller's own constraints still apply).
    Off,
}

/// Limits on the measured state. Unknown keys are errors; missing keys take
/// the defaults below, each documented with its source. Counts of ticks are
/// controller ticks (3 Hz in the paper, so 3 ticks are 1 s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyParams {
    /// A contact is failing when its compressive normal force stays below
    /// this, less the stated sensing's band, for
    /// [`SafetyParams::contact_lost_ticks`] ticks, N
    /// ([`crate::safety::checks::contact::lost_below_n`] derives the band: none for
    /// exact readings, half of this at most). Default 5 N, the paper's
    /// `f_break` (Eq. 13): the controller keeps every predicted force above
    /// it. It is also the force at which the simulator counts a contact as
    /// held (its harm criteria), read on true forces, without a band.
    pub contact_min_normal_n: f64,
    /// Ticks below [`SafetyParams::contact_min_normal_n`] before the contact
    /// counts as failing, at least. Default 2 (2/3 s at 3 Hz): a single low
    /// reading is a transient, two are reported within 1 s. Noisy sensing
    /// against a small threshold needs more, and the check counts them
    /// ([`crate::safety::checks::contact::lost_ticks`] derives how many: 8
    /// at the realistic sensing and 5 N).
    pub contact_lost_ticks: usize,
    /// Largest drift of a contact along its link since the task started, m.
    /// Default [`DEFAULT_SLIP_M`], below the paper's slip criterion by what
    /// slips during the response. A measured slip
    /// ([`crate::Measurement::slip_m`]) is compared as it is; a slip the
    /// monitor estimates from the contact positions and the angles is
    /// widened by `sigmas` of its noise (the position's noise, and the
    /// angles' through the contact's offset from the link's axis and the
    /// proximal links' lengths, for a difference of two readings), so that
    /// noise alone stops no lift. That widening is outward: at the default
    /// noise it is ~3 cm for a shank pad, so with an estimated slip the
    /// harm criterion holds only to within it, and an integrator who needs
    /// the criterion measures the slip (a pad-mounted sensor) or reduces the
    /// angle noise (`Supervisor::with_angle_filter`).
    pub max_slip_m: f64,
    /// Friction check: a contact whose measured tangential-to-normal force
    /// ratio exceeds the controller's `mu` (Eq. 12) by more than this for
    /// [`SafetyParams::friction_ticks`] ticks is an event (the pads lean on
    /// friction the controller was not told to trust). `None` disables it.
    /// Default [`DEFAULT_FRICTION_TOLERANCE`]. Its statistic's noise is
    /// `sigma_f sqrt(1 + ratio^2) / f_n`: large exactly when the normal
    /// force is small, which is why the ratio is not computed below
    /// [`SafetyParams::contact_min_normal_n`].
    pub friction_tolerance: Option<f64>,
    /// Ticks above the friction limit before the event. Default 2, as
    /// [`SafetyParams::contact_lost_ticks`]: one reading is a transient.
    pub friction_ticks: usize,
    /// Largest compressive normal force of each contact, N, one per contact
    /// (so that a shin can be given less than a thigh). Empty means the
    /// controller's `f_discomfort` (150 N in the paper) for every contact.
    pub max_normal_force_n: Vec<f64>,
    /// Largest rate of change of a measured normal force, N/s. Default
    /// 300 N/s: the controller moves an effector by at most its step limit
    /// per tick (0.01 m along each axis), which with the stiffest effectors of
    /// the paper (2000 N/m) changes a spring force by at most
    /// `2000 * 0.01 * sqrt(2) = 28 N` per 1/3 s tick, 85 N/s; 300 N/s is
    /// more than three times that, a blow or a collision rather than a lift.
    /// Widened by `sigmas` of the rate's noise, `sqrt(2) sigma_f / dt`
    /// (4.2 N/s at 1 N and 3 Hz).
    pub max_force_rate_n_per_s: f64,
    /// A measured joint angle beyond one of the controller's joint limits
    /// (`MpcParams::joint_limits`; for the leg the knee's upper limit is the
    /// hyperextension limit) by more than this is an event, rad. Default
    /// 0.02 rad, twice the paper's goal threshold (0.01 rad): the QP keeps
    /// the *predicted* angles inside the limits, and the measured ones lag
    /// or overshoot them by a few mrad. Widened by `sigmas` of the noise of
    /// a limit's value, `sqrt(2) sigma_q` (a relative angle is the
    /// difference of two measured ones).
    pub joint_limit_tolerance_rad: f64,
    /// Model mismatch: the error of the controller's prediction (measured
    /// angles less `StepResult::predicted_q` of the tick before), averaged
    /// over [`SafetyParams::mismatch_ticks`] ticks, changes from its mean
    /// over the [`SafetyParams::mismatch_baseline_ticks`] before by more than
    /// this, rad. `None` disables the check.
    /// Default [`DEFAULT_MISMATCH_RAD`] (which says how it was chosen).
    /// Widened by `sigmas` of the statistic's noise: each error reads two
    /// noisy angles (the prediction starts from the last reading), and the
    /// statistic is a difference of means over `w` and `b` ticks,
    /// `sqrt(2) sigma_q sqrt(1/w + 1/b)` (0.0082 rad at 0.01 rad of noise).
    pub max_mismatch_rad: Option<f64>,
    /// Window of the mismatch check, ticks. Default 3 (1 s at 3 Hz).
    pub mismatch_ticks: usize,
    /// Ticks before the window whose mean error is the baseline, so that a
    /// wrong model's steady prediction bias (a 15% length error biases the
    /// settled-pose prediction by ~0.1 rad on the paper's Goal 1) is not a
    /// mismatch. Default 9 (3 s): the check starts 4 s into a move.
    pub mismatch_baseline_ticks: usize,
    /// External moment: the smallest change of the joint moments that the
    /// measured forces exert beyond what the model's gravity and passive
    /// moments need, `tau_ext = J(q, p)^T f - g(q) - h(q)` (the residual of
    /// Eq. 6 at rest; what a person resisting, a push or an obstacle adds)
    /// worth a stop, N m, *above* the band that the sensors' noise, the
    /// model's declared uncertainty and the pads' geometry allow
    /// (`safety::external_moment` derives the band). Default
    /// [`DEFAULT_EXTERNAL_MOMENT_NM`]. `None` disables the check.
    pub max_external_moment_change_nm: Option<f64>,
    /// Window of the external-moment check, quasi-static ticks. Default 1:
    /// a change is reported on the first tick it is measured.
    pub external_moment_ticks: usize,
    /// Quasi-static ticks at the start of each phase whose mean is the
    /// external-moment anchor. Default 3 (1 s at 3 Hz): the anchor's noise
    /// adds `sqrt(1 + 1/3) = 1.15` times a tick's to the comparison, and
    /// the check is blind for that long after each phase starts.
    pub external_moment_baseline_ticks: usize,
    /// Quasi-static gate of the external-moment check: a tick counts when
    /// no joint moves faster than this, rad/s, beyond its noise. Default
    /// [`DEFAULT_QUASI_STATIC_SPEED_RAD_PER_S`].
    pub quasi_static_speed_rad_per_s: f64,
    /// Quasi-static gate: no normal force changes faster than this, N/s,
    /// beyond its noise. Default 85 N/s, the fastest a tick's step can
    /// change a spring force (see [`SafetyParams::max_force_rate_n_per_s`]).
    pub quasi_static_force_rate_n_per_s: f64,
    /// The limb's largest joint damping, N m s/rad: the moment a
    /// quasi-static tick may still carry is this times the gate's speed.
    /// Default 1 N m s/rad, the simulator ragdoll's (a robot integrator
    /// sets the limb's; [`SafetyParams::for_limb`] reads a description's).
    pub joint_damping_nms_per_rad: f64,
    /// Each pad's face width, m, one per contact: without a measured
    /// centre of pressure a force may act anywhere on the face. Empty
    /// means [`DEFAULT_PAD_FACE_WIDTH_M`] for every pad.
    pub pad_face_width_m: Vec<f64>,
    /// The noise of the readings, from which every check's noise band
    /// follows. Default [`SensorNoise::REALISTIC`].
    pub sensor_noise: SensorNoise,
    /// How far the model may be from the limb. Default
    /// [`ModelUncertainty::TABLE_I`].
    pub model_uncertainty: ModelUncertainty,
    /// The measured state is statically unstable when the smallest
    /// eigenvalue of the potential's Hessian (`LimbModel::stability` of the
    /// controller's model at the measured angles and forces) stays below
    /// this for [`SafetyParams::unstable_ticks`] ticks, N m/rad. Default 0:
    /// below zero the equilibrium branch folds. `None` disables the check.
    /// The measured stability reads noisy angles and forces: a reading
    /// counts as below the margin only when it is below by more than
    /// `sigmas` of its noise, propagated to first order from
    /// [`SafetyParams::sensor_noise`] (its change for a one-sigma change of
    /// each angle and each force axis, in quadrature).
    pub min_measured_stability_nm_per_rad: Option<f64>,
    /// Ticks of measured instability before the event. Default 2.
    pub unstable_ticks: usize,
    /// A move stalls when neither a new waypoint is reached nor the distance
    /// to the active one shrinks by [`SafetyParams::stall_progress_rad`] for
    /// this long, s. Default [`DEFAULT_STALL_S`]. Its statistic is the
    /// smallest distance read so far: angle noise makes a reading closer
    /// than the truth as often as farther, and a closer one resets the
    /// clock, so noise delays a stall and never causes one.
    pub stall_s: f64,
    /// Progress that resets the stall clock, rad. Default 0.002 rad, a fifth
    /// of the paper's waypoint spacing `q_step` (0.01 rad).
    pub stall_progress_rad: f64,
    /// Longest single move of the task, s. Default 60 s, the authors'
    /// per-movement timeout. `None` disables it.
    pub move_timeout_s: Option<f64>,
    /// A sensor channel (joint angles, contact positions, forces) that
    /// repeats exactly the same reading for this many ticks is frozen.
    /// Default 3 (1 s at 3 Hz): a live sensor's noise never repeats a
    /// floating-point reading bit for bit.
    pub frozen_ticks: usize,
    /// Largest joint speed a reading may imply, rad/s. Default 10 rad/s,
    /// above the fastest voluntary knee extension (~ 7-9 rad/s in kicking
    /// studies); a limb resting on compliant supports moves far slower, so a
    /// faster jump is a sensor fault.
    pub max_joint_speed_rad_per_s: f64,
    /// Largest contact-point speed a reading may imply, m/s. Default 3 m/s:
    /// 10 rad/s at the end of a 0.3 m lever.
    pub max_contact_speed_m_per_s: f64,
    /// A faulty sensor must read sanely for this many ticks before the
    /// supervisor leaves its hold and lowers the limb. Default 3.
    pub sensor_recovery_ticks: usize,
    /// Relaxed or zero steps in a row before the solver counts as failing.
    /// Default 3 (1 s at 3 Hz).
    pub solver_failure_ticks: usize,
    /// After a force, contact, joint, mismatch, external-moment or solver
    /// event the limb is held at the last safe equilibrium this long before
    /// it is lowered, s.
    /// Default 1 s: long enough for a transient (a cough, a twitch) to pass.
    pub hold_before_retreat_s: f64,
    /// What to do with a goal that cannot be held statically.
    pub reachability: ReachabilityPolicy,
    /// Whether events act (default true). `false`: observing only, the
    /// controller running as if unsupervised: every check still reads the
    /// measured state and records its events (with [`crate::Response::None`];
    /// a stall, a timeout or a solver failure streak once each), but no
    /// event holds, retreats or refuses, the reachability check is skipped,
    /// and each tick sends the controller's own step (the preset `paper`,
    /// [`SafetyParams::observing`]; a shadow run on a robot).
    pub enforce: bool,
    /// Friction reserve of the reachability test, in [0, 1). Default 0: the
    /// friction cone itself (Eq. 12 with the controller's `mu`). The
    /// controller's own reserve absorbs the error of its first-order force
    /// prediction; a pose is refused only when the model says it cannot be
    /// held at all. (With the controller's 10% reserve, two poses that the
    /// simulator's leg is held at, Goal 2 with a 15% heavier model and
    /// [0.314, -0.6], would be refused 0.01 rad before the goal.)
    pub reachability_friction_reserve: f64,
    /// Stability margin of the reachability test, N m/rad. Default 0: a pose
    /// that no admissible forces hold in a stable equilibrium (the fold of
    /// docs/controller.md). `None`: no stability requirement.
    pub reachability_min_stability_nm_per_rad: Option<f64>,
}

impl Default for SafetyParams {
    fn default() -> Self {
        Self {
            contact_min_normal_n: 5.0,
            contact_lost_ticks: crate::reserve::DEFAULT_CONTACT_LOST_TICKS,
            max_slip_m: DEFAULT_SLIP_M,
            friction_tolerance: DEFAULT_FRICTION_TOLERANCE,
            friction_ticks: 2,
            max_normal_force_n: Vec::new(),
            max_force_rate_n_per_s: 300.0,
            joint_limit_tolerance_rad: 0.02,
            max_mismatch_rad: Some(DEFAULT_MISMATCH_RAD),
            mismatch_ticks: 3,
            mismatch_baseline_ticks: 9,
            max_external_moment_change_nm: Some(DEFAULT_EXTERNAL_MOMENT_NM),
            external_moment_ticks: 1,
            external_moment_baseline_ticks: 3,
            quasi_static_speed_rad_per_s: DEFAULT_QUASI_STATIC_SPEED_RAD_PER_S,
            quasi_static_force_rate_n_per_s: 85.0,
            joint_damping_nms_per_rad: 1.0,
            pad_face_width_m: Vec::new(),
            sensor_noise: SensorNoise::REALISTIC,
            model_uncertainty: ModelUncertainty::TABLE_I,
            min_measured_stability_nm_per_rad: Some(0.0),
            unstable_ticks: 2,
            stall_s: DEFAULT_STALL_S,
            stall_progress_rad: 0.002,
            move_timeout_s: Some(60.0),
            frozen_ticks: 3,
            max_joint_speed_rad_per_s: 10.0,
            max_contact_speed_m_per_s: 3.0,
            sensor_recovery_ticks: 3,
            solver_failure_ticks: 3,
            hold_before_retreat_s: 1.0,
            reachability: ReachabilityPolicy::Refuse,
            reachability_friction_reserve: 0.0,
            reachability_min_stability_nm_per_rad: Some(0.0),
            enforce: true,
        }
    }
}

impl SafetyParams {
    /// The defaults observing only ([`SafetyParams::enforce`] off): what
    /// the preset `paper` runs, the paper's controller without this
    /// project's supervisor.
    pub fn observing() -> Self {
        Self { enforce: false, ..Self::default() }
    }

    /// These limits fitted to a limb: its pads' smallest normal force
    /// (`LimbDescription::min_normal_force_n`), when it has one, as the
    /// force below which a contact counts as failing, the same force the
    /// controller keeps them at ([`crate::MpcParams::for_limb`]).
    /// Also each pad's face width and the joints' largest damping, where
    /// the description gives them.
    pub fn for_limb(self, limb: &limb_model::LimbDescription) -> Self {
        let widths: Option<Vec<f64>> = limb.effectors.iter().map(|e| e.face_width_m).collect();
        let damping = limb
            .joints
            .iter()
            .filter_map(|j| j.damping_nms_per_rad)
            .fold(None, |a: Option<f64>, d| Some(a.map_or(d, |a| a.max(d))));
        Self {
            contact_min_normal_n: limb.min_normal_force_n.unwrap_or(self.contact_min_normal_n),
            pad_face_width_m: match widths {
                Some(w) if w.len() == limb.contacts.len() => w,
                _ => self.pad_face_width_m.clone(),
            },
            joint_damping_nms_per_rad: damping.unwrap_or(self.joint_damping_nms_per_rad),
            ..self
        }
    }

    /// Pad `i`'s face width, m ([`SafetyParams::pad_face_width_m`]).
    pub fn pad_face_width(&self, i: usize) -> f64 {
        self.pad_face_width_m.get(i).copied().unwrap_or(DEFAULT_PAD_FACE_WIDTH_M)
    }

    /// The friction check's limit on the measured tangential-to-normal force
    /// ratio for a controller with friction coefficient `mu`: `mu` plus
    /// [`SafetyParams::friction_tolerance`], or `None` when the check is off.
    pub fn max_friction_ratio(&self, mu: f64) -> Option<f64> {
        self.friction_tolerance.map(|t| mu + t)
    }

    /// The normal-force limit of each contact, N: the list, or `f_discomfort_n`
    /// for every contact when the list is empty.
    pub fn normal_force_limits_n(&self, num_contacts: usize, f_discomfort_n: f64) -> Vec<f64> {
        if self.max_normal_force_n.is_empty() {
            vec![f_discomfort_n; num_contacts]
        } else {
            self.max_normal_force_n.clone()
        }
    }
}
