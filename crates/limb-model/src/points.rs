//! One representation of a set of planar points (contact positions, forces,
//! equilibrium positions): the stacked vector `[x0, y0, x1, y1, ...]` of
//! Eq. 1 (`x`, `f`, `x_eq`, length `n d`), and its points.

use nalgebra::Vector2;

use crate::error::ModelError;
use crate::{DIM, Vector};

/// The stacked vector of `points`.
pub fn stack(points: &[Vector2<f64>]) -> Vector {
    Vector::from_iterator(points.len() * DIM, points.iter().flat_map(|p| [p.x, p.y]))
}

/// Point `i` of a stacked vector (panics when `v` holds fewer than `i + 1`
/// points: for vectors whose length the caller has checked).
pub fn point(v: &Vector, i: usize) -> Vector2<f64> {
    Vector2::new(v[DIM * i], v[DIM * i + 1])
}

/// The points of a stacked vector; `what` names it in the error when its
/// length is odd.
pub fn unstack(what: &'static str, v: &Vector) -> Result<Vec<Vector2<f64>>, ModelError> {
    if !v.len().is_multiple_of(DIM) {
        return Err(ModelError::InvalidParameter {
            field: what.into(),
            reason: format!("must hold {DIM} numbers per point, got {}", v.len()),
        });
    }
    Ok(v.as_slice().chunks_exact(DIM).map(|c| Vector2::new(c[0], c[1])).collect())
}

/// The stacked vector of `N` points as an array of `M = N d` numbers (the
/// fixed-size rows of a record); `None` when `M != N d`.
pub fn stack_array<const N: usize, const M: usize>(points: &[Vector2<f64>; N]) -> Option<[f64; M]> {
    stack(points).as_slice().try_into().ok()
}

/// `N` points from a stacked vector of exactly `N d` numbers.
pub fn unstack_array<const N: usize>(
    what: &'static str,
    v: &Vector,
) -> Result<[Vector2<f64>; N], ModelError> {
    if v.len() != N * DIM {
        return Err(ModelError::DimensionMismatch { what, expected: N * DIM, got: v.len() });
    }
    Ok(std::array::from_fn(|i| Vector2::new(v[DIM * i], v[DIM * i + 1])))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;

    #[test]
    fn stacking_and_unstacking_are_inverse() {
        let pts = [Vector2::new(1.0, 2.0), Vector2::new(-3.0, 4.5)];
        let v = stack(&pts);
        assert_eq!(v.as_slice(), &[1.0, 2.0, -3.0, 4.5]);
        assert_eq!(unstack("x", &v).unwrap(), pts.to_vec());
        assert_eq!(unstack_array::<2>("x", &v).unwrap(), pts);
        assert_eq!(point(&v, 1), pts[1]);
        assert_eq!(stack_array::<2, 4>(&pts), Some([1.0, 2.0, -3.0, 4.5]));
        assert_eq!(stack_array::<2, 3>(&pts), None);
        assert!(unstack("x_eq", &Vector::zeros(3)).unwrap_err().to_string().contains("x_eq"));
        assert!(unstack_array::<2>("x_eq", &Vector::zeros(6)).is_err());
    }
}
