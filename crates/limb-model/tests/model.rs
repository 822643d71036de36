//! Finite-difference, closed-form and bad-input tests of the limb model.

use approx::{abs_diff_eq, assert_abs_diff_eq};

mod common;

use common::{fd_gradient, fd_jacobian, rel_err};
use limb_model::{
    Contact, ContactSet, EquilibriumOptions, LimbModel, LimbParams, Linearization, LinkParams, ModelError,
    PassiveModel, Stiffness, Vector, coords,
};

/// The nominal start state of every trial (Section IV-D).
fn q_start() -> Vector {
    Vector::from_vec(vec![0.2, -0.1])
}

/// The leg of the support's hand calculation: the paper's model
/// with r_t = 0.07 m and r_s = 0.05 m.
fn notes_leg() -> LimbModel {
    let mut p = LimbParams::leg();
    p.links[0].radius_m = 0.07;
    p.links[1].radius_m = 0.05;
    LimbModel::new(p, ContactSet::leg()).expect("valid leg")
}

fn stiff() -> Stiffness {
    Stiffness::isotropic(2, 1000.0).expect("valid stiffness")
}

/// Step for central differences of smooth trigonometric functions of O(1)
/// arguments: truncation ~h^2 = 1e-12, rounding ~eps/h ~ 2e-11, so agreement
/// to 1e-8 relative is expected; 1e-7 leaves margin.
const H: f64 = 1e-5;
const FD_TOL: f64 = 1e-7;

#[test]
fn presets_are_valid() {
    LimbParams::leg().validate().expect("leg preset");
    ContactSet::leg().validate(&LimbParams::leg()).expect("contacts preset");
    assert_eq!(LimbModel::leg(), LimbModel::new(LimbParams::leg(), ContactSet::leg()).expect("valid"));
}

#[test]
fn gravity_is_gradient_of_potential() {
    let model = LimbModel::leg();
    for q in [q_start(), Vector::from_vec(vec![0.628, 0.385]), Vector::from_vec(vec![1.3, -0.7])] {
        let g = model.gravity(&q).expect("g");
        let fd = fd_gradient(|v| model.potential_energy(v).expect("V"), &q, H);
        assert!(rel_err(&g.as_slice(), &fd.as_slice()) < FD_TOL, "g {g} vs fd {fd}");
    }
}

#[test]
fn gravity_closed_form_two_links() {
    // Absolute angles: g_t = g_a cos q_t (m_t L_t/2 + m_s L_t), g_s = g_a m_s L_s/2 cos q_s.
    let model = LimbModel::leg();
    let q = q_start();
    let g = model.gravity(&q).expect("g");
    let ga = 9.81;
    let gt = ga * 0.2f64.cos() * (12.3 * 0.215 + 4.95 * 0.43);
    let gs = ga * 4.95 * 0.205 * (-0.1f64).cos();
    assert!(abs_diff_eq!(g[0], gt, epsilon = 1e-12) && abs_diff_eq!(g[1], gs, epsilon = 1e-12), "{g}");
}

#[test]
fn jacobian_matches_fd_of_positions() {
    let model = LimbModel::leg();
    let q = Vector::from_vec(vec![0.4, -0.3]);
    let j = model.contact_jacobian(&q).expect("J");
    let fd = fd_jacobian(|v| model.contact_positions(v).expect("x"), &q, H);
    assert!(rel_err(&j.as_slice(), &fd.as_slice()) < FD_TOL);
}

