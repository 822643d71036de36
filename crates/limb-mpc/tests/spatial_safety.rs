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
use limb_mpc::{Prediction, SafetyEventKind, SafetyParams, Sensor, SensorFault, SensorNoise};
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
    // One clock for every monitor here: each sees it advance by a tick.
    // Each reading differs from the last by a nanometre or a nanoradian, as
    // a live sensor's never repeat bit for bit.
    let clock = std::cell::Cell::new(0.0f64);
    let read = |mon: &mut SpatialMonitor, q: &Vector, f: &Vector, pads: &Vector| {
        clock.set(clock.get() + 1.0 / 3.0);
        let live = |v: &Vector| v.add_scalar(1e-9 * (3.0 * clock.get()).round());
        let (q, f, pads) = (live(q), live(f), live(pads));
        let reading = SpatialReading {
            t_s: clock.get(),
            prediction: Prediction::Restart,
            q: &q,
            forces_n: &f,
            pads_m: &pads,
            pressure_along_m: None,
        };
        mon.check(reading).unwrap()
    };
    for _ in 0..5 {
        assert_eq!(read(&mut mon, &q, &f, &pads), vec![]);
    }
    // What the checks read: the pads where the model holds them, leaning
    // within the holding test's cone, a stable state, nothing to compare
    // the angles with.
    let r = *mon.readings();
    assert!(r.slip_m < 1e-6 && r.mismatch_rad.is_none(), "{r:?}");
    assert!(r.friction_ratio > 0.0 && r.friction_ratio <= params().mu * (1.0 + 1e-6), "{r:?}");
    assert!(r.stability_nm_per_rad.is_some_and(|s| s > 0.0), "{r:?}");
    // A force limit below the thigh pad's force.
    let mut low_limit =
        monitor(SafetyParams { max_normal_force_n: vec![20.0], ..SafetyParams::default() }, 1000.0);
    let ev = read(&mut low_limit, &q, &f, &pads);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::ForceAboveLimit { contact: 0, .. })), "{ev:?}");
    // The shank pad unloaded: raised on the contact check's last tick (8 at
    // the default, realistic sensing). Under a leg that does not move, an
    // unloaded pad is also a moment the model does not explain: that check
    // is off here, and has its own test.
    let mut mon =
        monitor(SafetyParams { max_external_moment_change_nm: None, ..SafetyParams::default() }, 1000.0);
    let mut off = f.clone();
    off.rows_mut(6, 6).scale_mut(0.01);
    let ticks = lost_ticks(&SafetyParams::default());
    for _ in 1..ticks {
        assert!(read(&mut mon, &q, &off, &pads).is_empty());
    }
    let ev = read(&mut mon, &q, &off, &pads);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::ContactLost { contact: 1, .. })), "{ev:?}");
    // A pad 2 cm from where the model holds it: a slip read by exact
    // sensors; within what the default (realistic) sensors' noise and
    // biases alone can read of the thigh pad's drift (its own test below),
    // not one; 10 cm is one whatever the sensors.
    let exact = SafetyParams { sensor_noise: SensorNoise::NONE, ..SafetyParams::default() };
    let mut moved = pads.clone();
    moved[0] += 0.02;
    let ev = read(&mut monitor(exact.clone(), 1000.0), &q, &f, &moved);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::Slip { contact: 0, .. })), "{ev:?}");
    let ev = read(&mut monitor(SafetyParams::default(), 1000.0), &q, &f, &moved);
    assert!(!ev.iter().any(|e| matches!(e, SafetyEventKind::Slip { .. })), "{ev:?}");
    moved[0] += 0.08;
    let ev = read(&mut monitor(SafetyParams::default(), 1000.0), &q, &f, &moved);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::Slip { contact: 0, .. })), "{ev:?}");
    // The hip's abduction past its range, read by exact sensors (the
    // realistic ones' band has its own test below).
    let mut past = q.clone();
    past[1] = 0.6;
    let ev = read(&mut monitor(exact, 1000.0), &past, &f, &pads);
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
    // Readings of the wrong size are errors naming the field.
    let err = mon
        .check(SpatialReading {
            t_s: 0.0,
            prediction: Prediction::Restart,
            q: &q,
            forces_n: &Vector::zeros(3),
            pads_m: &pads,
            pressure_along_m: None,
        })
        .unwrap_err();
    assert!(err.to_string().contains("reading"), "{err}");
    let err = mon
        .check(SpatialReading {
            t_s: 0.0,
            prediction: Prediction::Restart,
            q: &q,
            forces_n: &f,
            pads_m: &pads,
            pressure_along_m: Some(&[0.0]),
        })
        .unwrap_err();
    assert!(err.to_string().contains("pressure_along_m"), "{err}");
    // Non-finite forces are a sensor fault, as in the plane.
    let nan = Vector::from_element(12, f64::NAN);
    let mut mon = monitor(SafetyParams::default(), 1000.0);
    let ev = mon
        .check(SpatialReading {
            t_s: 0.0,
            prediction: Prediction::Restart,
            q: &q,
            forces_n: &nan,
            pads_m: &pads,
            pressure_along_m: None,
        })
        .unwrap();
    assert_eq!(
        ev,
        vec![SafetyEventKind::Sensor { sensor: Sensor::Forces, fault: SensorFault::NonFinite }],
        "{ev:?}"
    );
}

