//! The spatial leg's joint coordinates from its links' rotations: the hip's
//! intrinsic z-y-x angles (flexion, abduction, rotation: `R = Rz(a) Ry(b)
//! Rx(c)`, the order of `SpatialModel::leg()`'s axes) and the knee's turn
//! about the thigh's `z`.

use nalgebra::Matrix3;

/// `(a, b, c)` with `r = Rz(a) Ry(b) Rx(c)`, `b` in `[-pi/2, pi/2]`.
pub fn zyx(r: &Matrix3<f64>) -> [f64; 3] {
    let b = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    [r[(1, 0)].atan2(r[(0, 0)]), b, r[(2, 1)].atan2(r[(2, 2)])]
}

/// The angle of `r` about `z`, for a rotation about `z` (`r = Rz(a)`).
pub fn about_z(r: &Matrix3<f64>) -> f64 {
    r[(1, 0)].atan2(r[(0, 0)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    #[test]
    fn the_angles_rebuild_the_rotation() {
        for (a, b, c) in [(0.3, -0.2, 0.1), (-1.0, 0.7, 2.0), (0.0, 0.0, 0.0)] {
            let r = Rotation3::from_axis_angle(&Vector3::z_axis(), a)
                * Rotation3::from_axis_angle(&Vector3::y_axis(), b)
                * Rotation3::from_axis_angle(&Vector3::x_axis(), c);
            let [x, y, z] = zyx(r.matrix());
            assert!((x - a).abs() < 1e-12 && (y - b).abs() < 1e-12 && (z - c).abs() < 1e-12);
        }
        let k = Rotation3::from_axis_angle(&Vector3::z_axis(), -0.4);
        assert!((about_z(k.matrix()) + 0.4).abs() < 1e-12);
    }
}
