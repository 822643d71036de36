//! The 3D safety layer: whether a pose can be held (`spatial_holding`:
//! its forces balance gravity inside every limit, and it answers no where
//! a limit cannot be met), and the 3D checks (`SpatialMonitor`): quiet on
//! a held leg, each check raised by the reading it is about.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{Matrix, SpatialModel, Vector};
use limb_mpc::safety::checks::contact::lost_ticks;
use limb_mpc::spatial::{
    SpatialEffectors, SpatialHolding, SpatialMonitor, SpatialQpParams, SpatialReading, spatial_holding,
    tangent_basis,
};
use limb_mpc::{SafetyEventKind, SafetyParams};
use nalgebra::Vector3;

fn leg() -> (SpatialModel, SpatialEffectors, Matrix) {
    (SpatialModel::leg(), SpatialEffectors::one_per_contact(2), Matrix::identity(6, 6) * 1000.0)
}

/// The leg with each pad a patch of two points 7.5 cm either side of its
/// centre line, each on half the effector's 1000 N/m.
fn leg_with_patches() -> (SpatialModel, SpatialEffectors, Matrix) {
    let e = SpatialEffectors::patches(2, 2).unwrap();
    let k = e.shared_stiffness(&[1000.0, 1000.0]).unwrap();
    (SpatialModel::leg().with_patches(0.075).unwrap(), e, k)
}

fn ranges() -> Vec<[f64; 2]> {
    limb_model::spatial::LEG3D_RANGES_RAD.to_vec()
}

fn params() -> SpatialQpParams {
    SpatialQpParams { mu: 0.5, joint_limits_rad: ranges(), ..SpatialQpParams::default() }
}

#[test]
fn a_holdable_poses_forces_balance_gravity_inside_every_limit() {
    let (m, e, k) = leg();
    let p = params();
    for q in [[0.3, 0.0, 0.0, -0.2], [0.5, 0.2, 0.1, -0.4], [0.4, -0.2, 0.0, -0.5]] {
        let q = Vector::from_row_slice(&q);
        let SpatialHolding::Holdable { forces_n, .. } = spatial_holding(&m, &e, &k, &q, &p).unwrap() else {
            panic!("{q} not holdable")
        };
        let residual = m.gravity(&q).unwrap() - m.contact_jacobian(&q).unwrap().transpose() * &forces_n;
        assert!(residual.amax() < 1e-6, "{residual}");
        for (i, n) in m.normals(&q).unwrap().iter().enumerate() {
            let f = Vector3::from_iterator(forces_n.fixed_rows::<3>(3 * i).iter().copied());
            let (t1, t2) = tangent_basis(n);
            let normal = -n.dot(&f);
            assert!(normal >= p.f_break_n - 1e-6 && normal <= p.f_discomfort_n + 1e-6, "{normal}");
            assert!(t1.dot(&f).hypot(t2.dot(&f)) <= p.mu * normal + 1e-6);
        }
    }
}

#[test]
fn a_pose_no_forces_can_hold_is_refused() {
    let (m, e, k) = leg();
    let q = Vector::from_row_slice(&[0.3, 0.0, 0.0, -0.2]);
    // The thigh pad alone carries more than 40 N at this pose.
    let weak = SpatialQpParams { f_discomfort_n: 40.0, ..params() };
    assert_eq!(spatial_holding(&m, &e, &k, &q, &weak).unwrap(), SpatialHolding::NoForces);
    // Abducted and turned, point pads must push sideways: not without
    // friction. Patches can: pressing one side of a pad harder turns the
    // thigh about its own axis with normal forces alone.
    let q = Vector::from_row_slice(&[0.5, 0.2, 0.1, -0.4]);
    assert!(spatial_holding(&m, &e, &k, &q, &params()).unwrap().is_holdable());
    let slippery = SpatialQpParams { mu: 1e-4, ..params() };
    assert_eq!(spatial_holding(&m, &e, &k, &q, &slippery).unwrap(), SpatialHolding::NoForces);
    let (mp, ep, kp) = leg_with_patches();
    assert!(spatial_holding(&mp, &ep, &kp, &q, &slippery).unwrap().is_holdable());
    // Out of its range.
    let q = Vector::from_row_slice(&[0.3, 0.9, 0.0, -0.2]);
    assert_eq!(spatial_holding(&m, &e, &k, &q, &params()).unwrap(), SpatialHolding::OutOfRange { joint: 1 });
}

