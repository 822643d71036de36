//! Limbs other than the ragdoll leg lifted by the supervised controller in the physics world and judged by the paper's
//! criteria (Section IV-E), and the leg's preset being the paper's trial.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::{abs_diff_eq, assert_abs_diff_eq};

mod common;

use limb_mpc::Preset;
use limb_sim::limb::{ARM_START_RAD, default_start_rad};
use limb_sim::{LimbPreset, TrialConfig, run_trial};

#[test]
fn the_arm_is_lifted_to_three_goals_and_returned() {
    for goal in [[0.35, 0.7], [0.45, 0.85], [0.55, 1.0]] {
        let mut cfg = LimbPreset::Arm.trial(Preset::Recommended).unwrap();
        cfg.goal_rad = goal.to_vec();
        cfg.hold_s = 1.0;
        let r = run_trial(&cfg).unwrap();
        let s = &r.summary;
        assert!(s.success, "goal {goal:?}: {:?}", s.failure);
        assert!(s.true_reach.as_ref().is_some_and(|t| t.is_reachable()), "{goal:?}: {:?}", s.true_reach);
        assert!(
            s.max_normal_force_n.iter().all(|f| *f < cfg.mpc.f_discomfort_n),
            "{:?}",
            s.max_normal_force_n
        );
        assert!(s.events.is_empty(), "{goal:?}: {:?}", s.events);
        // Back at the start, within the criterion's threshold.
        for (q, q0) in s.final_q_rad.iter().zip(ARM_START_RAD) {
            assert!(
                (q - q0).abs() < limb_sim::trial::GOAL_THRESHOLD_RAD,
                "goal {goal:?}: came back to {:?}",
                s.final_q_rad
            );
        }
    }
}

#[test]
fn a_one_link_and_a_three_link_limb_are_lifted_in_the_world() {
    use common::{contact, joint, link};
    let base = limb_model::LimbDescription::leg();
    let one = limb_model::LimbDescription {
        name: "one".into(),
        links: vec![link("rod", 0.45, 4.0, [0.06, 0.045])],
        joints: vec![joint(-0.5, 1.5)],
        contacts: vec![contact(0, 0.3)],
        ..base.clone()
    };
    let three = limb_model::LimbDescription {
        name: "three".into(),
        links: vec![
            link("a", 0.4, 6.0, [0.06, 0.05]),
            link("b", 0.35, 3.0, [0.05, 0.04]),
            link("c", 0.3, 1.5, [0.04, 0.03]),
        ],
        joints: vec![joint(-0.5, 1.5), joint(-1.0, 1.0), joint(-1.0, 1.0)],
        contacts: vec![contact(0, 0.2), contact(1, 0.18), contact(2, 0.15)],
        ..base
    };
    for limb in [one, three] {
        // The paper's controller (the recommended preset's stability margin
        // is the leg's, tuned on the leg: docs/controller_tuning.md).
        let cfg = TrialConfig { hold_s: 1.0, ..TrialConfig::for_any_limb(&limb, Preset::Paper).unwrap() };
        assert_eq!(cfg.start_rad, default_start_rad(&limb));
        assert_eq!(cfg.goal_rad.len(), limb.links.len());
        let r = run_trial(&cfg).unwrap();
        assert!(r.summary.success, "{}: {:?}", limb.name, r.summary.failure);
        assert!(r.timeseries.iter().all(|row| row.q_rad.len() == limb.links.len()
            && row.normal_force_n.len() == limb.contacts.len()
            && row.x_eq_m.len() == 2 * limb.contacts.len()));
        assert!(r.summary.max_slip_cm < 1.5, "{}: {}", limb.name, r.summary.max_slip_cm);
    }
}

