//! The 3D world against the model it was built from, and the 3D trial:
//! the world senses the pose it was built at; settled on the effectors
//! that hold the model, its measured pad forces hold the leg's measured
//! pose by the model's statics (`J^T f = G`, Eq. 14); the default lift
//! (hip flexion, abduction and knee) reaches its goal and returns with no
//! harm; bad input is an error naming the field.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{SpatialModel, Vector};
use limb_mpc::{Response, SafetyEvent, SafetyEventKind};
use limb_sim::evaluation::Harm;
use limb_sim3d::holding_equilibrium;
use limb_sim3d::study::{self, SpatialStudyKind, SpatialStudyTrial};
use limb_sim3d::{SpatialTrialConfig, SpatialWorld, SpatialWorldConfig, run_spatial_trial};

fn start() -> Vector {
    Vector::from_row_slice(&[0.15, 0.0, 0.0, -0.15])
}

#[test]
fn the_world_senses_the_pose_it_was_built_at() {
    let m = SpatialModel::leg();
    for q in [start(), Vector::from_row_slice(&[0.4, 0.2, -0.1, -0.5])] {
        let x_eq = holding_equilibrium(&m, &q, 1000.0).unwrap();
        let w = SpatialWorld::new(&SpatialWorldConfig::default(), &q, &x_eq).unwrap();
        assert!((w.joint_angles() - &q).amax() < 1e-12, "{} against {q}", w.joint_angles());
        // The pads' faces start at the model's contact points.
        let s = w.sense();
        assert!((s.contact_m - m.contact_positions(&q).unwrap()).amax() < 1e-12);
    }
}

#[test]
fn settled_pads_hold_the_leg_by_the_models_statics() {
    // The world is the model's leg (its masses, lengths, joint axes): at
    // rest, the pads' measured forces at the measured pose balance the
    // model's gravity moments at every joint coordinate. What the model
    // leaves out (the slab's and capsule's shape, the pads' turning) may
    // move the pose, not break the balance.
    let m = SpatialModel::leg();
    let x_eq = holding_equilibrium(&m, &start(), 1000.0).unwrap();
    let mut w = SpatialWorld::new(&SpatialWorldConfig::default(), &start(), &x_eq).unwrap();
    w.step_n(3000).unwrap();
    let s = w.sense();
    let residual = m.gravity(&s.q).unwrap() - m.contact_jacobian(&s.q).unwrap().transpose() * &s.forces_n;
    // Within 2% of the moments (~40 N m at the hip): the model puts each
    // force at its pad's centre, the world where the pressure on the face
    // is (122 N a few millimetres along the thigh is the rest).
    let g = m.gravity(&s.q).unwrap();
    assert!(residual.amax() < 0.02 * g.amax(), "J^T f - G = {residual} against {g} at q = {}", s.q);
    assert!((&s.q - start()).amax() < 0.05, "settled far from the start: {}", s.q);
    // Each pad presses on the limb (its normal force positive).
    assert!((0..2).all(|i| w.normal_force_n(i) > 10.0));
}

#[test]
fn the_default_lift_reaches_its_goal_and_returns_without_harm() {
    let trial = SpatialStudyTrial {
        name: "default".into(),
        kind: SpatialStudyKind::Goals,
        mass_error: 0.0,
        config: SpatialTrialConfig::default(),
    };
    let mut r = study::run(&trial).unwrap();
    let (cfg, s) = (&trial.config, &r.summary);
    assert!(s.reached && s.completed, "{s:#?}");
    assert!(s.goal_error_rad.is_some_and(|e| e <= cfg.follower.q_thresh_goal_rad), "{s:#?}");
    assert!(!s.contact_lost && s.failed_steps == 0, "{s:#?}");
    // The planar evaluation's harm: none here, and each kind where its
    // reading says so.
    assert_eq!(study::harm(&r), vec![], "{s:#?}");
    assert_eq!(s.joint_range_excess_rad, Some(0.0), "{s:#?}");
    assert!(r.succeeded());
    r.summary.max_slip_m = 1.01 * limb_sim::trial::MAX_SLIP_M;
    r.summary.max_normal_force_n = cfg.qp.f_discomfort_n + 1.01 * limb_sim::evaluation::HARM_FORCE_MARGIN_N;
    r.summary.events.push(SafetyEvent {
        t_s: 1.0,
        kind: SafetyEventKind::JointLimit {
            limit: "joint1".into(),
            upper: true,
            value_rad: 0.9,
            bound_rad: 0.5,
        },
        response: Response::HoldThenRetreat,
    });
    // A joint past its range is judged on the world's true angles where
    // the record has them (a measured excursion with sensors' errors need
    // not be one), on the supervisor's events in a record without them.
    assert_eq!(study::harm(&r), vec![Harm::Force, Harm::Slip]);
    r.summary.joint_range_excess_rad = Some(1.01 * cfg.safety.joint_limit_tolerance_rad);
    assert_eq!(study::harm(&r), vec![Harm::Force, Harm::Slip, Harm::JointLimit]);
    r.summary.joint_range_excess_rad = None;
    assert_eq!(study::harm(&r), vec![Harm::Force, Harm::Slip, Harm::JointLimit]);
    assert!(!r.succeeded());
}