/// The drift and joint-range checks' bands against the sensors' errors
/// they are told, by sampling: readings of a held leg through angles
/// biased within their bound and noisy, pad positions noisy (the realistic
/// sensing's figures) raise neither check in 2000 ticks, while the same
/// readings with the shank pad moved by twice the band's width raise a
/// slip, and a knee read past its range by more than its band a joint
/// limit.
#[test]
fn noise_and_biases_of_the_stated_size_raise_no_drift_or_joint_range_event() {
    use rand::{Rng, SeedableRng};
    use rand_distr::StandardNormal;
    let (q, f, pads) = held();
    let noise = SensorNoise::REALISTIC;
    let p = SafetyParams { sensor_noise: noise, ..SafetyParams::default() };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut t = 0.0;
    let mut tick =
        |mon: &mut SpatialMonitor, q: &Vector, pads: &Vector, rng: &mut rand_chacha::ChaCha8Rng| {
            t += 1.0 / 3.0;
            let qn = q.map(|v| v + noise.angle_rad * rng.sample::<f64, _>(StandardNormal));
            let pn = pads.map(|v| v + noise.position_m * rng.sample::<f64, _>(StandardNormal));
            let fnz = f.map(|v| v + noise.force_n * rng.sample::<f64, _>(StandardNormal));
            mon.check(SpatialReading {
                t_s: t,
                prediction: Prediction::Restart,
                q: &qn,
                forces_n: &fnz,
                pads_m: &pn,
                pressure_along_m: None,
            })
            .unwrap()
        };
    let mut widest = 0.0f64;
    for trial in 0..20 {
        // Each trial's biases, at their bound's corners.
        let bias =
            Vector::from_fn(4, |j, _| if (trial >> j) & 1 == 1 { 1.0 } else { -1.0 } * noise.angle_bias_rad);
        let biased = &q + &bias;
        let mut mon = monitor(p.clone(), 1000.0);
        for _ in 0..100 {
            let ev = tick(&mut mon, &biased, &pads, &mut rng);
            assert!(
                !ev.iter()
                    .any(|e| matches!(e, SafetyEventKind::Slip { .. } | SafetyEventKind::JointLimit { .. })),
                "{ev:?}"
            );
            widest = widest.max(mon.readings().slip_m);
        }
    }
    // The noise did read drifts beyond the exact sensors' limit: the band
    // is what kept them quiet.
    assert!(widest > p.max_slip_m, "largest drift read {widest}");
    let mut slipped = pads.clone();
    slipped[3] += 0.1;
    let mut mon = monitor(p.clone(), 1000.0);
    let ev = tick(&mut mon, &q, &slipped, &mut rng);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::Slip { contact: 1, .. })), "{ev:?}");
    let mut straight = q.clone();
    straight[3] = ranges()[3][1]
        + p.joint_limit_tolerance_rad
        + 2.0 * (noise.sigmas * noise.angle_rad + noise.angle_bias_rad);
    let ev = tick(&mut monitor(p.clone(), 1000.0), &straight, &pads, &mut rng);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::JointLimit { upper: true, .. })), "{ev:?}");
}

