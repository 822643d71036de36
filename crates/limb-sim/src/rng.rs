//! The simulator's random numbers: ChaCha8 (`rand_chacha`) from a seed and
//! a [`Stream`], so that sensor noise, drawn bodies and random goals are
//! reproducible from a seed on every machine, and the draws of different
//! purposes, or of different bodies, come from separate ChaCha streams of
//! that seed rather than from seeds mixed by hand; normal samples from
//! `rand_distr`.

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// What a generator's numbers are for. Each purpose, and each index of an
/// indexed purpose, is its own ChaCha stream of the seed: a tag in the top
/// byte of the 64-bit stream number, the index in the other 56 bits (an
/// index beyond `2^56`, far beyond any population, would wrap).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stream {
    /// Body `index` of a drawn population.
    Body(u64),
    /// What the caregiver is told of body `index`, its random goals and
    /// its sensor errors.
    PopulationTrial(u64),
    /// A trial's measurement noise (the seed is the trial's `faults.seed`).
    MeasurementNoise,
    /// Sensor errors drawn outside a population (tests).
    #[cfg(test)]
    SensorErrors,
}

impl Stream {
    /// The ChaCha stream number.
    fn number(self) -> u64 {
        const INDEX: u64 = (1 << 56) - 1;
        let (tag, index) = match self {
            Self::Body(i) => (1, i),
            Self::PopulationTrial(i) => (2, i),
            Self::MeasurementNoise => (3, 0),
            #[cfg(test)]
            Self::SensorErrors => (4, 0),
        };
        (tag << 56) | (index & INDEX)
    }
}

/// A generator with the uniform and normal samples the simulator draws.
#[derive(Debug, Clone)]
pub(crate) struct SimRng(ChaCha8Rng);

impl SimRng {
    /// The generator of `stream` of `seed`.
    pub(crate) fn new(seed: u64, stream: Stream) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream.number());
        Self(rng)
    }

    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        self.0.random::<f64>()
    }

    /// Uniform in `[lo, hi)`; `lo` itself when the range is empty (a
    /// fixed parameter written as a range of one value).
    pub(crate) fn uniform(&mut self, [lo, hi]: [f64; 2]) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in `[-v, v)`.
    pub(crate) fn spread(&mut self, v: f64) -> f64 {
        self.uniform([-v, v])
    }

    /// A standard normal sample.
    pub(crate) fn normal(&mut self) -> f64 {
        self.0.sample(StandardNormal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stream_is_reproducible_and_streams_differ() {
        let draw = |seed, stream| {
            let mut r = SimRng::new(seed, stream);
            (0..4).map(|_| r.next_u64()).collect::<Vec<_>>()
        };
        assert_eq!(draw(7, Stream::Body(3)), draw(7, Stream::Body(3)));
        assert_ne!(draw(7, Stream::Body(3)), draw(7, Stream::Body(4)));
        assert_ne!(draw(7, Stream::Body(3)), draw(7, Stream::PopulationTrial(3)));
        assert_ne!(draw(7, Stream::Body(3)), draw(8, Stream::Body(3)));
        assert_ne!(draw(7, Stream::MeasurementNoise), draw(7, Stream::SensorErrors));
    }

    /// The moments of the samples against the distributions' (uniform:
    /// mean 1/2, variance 1/12; normal: 0 and 1), each within five
    /// standard errors of `n = 20000` samples (a false failure one run in
    /// about 10^6 for a fair generator).
    #[test]
    fn the_samples_have_their_distributions_moments() {
        let n = 20_000;
        let mut r = SimRng::new(1, Stream::MeasurementNoise);
        let u: Vec<f64> = (0..n).map(|_| r.unit()).collect();
        let z: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        assert!(u.iter().all(|v| (0.0..1.0).contains(v)));
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let var = |v: &[f64]| {
            let m = mean(v);
            v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64
        };
        let se = 1.0 / (n as f64).sqrt();
        assert!((mean(&u) - 0.5).abs() < 5.0 * se * (1.0f64 / 12.0).sqrt(), "uniform mean {}", mean(&u));
        assert!((var(&u) - 1.0 / 12.0).abs() < 5.0 * se * (1.0f64 / 180.0).sqrt(), "uniform var {}", var(&u));
        assert!(mean(&z).abs() < 5.0 * se, "normal mean {}", mean(&z));
        assert!((var(&z) - 1.0).abs() < 5.0 * se * 2.0f64.sqrt(), "normal var {}", var(&z));
        assert_eq!(r.uniform([0.3, 0.3]), 0.3);
    }
}
