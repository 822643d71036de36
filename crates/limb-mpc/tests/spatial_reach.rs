//! Whether a 3D task may begin (`first_unreachable`, and the
//! `SpatialSupervisor` that refuses on it): a start the pads cannot hold in
//! a stable equilibrium at either end of the model's stated mass band is
//! refused before any command, as is a goal the model cannot be held at;
//! the band's ends bound it (the stability is concave in the mass scale);
//! observing only or with the check off nothing is refused; what the 3D
//! check cannot do is an error naming the field.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{Matrix, SpatialModel, Vector};
use limb_mpc::spatial::{
    SpatialController, SpatialEffectors, SpatialHolding, SpatialMeasurement, SpatialMethod, SpatialMonitor,
    SpatialQpParams, SpatialSupervisor, first_unreachable, spatial_holding,
};
use limb_mpc::{
    Command, FollowerParams, ModelUncertainty, Outcome, ReachabilityPolicy, Response, SafetyEventKind,
    SafetyParams, Task, UnreachableReason,
};

const START: [f64; 4] = [0.15, 0.0, 0.0, -0.15];
const GOAL: [f64; 4] = [0.45, 0.0, 0.0, -0.3];

fn qp() -> SpatialQpParams {
    SpatialQpParams {
        mu: 0.5,
        joint_limits_rad: limb_model::spatial::LEG3D_RANGES_RAD.to_vec(),
        ..SpatialQpParams::default()
    }
}

fn pads() -> (SpatialModel, SpatialEffectors) {
    (SpatialModel::leg().with_patches(0.075).unwrap(), SpatialEffectors::patches(2, 2).unwrap())
}

fn controller(k_n_per_m: f64, qp: SpatialQpParams) -> SpatialController {
    let (m, e) = pads();
    let k = e.shared_stiffness(&[k_n_per_m, k_n_per_m]).unwrap();
    SpatialController::new(m, e, k, qp, SpatialMethod::WarmActiveSet).unwrap()
}

fn task(goal: &[f64]) -> Task {
    Task::lift_and_return(
        &Vector::from_row_slice(&START),
        &Vector::from_row_slice(goal),
        1.0,
        FollowerParams::default(),
    )
    .unwrap()
}

/// The least-norm holding forces' stability of the leg with its masses
/// times `s`, straight from `spatial_holding` (not through the check).
fn stability(k_n_per_m: f64, s: f64, q: &[f64]) -> f64 {
    let (m, e) = pads();
    let scaled =
        SpatialModel::new(m.links().to_vec(), m.contacts().to_vec(), m.gravity_mps2().map(|g| g * s))
            .unwrap();
    let k: Matrix = e.shared_stiffness(&[k_n_per_m, k_n_per_m]).unwrap();
    match spatial_holding(&scaled, &e, &k, &Vector::from_row_slice(q), &qp()).unwrap() {
        SpatialHolding::Holdable { stability_nm_per_rad, .. } => stability_nm_per_rad,
        other => panic!("{other:?}"),
    }
}

fn supervisor(
    k_n_per_m: f64,
    goal: &[f64],
    safety: SafetyParams,
) -> Result<SpatialSupervisor, limb_mpc::MpcError> {
    let (m, e) = pads();
    let k = e.shared_stiffness(&[k_n_per_m, k_n_per_m]).unwrap();
    let monitor = SpatialMonitor::new(m, e, k, qp().joint_limits_rad, 150.0, safety).unwrap();
    SpatialSupervisor::new(controller(k_n_per_m, qp()), monitor, task(goal), Vector::zeros(6))
}

#[test]
fn soft_pads_under_the_start_are_refused_before_any_command() {
    // At 500 N/m the pads' springs are weaker than gravity's pull away
    // from the start at every mass of the band: no stable rest.
    assert!(stability(500.0, 1.0 / 1.15, &START) < 0.0);
    let u =
        first_unreachable(&controller(500.0, qp()), &task(&GOAL), &SafetyParams::default()).unwrap().unwrap();
    assert_eq!(u.phase, 0);
    assert_eq!(u.pose_rad, START.to_vec());
    assert_eq!(u.last_reachable_rad, None);
    // The worse end: the heavier leg.
    let UnreachableReason::Stability { best_tried_nm_per_rad } = u.reason else { panic!("{:?}", u.reason) };
    assert!((best_tried_nm_per_rad - stability(500.0, 1.0 / 0.85, &START)).abs() < 1e-9);
    // The supervisor refuses it at once; the first tick reports it and
    // commands nothing.
    let mut sup = supervisor(500.0, &GOAL, SafetyParams::default()).unwrap();
    assert_eq!(*sup.outcome(), Outcome::Refused);
    let (q, f, x) = (Vector::from_row_slice(&START), Vector::zeros(12), Vector::zeros(6));
    let m = SpatialMeasurement {
        t_s: 0.0,
        q: &q,
        forces_n: &f,
        pads_m: &x,
        pending_m: None,
        pressure_along_m: None,
    };
    let t = sup.tick(m).unwrap();
    assert_eq!(t.command, Command::Done { x_eq: Vector::zeros(6) });
    let refusal = t.events.iter().find(|e| matches!(e.kind, SafetyEventKind::Unreachable(_))).unwrap();
    assert_eq!(refusal.response, Response::Refuse);
    assert!(t.step.is_none() && t.task.is_none());
    let again = sup.tick(SpatialMeasurement { t_s: 1.0 / 3.0, ..m }).unwrap();
    assert!(again.events.iter().all(|e| !matches!(e.kind, SafetyEventKind::Unreachable(_))));
    // Stiffer pads hold the same task.
    assert_eq!(
        first_unreachable(&controller(2000.0, qp()), &task(&GOAL), &SafetyParams::default()).unwrap(),
        None
    );
    assert_eq!(*supervisor(2000.0, &GOAL, SafetyParams::default()).unwrap().outcome(), Outcome::Running);
}

