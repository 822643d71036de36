//! The sensor faults of a trial applied to what the supervisor is told:
//! latency, noise, bias, frozen and dropped readings.

use limb_mpc::{Measurement, MpcState, Vector};

use super::Faults;

/// The sensor faults applied to measurements, with their memory (frozen
/// readings) and noise generator.
#[derive(Debug, Clone)]
pub(crate) struct Sensing {
    faults: Faults,
    rng: crate::rng::SimRng,
    last_q: Option<Vector>,
    last_f: Option<Vector>,
    delayed: std::collections::VecDeque<(MpcState, Vector)>,
}

impl Sensing {
    pub(crate) fn new(faults: &Faults) -> Self {
        Self {
            faults: faults.clone(),
            rng: crate::rng::SimRng::new(faults.seed, crate::rng::Stream::MeasurementNoise),
            last_q: None,
            last_f: None,
            delayed: std::collections::VecDeque::new(),
        }
    }

    /// A standard normal sample.
    fn normal(&mut self) -> f64 {
        self.rng.normal()
    }

    /// What the supervisor is told at trial time `t_s`, given the truth
    /// (the state, the slip and the pads' centres of pressure).
    pub(crate) fn measure(
        &mut self,
        t_s: f64,
        truth: MpcState,
        slip_m: Vector,
        pressure: Vector,
    ) -> Measurement {
        // Latency: the state of `latency_ticks` ticks ago (the oldest one
        // there is at the start), the clock and the commanded x_eq current.
        self.delayed.push_back((truth.clone(), pressure.clone()));
        while self.delayed.len() > self.faults.latency_ticks + 1 {
            self.delayed.pop_front();
        }
        let (mut state, mut pressure) = match self.delayed.front() {
            Some((old, p)) => (MpcState { x_eq: truth.x_eq.clone(), ..old.clone() }, p.clone()),
            None => (truth, pressure),
        };
        for (q, b) in state.q.iter_mut().zip(&self.faults.angle_bias_rad) {
            *q += b;
        }
        for k in 0..state.f.len() {
            let sd = self.faults.force_noise_n[k % 2];
            if sd > 0.0 {
                state.f[k] += sd * self.normal();
            }
        }
        if self.faults.contact_noise_m > 0.0 {
            for k in 0..state.x.len() {
                state.x[k] += self.faults.contact_noise_m * self.normal();
            }
        }
        if self.faults.angle_noise_rad > 0.0 {
            for j in 0..state.q.len() {
                state.q[j] += self.faults.angle_noise_rad * self.normal();
            }
        }
        if let Some(b) = &self.faults.force_bias_n {
            for (k, bk) in b.iter().enumerate().take(state.f.len()) {
                state.f[k] += bk;
            }
        }
        match (&self.faults.angle_frozen, &self.last_q) {
            (Some(w), Some(last)) if w.contains(t_s) => state.q = last.clone(),
            _ => self.last_q = Some(state.q.clone()),
        }
        match (&self.faults.force_frozen, &self.last_f) {
            (Some(w), Some(last)) if w.contains(t_s) => state.f = last.clone(),
            _ => self.last_f = Some(state.f.clone()),
        }
        if self.faults.force_dropout.is_some_and(|w| w.contains(t_s)) {
            state.f.fill(f64::NAN);
            pressure.fill(f64::NAN);
        }
        // Drawn last, so that the other readings' noise is what it was
        // before centres of pressure were measured.
        if self.faults.contact_noise_m > 0.0 {
            for k in 0..pressure.len() {
                pressure[k] += self.faults.contact_noise_m * self.normal();
            }
        }
        Measurement { t_s, state, slip_m: Some(slip_m), pressure_centers_m: Some(pressure) }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;
    use approx::abs_diff_eq;

    fn state(k: f64) -> MpcState {
        MpcState {
            q: Vector::from_row_slice(&[0.2 + k, -0.1]),
            x: Vector::from_row_slice(&[0.2, -0.06, 0.6, -0.1]),
            f: Vector::from_row_slice(&[0.0, 50.0, 0.0, 40.0]),
            x_eq: Vector::from_row_slice(&[k, 0.0, 0.0, 0.0]),
        }
    }

    #[test]
    fn latency_delays_the_state_but_not_the_command() {
        let mut s = Sensing::new(&Faults { latency_ticks: 2, ..Faults::default() });
        let slip = Vector::zeros(2);
        for k in 0..5 {
            let m = s.measure(k as f64, state(k as f64), slip.clone(), Vector::from_element(4, k as f64));
            let seen = (k as f64 - 2.0).max(0.0);
            assert_eq!(m.state.q[0], 0.2 + seen, "tick {k}");
            assert_eq!(m.pressure_centers_m.unwrap()[0], seen, "the centres of pressure are as late");
            assert_eq!(m.state.x_eq[0], k as f64, "the commanded x_eq is current");
        }
    }

    #[test]
    fn noise_has_its_standard_deviation_and_bias_its_value() {
        let faults = Faults {
            force_noise_n: [1.0, 3.0],
            angle_bias_rad: vec![0.01, -0.02],
            contact_noise_m: 0.002,
            seed: 9,
            ..Faults::default()
        };
        let mut s = Sensing::new(&faults);
        let n = 4000;
        let (mut fx, mut fy, mut xs) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..n {
            let m = s.measure(k as f64, state(0.0), Vector::zeros(2), Vector::zeros(4));
            assert!(abs_diff_eq!(m.state.q[0], 0.21, epsilon = 1e-12) && (m.state.q[1] + 0.12).abs() < 1e-12);
            fx.push(m.state.f[0]);
            fy.push(m.state.f[1] - 50.0);
            xs.push(m.state.x[0] - 0.2);
        }
        let sd = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
        };
        // 4000 samples: the sample sd is within ~2.2% (1 sigma) of the true one.
        assert!(abs_diff_eq!(sd(&fx), 1.0, epsilon = 0.08), "{}", sd(&fx));
        assert!(abs_diff_eq!(sd(&fy), 3.0, epsilon = 0.24), "{}", sd(&fy));
        assert!(abs_diff_eq!(sd(&xs), 0.002, epsilon = 0.00016), "{}", sd(&xs));
        assert!(Faults { latency_ticks: 31, ..Faults::default() }.validate().is_err());
        assert!(Faults { force_noise_n: [f64::NAN, 0.0], ..Faults::default() }.validate().is_err());
    }
}
