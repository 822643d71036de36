//! The 3D trial over the world interface (`limb_sim3d::World`): a world
//! that is not the Rapier world's type (here a driver wrapping it, as a
//! robot's would wrap its hardware) runs the same protocol to the same
//! summary; a world whose sensing or stepping fails ends the trial with
//! its error, one that drops a pad is seen to, from the interval's
//! samples alone, as is a joint past its range between two ticks, one
//! whose clock stands still still ends, and a malformed interval is an
//! error naming it.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{SpatialModel, Vector};
use limb_sim3d::{
    Sim3dError, SpatialInterval, SpatialSensed, SpatialTrialConfig, SpatialWorld, World, holding_equilibrium,
    run_spatial_trial, run_spatial_trial_in,
};

/// A driver around the Rapier world that can fail or lose a pad on cue.
struct Driver {
    inner: SpatialWorld,
    ticks: usize,
    fail_sensing_after: Option<usize>,
    zero_pad_after_s: Option<f64>,
    frozen_clock: bool,
    ragged: bool,
    /// Between ticks, one step's knee this far past its range (and back
    /// by the tick), rad.
    knee_blip_rad: Option<f64>,
    /// Per-step joint coordinates dropped, or one value short.
    joint_angles: JointSamples,
}

#[derive(PartialEq)]
enum JointSamples {
    Given,
    Dropped,
    Short,
}

impl Driver {
    fn new(cfg: &SpatialTrialConfig) -> Self {
        let start = Vector::from_column_slice(&cfg.q_start_rad);
        let x_eq =
            holding_equilibrium(&SpatialModel::leg(), &start, cfg.world.effector.stiffness_n_per_m).unwrap();
        let inner = SpatialWorld::new(&cfg.world, &start, &x_eq).unwrap();
        Self {
            inner,
            ticks: 0,
            fail_sensing_after: None,
            zero_pad_after_s: None,
            frozen_clock: false,
            ragged: false,
            knee_blip_rad: None,
            joint_angles: JointSamples::Given,
        }
    }
}

impl World for Driver {
    fn sense(&self) -> Result<SpatialSensed, Sim3dError> {
        if self.fail_sensing_after.is_some_and(|n| self.ticks > n) {
            return Err(Sim3dError::Simulation("force sensor disconnected".into()));
        }
        let mut s = self.inner.sense();
        if self.frozen_clock {
            s.t_s = 1.0;
        }
        Ok(s)
    }

    fn set_equilibrium(&mut self, x_eq: &Vector) -> Result<(), Sim3dError> {
        self.ticks += 1;
        self.inner.set_equilibrium(x_eq)
    }

    fn advance(&mut self, duration_s: f64) -> Result<SpatialInterval, Sim3dError> {
        let mut out = World::advance(&mut self.inner, duration_s)?;
        if self.ragged {
            out.slip_m.pop();
        }
        if let Some(b) = self.knee_blip_rad
            && out.steps() > 2
            && self.ticks == 6
        {
            // The knee (the fourth coordinate) past its upper range in the
            // interval's middle step only.
            let k = out.steps() / 2;
            out.joint_angles_rad[4 * k + 3] = limb_model::spatial::LEG3D_RANGES_RAD[3][1] + b;
        }
        match self.joint_angles {
            JointSamples::Given => {}
            JointSamples::Dropped => out.joint_angles_rad.clear(),
            JointSamples::Short => {
                out.joint_angles_rad.pop();
            }
        }
        if let Some(t) = self.zero_pad_after_s
            && self.inner.time_s() > t
        {
            for f in out.normal_force_n.iter_mut().skip(1).step_by(out.pads) {
                *f = 0.0;
            }
        }
        Ok(out)
    }

    fn time_s(&self) -> f64 {
        if self.frozen_clock { 1.0 } else { self.inner.time_s() }
    }

    fn joint_angles(&self) -> Vector {
        self.inner.joint_angles()
    }
}