#[test]
fn a_start_stable_only_for_the_models_own_masses_is_refused_by_the_band() {
    // 900 N/m: stable at the model's masses, not with the leg 1 / 0.85
    // times heavier.
    assert!(stability(900.0, 1.0, &START) > 0.0);
    assert!(stability(900.0, 1.0 / 0.85, &START) < 0.0);
    let c = controller(900.0, qp());
    let banded = first_unreachable(&c, &task(&GOAL), &SafetyParams::default()).unwrap().unwrap();
    assert!(matches!(banded.reason, UnreachableReason::Stability { .. }), "{banded:?}");
    let exact = SafetyParams {
        model_uncertainty: ModelUncertainty { mass_fraction: 0.0, ..ModelUncertainty::TABLE_I },
        ..SafetyParams::default()
    };
    assert_eq!(first_unreachable(&c, &task(&GOAL), &exact).unwrap(), None);
    // No stability requirement: nothing to refuse for.
    let any = SafetyParams { reachability_min_stability_nm_per_rad: None, ..SafetyParams::default() };
    assert_eq!(first_unreachable(&c, &task(&GOAL), &any).unwrap(), None);
}

#[test]
fn the_bands_ends_bound_the_stability_inside_it() {
    // The module's claim: the stability is concave in the mass scale, so
    // its least over the band is at an end. Checked on a grid of scales.
    for k in [500.0, 900.0, 2000.0] {
        let (a, b) = (1.0 / 1.15, 1.0 / 0.85);
        let (fa, fb) = (stability(k, a, &START), stability(k, b, &START));
        for i in 1..20 {
            let s = a + (b - a) * f64::from(i) / 20.0;
            let chord = fa + (fb - fa) * (s - a) / (b - a);
            assert!(stability(k, s, &START) >= chord - 1e-6, "K {k}, s {s}");
        }
    }
}

#[test]
fn a_goal_the_model_cannot_be_held_at_is_refused_with_the_pose_before_it() {
    // Hip flexion past its range.
    let goal = [2.5, 0.0, 0.0, -0.3];
    let u = first_unreachable(&controller(1000.0, qp()), &task(&goal), &SafetyParams::default())
        .unwrap()
        .unwrap();
    assert_eq!(u.reason, UnreachableReason::JointLimit { limit: "joint0".into() });
    assert_eq!((u.phase, u.pose_rad.clone()), (0, goal.to_vec()));
    assert_eq!(u.last_reachable_rad, Some(START.to_vec()));
    // Abducted and turned, point pads must push sideways: not without
    // friction (the flat start rests on their normals alone). Point pads
    // leave the leg free to roll about its long axis: no stability asked.
    let (m, e) = (SpatialModel::leg(), SpatialEffectors::one_per_contact(2));
    let slippery = SpatialQpParams { mu: 1e-4, ..qp() };
    let points =
        SpatialController::new(m, e, Matrix::identity(6, 6) * 1000.0, slippery, SpatialMethod::WarmActiveSet)
            .unwrap();
    let goal = [0.5, 0.2, 0.1, -0.4];
    let any = SafetyParams { reachability_min_stability_nm_per_rad: None, ..SafetyParams::default() };
    let u = first_unreachable(&points, &task(&goal), &any).unwrap().unwrap();
    assert_eq!((u.pose_rad, u.reason), (goal.to_vec(), UnreachableReason::FrictionCone));
    // Pads that may press only lightly cannot carry the leg anywhere: the
    // start is the first pose refused.
    let light = SpatialQpParams { f_discomfort_n: 10.0, ..qp() };
    let u = first_unreachable(&controller(1000.0, light), &task(&GOAL), &SafetyParams::default())
        .unwrap()
        .unwrap();
    assert_eq!((u.phase, u.reason, u.last_reachable_rad), (0, UnreachableReason::NormalBounds, None));
}

#[test]
fn observing_or_with_the_check_off_nothing_is_refused_and_the_unsupported_policy_is_an_error() {
    for safety in [
        SafetyParams { enforce: false, ..SafetyParams::default() },
        SafetyParams { reachability: ReachabilityPolicy::Off, ..SafetyParams::default() },
    ] {
        assert_eq!(*supervisor(500.0, &GOAL, safety).unwrap().outcome(), Outcome::Running);
    }
    let shorten =
        SafetyParams { reachability: ReachabilityPolicy::GoAsFarAsReachable, ..SafetyParams::default() };
    let err = supervisor(1000.0, &GOAL, shorten).unwrap_err().to_string();
    assert!(err.contains("safety.reachability"), "{err}");
    let unbounded = SafetyParams {
        model_uncertainty: ModelUncertainty { mass_fraction: 1.0, ..ModelUncertainty::TABLE_I },
        ..SafetyParams::default()
    };
    let err = supervisor(1000.0, &GOAL, unbounded).unwrap_err().to_string();
    assert!(err.contains("safety.model_uncertainty.mass_fraction"), "{err}");
}
