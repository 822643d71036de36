//! The directions the sampled forms of Eq. 11 and 12 use: unit vectors
//! spread over the sphere ([`sphere_directions`]) and a basis of a
//! contact's tangent plane ([`tangent_basis`]).

use nalgebra::Vector3;

/// `count` unit directions spread over the sphere, in antipodal pairs (a
/// Fibonacci lattice on the upper half and its negation): the `s_j` of
/// Eq. 11's sampled form.
pub fn sphere_directions(count: usize) -> Vec<Vector3<f64>> {
    let half = count.div_ceil(2).max(1);
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let upper: Vec<Vector3<f64>> = (0..half)
        .map(|i| {
            let z = (i as f64 + 0.5) / half as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            Vector3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect();
    upper.iter().copied().chain(upper.iter().map(|d| -d)).take(count.max(2)).collect()
}

/// An orthonormal basis `(t1, t2)` of the plane normal to the unit `n`.
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let e = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let t1 = n.cross(&e).normalize();
    (t1, n.cross(&t1))
}
