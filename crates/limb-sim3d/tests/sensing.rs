//! The robot's sensors simulated around a world
//! (`limb_sim3d::sensing::WithSensorErrors`): perfect sensors read the
//! world as it is, the errors are reproducible from their seed, the noise
//! has the spread it is given and the biases stay within their bounds and
//! constant, the latency delays the state but not the clock or the
//! command, bad errors are refused by the field's name, and a trial's
//! configuration carries them (and, without them, serialises as before).

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{SpatialModel, Vector};
use limb_sim::SensorErrors;
use limb_sim3d::sensing::{SimulatedSensing, WithSensorErrors};
use limb_sim3d::{
    Sim3dError, SpatialInterval, SpatialSensed, SpatialTrialConfig, SpatialWorld, World, holding_equilibrium,
};

/// A world whose every reading is its advance count (and whose clock is
/// that count in seconds).
#[derive(Debug)]
struct Counter {
    advances: usize,
    x_eq: Vector,
}

impl World for Counter {
    fn sense(&self) -> Result<SpatialSensed, Sim3dError> {
        let k = self.advances as f64;
        Ok(SpatialSensed {
            t_s: k,
            q: Vector::from_element(4, k),
            forces_n: Vector::from_element(6, k),
            pressure_offsets_m: vec![k; 2],
            pressure_along_m: vec![k; 2],
            contact_m: Vector::from_element(6, k),
            x_eq: self.x_eq.clone(),
        })
    }
    fn set_equilibrium(&mut self, x_eq: &Vector) -> Result<(), Sim3dError> {
        self.x_eq = x_eq.clone();
        Ok(())
    }
    fn advance(&mut self, _duration_s: f64) -> Result<SpatialInterval, Sim3dError> {
        self.advances += 1;
        Ok(SpatialInterval { pads: 2, ..SpatialInterval::default() })
    }
    fn time_s(&self) -> f64 {
        self.advances as f64
    }
    fn joint_angles(&self) -> Vector {
        Vector::from_element(4, self.advances as f64)
    }
}

fn counter() -> Counter {
    Counter { advances: 0, x_eq: Vector::zeros(6) }
}

fn with(errors: SensorErrors, seed: u64) -> WithSensorErrors<Counter> {
    WithSensorErrors::new(counter(), &SimulatedSensing { errors, seed }).unwrap()
}

#[test]
fn perfect_sensors_read_the_rapier_world_as_it_is() {
    let cfg = SpatialTrialConfig::default();
    let start = Vector::from_column_slice(&cfg.q_start_rad);
    let x_eq =
        holding_equilibrium(&SpatialModel::leg(), &start, cfg.world.effector.stiffness_n_per_m).unwrap();
    let mut truth = SpatialWorld::new(&cfg.world, &start, &x_eq).unwrap();
    let mut sensed = WithSensorErrors::new(
        SpatialWorld::new(&cfg.world, &start, &x_eq).unwrap(),
        &SimulatedSensing { errors: SensorErrors::perfect(), seed: 3 },
    )
    .unwrap();
    for _ in 0..3 {
        assert_eq!(World::sense(&sensed).unwrap(), truth.sense());
        World::advance(&mut truth, 0.2).unwrap();
        sensed.advance(0.2).unwrap();
    }
}

#[test]
fn the_draws_are_reproducible_from_their_seed() {
    let read = |seed| {
        let mut w = with(SensorErrors::realistic(), seed);
        w.advance(1.0).unwrap();
        (w.sense().unwrap(), w.sense().unwrap())
    };
    assert_eq!(read(7), read(7));
    assert_ne!(read(7), read(8));
    let (a, b) = read(7);
    assert_ne!(a.q, b.q, "each reading draws its own noise");
}