#[test]
fn the_leg_preset_is_the_papers_trial_and_presets_have_names() {
    assert_eq!(LimbPreset::Leg.trial(Preset::Paper).unwrap(), TrialConfig::for_preset(Preset::Paper));
    for p in LimbPreset::ALL {
        assert_eq!(LimbPreset::from_name(p.name()).unwrap(), p);
        let cfg = p.trial(Preset::Recommended).unwrap();
        cfg.validate().unwrap();
        let d = p.description().unwrap();
        assert_eq!(cfg.world.num_links(), d.links.len());
        assert_eq!(cfg.contact_distances_m.len(), d.contacts.len());
        // A description equal to a preset's gives that preset's trial.
        if p != LimbPreset::Leg {
            assert_eq!(TrialConfig::for_any_limb(&d, Preset::Recommended).unwrap(), cfg);
        }
    }
    let e = LimbPreset::from_name("tail").unwrap_err().to_string();
    assert!(e.contains("limb"), "{e}");
}

#[test]
fn faults_must_fit_the_limb() {
    let arm = LimbPreset::Arm.trial(Preset::Recommended).unwrap();
    let leg3 = LimbPreset::Leg3.trial(Preset::Recommended).unwrap();
    let window = limb_sim::Window { start_s: 1.0, duration_s: 1.0 };
    let push = |link| limb_sim::Push { window, link, distance_m: 0.1, force_n: [0.0, 5.0] };
    let cases: [(TrialConfig, &str); 4] = [
        (
            TrialConfig {
                faults: limb_sim::Faults { push: Some(push(2)), ..Default::default() },
                ..arm.clone()
            },
            "faults.push.link",
        ),
        (
            TrialConfig {
                faults: limb_sim::Faults { force_bias_n: Some(vec![1.0; 4]), ..Default::default() },
                ..leg3.clone()
            },
            "faults.force_bias_n",
        ),
        (
            TrialConfig {
                faults: limb_sim::Faults { angle_bias_rad: vec![0.0, 0.0, 0.01], ..Default::default() },
                ..arm.clone()
            },
            "faults.angle_bias_rad",
        ),
        (TrialConfig { goal_rad: vec![0.4, 0.8, 0.1], ..arm.clone() }, "goal_rad"),
    ];
    for (cfg, field) in cases {
        let e = cfg.validate().unwrap_err();
        assert!(matches!(&e, limb_sim::SimError::Config { field: f, .. } if f == field), "{field}: {e}");
    }
    // Within the limb: a push on leg3's foot and a bias per link are fine.
    let ok = TrialConfig {
        faults: limb_sim::Faults {
            push: Some(push(2)),
            angle_bias_rad: vec![0.01, 0.0, -0.01],
            ..Default::default()
        },
        ..leg3
    };
    ok.validate().unwrap();
}

