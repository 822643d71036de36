//! The spatial model against independent evidence: every derivative against
//! central finite differences of the quantity it differentiates, at poses
//! out of every plane; the planar model as its special case (one axis per
//! link along z, gravity along -y); the linear model against the
//! equilibrium solved again with the effectors moved.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::assert_abs_diff_eq;
use limb_model::{LimbModel, Matrix, SpatialContact, SpatialLink, SpatialModel, Vector};

/// A leg with a 3-DOF hip and a 1-DOF knee at a pose out of every plane.
fn leg_pose() -> (SpatialModel, Vector) {
    (SpatialModel::leg(), Vector::from_row_slice(&[0.4, 0.25, -0.3, -0.5]))
}

/// A chain whose axes are not the coordinate axes and whose centres of
/// mass and contacts are off the links' axes, three links and three
/// contacts.
fn skewed() -> (SpatialModel, Vector) {
    let link = |length_m: f64, mass_kg: f64, com_m: [f64; 3], axes: Vec<[f64; 3]>| SpatialLink {
        length_m,
        mass_kg,
        com_m,
        axes,
    };
    let m = SpatialModel::new(
        vec![
            link(0.4, 8.0, [0.18, 0.02, -0.01], vec![[0.1, 0.2, 1.0], [0.0, 1.0, 0.3]]),
            link(0.35, 4.0, [0.15, -0.03, 0.02], vec![[0.3, -0.2, 1.0]]),
            link(0.2, 1.5, [0.08, 0.0, 0.03], vec![[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
        ],
        vec![
            SpatialContact { link: 0, point_m: [0.25, -0.06, 0.02], normal: [0.0, -1.0, 0.1] },
            SpatialContact { link: 1, point_m: [0.2, -0.05, -0.01], normal: [0.1, -1.0, 0.0] },
            SpatialContact { link: 2, point_m: [0.1, -0.03, 0.0], normal: [0.0, -1.0, 0.0] },
        ],
        [0.3, -9.81, 0.2],
    )
    .unwrap();
    (m, Vector::from_row_slice(&[0.3, -0.2, -0.6, 0.4, 0.7]))
}

/// Central differences of `f` at `q`, one column per coordinate.
fn fd(q: &Vector, f: impl Fn(&Vector) -> Vector) -> Matrix {
    let h = 1e-6;
    let cols: Vec<Vector> = (0..q.len())
        .map(|j| {
            let (mut a, mut b) = (q.clone(), q.clone());
            a[j] += h;
            b[j] -= h;
            (f(&a) - f(&b)) / (2.0 * h)
        })
        .collect();
    Matrix::from_columns(&cols)
}

fn models() -> Vec<(SpatialModel, Vector)> {
    vec![leg_pose(), skewed()]
}

#[test]
fn the_contact_jacobian_is_the_derivative_of_the_contact_positions() {
    for (m, q) in models() {
        let fd = fd(&q, |q| m.contact_positions(q).unwrap());
        assert_abs_diff_eq!(m.contact_jacobian(&q).unwrap(), fd, epsilon = 1e-8);
    }
}

#[test]
fn gravity_is_the_potentials_gradient_and_its_jacobian_the_hessian() {
    for (m, q) in models() {
        let fd_g = fd(&q, |q| Vector::from_element(1, m.potential_energy(q).unwrap())).transpose();
        assert_abs_diff_eq!(m.gravity(&q).unwrap(), fd_g.column(0).clone_owned(), epsilon = 1e-6);
        let fd_h = fd(&q, |q| m.gravity(q).unwrap());
        let h = m.gravity_jacobian(&q).unwrap();
        assert_abs_diff_eq!(h, fd_h, epsilon = 1e-6);
        assert_abs_diff_eq!(h, h.transpose(), epsilon = 1e-12);
        // The links' shares sum to it, and each is what its link's mass
        // adds: doubling that mass adds the share once more.
        let shares: Vec<Vector> = (0..m.num_links()).map(|k| m.link_gravity(&q, k).unwrap()).collect();
        let sum = shares.iter().fold(Vector::zeros(m.num_dofs()), |a, b| a + b);
        assert_abs_diff_eq!(sum, m.gravity(&q).unwrap(), epsilon = 1e-12);
        for (k, share) in shares.iter().enumerate() {
            let heavier = m.links().iter().enumerate().map(|(i, l)| limb_model::SpatialLink {
                mass_kg: if i == k { 2.0 * l.mass_kg } else { l.mass_kg },
                ..l.clone()
            });
            let two =
                limb_model::SpatialModel::new(heavier.collect(), m.contacts().to_vec(), m.gravity_mps2())
                    .unwrap();
            let added = two.gravity(&q).unwrap() - m.gravity(&q).unwrap();
            assert_abs_diff_eq!(added, share.clone(), epsilon = 1e-9);
        }
    }
    assert!(m_err().is_err());
}

/// A link index past the chain is an error, not a panic.
fn m_err() -> Result<Vector, limb_model::ModelError> {
    limb_model::SpatialModel::leg().link_gravity(&Vector::zeros(4), 2)
}

#[test]
fn the_jacobian_transposes_derivative_matches_finite_differences() {
    for (m, q) in models() {
        let f = Vector::from_fn(3 * m.num_contacts(), |i, _| 10.0 + 7.0 * (i as f64).sin());
        let fd = fd(&q, |q| m.contact_jacobian(q).unwrap().transpose() * &f);
        assert_abs_diff_eq!(m.jacobian_transpose_derivative(&q, &f).unwrap(), fd, epsilon = 1e-6);
    }
}

#[test]
fn the_planar_model_is_the_special_case_of_z_axes_and_gravity_along_minus_y() {
    // One z axis per link: the spatial angles are relative, the planar
    // ones absolute (their sums).
    let (planar, spatial) = (LimbModel::leg(), planar_leg_in_space());
    let rel = Vector::from_row_slice(&[0.5, -0.7]);
    let abs = Vector::from_row_slice(&[0.5, -0.2]);
    let x3 = spatial.contact_positions(&rel).unwrap();
    let x2 = planar.contact_positions(&abs).unwrap();
    for i in 0..2 {
        assert_abs_diff_eq!(x3[3 * i], x2[2 * i], epsilon = 1e-14);
        assert_abs_diff_eq!(x3[3 * i + 1], x2[2 * i + 1], epsilon = 1e-14);
        assert_eq!(x3[3 * i + 2], 0.0);
    }
    let v2 = planar.potential_energy(&abs).unwrap();
    assert_abs_diff_eq!(spatial.potential_energy(&rel).unwrap(), v2, epsilon = 1e-12);
    // q_abs = T q_rel with T lower-triangular ones: G_rel = T^T G_abs.
    let t = Matrix::from_row_slice(2, 2, &[1.0, 0.0, 1.0, 1.0]);
    let g2 = planar.gravity(&abs).unwrap();
    assert_abs_diff_eq!(spatial.gravity(&rel).unwrap(), t.transpose() * g2, epsilon = 1e-12);
}

/// The planar leg with only the flexion axes.
fn planar_leg_in_space() -> SpatialModel {
    let full = SpatialModel::leg();
    let links =
        full.links().iter().map(|l| SpatialLink { axes: vec![[0.0, 0.0, 1.0]], ..l.clone() }).collect();
    SpatialModel::new(links, full.contacts().to_vec(), [0.0, -9.81, 0.0]).unwrap()
}

/// The leg with each pad a patch: two points across the pad's face
/// (`half_width_m` either side of the link's axis), each on half the
/// effector's stiffness.
fn leg_with_patches(half_width_m: f64) -> SpatialModel {
    SpatialModel::leg().with_patches(half_width_m).unwrap()
}

/// The leg held in its plane by effectors of 1000 N/m each, lifted 5 cm
/// from a pose: the equilibrium of the planar chain (flexion axes only),
/// which by symmetry is one of the spatial leg's with its abduction and
/// rotation at zero, with each pad's points displaced as the pad is (so a
/// patch's points share its force). The stiffness, the effectors'
/// positions and the joint angles of `m`.
fn held(m: &SpatialModel) -> (Matrix, Vector, Vector) {
    let planar = planar_leg_in_space();
    let k2 = Matrix::identity(6, 6) * 1000.0;
    let pose = Vector::from_row_slice(&[0.3, -0.2]);
    let lift = Vector::from_row_slice(&[0.0, 0.05, 0.0, 0.0, 0.05, 0.0]);
    let x_eq2 = planar.contact_positions(&pose).unwrap() + lift;
    let (q2, _) = planar.equilibrium(&pose, &k2, &x_eq2, 1e-11, 100).unwrap();
    let spring = &x_eq2 - planar.contact_positions(&q2).unwrap();
    let q = Vector::from_row_slice(&[q2[0], 0.0, 0.0, q2[1]]);
    let x = m.contact_positions(&q).unwrap();
    let per_pad = m.num_contacts() / 2;
    let x_eq = Vector::from_fn(x.len(), |i, _| x[i] + spring[3 * (i / 3 / per_pad) + i % 3]);
    let k = Matrix::identity(x.len(), x.len()) * (1000.0 / per_pad as f64);
    let f = &k * (&x_eq - &x);
    let residual = m.gravity(&q).unwrap() - m.contact_jacobian(&q).unwrap().transpose() * &f;
    assert!(residual.amax() < 1e-9, "not an equilibrium of the spatial leg: {residual}");
    (k, x_eq, q)
}

#[test]
fn point_contacts_hold_the_legs_roll_by_their_offset_alone_a_patch_by_its_width() {
    // Turning the thigh about its own axis moves a point pad under the axis
    // sideways by r per radian, against the spring (k r^2) and with the
    // upward force pushing it further round (-F r): all that holds the
    // leg's roll on point contacts is that difference. Two points across a
    // pad's face of width w, each on half the effector's stiffness, add
    // k w^2 / 4 per pad.
    let planar = planar_leg_in_space();
    let (k, x_eq, q) = held(&SpatialModel::leg());
    let q2 = Vector::from_row_slice(&[q[0], q[3]]);
    let f2 = &k * (&x_eq - planar.contact_positions(&q2).unwrap());
    let in_plane = planar.min_stability(&q2, &k, &f2).unwrap();
    let stability = |m: &SpatialModel| {
        let (k, x_eq, q) = held(m);
        let f = &k * (&x_eq - m.contact_positions(&q).unwrap());
        m.min_stability(&q, &k, &f).unwrap()
    };
    let (points, patches) = (stability(&SpatialModel::leg()), stability(&leg_with_patches(0.075)));
    // On points the smallest stability is below the 3 N m/rad margin the
    // planar controller keeps (limb_mpc's RECOMMENDED_MIN_STABILITY_NM_PER_RAD)
    // and below the leg's in its plane: at this symmetric pose the in-plane
    // and out-of-plane directions decouple, so the weakest is out of the
    // plane (the roll).
    assert!(points < 3.0 && points < in_plane, "points {points}, in the plane {in_plane}");
    // The patches' width adds about 2 k w^2 / 4 (the coupling of the
    // directions takes a little of it).
    let added = 2.0 * 1000.0 * 0.15 * 0.15 / 4.0;
    assert!((0.8 * added..=1.05 * added).contains(&(patches - points)), "{points} -> {patches}, {added}");
}

#[test]
fn the_linear_model_predicts_the_equilibrium_of_moved_effectors() {
    let m = leg_with_patches(0.075);
    let (k, x_eq, q) = held(&m);
    let f = &k * (&x_eq - m.contact_positions(&q).unwrap());
    let lin = m.linearize(&q, &k, &f).unwrap();
    let h = 1e-6;
    for e in 0..x_eq.len() {
        let mut moved = x_eq.clone();
        moved[e] += h;
        let (q2, f2) = m.equilibrium(&q, &k, &moved, 1e-12, 50).unwrap();
        assert_abs_diff_eq!((q2 - &q) / h, lin.dq_dxeq.column(e).clone_owned(), epsilon = 1e-4);
        assert_abs_diff_eq!((f2 - &f) / h, lin.df_dxeq.column(e).clone_owned(), epsilon = 1e-2);
    }
}

#[test]
fn bad_input_is_an_error_naming_the_field() {
    let (m, q) = leg_pose();
    assert!(m.contact_positions(&Vector::zeros(3)).is_err());
    assert!(m.pose(&Vector::from_row_slice(&[f64::NAN, 0.0, 0.0, 0.0])).is_err());
    assert!(m.linearize(&q, &Matrix::identity(5, 5), &Vector::zeros(6)).is_err());
    let bad = |links: Vec<SpatialLink>, contacts: Vec<SpatialContact>| {
        SpatialModel::new(links, contacts, [0.0, -9.81, 0.0]).unwrap_err().to_string()
    };
    let link =
        SpatialLink { length_m: 0.4, mass_kg: 5.0, com_m: [0.2, 0.0, 0.0], axes: vec![[0.0, 0.0, 1.0]] };
    assert!(
        bad(vec![SpatialLink { axes: vec![[0.0; 3]], ..link.clone() }], vec![]).contains("links[0].axes[0]")
    );
    assert!(bad(vec![SpatialLink { axes: vec![], ..link.clone() }], vec![]).contains("links[0].axes"));
    assert!(bad(vec![SpatialLink { mass_kg: -1.0, ..link.clone() }], vec![]).contains("links[0].mass_kg"));
    let off = SpatialContact { link: 1, point_m: [0.1, 0.0, 0.0], normal: [0.0, -1.0, 0.0] };
    assert!(bad(vec![link.clone()], vec![off]).contains("contacts[0].link"));
    assert!(bad(vec![], vec![]).contains("links"));
    let flat = SpatialContact { link: 0, point_m: [0.1, 0.0, 0.0], normal: [0.0; 3] };
    assert!(bad(vec![link.clone()], vec![flat]).contains("contacts[0].normal"));
}

#[test]
fn the_stability_gradient_matches_differences_of_the_stability() {
    let m = leg_with_patches(0.075);
    let (k, x_eq, q) = held(&m);
    // Away from the symmetric pose, where the weakest mode is simple.
    let q = &q + Vector::from_row_slice(&[0.05, 0.1, 0.05, -0.1]);
    let f = &k * (&x_eq - m.contact_positions(&q).unwrap());
    let (lambda, grad_q, grad_f) = m.stability_gradient(&q, &k, &f).unwrap();
    assert_abs_diff_eq!(lambda, m.min_stability(&q, &k, &f).unwrap(), epsilon = 1e-9);
    let h = 1e-6;
    for j in 0..q.len() {
        let (mut up, mut down) = (q.clone(), q.clone());
        up[j] += h;
        down[j] -= h;
        let fd =
            (m.min_stability(&up, &k, &f).unwrap() - m.min_stability(&down, &k, &f).unwrap()) / (2.0 * h);
        assert_abs_diff_eq!(grad_q[j], fd, epsilon = 1e-3 * (1.0 + fd.abs()));
    }
    for i in 0..f.len() {
        let (mut up, mut down) = (f.clone(), f.clone());
        up[i] += 1e-3;
        down[i] -= 1e-3;
        let fd = (m.min_stability(&q, &k, &up).unwrap() - m.min_stability(&q, &k, &down).unwrap()) / 2e-3;
        assert_abs_diff_eq!(grad_f[i], fd, epsilon = 1e-5 * (1.0 + fd.abs()));
    }
}

#[test]
fn the_arm_in_space_is_the_planar_arm_in_its_plane() {
    // With the shoulder's abduction and rotation at zero the spatial arm's
    // contact points are the planar arm's, at the same (flexion, elbow).
    let arm = SpatialModel::arm();
    assert_eq!((arm.num_dofs(), arm.num_contacts()), (4, 2));
    let p = limb_model::LimbParams::arm();
    let planar = limb_model::LimbModel::new(p.clone(), limb_model::ContactSet::arm(&p)).unwrap();
    let q_abs = Vector::from_row_slice(&[0.6, 1.2]);
    let q3 = Vector::from_row_slice(&[0.6, 0.0, 0.0, 0.6]);
    let x2 = planar.contact_positions(&q_abs).unwrap();
    let x3 = arm.contact_positions(&q3).unwrap();
    for i in 0..2 {
        assert_abs_diff_eq!(x3[3 * i], x2[2 * i], epsilon = 1e-12);
        assert_abs_diff_eq!(x3[3 * i + 1], x2[2 * i + 1], epsilon = 1e-12);
        assert_abs_diff_eq!(x3[3 * i + 2], 0.0, epsilon = 1e-12);
    }
    let v2 = planar.potential_energy(&q_abs).unwrap();
    assert_abs_diff_eq!(arm.potential_energy(&q3).unwrap(), v2, epsilon = 1e-12);
}
