//! The paper's general formulation in three dimensions (Section III with
//! d = 3): a spatial serial chain of links, each on one or more revolute
//! joints at its proximal end (a hip's flexion, abduction and rotation; a
//! knee's flexion), with point contacts on the links, gravity, the contact
//! Jacobian, the linear model of Eq. 14-19 and the static stability of an
//! equilibrium (the smallest eigenvalue of the potential's Hessian).
//!
//! Coordinates: `q` holds every joint's angle relative to its parent, link
//! by link and, within a link, in the order of its axes (intrinsic
//! rotations: each axis is in the frame the previous ones have turned).
//! Link `k`'s frame is `R_k = R_{k-1} Rot(a_1, q_1) ... Rot(a_r, q_r)` over
//! its axes `a`, its proximal joint at `o_k = o_{k-1} + R_{k-1} [L_{k-1},
//! 0, 0]` (the base link's at the origin, `R_{-1} = I`): a link points
//! along its frame's `x`. The planar model ([`crate::LimbModel`]) is the
//! special case of one axis per link along `z` with gravity along `-y`
//! (absolute angles there are the sums of these relative ones;
//! `tests/spatial.rs` checks the two against each other).
//!
//! Every derivative is that of the kinematics in closed form: the column of
//! joint `j` (world axis `w_j`, origin `o_j`) in the Jacobian of a point `x`
//! distal to it is `w_j x (x - o_j)`, and for `i <= j` in chain order the
//! second derivative is `w_i x (w_j x (x - o_j))`.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use crate::error::{ModelError, check_len};
use crate::{Matrix, Vector};

/// Components of a spatial point.
pub const DIM3: usize = 3;

/// The ranges of [`SpatialModel::leg`]'s joint coordinates, rad, in its
/// order: hip flexion and the knee as the planar leg's
/// ([`crate::description::LEG_HIP_RANGE_RAD`],
/// [`crate::description::LEG_KNEE_RANGE_RAD`]); hip abduction and rotation
/// the smaller side of the clinical norms of hip motion (the AAOS's:
/// adduction 30 deg of abduction's 45, internal rotation 35 deg of
/// external's 45), on both sides, since the model does not say which leg
/// it is.
pub const LEG3D_RANGES_RAD: [[f64; 2]; 4] = [
    crate::description::LEG_HIP_RANGE_RAD,
    [-30.0 * std::f64::consts::PI / 180.0, 30.0 * std::f64::consts::PI / 180.0],
    [-35.0 * std::f64::consts::PI / 180.0, 35.0 * std::f64::consts::PI / 180.0],
    crate::description::LEG_KNEE_RANGE_RAD,
];

/// One link of a spatial chain.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialLink {
    /// Proximal to distal joint along the link's `x`, m.
    pub length_m: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the link's frame, m.
    pub com_m: [f64; 3],
    /// The revolute axes of the link's proximal joint, in order, each in
    /// the frame the previous ones have turned (unit length after
    /// normalisation; at least one).
    pub axes: Vec<[f64; 3]>,
}

/// A point contact on a link.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialContact {
    /// Index of the link it is on.
    pub link: usize,
    /// Its position in the link's frame, m.
    pub point_m: [f64; 3],
    /// The limb surface's outward normal there, in the link's frame (unit
    /// length after normalisation): a pad pressing on the limb pushes
    /// along its negative (the compressive normal force of Eq. 13 is
    /// `-n . f`).
    pub normal: [f64; 3],
}

/// A spatial limb: links, contacts and gravity.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialModel {
    links: Vec<SpatialLink>,
    contacts: Vec<SpatialContact>,
    gravity_mps2: Vector3<f64>,
    /// The link of each joint coordinate.
    dof_link: Vec<usize>,
    /// Each joint coordinate's axis in its link's intermediate frame (unit).
    dof_axis: Vec<Unit<Vector3<f64>>>,
}

