//! What the paper reports, for comparison (Chow & Kemp, Section V): Table I
//! and what its text says of the goal study (Fig. 4). Written once, here;
//! the reports and `lift_leg` read it from here.

/// One row of Table I ("results from further testing with two goal
/// configurations", mean +/- sd over the nine trials of each goal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableIRow {
    /// The goal's label in the robustness study (`goal1`, `goal2`).
    pub label: &'static str,
    /// The goal, rad (Section V-B).
    pub goal_rad: [f64; 2],
    /// Successful trials, of the nine.
    pub successes: usize,
    /// Mean slip, cm: mean and sd.
    pub slip_cm: (f64, f64),
    /// Mean linear fit R^2: mean and sd (the paper does not say whether over
    /// all nine trials or the successful ones).
    pub r2: (f64, f64),
    /// Mean of each trial's largest force, N: mean and sd.
    pub mean_max_force_n: (f64, f64),
    /// Largest force over the nine trials, N.
    pub max_max_force_n: f64,
}

/// Trials per goal in Table I: three stiffness settings, three modelled
/// masses, three modelled lengths, one factor at a time.
pub const TABLE_I_TRIALS: usize = 9;

/// Table I.
pub const TABLE_I: [TableIRow; 2] = [
    TableIRow {
        label: "goal1",
        goal_rad: [0.628, 0.385],
        successes: 8,
        slip_cm: (0.51, 0.098),
        r2: (0.993, 0.005),
        mean_max_force_n: (91.996, 10.891),
        max_max_force_n: 105.025,
    },
    TableIRow {
        label: "goal2",
        goal_rad: [0.471, -0.443],
        successes: 8,
        slip_cm: (0.374, 0.120),
        r2: (0.998, 0.004),
        mean_max_force_n: (102.927, 2.121),
        max_max_force_n: 105.240,
    },
];

/// The trial of each goal that failed in the paper (Section V-B).
pub const TABLE_I_FAILURES: [&str; 2] = ["low stiffness", "modelled length +15%"];

/// Goals of the paper's goal study (Section V-A: 25 trials, each with a
/// distinct goal; the goals themselves are shown in Fig. 4 only).
pub const FIG4_GOALS: usize = 25;

/// The goal study's range of thigh goals, rad: pi/20 to pi/4, the thigh
/// angles of Fig. 4 (a reconstruction: the text lists no goals; see
/// examples/studies/goals.toml).
pub const GOAL_STUDY_THIGH_RAD: [f64; 2] = [std::f64::consts::PI / 20.0, std::f64::consts::PI / 4.0];

/// The goal study's range of shank goals, rad (Fig. 4's shank angles lie
/// within 0.6 rad of horizontal).
pub const GOAL_STUDY_SHANK_RAD: [f64; 2] = [-0.6, 0.6];

/// Largest knee angle `q_s - q_t` of a goal, rad: no goal hyperextends the
/// knee (Section V-A).
pub const GOAL_STUDY_MAX_KNEE_RAD: f64 = -0.01;

/// The robustness study's model error: modelled mass and length within
/// this fraction of the truth (Section V-B: factors 0.85, 1, 1.15).
pub const MODEL_ERROR_FRACTION: f64 = 0.15;

/// Thigh goal of which the text says (Section V-A): "With the thigh goal
/// angle set at 0.157 rad (8.995 deg), the controller failed to complete
/// the task because the red support platform prevented the goal shank
/// angles from being reached" (how many of its goals failed, Fig. 4 shows
/// only), rad.
pub const FIG4_PLATFORM_FAILED_THIGH_RAD: f64 = 0.157;

/// The text's words on [`FIG4_PLATFORM_FAILED_THIGH_RAD`] (Section V-A).
pub const FIG4_PLATFORM_FAILED_QUOTE: &str = "With the thigh goal angle set at 0.157 rad (8.995\u{b0}), the \
     controller failed to complete the task because the red support platform prevented the goal shank angles \
     from being reached.";

/// Thigh goal with three failures, also caused by the platform, rad.
pub const FIG4_THREE_FAILED_THIGH_RAD: f64 = 0.314;

/// Failures at [`FIG4_THREE_FAILED_THIGH_RAD`].
pub const FIG4_FAILURES_AT_0314: usize = 3;

/// The authors' per-movement timeout, s: their published code's
/// (`gt-ros-pkg/hrl-haptic-manip`, `hrl_lmpc/robotic_repositioning`); the
/// paper gives no timeout.
pub const AUTHORS_MOVE_TIMEOUT_S: f64 = 60.0;

/// The simulator of the paper's evaluation (Section IV-C).
pub const SIMULATOR: &str = "Gazebo 1.8.3";
