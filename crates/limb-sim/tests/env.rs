//! The step-by-step environment (`LiftEnv`) and the renderer.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::{abs_diff_eq, assert_abs_diff_eq};
use limb_sim::render::render;
use limb_sim::trial::GOAL_1;
use limb_sim::{LiftEnv, Observation, SimError, TrialConfig};

#[test]
fn reset_places_the_leg_and_observes_the_goal() {
    let env = LiftEnv::new(TrialConfig::to_goal(GOAL_1)).unwrap();
    let o = env.observation();
    assert_eq!(o.to_vec().len(), Observation::len_for(2, 2));
    assert_eq!(o.goal_rad, GOAL_1);
    // The layout tiles the vector and names the fields where they are.
    let v = o.to_vec();
    let layout = Observation::layout(2, 2);
    assert!(layout.windows(2).all(|w| w[0].end == w[1].start) && layout[4].end == Observation::len_for(2, 2));
    let at = |name: &str| layout.iter().find(|f| f.name == name).map(|f| v[f.start..f.end].to_vec()).unwrap();
    assert_eq!((at("q_rad"), at("goal_rad")), (o.q_rad.to_vec(), o.goal_rad.to_vec()));
    assert_eq!(
        (at("contact_m"), at("x_eq_m"), at("force_n")),
        (o.contact_m.to_vec(), o.x_eq_m.to_vec(), o.force_n.to_vec())
    );
    // Within the follower's waypoint threshold of the start pose [0.2, -0.1].
    assert!(
        abs_diff_eq!(o.q_rad[0], 0.2, epsilon = 0.05) && (o.q_rad[1] + 0.1).abs() < 0.05,
        "{:?}",
        o.q_rad
    );
    // Both effectors press on the leg, inside the force bounds. The
    // placing controller holds the tangential forces on the edge of its
    // friction cone (mu = 0.15, the constraint is active at rest), so the
    // measured margins are near zero: within 0.1 N (0.2% of the ~60 N
    // normal forces).
    let s = env.safety();
    assert!(s.normal_margin_n.iter().all(|&m| m > 0.0), "{s:?}");
    assert!(s.friction_margin_n.iter().all(|&m| m > -0.1), "{s:?}");
    assert_eq!(env.ticks(), 0);
    assert_eq!(env.max_ticks(), (env.config().timeout_s * 3.0).ceil() as usize);
}

#[test]
fn actions_are_clipped_to_the_step_limits() {
    let mut env = LiftEnv::new(TrialConfig::default()).unwrap();
    // Each effector's step is scaled, keeping its direction (as the controller clips).
    assert_eq!(env.clip_action(&[0.5, -0.5, 0.004, -0.02]).unwrap(), [0.01, -0.01, 0.002, -0.01]);
    assert!(matches!(env.clip_action(&[f64::NAN, 0.0, 0.0, 0.0]), Err(SimError::Config { .. })));
    let x0 = env.observation().x_eq_m;
    let r = env.step(&[1.0, 1.0, 0.0, 0.0]).unwrap();
    assert_eq!(r.applied_action_m, [0.01, 0.01, 0.0, 0.0]);
    for ((x1, x0), a) in r.observation.x_eq_m.iter().zip(x0).zip(r.applied_action_m) {
        assert!((x1 - x0 - a).abs() < 1e-12);
    }
    // Oblique step directions: the effector's step is scaled until every
    // projection is within the limit.
    let mut cfg = TrialConfig::default();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    cfg.mpc.step_directions = vec![[1.0, 0.0], [0.0, 1.0], [h, h]];
    let env = LiftEnv::new(cfg).unwrap();
    let a = env.clip_action(&[0.01, 0.01, 0.0, 0.0]).unwrap();
    assert!(
        abs_diff_eq!(h * a[0] + h * a[1], 0.01, epsilon = 1e-12) && abs_diff_eq!(a[0], a[1], epsilon = 1e-15),
        "{a:?}"
    );
}

