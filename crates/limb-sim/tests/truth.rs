//! The true body as a model (`true_limb`) against the world it describes, and
//! the true-body reachability of a trial's task.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use approx::abs_diff_eq;
use limb_model::{Stiffness, Vector};
use limb_mpc::UnreachableReason;
use limb_sim::{BodyDistribution, SimWorld, TrialConfig, TrueReach, true_limb, true_reachability};
use nalgebra::Vector2;

fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The world of `cfg` built at `q0`, its effectors' equilibria where
/// `model`'s normal-only support at `q0` puts them, after `steps` physics
/// steps.
fn held_by_support(cfg: &TrialConfig, model: &limb_model::LimbModel, q0: [f64; 2], steps: usize) -> SimWorld {
    let mut w = SimWorld::new(&cfg.world, &q0, &cfg.contact_distances_m).unwrap();
    let k = Stiffness::isotropic(2, cfg.world.effector.stiffness_n_per_m).unwrap();
    let s = model.support(&Vector::from_column_slice(&q0), &k).unwrap();
    let c = w.sense().contact_m;
    let kk = cfg.world.effector.stiffness_n_per_m;
    w.set_equilibrium_stacked(&(limb_model::points::stack(&c) + &s.forces_n / kk)).unwrap();
    w.step_n(steps).unwrap();
    w
}

/// Gravity's moments about the hip (whole leg) and the knee (shank and foot)
/// in the world, from the rigid bodies' own masses and centres of mass,
/// against the true model's `g(q)` at the world's pose: the model that judges
/// reachability must be the body's statics.
fn check_gravity(cfg: &TrialConfig) {
    let q0 = [0.2, -0.1];
    let model = true_limb(cfg).unwrap();
    let w = held_by_support(cfg, &model, q0, 3000);
    let q = w.sense().q;
    let segs = w.segments();
    let (hip, knee) = {
        let j = w.joint_positions();
        (j[0], j[1])
    };
    let g = cfg.world.gravity_mps2;
    let weight = |m: f64| Vector2::new(0.0, -m * g);
    // The model's g(q) is the moment gravity exerts *against* (its sign
    // convention: the torque the supports must supply), so compare with the
    // negated world moment.
    let hip_m: f64 = -segs.iter().map(|(m, c)| cross(c - hip, weight(*m))).sum::<f64>();
    let knee_m: f64 = -segs[1..].iter().map(|(m, c)| cross(c - knee, weight(*m))).sum::<f64>();
    let gq = model.gravity(&Vector::from_column_slice(&q)).unwrap();
    // The model's coordinates are absolute link angles: g_0 is the moment
    // about the hip of the thigh alone plus the shank's weight at the knee,
    // g_1 the shank's about the knee. The hip moment of the whole leg is
    // g_0 + g_1.
    let (model_hip, model_knee) = (gq[0] + gq[1], gq[1]);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    eprintln!("hip {model_hip:.3} vs {hip_m:.3}, knee {model_knee:.3} vs {knee_m:.3} N m");
    // The foot is taken at the ankle; in the world its centre of mass is
    // 0.06 m from the ankle, turned with the foot: at these poses that moves
    // the knee moment by at most 1.19 kg * 9.81 * 0.06 m * sin(0.6) = 0.4 N m
    // of ~10 N m (the default leg), hence 5%; the hip's is larger, 2%.
    assert!(rel(model_hip, hip_m) < 0.02, "hip: model {model_hip} vs world {hip_m}");
    assert!(rel(model_knee, knee_m) < 0.05, "knee: model {model_knee} vs world {knee_m}");
}

#[test]
fn the_true_model_is_the_worlds_statics() {
    check_gravity(&TrialConfig::default());
    let dist = BodyDistribution::default();
    for i in 0..3 {
        check_gravity(&dist.draw(5, i).unwrap().trial(&TrialConfig::default()));
    }
}

#[test]
fn goal_1_is_reachable_for_the_ragdoll_and_a_goal_past_the_knee_limit_is_not() {
    let cfg = TrialConfig::default();
    assert_eq!(true_reachability(&cfg).unwrap(), TrueReach::Reachable);
    // A goal past the controller's knee limit is unreachable at a joint
    // limit, on the lift (phase 0).
    let far = TrialConfig { goal_rad: vec![0.3, 0.45], ..TrialConfig::default() };
    match true_reachability(&far).unwrap() {
        TrueReach::Unreachable(u) => {
            assert_eq!(u.phase, 0);
            assert!(matches!(u.reason, UnreachableReason::JointLimit { .. }), "{:?}", u.reason);
        }
        TrueReach::Reachable => panic!("a goal past the knee limit counted as reachable"),
    }
}

