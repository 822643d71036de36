//! Sizes are checked before anything is allocated: a trajectory of 1e12
//! waypoints or a 1e6 x 1e6 QP is an error, not an abort.

use approx::abs_diff_eq;
use limb_mpc::solver::{FixedPatternQp, MAX_QP_ROWS, MAX_QP_VARS};
use limb_mpc::{MAX_WAYPOINTS, MpcError, Trajectory, Vector};

#[test]
fn huge_trajectories_are_refused() {
    let a = Vector::from_row_slice(&[0.0, 0.0]);
    for far in [1e10, 1e300, f64::MAX] {
        let b = Vector::from_row_slice(&[far, far]);
        assert!(matches!(Trajectory::new(&a, &b, 0.01), Err(MpcError::InvalidParameter { .. })), "{far}");
    }
    // The largest accepted one is built.
    let b = Vector::from_row_slice(&[0.01 * MAX_WAYPOINTS as f64 * 0.999, 0.0]);
    let t = Trajectory::new(&a, &b, 0.01).map(|t| t.waypoints().len());
    assert!(matches!(t, Ok(n) if n <= MAX_WAYPOINTS), "{t:?}");
}

#[test]
fn qp_sizes_are_bounded() {
    for (n, m) in [(0, 0), (0, 3), (3, 0), (MAX_QP_VARS + 1, 3), (3, MAX_QP_ROWS + 1), (1_000_000, 1_000_000)]
    {
        assert!(FixedPatternQp::new(n, m, Vec::new(), 100).is_err(), "{n} x {m}");
    }
    assert!(FixedPatternQp::new(2, 3, Vec::new(), 100).is_ok());
}

#[test]
fn data_that_do_not_fit_the_pattern_are_an_error_naming_why() {
    use limb_mpc::Matrix;
    use limb_mpc::solver::QpSolveError;
    // min 1/2 |x|^2 - x_0 s.t. x_0 <= 0.5 (A's second column masked out).
    let mut qp = FixedPatternQp::new(2, 1, vec![true, false], 100).unwrap();
    let p = Matrix::identity(2, 2);
    let a = Matrix::from_row_slice(1, 2, &[1.0, 0.0]);
    let out = qp.solve(&p, &[-1.0, 0.0], &a, &[0.5]).unwrap();
    assert!(abs_diff_eq!(out.x[0], 0.5, epsilon = 1e-6) && out.x[1].abs() < 1e-6, "{:?}", out.x);
    let outside = Matrix::from_row_slice(1, 2, &[1.0, 2.0]);
    let e = qp.solve(&p, &[-1.0, 0.0], &outside, &[0.5]).unwrap_err();
    assert!(matches!(e, QpSolveError::Pattern(_)) && e.to_string().contains("mask"), "{e}");
    let e = qp.solve(&Matrix::identity(3, 3), &[0.0; 3], &a, &[0.5]).unwrap_err();
    assert!(matches!(e, QpSolveError::Pattern(_)), "{e}");
}

#[test]
fn a_step_limit_that_would_make_the_qp_degenerate_is_refused() {
    use limb_mpc::{MAX_STEP_LIMIT_M, MpcParams};
    for lim in [1e10, MAX_STEP_LIMIT_M * 1.01, f64::INFINITY] {
        let p = MpcParams { step_limit_m: lim, ..MpcParams::default() };
        assert!(
            matches!(p.validate(), Err(MpcError::InvalidParameter { ref field, .. }) if field == "step_limit_m")
        );
    }
    assert!(MpcParams { step_limit_m: MAX_STEP_LIMIT_M, ..MpcParams::default() }.validate().is_ok());
}

#[test]
fn the_paper_follower_advances_one_waypoint_per_update() {
    use limb_mpc::{Advance, FollowerParams, Preset, WaypointFollower};
    let a = Vector::from_row_slice(&[0.0, 0.0]);
    let b = Vector::from_row_slice(&[0.5, 0.5]);
    // The limb at the start: the first five waypoints (0.01 to 0.05 rad
    // away) are within q_thresh (0.05 rad); the skip-ahead follower passes
    // them all at once, the paper's one per update.
    let at_goal = a.clone();
    let mut ours = WaypointFollower::new(&a, &b, FollowerParams::default()).expect("follower");
    let mut paper = WaypointFollower::new(&a, &b, Preset::Paper.follower()).expect("follower");
    assert_eq!(Preset::Paper.follower().advance, Advance::OnePerTick);
    assert_eq!(ours.update(&at_goal).expect("update").active, 5);
    for k in 1..=5 {
        assert_eq!(paper.update(&at_goal).expect("update").active, k);
    }
    // And the paper's controller sends a zero step where ours relaxes.
    assert!(!limb_mpc::MpcParams::paper().relax_on_failure);
    assert!(limb_mpc::MpcParams::recommended().relax_on_failure);
    assert_eq!(Preset::from_name("paper").expect("name"), Preset::Paper);
    assert!(Preset::from_name("papr").is_err());
}