#[test]
fn jacobian_at_measured_points_matches_fd_of_a_point_fixed_to_its_link() {
    // A point displaced from the model's contact (moved along and off the
    // link, as a pad that slipped and a surface at another radius put it),
    // carried rigidly by its link: its Jacobian by finite differences.
    let model = LimbModel::leg();
    let q = Vector::from_vec(vec![0.4, -0.3]);
    let offset = [(0.03, -0.01), (-0.02, 0.015)];
    let moved = |v: &Vector| {
        let x = model.contact_positions(v).expect("x");
        let mut out = x.clone();
        for (i, c) in model.contacts().contacts.iter().enumerate() {
            let (a, b) = offset[i];
            let (u, n) = ((v[c.link].cos(), v[c.link].sin()), (v[c.link].sin(), -v[c.link].cos()));
            out[2 * i] += a * u.0 + b * n.0;
            out[2 * i + 1] += a * u.1 + b * n.1;
        }
        out
    };
    let j = model.contact_jacobian_at(&q, &moved(&q)).expect("J at x");
    let fd = fd_jacobian(moved, &q, H);
    assert!(rel_err(&j.as_slice(), &fd.as_slice()) < FD_TOL, "{j} vs {fd}");
    // At the model's own points it is the model's Jacobian.
    let x = model.contact_positions(&q).expect("x");
    let same = model.contact_jacobian_at(&q, &x).expect("J at x(q)");
    assert_abs_diff_eq!(same, model.contact_jacobian(&q).expect("J"), epsilon = 1e-15);
    assert!(model.contact_jacobian_at(&q, &Vector::zeros(3)).is_err());
}

#[test]
fn contact_positions_match_eq_21_22() {
    let model = notes_leg();
    let q = q_start();
    let x = model.contact_positions(&q).expect("x");
    let (qt, qs) = (0.2f64, -0.1f64);
    let xt = [0.07 * qt.sin() + 0.2 * qt.cos(), -0.07 * qt.cos() + 0.2 * qt.sin()];
    let xs = [
        0.05 * qs.sin() + 0.198 * qs.cos() + 0.43 * qt.cos(),
        -0.05 * qs.cos() + 0.198 * qs.sin() + 0.43 * qt.sin(),
    ];
    for (a, b) in x.iter().zip(xt.iter().chain(xs.iter())) {
        assert_abs_diff_eq!(a, b, epsilon = 1e-15);
    }
}

#[test]
fn gravity_and_passive_jacobians_match_fd() {
    let mut p = LimbParams::leg();
    p.passive = PassiveModel::RienerEdrich1999;
    let model = LimbModel::new(p, ContactSet::leg()).expect("valid");
    for q in [q_start(), Vector::from_vec(vec![0.628, 0.385]), Vector::from_vec(vec![0.471, -0.443])] {
        let dg = model.gravity_jacobian(&q).expect("dg");
        let fd = fd_jacobian(|v| model.gravity(v).expect("g"), &q, H);
        assert!(rel_err(&dg.as_slice(), &fd.as_slice()) < FD_TOL);
        let dh = model.passive_jacobian(&q).expect("dh");
        let fd = fd_jacobian(|v| model.passive_torque(v).expect("h"), &q, H);
        // h has exponentials with rates up to 0.15/deg = 8.6/rad: the third
        // derivative is ~600x larger than for trig terms, hence 1e-6.
        assert!(rel_err(&dh.as_slice(), &fd.as_slice()) < 1e-6, "dh {dh} fd {fd}");
    }
}

#[test]
fn passive_model_signs_follow_riener_edrich() {
    // With the knee straight (q_s = q_t) Riener & Edrich's knee moment is a
    // flexion moment (M_K(0, 0) = e^1.8 - e^-3.971 - 4.82 + e^2.22 ~ 10.4 N m),
    // which pulls the shank down: tau_s = -M_K < 0, so h_s = +M_K > 0.
    let mut p = LimbParams::leg();
    p.passive = PassiveModel::RienerEdrich1999;
    let model = LimbModel::new(p, ContactSet::leg()).expect("valid");
    let h = model.passive_torque(&Vector::from_vec(vec![0.0, 0.0])).expect("h");
    let mk = 1.8f64.exp() - (-3.971f64).exp() - 4.82 + 2.22f64.exp();
    let mh = 1.4655f64.exp() - 1.3403f64.exp() + 8.072;
    assert!(abs_diff_eq!(h[1], mk, epsilon = 1e-12), "{h}");
    assert!((h[0] + mh + mk).abs() < 1e-12, "{h}");
    // None gives zero.
    assert_eq!(LimbModel::leg().passive_torque(&q_start()).expect("h").amax(), 0.0);
}

