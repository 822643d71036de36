//! The geometry behind [`super::Reachability::check`]: the affine family of
//! forces that balance a load (`f = f_p + Z w`) and the least-norm point of
//! a polytope in `w` (the active-set method, or enumeration of vertices and
//! edges in one and two dimensions).

use super::MAX_ITER;
use crate::{Matrix, Vector, active_set};

/// The least-norm forces `f_p` with `J^T f_p = load` and an orthonormal basis
/// `Z` (columns) of the null space of `J^T`, by modified Gram-Schmidt with
/// reorthogonalisation on the columns of `J` and then the unit vectors (the
/// chain has a handful of links and contacts, so this is cheaper than an
/// SVD). `None` when no forces balance the load.
pub(super) fn balancing_forces(jt: &Matrix, load: &Vector) -> Option<(Vector, Matrix)> {
    let (m, nd) = jt.shape();
    let scale = jt.amax().max(f64::MIN_POSITIVE);
    let mut basis: Vec<Vector> = Vec::with_capacity(nd);
    let orthogonalise = |v: &mut Vector, basis: &[Vector]| {
        for _ in 0..2 {
            for b in basis {
                let d = b.dot(v);
                v.axpy(-d, b, 1.0);
            }
        }
    };
    for j in 0..m {
        let mut v = jt.row(j).transpose();
        orthogonalise(&mut v, &basis);
        let norm = v.norm();
        if norm > 1e-9 * scale {
            basis.push(v / norm);
        }
    }
    let rank = basis.len();
    // f_p = Q1 c (the least-norm solution lies in the range of J):
    // (J^T Q1) c = load, in the least-squares sense, then checked.
    let fp = if rank == 0 {
        Vector::zeros(nd)
    } else {
        let q1 = Matrix::from_columns(&basis);
        let b = jt * &q1;
        let c = (b.transpose() * &b).cholesky()?.solve(&(b.transpose() * load));
        &q1 * c
    };
    if !fp.iter().all(|v| v.is_finite()) || (jt * &fp - load).norm() > 1e-8 * (1.0 + load.norm()) {
        return None;
    }
    for i in 0..nd {
        if basis.len() == nd {
            break;
        }
        let mut v = Vector::zeros(nd);
        v[i] = 1.0;
        orthogonalise(&mut v, &basis);
        let norm = v.norm();
        if norm > 1e-6 {
            basis.push(v / norm);
        }
    }
    let z = if basis.len() > rank { Matrix::from_columns(&basis[rank..]) } else { Matrix::zeros(nd, 0) };
    Some((fp, z))
}

/// The least-norm `w` with `a_k^T w <= b_k` for every row and its active
/// rows, or `None` when the rows leave no point (to the active set's
/// feasibility tolerance). `warm`: rows guessed active (the previous
/// solution's, when rows have been added since); without a guess, the row
/// the origin violates most (by distance).
pub(super) fn least_norm(r: usize, rows: &[(Vector, f64)], warm: &[usize]) -> Option<(Vector, Vec<usize>)> {
    let origin_ok = |(_, b): &(Vector, f64)| *b >= -active_set::FEAS_TOL * (1.0 + b.abs());
    if rows.iter().all(origin_ok) {
        return Some((Vector::zeros(r), Vec::new()));
    }
    if r == 0 {
        return None;
    }
    if r <= 2 {
        return least_norm_planar(rows);
    }
    let g = Matrix::from_fn(rows.len(), r, |i, j| rows[i].0[j]);
    let h = Vector::from_iterator(rows.len(), rows.iter().map(|(_, b)| *b));
    let p = Matrix::identity(r, r);
    let c = Vector::zeros(r);
    let worst = rows
        .iter()
        .enumerate()
        .map(|(k, (a, b))| (k, -b / a.norm().max(f64::MIN_POSITIVE)))
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(k, _)| k);
    let guess: Vec<usize> = if warm.is_empty() { worst.into_iter().collect() } else { warm.to_vec() };
    match active_set::solve_or_why(active_set::Qp { p: &p, c: &c, g: &g, h: &h }, &guess, MAX_ITER) {
        Ok(s) => Some((s.x, s.active)),
        Err(active_set::Failure::Infeasible) => None,
        // The method could not certify the least-norm point (degenerate
        // vertices): any feasible point from its phase 1 will do.
        Err(_) => {
            let (x, _) = active_set::phase_one(&g, &h, MAX_ITER)?;
            active_set::is_feasible(&g, &h, &x).then_some((x, Vec::new()))
        }
    }
}