#[test]
fn a_descriptions_effectors_joints_base_and_bed_reach_the_world_and_the_controller() {
    let mut arm = limb_model::LimbDescription::arm();
    arm.effectors = vec![
        limb_model::EffectorDescription {
            face_width_m: Some(0.08),
            stiffness_n_per_m: Some(2000.0),
            damping_ns_per_m: Some(849.0),
        },
        limb_model::EffectorDescription::default(),
    ];
    arm.joints[1].damping_nms_per_rad = Some(0.3);
    arm.base_height_m = Some(0.09);
    arm.platform_top_m = Some(-0.12);
    let cfg = TrialConfig::for_any_limb(&arm, Preset::Paper).unwrap();
    // The bed and the base joint's height.
    assert_eq!(cfg.world.leg_platform_top_m, -0.12);
    assert_abs_diff_eq!(cfg.world.base_height_m(), 0.09, epsilon = 1e-15);
    assert_eq!(cfg.world.trunk_platform().range(1)[1], -0.09);
    // Each pad's stiffness, in the controller's model and in the world.
    assert_eq!(cfg.pad_stiffness_n_per_m(), vec![2000.0, cfg.stiffness_n_per_m]);
    let k = cfg.stiffness().unwrap();
    assert_eq!((k.blocks[0][(0, 0)], k.blocks[1][(1, 1)]), (2000.0, cfg.stiffness_n_per_m));
    let mut world = limb_sim::SimWorld::new(&cfg.world, &cfg.start_rad, &cfg.contact_distances_m).unwrap();
    let x = world.sense().contact_m;
    let up = nalgebra::Vector2::new(0.0, 0.001);
    world.set_equilibrium(&[x[0] + up, x[1] + up]).unwrap();
    world.step().unwrap();
    let f = world.sense().impedance_n;
    // One step after a 1 mm offset: K * 1 mm, less the damper's share.
    assert!(abs_diff_eq!(f[0].y / f[1].y, 2.0, epsilon = 0.1), "pad forces {f:?}");
    // A narrower pad fits nearer the joint.
    let mut near = arm.clone();
    near.contacts[0].distance_m = 0.05;
    assert!(limb_sim::WorldConfig::from_limb(&near).is_ok());
    near.effectors[0].face_width_m = None;
    let e = limb_sim::WorldConfig::from_limb(&near).unwrap_err().to_string();
    assert!(e.contains("contact_distances_m[0]"), "{e}");
    // Bad values name the field.
    let mut bad = arm.clone();
    bad.effectors.pop();
    assert!(bad.validate().unwrap_err().to_string().contains("effectors"));
    let mut bad = arm.clone();
    bad.effectors[0].stiffness_n_per_m = Some(-1.0);
    assert!(bad.validate().unwrap_err().to_string().contains("effectors[0].stiffness_n_per_m"));
    let mut bad = arm;
    bad.joints[0].damping_nms_per_rad = Some(f64::NAN);
    assert!(bad.validate().unwrap_err().to_string().contains("joints[0].damping_nms_per_rad"));
    // And the trial runs with them.
    let r = run_trial(&TrialConfig { hold_s: 1.0, ..cfg }).unwrap();
    assert!(
        r.summary.events.iter().all(|e| e.response != limb_mpc::Response::Refuse),
        "{:?}",
        r.summary.events
    );
}

#[test]
fn a_limbs_smallest_pad_force_is_the_controllers_f_break_and_the_supervisors_contact_threshold() {
    // A description's own force reaches both; without one both keep the
    // paper's 5 N (the leg's records unchanged).
    let mut arm = limb_model::LimbDescription::arm();
    arm.min_normal_force_n = Some(2.0);
    let cfg = TrialConfig::for_any_limb(&arm, Preset::Recommended).unwrap();
    assert_eq!((cfg.mpc.f_break_n, cfg.safety.contact_min_normal_n), (2.0, 2.0));
    let leg = TrialConfig::for_preset(Preset::Recommended);
    assert_eq!((leg.mpc.f_break_n, leg.safety.contact_min_normal_n), (5.0, 5.0));
    // The light limbs' presets take theirs (chosen on their tuning sets)
    // under `recommended`; `paper` keeps the paper's 5 N on every limb.
    let arm = LimbPreset::Arm.trial(Preset::Recommended).unwrap();
    assert_eq!(arm.mpc.f_break_n, limb_model::description::ARM_MIN_NORMAL_FORCE_N);
    assert_eq!(arm.safety.contact_min_normal_n, limb_model::description::ARM_MIN_NORMAL_FORCE_N);
    for limb in [LimbPreset::Arm, LimbPreset::Leg3] {
        assert_eq!(limb.trial(Preset::Paper).unwrap().mpc.f_break_n, 5.0);
    }
    let leg3 = LimbPreset::Leg3.description().unwrap();
    let cfg = LimbPreset::Leg3.trial(Preset::Recommended).unwrap();
    assert_eq!(Some(cfg.mpc.f_break_n), leg3.min_normal_force_n);
    assert_eq!(Some(cfg.safety.contact_min_normal_n), leg3.min_normal_force_n);
    // And their own stability margins where the preset keeps one.
    assert_eq!(cfg.mpc.min_stability_nm_per_rad, Some(limb_sim::limb::LEG3_MIN_STABILITY_NM_PER_RAD));
    assert_eq!(LimbPreset::Leg3.trial(Preset::Paper).unwrap().mpc.min_stability_nm_per_rad, None);
    // It must be positive; the error names the field.
    let mut bad = limb_model::LimbDescription::arm();
    bad.min_normal_force_n = Some(0.0);
    assert!(bad.validate().unwrap_err().to_string().contains("min_normal_force_n"));
}
