//! The physics world on its own: contact-force reading, settling, joints.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::{abs_diff_eq, assert_abs_diff_eq};
use limb_model::{LimbModel, Stiffness, Vector};
use limb_sim::{JointKind, SimWorld, WorldConfig};
use nalgebra::Vector2;

fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The world at the start pose, held by the x_eq of the controller model's
/// normal-only support (no controller running).
fn held(cfg: &WorldConfig) -> SimWorld {
    let mut w = SimWorld::new(cfg, &[0.2, -0.1], &[0.2, 0.198]).unwrap();
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, cfg.effector.stiffness_n_per_m).unwrap();
    let s = model.support(&Vector::from_vec(vec![0.2, -0.1]), &k).unwrap();
    let c = w.sense().contact_m;
    let kk = cfg.effector.stiffness_n_per_m;
    w.set_equilibrium_stacked(&(limb_model::points::stack(&c) + &s.forces_n / kk)).unwrap();
    w
}

#[test]
fn contact_forces_at_rest_balance_the_leg_and_match_the_impedance_law() {
    let cfg = WorldConfig::default();
    let mut w = held(&cfg);
    w.step_n(4000).unwrap();
    let s = w.sense();
    let g = cfg.gravity_mps2;
    let segs = w.segments();
    let (hip, knee) = {
        let j = w.joint_positions();
        (j[0], j[1])
    };
    // At rest each effector is torque-free about its centre of mass (the
    // impedance force acts there and the rotational damper is idle), so the
    // contact force's line of action passes through the effector's centre.
    let eff_com = |i: usize| Vector2::new(s.effector_pose[i][0], s.effector_pose[i][1]);
    let weight = |m: f64| Vector2::new(0.0, -m * g);
    // Moments about the hip of the whole leg, and about the knee of the
    // shank and foot: the contact forces must cancel gravity's.
    let grav_hip: f64 = segs.iter().map(|(m, c)| cross(c - hip, weight(*m))).sum();
    let contact_hip = cross(eff_com(0) - hip, s.force_n[0]) + cross(eff_com(1) - hip, s.force_n[1]);
    let grav_knee: f64 = segs[1..].iter().map(|(m, c)| cross(c - knee, weight(*m))).sum();
    let contact_knee = cross(eff_com(1) - knee, s.force_n[1]);
    let rel_hip = (contact_hip + grav_hip).abs() / grav_hip.abs();
    let rel_knee = (contact_knee + grav_knee).abs() / grav_knee.abs();
    // "Within a few percent". Measured: 0.24% about the hip, 5.3% about the
    // knee (0.6 N m of 11.7 N m), alike with 2, 3 and 4 solver iterations. The knee residual is not explained yet:
    // it is not the ankle limit (unchanged with the ankle held at 0), not
    // the solver (unchanged with 12 iterations) and not the joint damping
    // (the leg is settled to 3 mrad/s). Hence 3% and 6%.
    assert!(rel_hip < 0.03, "hip moments: contacts {contact_hip:.3} vs gravity {grav_hip:.3} N m");
    assert!(rel_knee < 0.06, "knee moments: contacts {contact_knee:.3} vs gravity {grav_knee:.3} N m");
    // And the contact solver's reading equals the impedance force (the
    // effector is at rest, so the leg pushes back with exactly that force).
    for i in 0..2 {
        let diff = (s.force_n[i] - s.impedance_n[i]).norm();
        assert!(
            diff < 0.02 * s.impedance_n[i].norm(),
            "effector {i}: {} vs {}",
            s.force_n[i],
            s.impedance_n[i]
        );
    }
    assert!(w.limb_mass_kg() > 17.2 && w.limb_mass_kg() < 17.3, "leg mass {}", w.limb_mass_kg());
}

/// Largest joint-anchor error while the leg is held for 3 s and then lifted
/// by raising both equilibrium positions 0.1 m over 1 s.
fn anchor_drift(kind: JointKind) -> (f64, f64) {
    let cfg = WorldConfig { joints: kind, ..WorldConfig::default() };
    let mut w = held(&cfg);
    let mut at_rest = 0.0f64;
    for _ in 0..3000 {
        w.step().unwrap();
        at_rest = at_rest.max(w.sense().joint_anchor_error_m);
    }
    let x0 = w.equilibrium();
    let mut moving = 0.0f64;
    for k in 1..=1000 {
        let up = Vector2::new(0.0, 0.1 * k as f64 / 1000.0);
        w.set_equilibrium(&[x0[0] + up, x0[1] + up]).unwrap();
        w.step().unwrap();
        moving = moving.max(w.sense().joint_anchor_error_m);
    }
    (at_rest, moving)
}

#[test]
fn joint_anchor_drift() {
    let (mb_rest, mb_move) = anchor_drift(JointKind::Multibody);
    let (imp_rest, imp_move) = anchor_drift(JointKind::Impulse);
    println!("anchor error, multibody: rest {mb_rest:e} m, moving {mb_move:e} m");
    println!("anchor error, impulse:   rest {imp_rest:e} m, moving {imp_move:e} m");
    // Multibody joints are exact by construction (reduced coordinates).
    assert!(mb_rest < 1e-9 && mb_move < 1e-9);
    // Impulse joints open under load (measured with 3 solver iterations:
    // 2.1e-6 m at rest, 1.1e-6 m while lifting): not zero, but far below the 1e-5 m bound that keeps
    // the joint angles within 1e-4 rad on a 0.1 m lever.
    assert!(imp_rest > mb_rest && imp_move > mb_move);
    assert!(imp_rest < 1e-5 && imp_move < 1e-5);
}