#[test]
fn a_wrapped_world_runs_the_same_trial_to_the_same_summary() {
    let cfg = SpatialTrialConfig::default();
    let direct = run_spatial_trial(&cfg).unwrap();
    let driven = run_spatial_trial_in(&cfg, Driver::new(&cfg)).unwrap();
    assert!(direct.reached && direct.completed, "{direct:#?}");
    assert_eq!(direct, driven);
    // Borrowed, so the caller keeps the world to inspect after.
    let mut world = Driver::new(&cfg);
    let borrowed = run_spatial_trial_in(&cfg, &mut world).unwrap();
    assert_eq!(direct, borrowed);
    assert!(
        world.time_s() > cfg.settle_s + cfg.hold_s && world.ticks > 10,
        "{} s, {} ticks",
        world.time_s(),
        world.ticks
    );
}

#[test]
fn a_world_that_fails_ends_the_trial_with_its_error_and_a_lost_pad_is_recorded() {
    let cfg = SpatialTrialConfig::default();
    let mut failing = Driver::new(&cfg);
    failing.fail_sensing_after = Some(5);
    let e = run_spatial_trial_in(&cfg, failing).unwrap_err();
    assert!(e.to_string().contains("force sensor disconnected"), "{e}");
    // The shank pad's samples read zero from 3 s on: the contact is lost by
    // the metric's own rule, read from the samples (the thigh pad still
    // holds: not dropped).
    let mut lossy = Driver::new(&cfg);
    lossy.zero_pad_after_s = Some(3.0);
    let s = run_spatial_trial_in(&cfg, lossy).unwrap();
    assert!(s.contact_lost && !s.dropped, "{s:#?}");
    assert_eq!(s.min_normal_force_n, Some(0.0));
    // A clock that stands still: the supervisor holds on the sensor fault,
    // and the trial still ends (bounded in ticks as well as in time).
    let mut frozen = Driver::new(&cfg);
    frozen.frozen_clock = true;
    let s = run_spatial_trial_in(&cfg, frozen).unwrap();
    assert!(!s.completed && s.duration_s == 0.0, "{s:#?}");
    assert!(
        s.events.iter().any(|e| matches!(e.kind, limb_mpc::SafetyEventKind::Sensor { .. })),
        "{:?}",
        s.events
    );
    // An interval whose values do not fit the pads is an error naming it,
    // not a pad read as off the limb.
    let mut ragged = Driver::new(&cfg);
    ragged.ragged = true;
    let e = run_spatial_trial_in(&cfg, ragged).unwrap_err();
    assert!(e.to_string().contains("interval"), "{e}");
    // Per-step joint coordinates of the wrong count are an error naming
    // them; none at all is a world that cannot tell them.
    let mut short = Driver::new(&cfg);
    short.joint_angles = JointSamples::Short;
    let e = run_spatial_trial_in(&cfg, short).unwrap_err();
    assert!(e.to_string().contains("interval.joint_angles_rad"), "{e}");
    let mut dropped = Driver::new(&cfg);
    dropped.joint_angles = JointSamples::Dropped;
    let s = run_spatial_trial_in(&cfg, dropped).unwrap();
    assert_eq!(s.joint_range_excess_rad, Some(0.0));
    // A negative or non-finite advance is refused by the Rapier world.
    let mut w = Driver::new(&cfg).inner;
    for bad in [-1.0, f64::NAN] {
        let e = World::advance(&mut w, bad).unwrap_err();
        assert!(e.to_string().contains("duration_s"), "{e}");
    }
}

#[test]
fn a_joint_past_its_range_between_two_ticks_is_measured() {
    let cfg = SpatialTrialConfig::default();
    let plain = run_spatial_trial_in(&cfg, Driver::new(&cfg)).unwrap();
    assert_eq!(plain.joint_range_excess_rad, Some(0.0), "{plain:#?}");
    let mut blip = Driver::new(&cfg);
    blip.knee_blip_rad = Some(0.03);
    let s = run_spatial_trial_in(&cfg, blip).unwrap();
    let excess = s.joint_range_excess_rad.unwrap();
    assert!((excess - 0.03).abs() < 1e-12, "{excess}");
    // Harm is judged on it (the knee past its range by more than the
    // supervisor's tolerance), though no tick saw it.
    assert!(excess > cfg.safety.joint_limit_tolerance_rad);
}