/// The leg on patches held at a pose by the least-norm forces, its pads
/// where the model holds them.
fn held() -> (Vector, Vector, Vector) {
    let (m, e, k) = leg_with_patches();
    let q = Vector::from_row_slice(&[0.3, 0.0, 0.0, -0.2]);
    let SpatialHolding::Holdable { forces_n, .. } = spatial_holding(&m, &e, &k, &q, &params()).unwrap()
    else {
        panic!()
    };
    let x = m.contact_positions(&q).unwrap();
    let pads =
        Vector::from_fn(6, |r, _| 0.5 * (x[3 * (2 * (r / 3)) + r % 3] + x[3 * (2 * (r / 3) + 1) + r % 3]));
    (q, forces_n, pads)
}

fn monitor(safety: SafetyParams, k: f64) -> SpatialMonitor {
    let (m, e, _) = leg_with_patches();
    let k = e.shared_stiffness(&[k, k]).unwrap();
    SpatialMonitor::new(m, e, k, ranges(), 150.0, safety).unwrap()
}

#[test]
fn the_monitor_is_quiet_on_a_held_leg_and_raises_each_check_on_its_reading() {
    let (q, f, pads) = held();
    let mut mon = monitor(SafetyParams::default(), 1000.0);
    let read = |mon: &mut SpatialMonitor, q: &Vector, f: &Vector, pads: &Vector| {
        mon.check(SpatialReading { q, forces_n: f, pads_m: pads }).unwrap()
    };
    for _ in 0..5 {
        assert_eq!(read(&mut mon, &q, &f, &pads), vec![]);
    }
    // A force limit below the thigh pad's force.
    let mut low_limit =
        monitor(SafetyParams { max_normal_force_n: vec![20.0], ..SafetyParams::default() }, 1000.0);
    let ev = read(&mut low_limit, &q, &f, &pads);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::ForceAboveLimit { contact: 0, .. })), "{ev:?}");
    // The shank pad unloaded: raised on the contact check's last tick (8 at
    // the default, realistic sensing).
    let mut off = f.clone();
    off.rows_mut(6, 6).scale_mut(0.01);
    let ticks = lost_ticks(&SafetyParams::default());
    for _ in 1..ticks {
        assert!(read(&mut mon, &q, &off, &pads).is_empty());
    }
    let ev = read(&mut mon, &q, &off, &pads);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::ContactLost { contact: 1, .. })), "{ev:?}");
    // A pad 2 cm from where the model holds it.
    let mut moved = pads.clone();
    moved[0] += 0.02;
    let ev = read(&mut monitor(SafetyParams::default(), 1000.0), &q, &f, &moved);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::Slip { contact: 0, .. })), "{ev:?}");
    // The hip's abduction past its range.
    let mut past = q.clone();
    past[1] = 0.6;
    let ev = read(&mut monitor(SafetyParams::default(), 1000.0), &past, &f, &pads);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::JointLimit { upper: true, .. })), "{ev:?}");
    // Effectors too soft to hold the roll: the measured state is unstable.
    let mut soft = monitor(SafetyParams::default(), 10.0);
    let ticks = SafetyParams::default().unstable_ticks;
    for t in 1..=ticks {
        let ev = read(&mut soft, &q, &f, &pads);
        assert_eq!(
            ev.iter().any(|e| matches!(e, SafetyEventKind::Unstable { .. })),
            t == ticks,
            "tick {t}: {ev:?}"
        );
    }
    // Bad readings are errors naming the field.
    let err = mon.check(SpatialReading { q: &q, forces_n: &Vector::zeros(3), pads_m: &pads }).unwrap_err();
    assert!(err.to_string().contains("reading"), "{err}");
    let nan = Vector::from_element(12, f64::NAN);
    let err = mon.check(SpatialReading { q: &q, forces_n: &nan, pads_m: &pads }).unwrap_err();
    assert!(err.to_string().contains("forces_n"), "{err}");
}

#[test]
fn the_holding_test_refuses_bad_input_by_name() {
    let (m, e, k) = leg();
    let err =
        spatial_holding(&m, &SpatialEffectors::patches(2, 2).unwrap(), &k, &Vector::zeros(4), &params())
            .unwrap_err()
            .to_string();
    assert!(err.contains("effectors"), "{err}");
    let err = spatial_holding(&m, &e, &k, &Vector::zeros(2), &params()).unwrap_err().to_string();
    assert!(err.contains('q') || err.contains("joint"), "{err}");
}