#[test]
fn same_actions_same_episode_and_reward_is_minus_the_cost() {
    let run = || {
        let mut env = LiftEnv::new(TrialConfig::to_goal(GOAL_1)).unwrap();
        (0..5).map(|k| env.step(&[0.002 * k as f64, 0.01, -0.003, 0.01]).unwrap()).collect::<Vec<_>>()
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    for s in &a {
        let t = s.terms;
        assert!(t.tracking >= 0.0 && t.force >= 0.0 && t.balance >= 0.0);
        assert_eq!((t.stop_penalty, t.success_bonus), (0.0, 0.0), "no step ended the episode");
        assert_eq!(s.reward, -(t.tracking + t.force + t.balance));
        let q = s.observation.q_rad.clone();
        assert_abs_diff_eq!(
            t.tracking,
            (GOAL_1[0] - q[0]).powi(2) + (GOAL_1[1] - q[1]).powi(2),
            epsilon = 1e-15
        );
    }
    // Lifting both effectors moves the leg towards Goal 1.
    assert!(a[4].terms.tracking < a[0].terms.tracking);
}

#[test]
fn episode_ends_on_a_safety_monitor_and_then_refuses_steps() {
    let mut env = LiftEnv::new(TrialConfig::default()).unwrap();
    let mut last = None;
    for _ in 0..100 {
        let r = env.step(&[0.0, -0.01, 0.0, -0.01]).unwrap();
        let done = r.terminated || r.truncated;
        last = Some(r);
        if done {
            break;
        }
    }
    let r = last.unwrap();
    assert!(r.terminated && !r.goal_reached && r.violation.is_some(), "{r:?}");
    assert!(matches!(env.step(&[0.0; 4]), Err(SimError::Simulation(_))));
    // The stop costs its state held to the time-out, and the bonus.
    let t = r.terms;
    let left = (env.max_ticks() - env.ticks()) as f64;
    let held = (t.tracking + t.force + t.balance) * left + limb_sim::SUCCESS_BONUS;
    assert!((t.stop_penalty - held).abs() <= 1e-9 * held, "{t:?}");
    assert!(r.reward < -held, "{}", r.reward);
}

#[test]
fn reaching_the_goal_earns_the_bonus() {
    // A goal within the threshold of the settled start: the first tick
    // reaches it.
    let start = LiftEnv::new(TrialConfig::default()).unwrap().observation().q_rad;
    let mut env = LiftEnv::new(TrialConfig::to_goal([start[0], start[1]])).unwrap();
    let r = env.step(&[0.0; 4]).unwrap();
    assert!(r.goal_reached && r.terminated && r.violation.is_none(), "{r:?}");
    assert_eq!((r.terms.success_bonus, r.terms.stop_penalty), (limb_sim::SUCCESS_BONUS, 0.0));
    assert!(r.reward > limb_sim::SUCCESS_BONUS - 1.0, "{}", r.reward);
}

#[test]
fn render_draws_the_world_and_rejects_bad_sizes() {
    let env = LiftEnv::new(TrialConfig::default()).unwrap();
    let img = render(env.world(), 200, 150, Some(&GOAL_1)).unwrap();
    assert_eq!((img.width, img.height, img.rgb.len()), (200, 150, 200 * 150 * 3));
    let count = |c: [u8; 3]| img.rgb.chunks(3).filter(|p| *p == c).count();
    // Leg, effectors, equilibrium markers and the goal line each cover some pixels.
    for c in [[222, 170, 135], [40, 90, 200], [220, 40, 40], [30, 160, 60]] {
        assert!(count(c) > 5, "colour {c:?}: {} pixels", count(c));
    }
    assert!(render(env.world(), 8, 150, None).is_err());
    assert!(render(env.world(), 200, 100_000, None).is_err());
}

#[test]
fn the_environment_runs_the_trials_faults() {
    // The same Episode as run_trial: a force dropout from t = 1 s is a
    // sensor event of the environment's monitor too.
    let mut cfg = TrialConfig::default();
    cfg.faults.force_dropout = Some(limb_sim::Window { start_s: 1.0, duration_s: 1.0 });
    let mut env = LiftEnv::new(cfg).unwrap();
    let mut first = None;
    for k in 0..10 {
        let r = env.step(&[0.0; 4]).unwrap();
        if let Some(v) = r.violation {
            first = Some((k, v));
            break;
        }
    }
    let (k, v) = first.expect("a sensor event");
    assert!(matches!(v, limb_mpc::SafetyEventKind::Sensor { .. }), "{v:?}");
    assert!((2..=4).contains(&k), "tick {k}");
}