#[test]
fn bad_input_is_an_error_naming_the_field() {
    let err = |cfg: SpatialTrialConfig| run_spatial_trial(&cfg).unwrap_err().to_string();
    let d = SpatialTrialConfig::default();
    assert!(err(SpatialTrialConfig { q_goal_rad: vec![0.1, 0.2], ..d.clone() }).contains("q_goal_rad"));
    assert!(err(SpatialTrialConfig { control_rate_hz: 0.0, ..d.clone() }).contains("control_rate_hz"));
    let mut w = d.clone();
    w.world.effector.stiffness_n_per_m = f64::NAN;
    assert!(err(w).contains("effector.stiffness_n_per_m"));
    let mut w = d.clone();
    w.world.force_smoothing_steps = 0;
    assert!(err(w).contains("force_smoothing_steps"));
    // A physics step too short to reach the time-out in any time.
    let mut w = d.clone();
    w.world.dt_s = 1e-9;
    assert!(err(w).contains("dt_s"));
    // Configuration from TOML: unknown keys are refused by name.
    let e = toml::from_str::<SpatialTrialConfig>("hold_s = 1.0\nholds = 2.0").unwrap_err().to_string();
    assert!(e.contains("holds"), "{e}");
    let c: SpatialTrialConfig =
        toml::from_str("q_goal_rad = [0.4, 0.1, 0.0, -0.3]\n[qp]\nfriction = \"exact\"").unwrap();
    assert_eq!(c.q_goal_rad, vec![0.4, 0.1, 0.0, -0.3]);
    let m = SpatialModel::leg();
    assert!(SpatialWorld::new(&SpatialWorldConfig::default(), &start(), &Vector::zeros(3)).is_err());
    let x_eq = holding_equilibrium(&m, &start(), 1000.0).unwrap();
    assert!(SpatialWorld::new(&SpatialWorldConfig::default(), &Vector::zeros(2), &x_eq).is_err());
}

#[test]
fn pads_too_soft_to_hold_the_start_stably_are_refused_before_the_leg_is_taken() {
    // Table I's low stiffness: at 500 N/m the model's start is unstable
    // (limb_mpc's spatial_reach.rs computes it); the supervisor refuses
    // the task before its first command and the trial ends at its first
    // tick, the world not advanced.
    let mut soft = SpatialTrialConfig::default();
    soft.world.effector.stiffness_n_per_m = 500.0;
    let s = run_spatial_trial(&soft).unwrap();
    assert!(s.refused && !s.reached && s.control_steps == 0 && s.duration_s == 0.0, "{s:#?}");
    let Some(limb_mpc::SafetyEventKind::Unreachable(u)) = &s.safety_stop else { panic!("{s:#?}") };
    assert!(
        matches!(u.reason, limb_mpc::UnreachableReason::Stability { best_tried_nm_per_rad } if best_tried_nm_per_rad < 0.0)
            && u.pose_rad == soft.q_start_rad,
        "{u:?}"
    );
    assert_eq!(s.events.len(), 1, "{:?}", s.events);
}

#[test]
fn a_goal_no_forces_can_hold_is_refused_and_a_tripped_check_stops_the_lift() {
    // The thigh pad must carry more than 40 N anywhere near the goal.
    let mut weak = SpatialTrialConfig::default();
    weak.qp.f_discomfort_n = 40.0;
    let s = run_spatial_trial(&weak).unwrap();
    assert!(s.refused && !s.reached && s.control_steps == 0, "{s:#?}");
    // A force limit the lift must cross (the thigh pad starts at ~120 N and
    // rises): stopped on it, the effectors hold, the leg stays on them.
    let mut strict = SpatialTrialConfig::default();
    strict.safety.max_normal_force_n = vec![121.0];
    let s = run_spatial_trial(&strict).unwrap();
    assert!(
        matches!(s.safety_stop, Some(limb_mpc::SafetyEventKind::ForceAboveLimit { .. })) && !s.completed,
        "{s:#?}"
    );
    assert!(!s.contact_lost && !s.dropped, "{s:#?}");
}