#[test]
fn the_monitor_raises_frozen_and_jumping_readings_and_nothing_else_of_their_tick() {
    let (q, f, pads) = held();
    let p = SafetyParams::default();
    let read = |mon: &mut SpatialMonitor, t: usize, q: &Vector, f: &Vector, pads: &Vector| {
        let reading = SpatialReading {
            t_s: t as f64 / 3.0,
            prediction: Prediction::Restart,
            q,
            forces_n: f,
            pads_m: pads,
            pressure_along_m: None,
        };
        mon.check(reading).unwrap()
    };
    let frozen = |ev: &[SafetyEventKind], sensor: Sensor| {
        ev.iter().any(|e| matches!(e, SafetyEventKind::Sensor { sensor: s, fault: SensorFault::Frozen { .. } } if *s == sensor))
    };
    // The same forces, bit for bit, from the first tick: raised on the
    // `frozen_ticks`-th, while the angles and pads still move.
    let mut mon = monitor(p.clone(), 1000.0);
    for t in 1..=p.frozen_ticks {
        let live = |v: &Vector| v.add_scalar(1e-9 * t as f64);
        let ev = read(&mut mon, t, &live(&q), &f, &live(&pads));
        assert_eq!(frozen(&ev, Sensor::Forces), t == p.frozen_ticks, "tick {t}: {ev:?}");
        assert!(!frozen(&ev, Sensor::JointAngles) && !frozen(&ev, Sensor::ContactPositions), "{ev:?}");
    }
    // A joint coordinate jumping faster than a limb moves, then a pad: each
    // raised alone (not as slip or a joint limit), and measured from the
    // last sane tick.
    let mut mon = monitor(p.clone(), 1000.0);
    assert!(read(&mut mon, 1, &q, &f, &pads).is_empty());
    let jump = p.max_joint_speed_rad_per_s / 3.0 * 1.5;
    let mut jumped = q.clone();
    jumped[0] += jump;
    let ev = read(&mut mon, 2, &jumped, &f.add_scalar(1e-9), &pads.add_scalar(1e-9));
    assert!(
        matches!(
            ev.as_slice(),
            [SafetyEventKind::Sensor { sensor: Sensor::JointAngles, fault: SensorFault::Jump { .. } }]
        ),
        "{ev:?}"
    );
    let mut moved = pads.clone();
    // (Two ticks after the last sane one: 1.5 times the limit over them.)
    moved[0] += p.max_contact_speed_m_per_s * 2.0 / 3.0 * 1.5;
    let ev = read(&mut mon, 3, &q.add_scalar(2e-9), &f.add_scalar(2e-9), &moved);
    assert!(
        matches!(
            ev.as_slice(),
            [SafetyEventKind::Sensor { sensor: Sensor::ContactPositions, fault: SensorFault::Jump { .. } }]
        ),
        "{ev:?}"
    );
    // Back to the held readings: sane again, nothing raised.
    let ev = read(&mut mon, 4, &q.add_scalar(3e-9), &f.add_scalar(3e-9), &pads.add_scalar(3e-9));
    assert!(ev.is_empty(), "{ev:?}");
}

/// The pads' forces scaled by `s` (the shank pad's alone when `shank`).
fn scaled(f: &Vector, s: f64, shank: bool) -> Vector {
    let mut out = f.clone();
    let (start, len) = if shank { (6, 6) } else { (0, 12) };
    out.rows_mut(start, len).scale_mut(s);
    out
}