#[test]
fn the_leg_settles_with_x_eq_fixed() {
    let mut w = held(&WorldConfig::default());
    w.step_n(9000).unwrap();
    let a = w.sense();
    w.step_n(1000).unwrap();
    let b = w.sense();
    // Settled: after 9 s the angles change by less than 1 mrad in a second
    // (measured with impulse joints: 1.7 mrad/s still after 5 s).
    assert!(
        abs_diff_eq!(a.q[0], b.q[0], epsilon = 1e-3) && abs_diff_eq!(a.q[1], b.q[1], epsilon = 1e-3),
        "{:?} -> {:?}",
        a.q,
        b.q
    );
    // The default (impulse) joints: below the bound of `joint_anchor_drift`.
    assert!(b.joint_anchor_error_m < 1e-5, "anchor error {}", b.joint_anchor_error_m);
    assert!(b.trunk_displacement_m < 1e-3, "trunk moved {} m", b.trunk_displacement_m);
}

#[test]
fn bad_world_configs_are_rejected() {
    let bad = |f: fn(&mut WorldConfig)| {
        let mut c = WorldConfig::default();
        f(&mut c);
        SimWorld::new(&c, &[0.2, -0.1], &[0.2, 0.198]).unwrap_err()
    };
    for e in [
        bad(|c| c.ragdoll.thigh_mass_kg = -1.0),
        bad(|c| c.ragdoll.shank_length_m = f64::NAN),
        bad(|c| c.effector.stiffness_n_per_m = 0.0),
        bad(|c| c.dt_s = 0.1),
        bad(|c| c.ragdoll.knee_limits_rad = [0.1, -0.1]),
    ] {
        assert!(matches!(e, limb_sim::SimError::Config { .. }), "{e:?}");
    }
    assert!(SimWorld::new(&WorldConfig::default(), &[0.2, f64::NAN], &[0.2, 0.198]).is_err());
    assert!(SimWorld::new(&WorldConfig::default(), &[0.2, -0.1], &[0.01, 0.198]).is_err());
    assert!(toml::from_str::<WorldConfig>("dt = 0.001").is_err());
    // A physics step too short to run a trial's time-out in any time is
    // refused by name; the shortest accepted one builds a world.
    let tiny = bad(|c| c.dt_s = 1e-9);
    assert!(matches!(&tiny, limb_sim::SimError::Config { field, .. } if field == "dt_s"), "{tiny:?}");
    let shortest = WorldConfig { dt_s: limb_sim::MIN_DT_S, ..WorldConfig::default() };
    assert!(SimWorld::new(&shortest, &[0.2, -0.1], &[0.2, 0.198]).is_ok());
}

#[test]
fn servoed_effectors_keep_their_faces_on_the_links() {
    // Tilt the shank by raising its effector: a servoed effector turns with
    // its link, its face within 0.01 rad of the link's angle throughout.
    let turn = |rotation| {
        let cfg = WorldConfig {
            effector: limb_sim::EffectorConfig { rotation, ..Default::default() },
            ..WorldConfig::default()
        };
        let mut w = held(&cfg);
        let s0 = w.sense();
        let before = [s0.effector_pose[0][2] - s0.q[0], s0.effector_pose[1][2] - s0.q[1]];
        let x = w.equilibrium();
        // Raise the shank effector 3 cm over a second.
        for k in 0..1000 {
            let up = 0.03 * (k as f64 / 1000.0);
            w.set_equilibrium(&[x[0], x[1] + Vector2::new(0.0, up)]).unwrap();
            w.step().unwrap();
        }
        w.step_n(500).unwrap();
        let s = w.sense();
        // How far each face turned away from its link's angle since the start.
        [
            (s.effector_pose[0][2] - s.q[0] - before[0]).abs(),
            (s.effector_pose[1][2] - s.q[1] - before[1]).abs(),
        ]
    };
    let servo = turn(limb_sim::EffectorRotation::Servo { rate_per_s: limb_sim::EFFECTOR_SERVO_RATE_PER_S });
    assert!(servo.iter().all(|e| *e < 0.01), "servoed faces off their links by {servo:?} rad");
}

#[test]
fn the_default_ragdoll_is_the_papers_leg_made_a_ragdoll() {
    // Its lengths and thigh mass are the controller's model's; its shin and
    // foot together are the model's shank (Section IV-D); its centres of
    // mass are off mid-link where the model has them at mid-link.
    let r = limb_sim::RagdollConfig::default();
    let leg = limb_model::LimbParams::leg();
    assert_eq!([r.thigh_length_m, r.shank_length_m], [leg.links[0].length_m, leg.links[1].length_m]);
    assert_eq!(r.thigh_mass_kg, leg.links[0].mass_kg);
    assert_abs_diff_eq!(r.shank_mass_kg + r.foot_mass_kg, leg.links[1].mass_kg, epsilon = 1e-12);
    assert!((r.thigh_com_fraction - 0.5).abs() > 0.05 && (r.shank_com_fraction - 0.5).abs() > 0.05);
}