#[test]
fn a_leg_four_times_as_heavy_cannot_be_held() {
    // The same goal on a ragdoll whose leg weighs 4x the default (677 N):
    // two pads of at most 150 N normal force with tangential forces inside
    // the controller's cone (mu = 0.15 on links tilted by < 0.7 rad) carry at
    // most 2 x 150 x (1 + 0.15) < 350 N. Normal bounds alone can be met
    // (with tangential forces unbounded), so the test fails at the cones.
    let mut cfg = TrialConfig::default();
    let r = &mut cfg.world.ragdoll;
    for m in [&mut r.thigh_mass_kg, &mut r.shank_mass_kg, &mut r.foot_mass_kg] {
        *m *= 4.0;
    }
    match true_reachability(&cfg).unwrap() {
        TrueReach::Unreachable(u) => {
            assert!(matches!(u.reason, UnreachableReason::FrictionCone), "{:?}", u.reason)
        }
        TrueReach::Reachable => panic!("a 4x heavy leg counted as reachable"),
    }
}

/// The world of `cfg` held by the x_eq of the gravity-only model's support
/// at `q0`, settled: the contact moments less gravity's (from the rigid
/// bodies' own masses and centres of mass) about the hip and the knee, and
/// the pose, N m and rad. What is left is what else the contacts carry.
fn held_residual(cfg: &TrialConfig, q0: [f64; 2]) -> (f64, f64, Vec<f64>) {
    let mut bare = cfg.clone();
    bare.world.ragdoll.passive = limb_model::PassiveModel::None;
    let w = held_by_support(cfg, &true_limb(&bare).unwrap(), q0, 4000);
    let s = w.sense();
    let (hip, knee) = {
        let j = w.joint_positions();
        (j[0], j[1])
    };
    let segs = w.segments();
    let weight = |m: f64| Vector2::new(0.0, -m * cfg.world.gravity_mps2);
    let eff = |i: usize| Vector2::new(s.effector_pose[i][0], s.effector_pose[i][1]);
    let hip_m = cross(eff(0) - hip, s.force_n[0])
        + cross(eff(1) - hip, s.force_n[1])
        + segs.iter().map(|(m, c)| cross(c - hip, weight(*m))).sum::<f64>();
    let knee_m = cross(eff(1) - knee, s.force_n[1])
        + segs[1..].iter().map(|(m, c)| cross(c - knee, weight(*m))).sum::<f64>();
    (hip_m, knee_m, s.q)
}

#[test]
fn the_worlds_passive_moments_are_the_models() {
    // Riener & Edrich's moments scaled by 1.5, the leg held by the same
    // effector equilibria with and without them: the contacts' extra
    // moments (beyond gravity's, at each world's own pose) are the model's
    // h at the pose the passive world settled to. At Goal 2's pose (the knee
    // flexed 52 deg) both joints carry passive moments (hip ~8 N m, knee
    // ~4.4 N m); nearer a straight knee the passive moments straighten it
    // to where the knee's is ~0.
    let q0 = [0.471, -0.443];
    let off = TrialConfig::default();
    let mut on = off.clone();
    on.world.ragdoll.passive = limb_model::PassiveModel::RienerEdrich1999;
    on.world.ragdoll.passive_scale = 1.5;
    let (hip0, knee0, q_off) = held_residual(&off, q0);
    let (hip1, knee1, q_on) = held_residual(&on, q0);
    let h = true_limb(&on).unwrap().passive_torque(&Vector::from_column_slice(&q_on)).unwrap();
    let (dh_hip, dh_knee) = (hip1 - hip0, knee1 - knee0);
    eprintln!(
        "poses {q_off:?} {q_on:?}; hip {dh_hip:.3} vs {:.3}, knee {dh_knee:.3} vs {:.3}",
        h[0] + h[1],
        h[1]
    );
    assert!(h[1].abs() > 1.0 && (h[0] + h[1]).abs() > 1.0, "the test pose should load both joints: {h}");
    // 15%: the residual without passive moments (the knee's, ~0.4-0.6 N m,
    // tests/world.rs) changes with the pose, and the two worlds settle
    // 0.1 rad apart at the shank (measured: 5% at the hip, 9% at the knee).
    assert!((dh_hip - (h[0] + h[1])).abs() < 0.15 * (h[0] + h[1]).abs(), "hip {dh_hip} vs {}", h[0] + h[1]);
    assert!((dh_knee - h[1]).abs() < 0.15 * h[1].abs(), "knee {dh_knee} vs {}", h[1]);
}

