//! [`AngleObserver`]: the supervisors' fixed-gain observer of the joint
//! angles, which blends each measurement with the controller's own
//! prediction of it.

use crate::Vector;
use crate::error::MpcError;

/// A fixed-gain observer, `q_hat = p + gain (q - p)` with `p` the
/// controller's prediction of the angles and `q` their measurement. With
/// readings as noisy as a vision pose estimate (0.01 rad) a controller
/// that reads them raw chases noise as large as the follower's 0.01 rad
/// steps; blended with its prediction, the noise reaching it is `gain`
/// times as large in each tick's innovation. `gain` is in (0, 1]; 1 is the
/// raw measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleObserver {
    gain: f64,
}

impl AngleObserver {
    /// The observer of `gain`, or the error naming `angle_filter_gain` when
    /// it is not in (0, 1] (NaN included).
    pub fn new(gain: f64) -> Result<Self, MpcError> {
        if gain > 0.0 && gain <= 1.0 {
            Ok(Self { gain })
        } else {
            Err(MpcError::InvalidParameter {
                field: "angle_filter_gain".into(),
                reason: format!("must be in (0, 1], got {gain}"),
            })
        }
    }

    /// Its gain.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// The observed angles from the prediction `predicted` and the
    /// measurement `measured`.
    pub fn blend(&self, predicted: &Vector, measured: &Vector) -> Vector {
        predicted + (measured - predicted) * self.gain
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;

    #[test]
    fn a_gain_outside_the_unit_interval_is_refused_by_name() {
        for g in [0.0, -0.5, 1.0 + 1e-12, f64::NAN, f64::INFINITY] {
            let err = AngleObserver::new(g).unwrap_err().to_string();
            assert!(err.contains("angle_filter_gain"), "{g}: {err}");
        }
        assert_eq!(AngleObserver::new(1.0).unwrap().gain(), 1.0);
    }

    #[test]
    fn the_blend_moves_gain_of_the_way_from_the_prediction_to_the_measurement() {
        let p = Vector::from_row_slice(&[0.2, -0.1]);
        let q = Vector::from_row_slice(&[0.3, -0.3]);
        let o = AngleObserver::new(0.25).unwrap();
        let b = o.blend(&p, &q);
        approx::assert_relative_eq!(b, Vector::from_row_slice(&[0.225, -0.15]), epsilon = 1e-15);
        approx::assert_relative_eq!(AngleObserver::new(1.0).unwrap().blend(&p, &q), q, epsilon = 1e-15);
    }
}