/// One configuration's kinematics ([`SpatialModel::pose`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialPose {
    /// Each link's frame in the world.
    pub rotations: Vec<Matrix3<f64>>,
    /// Each link's proximal joint in the world, and the last link's tip, m.
    pub origins: Vec<Vector3<f64>>,
    /// Each joint coordinate's axis in the world.
    pub axes: Vec<Vector3<f64>>,
}

/// The linear model of Eq. 14-19 in three dimensions
/// ([`SpatialModel::linearize`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialLinearModel {
    /// `dq/dx_eq`, rad/m, `m x 3n` (Eq. 17).
    pub dq_dxeq: Matrix,
    /// `df/dx_eq`, N/m, `3n x 3n` (Eq. 19).
    pub df_dxeq: Matrix,
    /// The contact Jacobian `J(q)`, `3n x m`.
    pub jacobian: Matrix,
    /// `dG/dq + J^T K J - d(J^T f)/dq`, `m x m`: the Hessian of the
    /// potential of gravity and the effectors' springs at fixed `x_eq`
    /// (Eq. 16 with the contact Jacobian's derivative kept).
    pub system: Matrix,
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> ModelError {
    ModelError::InvalidParameter { field: field.into(), reason: reason.into() }
}

fn finite3(field: &str, v: &[f64; 3]) -> Result<(), ModelError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(invalid(field, format!("must be finite, got {v:?}")))
    }
}

impl SpatialModel {
    /// Validate and build the model: every link with a positive length and
    /// mass, a finite centre of mass and at least one non-zero finite axis;
    /// every contact on a link, at a finite point; gravity finite.
    pub fn new(
        links: Vec<SpatialLink>,
        contacts: Vec<SpatialContact>,
        gravity_mps2: [f64; 3],
    ) -> Result<Self, ModelError> {
        if links.is_empty() {
            return Err(invalid("links", "needs at least one link"));
        }
        let mut dof_link = Vec::new();
        let mut dof_axis = Vec::new();
        for (k, l) in links.iter().enumerate() {
            crate::check::positive(format!("links[{k}].length_m"), l.length_m)?;
            crate::check::positive(format!("links[{k}].mass_kg"), l.mass_kg)?;
            finite3(&format!("links[{k}].com_m"), &l.com_m)?;
            if l.axes.is_empty() {
                return Err(invalid(format!("links[{k}].axes"), "needs at least one joint axis"));
            }
            for (a, axis) in l.axes.iter().enumerate() {
                let field = format!("links[{k}].axes[{a}]");
                finite3(&field, axis)?;
                let v = Vector3::from(*axis);
                let unit = Unit::try_new(v, 1e-9).ok_or_else(|| invalid(field, "must not be zero"))?;
                dof_link.push(k);
                dof_axis.push(unit);
            }
        }
        for (i, c) in contacts.iter().enumerate() {
            if c.link >= links.len() {
                return Err(invalid(
                    format!("contacts[{i}].link"),
                    format!("must be a link, 0 to {}, got {}", links.len() - 1, c.link),
                ));
            }
            finite3(&format!("contacts[{i}].point_m"), &c.point_m)?;
            let field = format!("contacts[{i}].normal");
            finite3(&field, &c.normal)?;
            if Vector3::from(c.normal).norm() < 1e-9 {
                return Err(invalid(field, "must not be zero"));
            }
        }
        finite3("gravity_mps2", &gravity_mps2)?;
        Ok(Self { links, contacts, gravity_mps2: Vector3::from(gravity_mps2), dof_link, dof_axis })
    }

    /// The planar model's leg ([`crate::LimbParams::leg`], its pads where
    /// [`crate::ContactSet::leg`] puts them) in space: the platform's plane
    /// is `x` (distal) and `z` (lateral), `y` up; the hip turns about `z`
    /// (flexion, the planar angle), then `y` (abduction), then the thigh's
    /// own `x` (rotation); the knee about `z` (flexion). Each pad on its
    /// link's underside, as in the plane.
    pub fn leg() -> Self {
        // The planar leg's own parameters are valid, so this one is.
        Self::from_planar(&crate::LimbParams::leg(), &crate::ContactSet::leg())
            .unwrap_or_else(|_| unreachable!())
    }