#[test]
fn passive_scale_multiplies_the_torques_and_their_jacobian() {
    let mut p = LimbParams::leg();
    p.passive = PassiveModel::RienerEdrich1999;
    let one = LimbModel::new(p.clone(), ContactSet::leg()).expect("valid");
    p.passive_scale = 1.7;
    let scaled = LimbModel::new(p.clone(), ContactSet::leg()).expect("valid");
    let q = Vector::from_vec(vec![0.628, 0.385]);
    let (h1, h) = (one.passive_torque(&q).expect("h"), scaled.passive_torque(&q).expect("h"));
    assert!((&h - &h1 * 1.7).amax() < 1e-12 * h1.amax(), "{h} vs {h1}");
    let (d1, d) = (one.passive_jacobian(&q).expect("dh"), scaled.passive_jacobian(&q).expect("dh"));
    assert!((&d - &d1 * 1.7).amax() < 1e-12 * d1.amax());
    for bad in [-0.1, f64::NAN, f64::INFINITY] {
        p.passive_scale = bad;
        assert!(
            matches!(p.validate(), Err(ModelError::InvalidParameter { field, .. }) if field == "passive_scale"),
            "{bad}"
        );
    }
}

#[test]
fn passive_model_needs_two_links() {
    let mut p = LimbParams::leg();
    p.links.push(p.links[1]);
    p.passive = PassiveModel::RienerEdrich1999;
    assert!(matches!(p.validate(), Err(ModelError::InvalidParameter { field, .. }) if field == "passive"));
}

#[test]
fn jacobian_transpose_derivative_matches_fd() {
    let model = notes_leg();
    let q = Vector::from_vec(vec![0.3, -0.2]);
    let f = Vector::from_vec(vec![-20.0, 120.0, 10.0, 50.0]);
    let d = model.jacobian_transpose_derivative(&q, &f).expect("dJ^T f");
    let fd = fd_jacobian(|v| model.contact_jacobian(v).expect("J").transpose() * &f, &q, H);
    assert!(rel_err(&d.as_slice(), &fd.as_slice()) < FD_TOL);
}

#[test]
fn support_at_start_matches_hand_calculation() {
    let model = notes_leg();
    let q = q_start();
    let s = model.support(&q, &stiff()).expect("support");
    // Hand calculation. A compressive normal force lambda at distance d along
    // a link, applied at radius r below the axis along -n, has moment
    // (d u + r n) x (-lambda n) = lambda d about the link's proximal joint
    // (u x -n = 1, n x n = 0): the radius drops out.
    // Shank, moments about the knee: lambda_s d_s = m_s g L_s/2 cos q_s.
    let (qt, qs, g) = (0.2f64, -0.1f64, 9.81);
    let (mt, lt, ms, ls, dt, ds) = (12.3, 0.43, 4.95, 0.41, 0.2, 0.198);
    let lambda_s = ms * g * ls / 2.0 * qs.cos() / ds;
    // Whole leg, moments about the hip: the shank force also acts at the knee
    // L_t u_t, adding lambda_s L_t (u_t x -n_s) = lambda_s L_t cos(q_t - q_s).
    let lambda_t = (mt * g * lt / 2.0 * qt.cos() + ms * g * (lt * qt.cos() + ls / 2.0 * qs.cos())
        - lambda_s * ds
        - lambda_s * lt * (qt - qs).cos())
        / dt;
    assert!(
        abs_diff_eq!(lambda_s, 50.03, epsilon = 0.01) && abs_diff_eq!(lambda_t, 126.7, epsilon = 0.1),
        "{lambda_t} {lambda_s}"
    );
    assert!(abs_diff_eq!(s.normal_forces_n[0], lambda_t, epsilon = 1e-9), "{}", s.normal_forces_n);
    assert!(abs_diff_eq!(s.normal_forces_n[1], lambda_s, epsilon = 1e-9), "{}", s.normal_forces_n);
    // The forces are normal: zero tangential component.
    let t = model.tangents(&q).expect("c");
    for i in 0..2 {
        let ti = t.fixed_rows::<2>(2 * i);
        assert!(ti.dot(&s.forces_n.fixed_rows::<2>(2 * i)).abs() < 1e-9);
    }
    // And x_eq reproduces them: K (x_eq - x) = f.
    let x = model.contact_positions(&q).expect("x");
    assert_abs_diff_eq!((&s.x_eq - x) * 1000.0, s.forces_n, epsilon = 1e-9);
}

