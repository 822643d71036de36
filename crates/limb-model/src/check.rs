//! The range checks that configuration structs repeat across the crates
//! (the model's, the controller's, the simulator's), each error naming the
//! field. Every crate turns an [`Invalid`] into its own error with `?`
//! (`ModelError::InvalidParameter`, `limb_mpc::MpcError::InvalidParameter`,
//! `limb_sim::SimError::Config`).
//!
//! ```
//! use limb_model::check;
//!
//! assert!(check::positive("alpha", 5e8).is_ok());
//! let e = check::all_non_negative(&[("beta", 0.0), ("gamma", -1.0)]).unwrap_err();
//! assert_eq!(e.to_string(), "`gamma` must be finite and non-negative, got -1");
//! ```

/// A value that failed a check: the field's dotted path and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{field}` {reason}")]
pub struct Invalid {
    /// Dotted path of the offending field (`links[1].mass_kg`).
    pub field: String,
    /// Why it was rejected (`must be finite and positive, got 0`).
    pub reason: String,
}

impl Invalid {
    /// `field` rejected because `reason`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self { field: field.into(), reason: reason.into() }
    }
}

/// `v` finite and above zero.
pub fn positive(field: impl Into<String>, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Invalid::new(field, format!("must be finite and positive, got {v}")))
    }
}

/// `v` finite and at least zero.
pub fn non_negative(field: impl Into<String>, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Invalid::new(field, format!("must be finite and non-negative, got {v}")))
    }
}

/// `v` a fraction in `[0, 1)` (a reserve, a share).
pub fn fraction(field: impl Into<String>, v: f64) -> Result<(), Invalid> {
    if v.is_finite() && (0.0..1.0).contains(&v) {
        Ok(())
    } else {
        Err(Invalid::new(field, format!("must lie in [0, 1), got {v}")))
    }
}

/// [`positive`] for each `(field, value)`; the error names the first
/// offending one.
pub fn all_positive(fields: &[(&str, f64)]) -> Result<(), Invalid> {
    fields.iter().try_for_each(|&(f, v)| positive(f, v))
}

/// [`non_negative`] for each `(field, value)`; the error names the first
/// offending one.
pub fn all_non_negative(fields: &[(&str, f64)]) -> Result<(), Invalid> {
    fields.iter().try_for_each(|&(f, v)| non_negative(f, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_bad_field_is_named() {
        assert!(all_positive(&[("a", 1.0), ("b", 2.0)]).is_ok());
        let e = all_positive(&[("a", 1.0), ("b", 0.0), ("c", f64::NAN)]);
        assert_eq!(e, Err(Invalid::new("b", "must be finite and positive, got 0")));
        assert!(positive("x", f64::INFINITY).is_err() && positive("x", f64::NAN).is_err());
        assert!(all_non_negative(&[("a", 0.0)]).is_ok());
        assert_eq!(
            non_negative("a", -1.0),
            Err(Invalid::new("a", "must be finite and non-negative, got -1"))
        );
        assert!(non_negative("x", f64::INFINITY).is_err());
        assert!(fraction("r", 0.0).is_ok() && fraction("r", 0.99).is_ok());
        assert!(
            fraction("r", 1.0).is_err() && fraction("r", -0.1).is_err() && fraction("r", f64::NAN).is_err()
        );
    }
}
