//! Absolute link angles (the model's generalised coordinates) and relative
//! joint angles.
//!
//! Absolute: `q[k]` is link `k`'s angle from the horizontal. Relative:
//! `theta[0] = q[0]` (the hip), `theta[k] = q[k] - q[k-1]` (the knee angle of
//! the leg is `q_s - q_t`, negative when flexed).

use crate::Vector;

/// Relative joint angles from absolute link angles, rad.
pub fn absolute_to_relative(q_abs: &Vector) -> Vector {
    Vector::from_fn(q_abs.len(), |k, _| if k == 0 { q_abs[0] } else { q_abs[k] - q_abs[k - 1] })
}

/// Absolute link angles from relative joint angles, rad (a running sum).
pub fn relative_to_absolute(theta: &Vector) -> Vector {
    let mut acc = 0.0;
    Vector::from_iterator(
        theta.len(),
        theta.iter().map(|t| {
            acc += t;
            acc
        }),
    )
}
