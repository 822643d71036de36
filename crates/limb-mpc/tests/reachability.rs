//! Reachability (static holdability) against independent evidence: a brute
//! force search over the two-parameter family of balancing forces, the
//! model's own stability, and the proof that Goal 1 at K = 500 N/m cannot be
//! held inside the friction cone.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{Contact, ContactSet, LimbModel, LimbParams, Stiffness, Vector};
use limb_mpc::{MpcParams, Reachability, UnreachableReason};

const GOAL_1: [f64; 2] = [0.628, 0.385];

fn reach(k: f64, mpc: &MpcParams) -> Reachability {
    Reachability::new(LimbModel::leg(), Stiffness::isotropic(2, k).unwrap(), mpc, &[]).unwrap()
}

/// Every constraint the check claims, evaluated directly on `f`.
fn admissible(model: &LimbModel, k: f64, mpc: &MpcParams, q: &Vector, f: &Vector) -> Result<(), String> {
    let load = model.static_load(q).unwrap();
    let res = model.contact_jacobian(q).unwrap().transpose() * f - &load;
    if res.norm() > 1e-6 * (1.0 + load.norm()) {
        return Err(format!("J^T f - g = {res}"));
    }
    let (nrm, tan) = (model.normals(q).unwrap(), model.tangents(q).unwrap());
    let mu = (1.0 - mpc.friction_reserve) * mpc.mu;
    for i in 0..2 {
        let n = -(nrm[2 * i] * f[2 * i] + nrm[2 * i + 1] * f[2 * i + 1]);
        let t = tan[2 * i] * f[2 * i] + tan[2 * i + 1] * f[2 * i + 1];
        if n < mpc.f_break_n - 1e-6 || n > mpc.f_discomfort_n + 1e-6 {
            return Err(format!("normal {n}"));
        }
        if t.abs() > mu * n + 1e-6 {
            return Err(format!("friction |{t}| > {mu} * {n}"));
        }
    }
    if let Some(margin) = mpc.min_stability_nm_per_rad {
        let s = model.stability(q, &Stiffness::isotropic(2, k).unwrap(), f).unwrap();
        if s.min_eigenvalue_nm_per_rad < margin - 1e-6 {
            return Err(format!("stability {}", s.min_eigenvalue_nm_per_rad));
        }
    }
    Ok(())
}

/// Brute force: the balancing forces are `f_p + a z1 + b z2`; search a fine
/// grid of `(a, b)` for an admissible one.
fn brute_force_holdable(model: &LimbModel, k: f64, mpc: &MpcParams, q: &Vector) -> bool {
    let jt = model.contact_jacobian(q).unwrap().transpose();
    let load = model.static_load(q).unwrap();
    let svd = jt.clone().svd(true, true);
    let fp = svd.solve(&load, 1e-12).unwrap();
    // Null space of J^T (2 x 4) from the full SVD of J^T^T.
    let full = (jt.transpose() * jt.clone()).symmetric_eigen();
    let mut z = Vec::new();
    for c in 0..4 {
        if full.eigenvalues[c].abs() < 1e-9 {
            z.push(full.eigenvectors.column(c).into_owned());
        }
    }
    assert_eq!(z.len(), 2);
    let steps = 240;
    let range = 2.0 * mpc.f_discomfort_n;
    for ia in 0..=steps {
        for ib in 0..=steps {
            let a = -range + 2.0 * range * ia as f64 / steps as f64;
            let b = -range + 2.0 * range * ib as f64 / steps as f64;
            let f = &fp + &z[0] * a + &z[1] * b;
            if admissible(model, k, mpc, q, &f).is_ok() {
                return true;
            }
        }
    }
    false
}

#[test]
fn goal_1_at_low_stiffness_is_refused_for_stability() {
    let mpc = MpcParams::recommended();
    let r = reach(500.0, &mpc).check(&Vector::from_row_slice(&GOAL_1)).unwrap();
    assert!(matches!(r, Err(UnreachableReason::Stability { .. })), "{r:?}");
    // Even the paper's cone (no reserve) with a margin of 0: the proof of
    // docs/controller.md says no admissible forces make it stable.
    let paper_cone = MpcParams { friction_reserve: 0.0, min_stability_nm_per_rad: Some(0.0), ..mpc.clone() };
    let r = reach(500.0, &paper_cone).check(&Vector::from_row_slice(&GOAL_1)).unwrap();
    assert!(matches!(r, Err(UnreachableReason::Stability { .. })), "{r:?}");
    // Without the stability requirement the forces exist.
    let no_margin = MpcParams { min_stability_nm_per_rad: None, ..mpc };
    assert!(reach(500.0, &no_margin).check(&Vector::from_row_slice(&GOAL_1)).unwrap().is_ok());
}

#[test]
fn holdable_poses_come_with_forces_that_hold_them() {
    let mpc = MpcParams::recommended();
    let model = LimbModel::leg();
    for k in [1000.0, 2000.0] {
        let h = reach(k, &mpc).check(&Vector::from_row_slice(&GOAL_1)).unwrap().unwrap();
        admissible(&model, k, &mpc, &Vector::from_row_slice(&GOAL_1), &h.forces_n).unwrap();
    }
}