#[test]
fn equilibrium_returns_to_start_from_elsewhere() {
    let model = notes_leg();
    let q = q_start();
    let s = model.support(&q, &stiff()).expect("support");
    for q0 in [
        Vector::from_vec(vec![0.0, 0.0]),
        Vector::from_vec(vec![0.5, 0.2]),
        Vector::from_vec(vec![0.1, -0.5]),
    ] {
        let sol = model.equilibrium(&s.x_eq, &stiff(), &q0, &EquilibriumOptions::default()).expect("eq");
        assert!(abs_diff_eq!(&sol.q, &q, epsilon = 1e-10), "{} from {q0}", sol.q);
        assert_abs_diff_eq!(&sol.forces_n, &s.forces_n, epsilon = 1e-6);
    }
}

/// Solve the equilibrium at `x_eq`, starting from `q0`.
fn solve(model: &LimbModel, k: &Stiffness, x_eq: &Vector, q0: &Vector) -> Vector {
    model.equilibrium(x_eq, k, q0, &EquilibriumOptions::default()).expect("equilibrium").q
}

#[test]
fn exact_linearization_matches_fd_of_equilibrium() {
    for model in [LimbModel::leg(), notes_leg()] {
        let k = stiff();
        let q = q_start();
        let s = model.support(&q, &k).expect("support");
        let lin = model.linearize(&q, &k, &s.forces_n, Linearization::Exact).expect("lin");
        // Step 1e-6 m on x_eq; the equilibrium is solved to 1e-13 relative, so
        // the quotient carries ~1e-7 relative noise, plus O(h^2) truncation.
        let h = 1e-6;
        let fd_q = fd_jacobian(|xe| solve(&model, &k, xe, &q), &s.x_eq, h);
        let rel = (&lin.dq_dxeq - &fd_q).norm() / fd_q.norm();
        assert!(rel < 1e-6, "dq/dx_eq rel err {rel}");
        let x_of = |xe: &Vector| {
            let qe = solve(&model, &k, xe, &q);
            k.matrix() * (xe - model.contact_positions(&qe).expect("x"))
        };
        let fd_f = fd_jacobian(x_of, &s.x_eq, h);
        let rel = (&lin.df_dxeq - &fd_f).norm() / fd_f.norm();
        assert!(rel < 1e-6, "df/dx_eq rel err {rel}");
    }
}

#[test]
fn paper_form_differs_from_exact_by_about_twenty_percent() {
    let model = notes_leg();
    let k = stiff();
    let q = q_start();
    let s = model.support(&q, &k).expect("support");
    let exact = model.linearize(&q, &k, &s.forces_n, Linearization::Exact).expect("exact");
    let paper = model.linearize(&q, &k, &s.forces_n, Linearization::ConstantJacobian).expect("paper");
    let rel = (&paper.dq_dxeq - &exact.dq_dxeq).norm() / exact.dq_dxeq.norm();
    // Holding J fixed drops about 20% of the stiffness here.
    assert!((0.1..0.3).contains(&rel), "relative difference {rel}");
}

#[test]
fn coords_round_trip() {
    let q = Vector::from_vec(vec![0.628, 0.385, -0.2]);
    let rel = coords::absolute_to_relative(&q);
    assert_abs_diff_eq!(rel[1], 0.385 - 0.628, epsilon = 1e-15);
    assert_abs_diff_eq!(coords::relative_to_absolute(&rel), q, epsilon = 1e-15);
}

#[test]
fn scaling_scales_mass_and_length() {
    let p = LimbParams::leg().scaled(1.15, 0.85).expect("scaled");
    assert_abs_diff_eq!(p.links[0].mass_kg, 12.3 * 1.15, epsilon = 1e-12);
    assert_abs_diff_eq!(p.links[1].length_m, 0.41 * 0.85, epsilon = 1e-12);
    assert_abs_diff_eq!(p.links[1].com_m, 0.205 * 0.85, epsilon = 1e-12);
    assert_eq!(p.links[0].radius_m, LimbParams::leg().links[0].radius_m);
    assert!(LimbParams::leg().scaled(0.0, 1.0).is_err());
    assert!(LimbParams::leg().scaled(1.0, f64::NAN).is_err());
}