#[test]
fn the_noise_has_its_spread_and_the_biases_their_bounds() {
    let errors = SensorErrors {
        angle_noise_rad: 0.01,
        force_noise_n: 2.0,
        contact_noise_m: 0.001,
        angle_bias_rad: 0.0,
        force_bias_n: 0.0,
        latency_ticks: 0,
    };
    let w = with(errors, 1);
    let n = 4000;
    let (mut sum, mut sum2) = (0.0, 0.0);
    let (mut fsum2, mut csum2) = (0.0, 0.0);
    for _ in 0..n {
        let r = w.sense().unwrap();
        sum += r.q[0];
        sum2 += r.q[0] * r.q[0];
        fsum2 += r.forces_n[4].powi(2);
        csum2 += r.contact_m[2].powi(2);
    }
    let mean = sum / n as f64;
    let sd = (sum2 / n as f64 - mean * mean).sqrt();
    // The mean within 4 standard errors of zero; the spreads within 5%
    // (the sample deviation's standard error is 1/sqrt(2n), 1.1%).
    assert!(mean.abs() < 4.0 * 0.01 / (n as f64).sqrt(), "mean {mean}");
    assert!((sd / 0.01 - 1.0).abs() < 0.05, "angle sd {sd}");
    assert!(((fsum2 / n as f64).sqrt() / 2.0 - 1.0).abs() < 0.05);
    assert!(((csum2 / n as f64).sqrt() / 0.001 - 1.0).abs() < 0.05);

    let biased = with(SensorErrors { angle_bias_rad: 0.01, force_bias_n: 1.0, ..SensorErrors::perfect() }, 2);
    let (angle, force) = biased.biases();
    assert_eq!((angle.len(), force.len()), (4, 6));
    assert!(angle.iter().all(|b| b.abs() <= 0.01) && force.iter().all(|b| b.abs() <= 1.0));
    assert!(angle.iter().any(|b| b.abs() > 0.0));
    let (a, b) = (biased.sense().unwrap(), biased.sense().unwrap());
    assert_eq!(a, b, "a bias is the same at every reading");
    for (j, bias) in angle.iter().enumerate() {
        assert_eq!(a.q[j], *bias);
    }
    assert_eq!(a.x_eq, Vector::zeros(6), "the command is the robot's own, read exactly");
}

#[test]
fn latency_delays_the_state_but_not_the_clock_or_the_command() {
    let mut w = with(SensorErrors { latency_ticks: 2, ..SensorErrors::perfect() }, 0);
    let expect = [0.0, 0.0, 0.0, 1.0, 2.0];
    for (k, &state) in expect.iter().enumerate() {
        let r = w.sense().unwrap();
        assert_eq!((r.t_s, r.q[0], r.forces_n[0], r.pressure_along_m[1]), (k as f64, state, state, state));
        assert_eq!(w.joint_angles()[0], k as f64, "the truth is the world's now");
        let cmd = Vector::from_element(6, k as f64 + 0.5);
        w.set_equilibrium(&cmd).unwrap();
        assert_eq!(w.sense().unwrap().x_eq, cmd);
        w.advance(1.0).unwrap();
    }
}

#[test]
fn bad_errors_are_refused_by_name() {
    let bad = SimulatedSensing {
        errors: SensorErrors { angle_noise_rad: -1.0, ..SensorErrors::realistic() },
        seed: 0,
    };
    let err = WithSensorErrors::new(counter(), &bad).unwrap_err().to_string();
    assert!(err.contains("sensing.angle_noise_rad"), "{err}");
    let cfg = SpatialTrialConfig { sensing: Some(bad), ..SpatialTrialConfig::default() };
    let err = limb_sim3d::run_spatial_trial(&cfg).unwrap_err().to_string();
    assert!(err.contains("sensing.angle_noise_rad"), "{err}");
}

#[test]
fn a_configuration_carries_its_sensing() {
    let plain = serde_json::to_string(&SpatialTrialConfig::default()).unwrap();
    assert!(!plain.contains("sensing"), "a configuration without sensors' errors serialises as before");
    let cfg =
        SpatialTrialConfig { sensing: Some(SimulatedSensing::realistic(5)), ..SpatialTrialConfig::default() };
    let text = serde_json::to_string(&cfg).unwrap();
    assert_eq!(serde_json::from_str::<SpatialTrialConfig>(&text).unwrap(), cfg);
    let unknown = text.replace("\"seed\":5", "\"seed\":5,\"sead\":1");
    assert!(serde_json::from_str::<SpatialTrialConfig>(&unknown).is_err(), "unknown fields are refused");
}
