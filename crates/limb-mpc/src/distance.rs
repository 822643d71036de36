//! The largest per-entry difference of two readings (their infinity-norm
//! distance): how far the joints moved between two ticks, how far the limb
//! is from a waypoint, how fast the normal forces change.

/// `max_k |a_k - b_k|` over the common length, 0 for none; an entry that is
/// NaN on either side is skipped (the readings are checked finite first).
pub(crate) fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::max_abs_diff;

    #[test]
    fn the_largest_difference_whatever_its_sign() {
        assert_eq!(max_abs_diff(&[1.0, -2.0, 0.5], &[1.5, 1.0, 0.5]), 3.0);
        assert_eq!(max_abs_diff(&[], &[]), 0.0);
        assert_eq!(max_abs_diff(&[f64::NAN, 2.0], &[0.0, 0.0]), 2.0);
    }
}