fn field_of(e: ModelError) -> String {
    match e {
        ModelError::InvalidParameter { field, .. } => field,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn validation_names_the_field() {
    type Mutation = Box<dyn Fn(&mut LimbParams)>;
    let cases: Vec<(Mutation, &str)> = vec![
        (Box::new(|p| p.links[0].length_m = 0.0), "links[0].length_m"),
        (Box::new(|p| p.links[1].length_m = f64::INFINITY), "links[1].length_m"),
        (Box::new(|p| p.links[0].mass_kg = -1.0), "links[0].mass_kg"),
        (Box::new(|p| p.links[1].mass_kg = f64::NAN), "links[1].mass_kg"),
        (Box::new(|p| p.links[0].com_m = 0.5), "links[0].com_m"),
        (Box::new(|p| p.links[1].com_m = -0.01), "links[1].com_m"),
        (Box::new(|p| p.links[0].radius_m = -0.01), "links[0].radius_m"),
        (Box::new(|p| p.gravity_mps2 = f64::NAN), "gravity_mps2"),
        (Box::new(|p| p.links.clear()), "links"),
    ];
    for (mutate, field) in cases {
        let mut p = LimbParams::leg();
        mutate(&mut p);
        assert_eq!(field_of(p.validate().expect_err(field)), field);
        assert!(LimbModel::new(p, ContactSet::leg()).is_err());
    }
    let bad_link = ContactSet { contacts: vec![Contact { link: 2, distance_m: 0.1 }] };
    assert_eq!(field_of(bad_link.validate(&LimbParams::leg()).expect_err("link")), "contacts[0].link");
    let bad_d = ContactSet { contacts: vec![Contact { link: 0, distance_m: 0.5 }] };
    assert_eq!(field_of(bad_d.validate(&LimbParams::leg()).expect_err("d")), "contacts[0].distance_m");
    let empty = ContactSet { contacts: vec![] };
    assert_eq!(field_of(empty.validate(&LimbParams::leg()).expect_err("empty")), "contacts");
}

#[test]
fn stiffness_validation() {
    assert!(Stiffness::isotropic(2, -5.0).is_err());
    assert!(Stiffness::isotropic(2, f64::NAN).is_err());
    let asym = Stiffness { blocks: vec![nalgebra::Matrix2::new(1000.0, 10.0, 0.0, 1000.0)] };
    assert!(asym.validate().is_err());
    let indefinite = Stiffness { blocks: vec![nalgebra::Matrix2::new(1000.0, 0.0, 0.0, -1.0)] };
    assert!(indefinite.validate().is_err());
    // Wrong number of blocks for the model.
    let model = LimbModel::leg();
    let k1 = Stiffness::isotropic(1, 1000.0).expect("k");
    assert!(matches!(model.support(&q_start(), &k1), Err(ModelError::DimensionMismatch { .. })));
    let k = stiff().matrix();
    assert_eq!(k.shape(), (4, 4));
    assert_eq!(k[(2, 2)], 1000.0);
    assert_eq!(k[(0, 2)], 0.0);
}

#[test]
fn non_finite_and_misshapen_inputs_are_errors() {
    let model = LimbModel::leg();
    let k = stiff();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let q = Vector::from_vec(vec![0.2, bad]);
        assert!(matches!(model.gravity(&q), Err(ModelError::NonFinite { what: "q" })));
        assert!(model.contact_positions(&q).is_err());
        assert!(model.contact_jacobian(&q).is_err());
        assert!(model.support(&q, &k).is_err());
        let f = Vector::zeros(4);
        assert!(model.linearize(&q, &k, &f, Linearization::Exact).is_err());
        let xeq = Vector::from_vec(vec![0.2, bad, 0.6, 0.0]);
        let r = model.equilibrium(&xeq, &k, &q_start(), &EquilibriumOptions::default());
        assert!(matches!(r, Err(ModelError::NonFinite { what: "x_eq" })));
        let f_bad = Vector::from_vec(vec![0.0, bad, 0.0, 0.0]);
        assert!(model.linearize(&q_start(), &k, &f_bad, Linearization::Exact).is_err());
    }
    let short = Vector::from_vec(vec![0.2]);
    assert!(matches!(model.gravity(&short), Err(ModelError::DimensionMismatch { .. })));
}

#[test]
fn non_converging_equilibrium_is_an_error() {
    let model = LimbModel::leg();
    let k = stiff();
    let s = model.support(&q_start(), &k).expect("support");
    let opts = EquilibriumOptions { max_iterations: 1, ..Default::default() };
    let r = model.equilibrium(&s.x_eq, &k, &Vector::from_vec(vec![1.5, -1.0]), &opts);
    assert!(matches!(r, Err(ModelError::NotConverged { .. })), "{r:?}");
    // x_eq far above the limb's reach: the effectors pull the leg into a
    // stretched configuration where the solver may still converge, but with
    // a nonsense tolerance it must say so rather than return garbage.
    let opts = EquilibriumOptions { tolerance: f64::NAN, ..Default::default() };
    assert!(model.equilibrium(&s.x_eq, &k, &q_start(), &opts).is_err());
}

#[test]
fn singular_linear_model_is_an_error() {
    // One contact at the hip (d = 0, r = 0) gives J = 0 on the thigh and a
    // horizontal thigh has dg/dq = 0: the m x m matrix has a zero row.
    let mut p = LimbParams::leg();
    p.links[0].radius_m = 0.0;
    let model = LimbModel::new(p, ContactSet { contacts: vec![Contact { link: 0, distance_m: 0.0 }] })
        .expect("valid");
    let k = Stiffness::isotropic(1, 1000.0).expect("k");
    let q = Vector::from_vec(vec![0.0, 0.0]);
    let r = model.linearize(&q, &k, &Vector::zeros(2), Linearization::ConstantJacobian);
    assert!(matches!(r, Err(ModelError::Singular { .. })), "{r:?}");
}

#[test]
fn support_that_would_pull_is_an_error() {
    // Both contacts on the thigh and none on the shank: the shank cannot be held.
    let model = LimbModel::new(
        LimbParams::leg(),
        ContactSet {
            contacts: vec![Contact { link: 0, distance_m: 0.1 }, Contact { link: 0, distance_m: 0.3 }],
        },
    )
    .expect("valid");
    assert!(model.support(&q_start(), &stiff()).is_err());
    // The leg lifted so high that the thigh is past vertical: the shank
    // support must pull.
    let model = LimbModel::leg();
    let r = model.support(&Vector::from_vec(vec![2.0, 2.5]), &stiff());
    assert!(matches!(r, Err(ModelError::NoSupport { .. })), "{r:?}");
}

#[test]
fn config_rejects_unknown_keys() {
    let json = r#"{"links":[{"length_m":0.4,"mass_kg":1.0,"com_m":0.2,"radius_m":0.05,"colour":"red"}]}"#;
    assert!(serde_json::from_str::<LimbParams>(json).is_err());
    let toml_ok = "[[links]]\nlength_m = 0.4\nmass_kg = 1.0\ncom_m = 0.2\nradius_m = 0.05\n";
    let p: LimbParams = toml::from_str(toml_ok).expect("valid toml");
    assert_eq!(p.gravity_mps2, 9.81);
    assert_eq!(p.passive, PassiveModel::None);
    assert!(toml::from_str::<LimbParams>(&format!("{toml_ok}masss = 2\n")).is_err());
    let p: LimbParams = toml::from_str(&format!("passive = \"riener_edrich1999\"\n{toml_ok}")).expect("p");
    assert_eq!(p.passive, PassiveModel::RienerEdrich1999);
    let _ = LinkParams { length_m: 1.0, mass_kg: 1.0, com_m: 0.5, radius_m: 0.0 };
}

#[test]
fn three_link_arm_needs_no_code_change() {
    let link = LinkParams { length_m: 0.3, mass_kg: 2.0, com_m: 0.13, radius_m: 0.04 };
    let p = LimbParams {
        links: vec![link; 3],
        gravity_mps2: 9.81,
        passive: PassiveModel::None,
        passive_scale: 1.0,
    };
    let c = ContactSet { contacts: (0..3).map(|l| Contact { link: l, distance_m: 0.15 }).collect() };
    let model = LimbModel::new(p, c).expect("arm");
    let q = Vector::from_vec(vec![0.3, 0.1, -0.2]);
    let s = model.support(&q, &Stiffness::isotropic(3, 800.0).expect("k")).expect("support");
    assert_eq!(s.x_eq.len(), 6);
    assert!(s.normal_forces_n.iter().all(|&l| l > 0.0));
}
