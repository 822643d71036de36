//! The configuration checks that many structs repeat, each error naming
//! the first offending field.

use crate::error::{SimError, config_err};

/// Every value finite and positive.
pub(crate) fn positive(fields: &[(&str, f64)]) -> Result<(), SimError> {
    match fields.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        Some((f, v)) => Err(config_err(*f, format!("must be finite and positive, got {v}"))),
        None => Ok(()),
    }
}

/// Every value finite and non-negative.
pub(crate) fn non_negative(fields: &[(&str, f64)]) -> Result<(), SimError> {
    match fields.iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
        Some((f, v)) => Err(config_err(*f, format!("must be finite and non-negative, got {v}"))),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;

    #[test]
    fn the_first_bad_field_is_named() {
        assert!(positive(&[("a", 1.0), ("b", 2.0)]).is_ok());
        let e = positive(&[("a", 1.0), ("b", 0.0), ("c", f64::NAN)]).unwrap_err().to_string();
        assert_eq!(e, "invalid configuration `b`: must be finite and positive, got 0");
        assert!(non_negative(&[("a", 0.0)]).is_ok());
        let e = non_negative(&[("a", -1.0)]).unwrap_err().to_string();
        assert_eq!(e, "invalid configuration `a`: must be finite and non-negative, got -1");
        assert!(non_negative(&[("x", f64::INFINITY)]).is_err());
    }
}
