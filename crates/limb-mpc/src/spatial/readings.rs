//! What the 3D controller reads, from what a robot measures: each pad's
//! force shared among its patch's two points by the pad's centre of
//! pressure ([`patch_forces`]), and each effector's displacement still to
//! come under its impedance ([`pending_settling_m`]).

use limb_model::spatial::DIM3;

use crate::Vector;
use crate::error::MpcError;

/// Each pad's force on the limb (stacked `3E`, N: an F/T sensor's
/// resultant) shared between its patch's two points at `-h` and `+h`
/// across the face (`h` = `half_width_m`, the order of
/// `limb_model::SpatialModel::with_patches`) by the lever rule on its
/// centre of pressure `pressure_offsets_m` (one per pad, m from the face's
/// centre line toward the `+h` point; clamped to the face). `h = 0`: the
/// pads' forces unchanged (one point each).
pub fn patch_forces(
    pad_forces_n: &Vector,
    pressure_offsets_m: &[f64],
    half_width_m: f64,
) -> Result<Vector, MpcError> {
    let pads = pressure_offsets_m.len();
    if pad_forces_n.len() != DIM3 * pads {
        return Err(MpcError::InvalidState {
            what: "pad_forces_n",
            reason: format!("needs 3 values per pad ({pads} pads), got {}", pad_forces_n.len()),
        });
    }
    if !(half_width_m.is_finite() && half_width_m >= 0.0) {
        return Err(MpcError::InvalidParameter {
            field: "half_width_m".into(),
            reason: format!("must be finite and non-negative, got {half_width_m}"),
        });
    }
    if half_width_m == 0.0 {
        return Ok(pad_forces_n.clone());
    }
    let mut out = Vector::zeros(2 * DIM3 * pads);
    for (i, &o) in pressure_offsets_m.iter().enumerate() {
        let plus = (0.5 + o / (2.0 * half_width_m)).clamp(0.0, 1.0);
        let f = pad_forces_n.fixed_rows::<3>(DIM3 * i);
        out.fixed_rows_mut::<3>(DIM3 * 2 * i).copy_from(&(f * (1.0 - plus)));
        out.fixed_rows_mut::<3>(DIM3 * (2 * i + 1)).copy_from(&(f * plus));
    }
    Ok(out)
}

/// Each effector's displacement still to come (stacked `3E`, m), the
/// input of `SpatialController::step_settling`: its equilibrium `x_eq_m`
/// less its pad's face centre `pads_m` less the pad's force on the limb
/// over the impedance's stiffness `k_n_per_m` (at rest the force on the
/// limb is `K (x_eq - x)`, the impedance carrying the pad's own weight, so
/// this is zero once the pad has settled).
pub fn pending_settling_m(x_eq_m: &Vector, pads_m: &Vector, pad_forces_n: &Vector, k_n_per_m: f64) -> Vector {
    x_eq_m - pads_m - pad_forces_n / k_n_per_m
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;

    #[test]
    fn the_lever_rule_keeps_the_resultant_and_its_moment_about_the_centre() {
        let f = Vector::from_row_slice(&[1.0, -2.0, 30.0, 0.5, 0.0, 10.0]);
        let (offsets, h) = ([0.02, -0.075], 0.075);
        let split = patch_forces(&f, &offsets, h).unwrap();
        for (pad, &o) in offsets.iter().enumerate() {
            let minus = split.fixed_rows::<3>(6 * pad);
            let plus = split.fixed_rows::<3>(6 * pad + 3);
            let resultant = f.fixed_rows::<3>(3 * pad);
            assert!((minus + plus - resultant).amax() < 1e-12);
            // The points' moment about the centre line is the resultant's
            // at its centre of pressure.
            assert!(((plus - minus) * h - resultant * o).amax() < 1e-12);
        }
        assert_eq!(patch_forces(&f, &offsets, 0.0).unwrap(), f);
        assert!(patch_forces(&f, &[0.0], h).unwrap_err().to_string().contains("pad_forces_n"));
        assert!(patch_forces(&f, &offsets, -1.0).unwrap_err().to_string().contains("half_width_m"));
    }
}