/// [`least_norm`] for `w` of one or two dimensions (a leg or an arm held at
/// two points), by enumeration: the least-norm point of a polygon is the
/// origin, the projection of the origin onto one row's line, or a vertex of
/// two rows, whichever satisfies the KKT conditions (multipliers
/// non-negative, every row held); the point is unique, so the first found is
/// it. Without allocation, which for the leg makes it several times faster
/// than the general active-set method. The active rows are returned for a
/// warm start.
fn least_norm_planar(rows: &[(Vector, f64)]) -> Option<(Vector, Vec<usize>)> {
    let r = rows.first()?.0.len();
    let a = |k: usize| -> [f64; 2] {
        let v = &rows[k].0;
        [v[0], if r == 2 { v[1] } else { 0.0 }]
    };
    let holds = |w: [f64; 2]| {
        rows.iter().all(|(v, b)| {
            let lhs = v[0] * w[0] + if r == 2 { v[1] * w[1] } else { 0.0 };
            lhs - b <= active_set::FEAS_TOL * (1.0 + b.abs())
        })
    };
    let out = |w: [f64; 2], act: Vec<usize>| Some((Vector::from_fn(r, |i, _| w[i]), act));
    // One active row k: w = (b_k / |a_k|^2) a_k, whose multiplier
    // -b_k / |a_k|^2 is positive only if b_k < 0 (the origin violates it).
    for (k, (_, b)) in rows.iter().enumerate() {
        let ak = a(k);
        let nn = ak[0] * ak[0] + ak[1] * ak[1];
        if *b < 0.0 && nn > 0.0 {
            let w = [ak[0] * b / nn, ak[1] * b / nn];
            if holds(w) {
                return out(w, vec![k]);
            }
        }
    }
    if r == 2 {
        for i in 0..rows.len() {
            for j in (i + 1)..rows.len() {
                let (ai, aj) = (a(i), a(j));
                let det = ai[0] * aj[1] - ai[1] * aj[0];
                let scale = (ai[0].hypot(ai[1])) * (aj[0].hypot(aj[1]));
                if det.abs() <= 1e-12 * scale {
                    continue;
                }
                let (bi, bj) = (rows[i].1, rows[j].1);
                // The vertex a_i^T w = b_i, a_j^T w = b_j ...
                let w = [(bi * aj[1] - bj * ai[1]) / det, (ai[0] * bj - aj[0] * bi) / det];
                // ... and its multipliers, from -w = l_i a_i + l_j a_j.
                let li = (-w[0] * aj[1] + w[1] * aj[0]) / det;
                let lj = (-ai[0] * w[1] + ai[1] * w[0]) / det;
                if li >= 0.0 && lj >= 0.0 && holds(w) {
                    return out(w, vec![i, j]);
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test
    use approx::abs_diff_eq;

    use super::*;

    /// A small deterministic generator (no test dependency needed).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// The enumeration for one and two dimensions agrees with the general
    /// active-set method (a second solver) on random polygons, feasible and
    /// not, and its point satisfies the KKT conditions.
    #[test]
    fn planar_least_norm_agrees_with_the_active_set() {
        let mut rng = Lcg(7);
        let (mut found, mut empty, mut far) = (0, 0, 0);
        for case in 0..3000 {
            let r = 1 + case % 2;
            let rows: Vec<(Vector, f64)> = (0..2 + case % 9)
                .map(|_| (Vector::from_fn(r, |_, _| rng.next()), 2.0 * rng.next()))
                .collect();
            let planar = least_norm_planar(&rows);
            let g = Matrix::from_fn(rows.len(), r, |i, j| rows[i].0[j]);
            let h = Vector::from_iterator(rows.len(), rows.iter().map(|(_, b)| *b));
            let general = active_set::solve_or_why(
                active_set::Qp { p: &Matrix::identity(r, r), c: &Vector::zeros(r), g: &g, h: &h },
                &[],
                MAX_ITER,
            );
            match (&planar, &general) {
                (Some((w, _)), Ok(s)) => {
                    assert!(abs_diff_eq!(w, &s.x, epsilon = 1e-7), "case {case}: {w} against {}", s.x);
                    found += 1;
                }
                // Far from the origin the general method's phase 1 gives up
                // (its regularisation, `active_set::PHASE_ONE_REGULARISATION`);
                // a point that holds every row proves the polygon non-empty.
                (Some((w, _)), Err(active_set::Failure::Infeasible)) => {
                    assert!(active_set::is_feasible(&g, &h, w) && w.norm() > 10.0, "case {case}: {w}");
                    far += 1;
                }
                (None, Err(active_set::Failure::Infeasible)) => empty += 1,
                // The origin is handled before the enumeration.
                (None, Ok(s)) if s.x.amax() == 0.0 => {}
                _ => panic!("case {case}: planar {planar:?}, active set {general:?}"),
            }
        }
        assert!(found > 300 && empty > 300 && far < found / 10, "found {found}, empty {empty}, far {far}");
    }
}