#[test]
fn the_monitor_raises_force_rates_and_mismatched_predictions() {
    let (q, f, pads) = held();
    let exact = SafetyParams { sensor_noise: limb_mpc::SensorNoise::NONE, ..SafetyParams::default() };
    // Each reading moves by a nanounit per second of its time, as a live
    // sensor's never repeat bit for bit.
    let read = |mon: &mut SpatialMonitor, t: f64, prediction: Prediction<'_>, f: &Vector| {
        let live = |v: &Vector| v.add_scalar(1e-12 * (1e3 * t).round());
        let (q, f, pads) = (live(&q), live(f), live(&pads));
        mon.check(SpatialReading {
            t_s: t,
            prediction,
            q: &q,
            forces_n: &f,
            pads_m: &pads,
            pressure_along_m: None,
        })
        .unwrap()
    };
    // The shank pad's force (~50 N) up by 60% in 0.1 s: ~300 N/s and
    // more, past the 300 N/s limit; the same change over a whole second is
    // a lift's.
    let shank_n = |f: &Vector| -> f64 { f[7] + f[10] };
    let rise = scaled(&f, 1.6, true);
    let rate = (shank_n(&rise) - shank_n(&f)) / 0.1;
    assert!(rate > exact.max_force_rate_n_per_s, "{rate} N/s");
    let mut mon = monitor(exact.clone(), 1000.0);
    assert!(read(&mut mon, 0.0, Prediction::Restart, &f).is_empty());
    let ev = read(&mut mon, 0.1, Prediction::Restart, &rise);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::ForceRate { contact: 1, .. })), "{ev:?}");
    let mut slow = monitor(exact.clone(), 1000.0);
    assert!(read(&mut slow, 0.0, Prediction::Restart, &f).is_empty());
    assert!(read(&mut slow, 1.0, Prediction::Restart, &rise).is_empty());
    // A force rising into its limit before the next tick: the thigh pad's
    // vertical force 120 N then 140 N a third of a second later (its
    // normal force a little more) is on course for 160 N by the next.
    let limit = SafetyParams { max_normal_force_n: vec![150.0, 150.0], ..exact.clone() };
    let mut near = monitor(limit, 1000.0);
    let thigh_n = f[1] + f[4];
    let (a, b) = (scaled(&f, 120.0 / thigh_n, false), scaled(&f, 140.0 / thigh_n, false));
    assert!(read(&mut near, 0.0, Prediction::Restart, &a).is_empty());
    let ev = read(&mut near, 1.0 / 3.0, Prediction::Restart, &b);
    assert!(ev.iter().any(|e| matches!(e, SafetyEventKind::ForceAboveLimit { contact: 0, .. })), "{ev:?}");
    // Predictions that were right, then off by 0.3 rad in the abduction:
    // the window's change passes max_mismatch_rad once the window holds it.
    let mut mm = monitor(exact.clone(), 1000.0);
    let (window, baseline) = (exact.mismatch_ticks, exact.mismatch_baseline_ticks);
    let mut off = q.clone();
    off[1] -= 0.3;
    let mut first = None;
    for k in 0..(baseline + window) {
        let pq = if k < baseline { &q } else { &off };
        let ev = read(&mut mm, k as f64 / 3.0, Prediction::Angles(pq), &f);
        if first.is_none() && ev.iter().any(|e| matches!(e, SafetyEventKind::ModelMismatch { joint: 1, .. }))
        {
            first = Some(k);
        }
    }
    // The window's mean change reaches 0.3 w'/w after w' wrong ticks: past
    // the default limit at the window's third tick of three.
    assert!((0.2..0.3).contains(&limb_mpc::safety::DEFAULT_MISMATCH_RAD));
    assert_eq!(first, Some(baseline + window - 1));
    // A clock that does not advance is a sensor fault; a prediction must
    // have the angles' length.
    let mut clock = monitor(exact, 1000.0);
    assert!(read(&mut clock, 1.0, Prediction::Restart, &f).is_empty());
    let stale = SpatialReading {
        t_s: 1.0,
        prediction: Prediction::Restart,
        q: &q,
        forces_n: &f,
        pads_m: &pads,
        pressure_along_m: None,
    };
    let ev = clock.check(stale).unwrap();
    assert!(
        ev.contains(&SafetyEventKind::Sensor { sensor: Sensor::Time, fault: SensorFault::TimeNotAdvancing }),
        "{ev:?}"
    );
    let short = Vector::zeros(2);
    let bad = SpatialReading {
        t_s: 2.0,
        prediction: Prediction::Angles(&short),
        q: &q,
        forces_n: &f,
        pads_m: &pads,
        pressure_along_m: None,
    };
    assert!(clock.check(bad).unwrap_err().to_string().contains("prediction"));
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