    /// The planar model's arm ([`crate::LimbParams::arm`], de Leva's
    /// segments, its pads where [`crate::ContactSet::arm`] puts them) in
    /// space as [`Self::leg`] is: a 3-DOF shoulder (flexion about `z`,
    /// abduction about `y`, the upper arm's rotation about its own `x`) and
    /// the elbow about `z`.
    pub fn arm() -> Self {
        let p = crate::LimbParams::arm();
        // The planar arm's own parameters are valid, so this one is.
        Self::from_planar(&p, &crate::ContactSet::arm(&p)).unwrap_or_else(|_| unreachable!())
    }

    /// A planar chain in space: its first joint a 3-DOF ball (about `z`, the
    /// planar angle, then `y`, then the link's own `x`), the others hinges
    /// about `z`; each link's centre of mass on its axis; each contact on
    /// its link's underside (`-y` of the link, the planar radius below the
    /// axis) with the outward normal `-y`; gravity along `-y`.
    pub fn from_planar(p: &crate::LimbParams, c: &crate::ContactSet) -> Result<Self, ModelError> {
        let links = p
            .links
            .iter()
            .enumerate()
            .map(|(k, l)| SpatialLink {
                length_m: l.length_m,
                mass_kg: l.mass_kg,
                com_m: [l.com_m, 0.0, 0.0],
                axes: if k == 0 {
                    vec![[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]
                } else {
                    vec![[0.0, 0.0, 1.0]]
                },
            })
            .collect();
        let mut contacts = Vec::with_capacity(c.contacts.len());
        for (i, c) in c.contacts.iter().enumerate() {
            let link = p.links.get(c.link).ok_or_else(|| {
                invalid(format!("contacts[{i}].link"), format!("must be a link, 0 to {}", p.links.len() - 1))
            })?;
            contacts.push(SpatialContact {
                link: c.link,
                point_m: [c.distance_m, -link.radius_m, 0.0],
                normal: [0.0, -1.0, 0.0],
            });
        }
        Self::new(links, contacts, [0.0, -p.gravity_mps2, 0.0])
    }

    /// The same chain with other contacts (validated as [`Self::new`]
    /// does): several points on one link model a pad's patch.
    pub fn with_contacts(&self, contacts: Vec<SpatialContact>) -> Result<Self, ModelError> {
        Self::new(self.links.clone(), contacts, self.gravity_mps2.into())
    }

    /// The same chain with each contact a patch of two points
    /// `half_width_m` either side of it along its link's `z` (across a
    /// pad's face, for [`Self::leg`]'s pads), contact `i`'s points at `2i`
    /// and `2i + 1`: a pad that can hold the link's roll by pressing one
    /// side harder, which a point cannot.
    pub fn with_patches(&self, half_width_m: f64) -> Result<Self, ModelError> {
        crate::check::non_negative("half_width_m", half_width_m)?;
        let points = self
            .contacts
            .iter()
            .flat_map(|c| {
                [-half_width_m, half_width_m].map(|dz| SpatialContact {
                    point_m: [c.point_m[0], c.point_m[1], c.point_m[2] + dz],
                    ..*c
                })
            })
            .collect();
        self.with_contacts(points)
    }

    /// Number of joint coordinates `m` (the length of `q`).
    pub fn num_dofs(&self) -> usize {
        self.dof_link.len()
    }

    /// Number of links.
    pub fn num_links(&self) -> usize {
        self.links.len()
    }

    /// Number of contacts `n`.
    pub fn num_contacts(&self) -> usize {
        self.contacts.len()
    }

    /// The links.
    pub fn links(&self) -> &[SpatialLink] {
        &self.links
    }

    /// The contacts.
    pub fn contacts(&self) -> &[SpatialContact] {
        &self.contacts
    }

    /// Check that `q` has one finite angle per joint coordinate.
    pub fn check_q(&self, q: &Vector) -> Result<(), ModelError> {
        check_len("q", self.num_dofs(), q.len())?;
        if q.iter().all(|v| v.is_finite()) { Ok(()) } else { Err(ModelError::NonFinite { what: "q" }) }
    }

    /// The kinematics at `q`: each link's frame and proximal joint, each
    /// joint coordinate's world axis.
    pub fn pose(&self, q: &Vector) -> Result<SpatialPose, ModelError> {
        self.check_q(q)?;
        let mut rotations = Vec::with_capacity(self.num_links());
        let mut origins = Vec::with_capacity(self.num_links() + 1);
        let mut axes = Vec::with_capacity(self.num_dofs());
        let mut r = Matrix3::identity();
        let mut o = Vector3::zeros();
        let mut j = 0;
        for (k, link) in self.links.iter().enumerate() {
            while j < self.num_dofs() && self.dof_link[j] == k {
                let a = self.dof_axis[j];
                axes.push(r * a.into_inner());
                r *= Rotation3::from_axis_angle(&a, q[j]).into_inner();
                j += 1;
            }
            origins.push(o);
            rotations.push(r);
            o += r * Vector3::new(link.length_m, 0.0, 0.0);
        }
        origins.push(o);
        Ok(SpatialPose { rotations, origins, axes })
    }

    /// The world position of a point at `local` in link `k`'s frame.
    fn point(pose: &SpatialPose, k: usize, local: &[f64; 3]) -> Vector3<f64> {
        pose.origins[k] + pose.rotations[k] * Vector3::from(*local)
    }

    /// `dx/dq` (`3 x m`) of the point `x` on link `k`.
    fn point_jacobian(&self, pose: &SpatialPose, k: usize, x: &Vector3<f64>) -> Matrix {
        let mut out = Matrix::zeros(DIM3, self.num_dofs());
        for (j, &l) in self.dof_link.iter().enumerate().take_while(|(_, l)| **l <= k) {
            let col = pose.axes[j].cross(&(x - pose.origins[l]));
            out.fixed_view_mut::<3, 1>(0, j).copy_from(&col);
        }
        out
    }

    /// `d^2 x / dq_i dq_j` of the point `x` on link `k`, for `i, j` of
    /// links up to `k` (zero otherwise).
    fn point_hessian(
        &self,
        pose: &SpatialPose,
        k: usize,
        x: &Vector3<f64>,
        i: usize,
        j: usize,
    ) -> Vector3<f64> {
        let (i, j) = (i.min(j), i.max(j));
        if self.dof_link[j] > k {
            return Vector3::zeros();
        }
        let r = x - pose.origins[self.dof_link[j]];
        pose.axes[i].cross(&pose.axes[j].cross(&r))
    }

    /// The contact positions, stacked `3n`, m.
    pub fn contact_positions(&self, q: &Vector) -> Result<Vector, ModelError> {
        Ok(self.contact_positions_at(&self.pose(q)?))
    }

    /// [`Self::contact_positions`] at a pose.
    fn contact_positions_at(&self, pose: &SpatialPose) -> Vector {
        let mut x = Vector::zeros(DIM3 * self.num_contacts());
        for (i, c) in self.contacts.iter().enumerate() {
            x.fixed_rows_mut::<3>(DIM3 * i).copy_from(&Self::point(pose, c.link, &c.point_m));
        }
        x
    }

    /// Each contact's outward surface normal in the world (unit).
    pub fn normals(&self, q: &Vector) -> Result<Vec<Vector3<f64>>, ModelError> {
        let pose = self.pose(q)?;
        Ok(self
            .contacts
            .iter()
            .map(|c| (pose.rotations[c.link] * Vector3::from(c.normal)).normalize())
            .collect())
    }

    /// The contact Jacobian `J = dx/dq`, `3n x m`.
    pub fn contact_jacobian(&self, q: &Vector) -> Result<Matrix, ModelError> {
        Ok(self.contact_jacobian_at(&self.pose(q)?))
    }

    /// [`Self::contact_jacobian`] at a pose.
    fn contact_jacobian_at(&self, pose: &SpatialPose) -> Matrix {
        let mut out = Matrix::zeros(DIM3 * self.num_contacts(), self.num_dofs());
        for (i, c) in self.contacts.iter().enumerate() {
            let x = Self::point(pose, c.link, &c.point_m);
            out.rows_mut(DIM3 * i, DIM3).copy_from(&self.point_jacobian(pose, c.link, &x));
        }
        out
    }

    /// Gravitational potential energy `V = -sum_k m_k g . c_k`, J, with `c_k`
    /// link `k`'s centre of mass.
    pub fn potential_energy(&self, q: &Vector) -> Result<f64, ModelError> {
        let pose = self.pose(q)?;
        Ok(self
            .links
            .iter()
            .enumerate()
            .map(|(k, l)| -l.mass_kg * self.gravity_mps2.dot(&Self::point(&pose, k, &l.com_m)))
            .sum())
    }

    /// The gravity vector `G = dV/dq`, N m (the `g(q)` of Eq. 5).
    pub fn gravity(&self, q: &Vector) -> Result<Vector, ModelError> {
        Ok(self.gravity_at(&self.pose(q)?))
    }

    /// [`Self::gravity`] at a pose.
    fn gravity_at(&self, pose: &SpatialPose) -> Vector {
        let mut g = Vector::zeros(self.num_dofs());
        for (k, l) in self.links.iter().enumerate() {
            let c = Self::point(pose, k, &l.com_m);
            g -= self.point_jacobian(pose, k, &c).transpose() * (l.mass_kg * self.gravity_mps2);
        }
        g
    }

    /// `out += sum_i w_i . d^2 x_i / dq dq` over the points `x_i` on links
    /// `k_i` with weights `w_i` (symmetric: each pair once, mirrored).
    fn add_weighted_hessians(
        &self,
        pose: &SpatialPose,
        points: impl Iterator<Item = (usize, Vector3<f64>, Vector3<f64>)>,
        out: &mut Matrix,
    ) {
        let m = self.num_dofs();
        for (k, x, w) in points {
            for i in 0..m {
                for j in i..m {
                    let v = w.dot(&self.point_hessian(pose, k, &x, i, j));
                    out[(i, j)] += v;
                    if i != j {
                        out[(j, i)] += v;
                    }
                }
            }
        }
    }

    /// `dG/dq`, N m/rad, `m x m` (symmetric: the potential's Hessian).
    pub fn gravity_jacobian(&self, q: &Vector) -> Result<Matrix, ModelError> {
        let pose = self.pose(q)?;
        let mut out = Matrix::zeros(self.num_dofs(), self.num_dofs());
        self.add_gravity_jacobian(&pose, &mut out);
        Ok(out)
    }

    /// `out += dG/dq` at a pose.
    fn add_gravity_jacobian(&self, pose: &SpatialPose, out: &mut Matrix) {
        let coms = self
            .links
            .iter()
            .enumerate()
            .map(|(k, l)| (k, Self::point(pose, k, &l.com_m), -l.mass_kg * self.gravity_mps2));
        self.add_weighted_hessians(pose, coms, out);
    }

    /// `d(J^T f)/dq`, `m x m`, at fixed forces `forces_n` (stacked `3n`, N):
    /// the term Eq. 16's paper form drops.
    pub fn jacobian_transpose_derivative(&self, q: &Vector, forces_n: &Vector) -> Result<Matrix, ModelError> {
        check_len("forces_n", DIM3 * self.num_contacts(), forces_n.len())?;
        let pose = self.pose(q)?;
        let mut out = Matrix::zeros(self.num_dofs(), self.num_dofs());
        self.add_jacobian_transpose_derivative(&pose, forces_n, 1.0, &mut out);
        Ok(out)
    }

    /// `out += sign d(J^T f)/dq` at a pose (`forces_n` of the right length).
    fn add_jacobian_transpose_derivative(
        &self,
        pose: &SpatialPose,
        forces_n: &Vector,
        sign: f64,
        out: &mut Matrix,
    ) {
        let points = self.contacts.iter().enumerate().map(|(i, c)| {
            let f: Vector3<f64> = forces_n.fixed_rows::<3>(DIM3 * i).into_owned();
            (c.link, Self::point(pose, c.link, &c.point_m), f * sign)
        });
        self.add_weighted_hessians(pose, points, out);
    }

    /// Linearise the quasistatic equilibrium `G(q) = J^T K (x_eq - x)` at
    /// `q` with the effectors' forces on the limb `forces_n` (stacked `3n`)
    /// and their Cartesian stiffness `stiffness` (`3n x 3n`, N/m):
    /// `dq/dx_eq = (dG/dq + J^T K J - d(J^T f)/dq)^-1 J^T K` (Eq. 17) and
    /// `df/dx_eq = K (I - J dq/dx_eq)` (Eq. 19). Returns
    /// [`ModelError::Singular`] when the `m x m` matrix is ill-conditioned
    /// ([`crate::linear::MIN_RCOND`]).
    pub fn linearize(
        &self,
        q: &Vector,
        stiffness: &Matrix,
        forces_n: &Vector,
    ) -> Result<SpatialLinearModel, ModelError> {
        const WHAT: &str = "dG/dq + J^T K J - d(J^T f)/dq (Eq. 16, d = 3)";
        let (jac, system) = self.hessian(q, stiffness, forces_n)?;
        crate::linear::check_conditioning(WHAT, &system)?;
        let jtk = jac.transpose() * stiffness;
        let dq_dxeq =
            system.clone().lu().solve(&jtk).ok_or(ModelError::Singular { what: WHAT, rcond: 0.0 })?;
        let nd = stiffness.nrows();
        let df_dxeq = stiffness * (Matrix::identity(nd, nd) - &jac * &dq_dxeq);
        Ok(SpatialLinearModel { dq_dxeq, df_dxeq, jacobian: jac, system })
    }

    /// The contact Jacobian and `dG/dq + J^T K J - d(J^T f)/dq` (the
    /// potential's Hessian at fixed `x_eq`), `stiffness` checked: `3n x 3n`
    /// and finite.
    fn hessian(
        &self,
        q: &Vector,
        stiffness: &Matrix,
        forces_n: &Vector,
    ) -> Result<(Matrix, Matrix), ModelError> {
        let nd = DIM3 * self.num_contacts();
        check_len("stiffness (rows)", nd, stiffness.nrows())?;
        check_len("stiffness (columns)", nd, stiffness.ncols())?;
        if !stiffness.iter().all(|v| v.is_finite()) {
            return Err(invalid("stiffness", "must be finite"));
        }
        check_len("forces_n", nd, forces_n.len())?;
        let pose = self.pose(q)?;
        let jac = self.contact_jacobian_at(&pose);
        let mut h = jac.transpose() * stiffness * &jac;
        self.add_gravity_jacobian(&pose, &mut h);
        self.add_jacobian_transpose_derivative(&pose, forces_n, -1.0, &mut h);
        Ok((jac, h))
    }

    /// The static stability of the equilibrium at `q` held by springs of
    /// `stiffness` with forces `forces_n` on the limb: the smallest
    /// eigenvalue of the potential's Hessian at fixed `x_eq`
    /// ([`SpatialLinearModel::system`], symmetrised), N m/rad. Positive:
    /// every small displacement of the joints raises the potential.
    pub fn min_stability(
        &self,
        q: &Vector,
        stiffness: &Matrix,
        forces_n: &Vector,
    ) -> Result<f64, ModelError> {
        let (_, h) = self.hessian(q, stiffness, forces_n)?;
        let sym = (&h + h.transpose()) * 0.5;
        Ok(sym.symmetric_eigenvalues().min())
    }

    /// The stability ([`Self::min_stability`]) and its gradients, for a
    /// controller's first-order stability row: `(lambda, d lambda/dq at
    /// fixed forces, d lambda/df at fixed q)`, N m/rad, N m/rad^2 and
    /// m/rad. With `v` the weakest mode (the unit eigenvector), `d lambda =
    /// v^T dH v` for a simple eigenvalue. The potential's Hessian `H` is
    /// linear in the forces through `-d(J^T f)/dq`, the Hessian of `f .
    /// x(q)`, so `d lambda/df_i = -d^2 x_i(q + s v)/ds^2`, the contact
    /// points' second derivative along the mode (central differences of
    /// the positions); `d lambda/dq_j` is `v^T dH/dq_j v` by central
    /// differences of `H` (step 1e-5 rad).
    pub fn stability_gradient(
        &self,
        q: &Vector,
        stiffness: &Matrix,
        forces_n: &Vector,
    ) -> Result<(f64, Vector, Vector), ModelError> {
        let sym = |q: &Vector| -> Result<Matrix, ModelError> {
            let (_, h) = self.hessian(q, stiffness, forces_n)?;
            Ok((&h + h.transpose()) * 0.5)
        };
        let h0 = sym(q)?;
        let eig = h0.clone().symmetric_eigen();
        let (k, lambda) = eig
            .eigenvalues
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .ok_or_else(|| invalid("q", "needs at least one joint coordinate"))?;
        let v = eig.eigenvectors.column(k).clone_owned();
        let m = self.num_dofs();
        let step = 1e-5;
        let mut grad_q = Vector::zeros(m);
        for j in 0..m {
            let (mut up, mut down) = (q.clone(), q.clone());
            up[j] += step;
            down[j] -= step;
            let (hu, hd) = (sym(&up)?, sym(&down)?);
            grad_q[j] = (v.dot(&(&hu * &v)) - v.dot(&(&hd * &v))) / (2.0 * step);
        }
        let along = 1e-4;
        let x = |s: f64| self.contact_positions(&(q + &v * s));
        let second = (x(along)? - x(0.0)? * 2.0 + x(-along)?) / (along * along);
        Ok((lambda, grad_q, -second))
    }

    /// The quasistatic equilibrium for effectors at `x_eq` (stacked `3n`)
    /// with stiffness `stiffness`, by Newton's method from `q0` with a
    /// backtracking line search on the residual: `q` with `G(q) = J^T K
    /// (x_eq - x(q))` to `tol` N m, and the forces on the limb there.
    /// [`ModelError::NotConverged`] after `max_iter` steps. Newton's method
    /// finds an equilibrium, not necessarily a stable one: see
    /// [`Self::min_stability`].
    pub fn equilibrium(
        &self,
        q0: &Vector,
        stiffness: &Matrix,
        x_eq: &Vector,
        tol: f64,
        max_iter: usize,
    ) -> Result<(Vector, Vector), ModelError> {
        check_len("x_eq", DIM3 * self.num_contacts(), x_eq.len())?;
        let residual_at = |q: &Vector| -> Result<(Vector, Vector), ModelError> {
            let pose = self.pose(q)?;
            let f = stiffness * (x_eq - self.contact_positions_at(&pose));
            Ok((self.gravity_at(&pose) - self.contact_jacobian_at(&pose).transpose() * &f, f))
        };
        let mut q = q0.clone();
        let (mut residual, mut f) = residual_at(&q)?;
        for _ in 0..max_iter {
            if residual.amax() <= tol {
                return Ok((q, f));
            }
            let lin = self.linearize(&q, stiffness, &f)?;
            let step = lin.system.lu().solve(&residual).ok_or(ModelError::Singular {
                what: "the equilibrium's Newton matrix (d = 3)",
                rcond: 0.0,
            })?;
            // Halve the step until the residual shrinks (at most 2^-20).
            let mut scale = 1.0;
            loop {
                let trial = &q - &step * scale;
                let (r, f_trial) = residual_at(&trial)?;
                if r.norm() < residual.norm() || scale < 1e-6 {
                    (q, residual, f) = (trial, r, f_trial);
                    break;
                }
                scale *= 0.5;
            }
        }
        Err(ModelError::NotConverged { iterations: max_iter, residual: residual.amax() })
    }
}