#[test]
fn the_worlds_gravity_moments_have_their_closed_form() {
    // At the pose the world is built in (the foot at its quarter turn, its
    // centre of mass FOOT_COM_M from the ankle), with centres of mass off
    // the links' axes: G_j = g (m_j a_j + L_j M_distal), G'_j = -g m_j b_j,
    // the foot's across offset 0.06 m on the shank's G'.
    let mut cfg = TrialConfig::default();
    cfg.world.ragdoll.com_across_m = [0.02, -0.01];
    let mut w = SimWorld::new(&cfg.world, &[0.3, -0.2], &cfg.contact_distances_m).unwrap();
    // Rapier computes the bodies' mass properties in its first step (1 ms:
    // the foot turns by ~3e-5 rad, 2e-5 N m).
    w.step().unwrap();
    let r = &cfg.world.ragdoll;
    let g = cfg.world.gravity_mps2;
    let [fa, fb] = limb_sim::ragdoll::FOOT_COM_M;
    let expect = [
        [
            g * (r.thigh_mass_kg * r.thigh_com_fraction * r.thigh_length_m
                + r.thigh_length_m * (r.shank_mass_kg + r.foot_mass_kg)),
            -g * r.thigh_mass_kg * 0.02,
        ],
        [
            g * (r.shank_mass_kg * r.shank_com_fraction * r.shank_length_m
                + r.foot_mass_kg * (r.shank_length_m - fb)),
            -g * (r.shank_mass_kg * -0.01 + r.foot_mass_kg * fa),
        ],
    ];
    let got = w.gravity_moments_nm();
    for j in 0..2 {
        for k in 0..2 {
            assert!(
                abs_diff_eq!(got[j][k], expect[j][k], epsilon = 1e-3),
                "link {j} part {k}: {} vs {}",
                got[j][k],
                expect[j][k]
            );
        }
    }
}