#[test]
fn a_moment_the_model_does_not_explain_is_raised_and_one_its_band_allows_is_not() {
    // The held leg's readings repeated (a nanounit apart each tick, as a
    // live sensor's): quiet. Then, the leg unmoved, a change of J^T f that
    // G does not make. Pressing the shank pad harder is one a centre of
    // pressure anywhere along the 15 cm pads could explain up to tens of
    // N m at the hip (their forces' moments per metre of shift times 7.5
    // cm, at each end): not raised at 60 N. A roll moment across the thigh
    // pad's face (its two points pressing unequally, the pad's force
    // unchanged) is one no shift along the link explains: raised on its
    // first tick when past the band, never when a tenth of the margin.
    // With the centre of pressure along each face measured (an F/T
    // sensor's), the harder shank pad is raised too.
    let (m, _, _) = leg_with_patches();
    let (q, f, pads) = held();
    let p = SafetyParams::default();
    let normals = m.normals(&q).unwrap();
    let edited = |points: [(usize, f64); 2]| {
        let mut out = f.clone();
        for (i, extra_n) in points {
            for r in 0..3 {
                out[3 * i + r] -= extra_n * normals[i][r];
            }
        }
        out
    };
    let start = p.external_moment_baseline_ticks + 3;
    let run_with = |changed: &Vector, along: Option<&[f64]>| {
        let mut mon = monitor(p.clone(), 1000.0);
        let mut raised = Vec::new();
        for t in 0..start + 6 {
            let now = if t >= start { changed.clone() } else { f.clone() };
            let live = |v: &Vector| v.add_scalar(1e-9 * t as f64);
            let (q, now, pads) = (live(&q), live(&now), live(&pads));
            let reading = SpatialReading {
                t_s: t as f64 / 3.0,
                prediction: Prediction::Restart,
                q: &q,
                forces_n: &now,
                pads_m: &pads,
                pressure_along_m: along,
            };
            for e in mon.check(reading).unwrap() {
                if let SafetyEventKind::ExternalMoment { joint, change_nm, bound_nm } = e {
                    raised.push((t, joint, change_nm, bound_nm));
                }
            }
        }
        raised
    };
    let run = |changed: &Vector| run_with(changed, None);
    let harder = edited([(2, 30.0), (3, 30.0)]);
    assert_eq!(run(&harder), vec![], "a harder shank pad");
    let measured = run_with(&harder, Some(&[0.0, 0.0]));
    assert!(measured.first().is_some_and(|(t, _, c, b)| *t == start + 1 && c.abs() > *b), "{measured:?}");
    let rolled = run(&edited([(0, 40.0), (1, -40.0)]));
    assert!(
        rolled.first().is_some_and(|(t, joint, c, b)| *t == start && *joint == 2 && c.abs() > *b),
        "{rolled:?}"
    );
    assert_eq!(run(&edited([(0, 0.5), (1, -0.5)])), vec![], "a tenth of the margin");
}