/// Over the goal study's workspace and all three stiffnesses, the check
/// agrees with the brute-force search: a pose it calls holdable has
/// admissible forces (its own, checked directly), and a pose it refuses has
/// none on the grid.
#[test]
fn agrees_with_brute_force_over_the_workspace() {
    let model = LimbModel::leg();
    let mpc = MpcParams::recommended();
    let mut refused = 0;
    let mut held = 0;
    for k in [500.0, 1000.0, 2000.0] {
        let r = reach(k, &mpc);
        for qt in [0.157, 0.471, 0.785, 1.0] {
            for qs in [-0.6, -0.2, 0.2, 0.6] {
                let q = Vector::from_row_slice(&[qt, qs]);
                if qs - qt > -0.01 {
                    continue;
                }
                match r.check(&q).unwrap() {
                    Ok(h) => {
                        admissible(&model, k, &mpc, &q, &h.forces_n)
                            .unwrap_or_else(|e| panic!("{q} K {k}: {e}"));
                        held += 1;
                    }
                    Err(reason) => {
                        assert!(
                            !brute_force_holdable(&model, k, &mpc, &q),
                            "{q} K {k}: refused ({reason:?})"
                        );
                        refused += 1;
                    }
                }
            }
        }
    }
    assert!(held > 10 && refused > 0, "held {held}, refused {refused}");
}

#[test]
fn each_reason_is_reported() {
    let q = Vector::from_row_slice(&[0.4, 0.1]);
    let mpc = MpcParams::recommended();
    // Beyond the knee limit (hyperextended).
    let r = reach(1000.0, &mpc).check(&Vector::from_row_slice(&[0.2, 0.3])).unwrap();
    assert_eq!(r, Err(UnreachableReason::JointLimit { limit: "knee".into() }));
    // A normal-force limit too low for the leg's weight. With two contacts
    // on two links the balancing forces have two free parameters, enough to
    // put both normal forces anywhere: within 20 N the tangential forces
    // must carry the rest, outside the cones.
    let r =
        Reachability::new(LimbModel::leg(), Stiffness::isotropic(2, 1000.0).unwrap(), &mpc, &[20.0, 20.0])
            .unwrap()
            .check(&q)
            .unwrap();
    assert_eq!(r, Err(UnreachableReason::FrictionCone));
    // One contact on the shank: the forces are determined (no free
    // parameter), and the one that balances the leg presses above 20 N.
    let shank_only = LimbModel::new(
        LimbParams::leg(),
        ContactSet { contacts: vec![Contact { link: 1, distance_m: 0.198 }] },
    )
    .unwrap();
    let one = MpcParams { beta: vec![500.0], ..mpc.clone() };
    let lone = Reachability::new(shank_only.clone(), Stiffness::isotropic(1, 1000.0).unwrap(), &one, &[20.0])
        .unwrap()
        .check(&q)
        .unwrap();
    assert_eq!(lone, Err(UnreachableReason::NormalBounds));
    let load = shank_only.static_load(&q).unwrap();
    let jt = shank_only.contact_jacobian(&q).unwrap().transpose();
    let f = jt.lu().solve(&load).unwrap();
    let normal = -shank_only.normals(&q).unwrap().dot(&f);
    assert!(normal > 20.0, "the one balancing force presses {normal} N");
    // No friction: only the normal-only support (LimbModel::support) can
    // hold the leg; where it would have to pull, the cone is the reason.
    let frictionless = MpcParams { mu: 0.0, min_stability_nm_per_rad: None, ..mpc.clone() };
    let k = Stiffness::isotropic(2, 1000.0).unwrap();
    let model = LimbModel::leg();
    let mut found = 0;
    for qt in [0.0, 0.3, 0.6, 0.9, 1.2, 1.5] {
        for qs in [-1.5, -1.0, -0.5, 0.0, 0.5, 1.0] {
            let q = Vector::from_row_slice(&[qt, qs]);
            if qs - qt > -0.01 || qs - qt < -1.8 {
                continue;
            }
            let verdict = reach(1000.0, &frictionless).check(&q).unwrap();
            match model.support(&q, &k) {
                Ok(s) if s.normal_forces_n.iter().all(|&n| (5.0..=150.0).contains(&n)) => {
                    assert!(verdict.is_ok(), "{q}: {verdict:?}")
                }
                Ok(_) => {}
                Err(_) => {
                    assert_eq!(verdict, Err(UnreachableReason::FrictionCone), "{q}");
                    found += 1;
                }
            }
        }
    }
    assert!(found > 0);
    // A contact on the thigh alone cannot hold the shank.
    let thigh_only = LimbModel::new(
        LimbParams::leg(),
        ContactSet { contacts: vec![Contact { link: 0, distance_m: 0.2 }] },
    )
    .unwrap();
    let one = MpcParams { beta: vec![500.0], ..mpc };
    let r = Reachability::new(thigh_only, Stiffness::isotropic(1, 1000.0).unwrap(), &one, &[])
        .unwrap()
        .check(&q)
        .unwrap();
    assert_eq!(r, Err(UnreachableReason::NoSupport));
    // Malformed input is an error, not a verdict.
    assert!(
        reach(1000.0, &MpcParams::recommended()).check(&Vector::from_row_slice(&[f64::NAN, 0.0])).is_err()
    );
}