/// Uniform draws in `[lo, hi)` from a xorshift64 stream seeded with `seed`.
fn uniform_from(seed: u64) -> impl FnMut(f64, f64) -> f64 {
    let mut state = seed;
    move |lo, hi| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        lo + (hi - lo) * (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn a_world_built_from_a_description_agrees_with_its_model_at_random_poses() {
    // Drawn bodies as descriptions: the world built from each
    // (`WorldConfig::from_limb`) and the model derived from it
    // (`LimbDescription::model`) put the contacts at the same points and
    // have the same gravity torques along the links, at poses drawn inside
    // the joint ranges and clear of the platform. (The model has no
    // centre of mass across a link; the world's across moments are checked
    // against their closed form above.)
    let dist = BodyDistribution::default();
    let mut uniform = uniform_from(0x2545_f491_4f6c_dd1d);
    for i in 0..4 {
        let body = dist.draw(7, i).unwrap().trial(&TrialConfig::default());
        let mut ragdoll = body.world.ragdoll.clone();
        ragdoll.foot_com_m = limb_sim::ragdoll::FOOT_COM_M; // the foot on the shank's axis
        let d = &body.contact_distances_m;
        let limb = ragdoll.description([d[0], d[1]], body.world.gravity_mps2);
        let (world, distances) = limb_sim::WorldConfig::from_limb(&limb).unwrap();
        assert_eq!(&distances, d);
        let model = limb.model().unwrap();
        for _ in 0..3 {
            let q0 = uniform(0.1, 0.9);
            let q = [q0, uniform((q0 - 1.2).max(-0.2), q0 - 0.05)];
            let mut w = SimWorld::new(&world, &q, &distances).unwrap();
            w.step().unwrap();
            let s = w.sense();
            let qv = Vector::from_column_slice(&s.q);
            let x = model.contact_positions(&qv).unwrap();
            for c in 0..2 {
                let err = (s.contact_m[c] - Vector2::new(x[2 * c], x[2 * c + 1])).norm();
                assert!(err < 1e-4, "body {i} q {q:?} contact {c}: {err} m apart");
            }
            let g = model.gravity(&qv).unwrap();
            let gw = w.gravity_moments_nm();
            for j in 0..2 {
                let world_along = gw[j][0] * s.q[j].cos();
                assert!(
                    (world_along - g[j]).abs() < 1e-5 * (1.0 + g[j].abs()),
                    "body {i} q {q:?} link {j}: world {world_along} vs model {}",
                    g[j]
                );
            }
        }
    }
}

#[test]
fn worlds_of_one_to_four_links_and_up_to_three_pads_agree_with_their_models() {
    // The arm, the leg's description, and chains of one, three and four
    // links with one to three pads: the world built from each description
    // and the model derived from it put the contacts at the same points and
    // have the same gravity torques, at random poses inside the joint ranges.
    let mut limbs = vec![limb_model::LimbDescription::arm(), limb_model::LimbDescription::leg()];
    use common::{contact, joint};
    let link = |name: &str, length_m: f64, mass_kg: f64| common::link(name, length_m, mass_kg, [0.05, 0.04]);
    let base = limb_model::LimbDescription::leg();
    limbs.push(limb_model::LimbDescription {
        links: vec![link("a", 0.4, 3.0)],
        joints: vec![joint(-0.3, 1.2)],
        contacts: vec![contact(0, 0.25)],
        distal_load: Some(limb_model::DistalLoad { name: "end".into(), mass_kg: 0.8 }),
        ..base.clone()
    });
    limbs.push(limb_model::LimbDescription {
        links: vec![link("a", 0.43, 9.0), link("b", 0.41, 3.8), link("c", 0.25, 1.2)],
        joints: vec![joint(-0.5, 1.8), joint(-1.6, -0.05), joint(0.2, 1.4)],
        contacts: vec![contact(0, 0.2), contact(1, 0.2), contact(2, 0.12)],
        ..base.clone()
    });
    limbs.push(limb_model::LimbDescription {
        links: vec![link("a", 0.3, 2.0), link("b", 0.3, 1.5), link("c", 0.3, 1.0), link("d", 0.3, 0.5)],
        joints: vec![joint(-0.5, 1.0), joint(-0.5, 0.5), joint(-0.5, 0.5), joint(-0.5, 0.5)],
        contacts: vec![contact(0, 0.15), contact(3, 0.15)],
        ..base
    });
    let mut uniform = uniform_from(0x9e37_79b9_7f4a_7c15);
    for limb in &limbs {
        let (world, distances) = limb_sim::WorldConfig::from_limb(limb).unwrap();
        let model = limb.model().unwrap();
        let (m, n) = (limb.links.len(), limb.contacts.len());
        let mut tried = 0;
        let mut done = 0;
        while done < 3 {
            tried += 1;
            assert!(tried < 1000, "{}: no pose clear of the platform", limb.name);
            // Absolute angles from relative ones inside each joint's range,
            // every joint clear of the platform (the pads' springs hold the
            // limb; the platform would push it off them).
            let mut q = Vec::with_capacity(m);
            for (j, jd) in limb.joints.iter().enumerate() {
                let [lo, hi] = jd.range_rad;
                let rel = uniform(lo + 0.05, hi - 0.05);
                q.push(if j == 0 { rel } else { q[j - 1] + rel });
            }
            let mut y = 0.0_f64;
            let clear = limb.links.iter().zip(&q).all(|(l, qj)| {
                y += l.length_m * qj.sin();
                y > world.leg_platform_top_m + 0.15
            });
            if !clear {
                continue;
            }
            done += 1;
            let mut w = SimWorld::new(&world, &q, &distances).unwrap();
            assert_eq!((w.num_links(), w.num_effectors()), (m, n));
            w.step().unwrap();
            let s = w.sense();
            let qv = Vector::from_column_slice(&s.q);
            let x = model.contact_positions(&qv).unwrap();
            for c in 0..n {
                let err = (s.contact_m[c] - Vector2::new(x[2 * c], x[2 * c + 1])).norm();
                assert!(err < 1e-4, "{} q {q:?} contact {c}: {err} m apart", limb.name);
            }
            let g = model.gravity(&qv).unwrap();
            let gw = w.gravity_moments_nm();
            for j in 0..m {
                let world_along = gw[j][0] * s.q[j].cos();
                assert!(
                    (world_along - g[j]).abs() < 1e-5 * (1.0 + g[j].abs()),
                    "{} q {q:?} link {j}: world {world_along} vs model {}",
                    limb.name,
                    g[j]
                );
            }
            assert_eq!(s.joint_angles_rad.len(), m + usize::from(limb.distal_load.is_some()));
        }
    }
    // A description the world cannot hold is a configuration error naming it.
    let mut none = limb_model::LimbDescription::arm();
    none.contacts.clear();
    let e = limb_sim::WorldConfig::from_limb(&none).unwrap_err().to_string();
    assert!(e.contains("contacts"), "{e}");
}

#[test]
fn the_legs_description_world_holds_the_pads_where_the_ragdoll_world_does() {
    // The ragdoll's leg as a description, built as a generic chain (its
    // foot a point load at the ankle), puts the links and the pads where
    // the ragdoll's own world does at the same pose.
    let cfg = TrialConfig::default();
    let limb = cfg.world.limb_description(&cfg.contact_distances_m).unwrap();
    let (world, d) = limb_sim::WorldConfig::from_limb(&limb).unwrap();
    assert_eq!(d, cfg.contact_distances_m);
    let a = SimWorld::new(&world, &cfg.start_rad, &d).unwrap().sense();
    let b = SimWorld::new(&cfg.world, &cfg.start_rad, &d).unwrap().sense();
    assert_eq!(a.q, b.q);
    for (p, r) in a.contact_m.iter().zip(&b.contact_m) {
        assert!((p - r).norm() < 1e-12, "{p} vs {r}");
    }
    assert_eq!(a.joint_angles_rad.len(), 3);
}
