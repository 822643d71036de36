//! [`LimbModel`]: kinematics, contact Jacobians and statics of a planar
//! serial chain in absolute link angles (the statics, gravity and passive
//! moments, in `statics`).
//!
//! Notation: `u(a) = [cos a, sin a]` points along a link, `u'(a) = [-sin a, cos a]`,
//! and the outward normal of the underside surface is `n(a) = [sin a, -cos a]`
//! (the pads press from below), with `n' = u` and `u' = -n`.

use nalgebra::Vector2;

use crate::contact::{ContactFrames, ContactSet};
use crate::error::{ModelError, check_finite, check_len};
use crate::params::LimbParams;
use crate::pose::{Pose, along, normal_of, perp, push_joints};
use crate::{DIM, Matrix, Vector};

mod statics;

/// A validated limb with its contacts. Every method that takes `q` checks its
/// length and finiteness and returns [`ModelError`] rather than NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct LimbModel {
    params: LimbParams,
    contacts: ContactSet,
    /// `sum_{k > j} m_k` for each link `j`: the mass hanging beyond joint `j+1`.
    distal_mass_kg: Vec<f64>,
}

impl LimbModel {
    /// Validate `params` and `contacts` and build the model.
    pub fn new(params: LimbParams, contacts: ContactSet) -> Result<Self, ModelError> {
        params.validate()?;
        contacts.validate(&params)?;
        Ok(Self::assemble(params, contacts))
    }

    /// Build from parameters already validated.
    fn assemble(params: LimbParams, contacts: ContactSet) -> Self {
        let m = params.links.len();
        let distal_mass_kg = (0..m).map(|j| params.links[j + 1..].iter().map(|l| l.mass_kg).sum()).collect();
        Self { params, contacts, distal_mass_kg }
    }

    /// The paper's leg: [`LimbParams::leg`] with [`ContactSet::leg`]. The
    /// presets are valid by construction (a test validates them).
    pub fn leg() -> Self {
        Self::assemble(LimbParams::leg(), ContactSet::leg())
    }

    /// The limb's parameters.
    pub fn params(&self) -> &LimbParams {
        &self.params
    }

    /// The contacts.
    pub fn contacts(&self) -> &ContactSet {
        &self.contacts
    }

    /// A copy with the contacts moved (for example to where the effectors
    /// actually touch the limb).
    pub fn with_contacts(&self, contacts: ContactSet) -> Result<Self, ModelError> {
        Self::new(self.params.clone(), contacts)
    }

    /// Number of links `m`.
    pub fn num_links(&self) -> usize {
        self.params.links.len()
    }

    /// Number of contacts `n`.
    pub fn num_contacts(&self) -> usize {
        self.contacts.len()
    }

    /// Check a configuration vector: length `m` and finite.
    pub fn check_q(&self, q: &Vector) -> Result<(), ModelError> {
        check_len("q", self.num_links(), q.len())?;
        check_finite("q", q.iter())
    }

    /// Check a stacked contact-space vector (`x`, `f`, `x_eq`): length `nd`, finite.
    pub fn check_contact_vector(&self, what: &'static str, v: &Vector) -> Result<(), ModelError> {
        check_len(what, self.num_contacts() * DIM, v.len())?;
        check_finite(what, v.iter())
    }

    /// Positions of the `m + 1` joints (the base at the origin, then each
    /// link's distal end), m.
    pub fn joint_positions(&self, q: &Vector) -> Result<Vec<Vector2<f64>>, ModelError> {
        self.check_q(q)?;
        let mut out = Vec::with_capacity(self.num_links() + 1);
        push_joints(&self.params, q.iter().map(|&a| along(a)), &mut out);
        Ok(out)
    }

    /// The kinematics of `q` ([`Pose`]), for the methods that take one.
    pub fn pose(&self, q: &Vector) -> Result<Pose, ModelError> {
        let mut pose = Pose::default();
        self.pose_into(q, &mut pose)?;
        Ok(pose)
    }

    /// [`Self::pose`] into `pose`, reusing its storage; `q` is checked.
    pub fn pose_into(&self, q: &Vector, pose: &mut Pose) -> Result<(), ModelError> {
        self.check_q(q)?;
        pose.fill(&self.params, q);
        Ok(())
    }

    /// Check that `pose` is of a configuration of this limb.
    fn check_pose(&self, pose: &Pose) -> Result<(), ModelError> {
        check_len("pose", self.num_links(), pose.num_links())
    }

    /// Contact positions `x(q)`, stacked `nd` (Eq. 21-22 generalised):
    /// `x_i = sum_{j < l} L_j u(q_j) + d_i u(q_l) + r_l n(q_l)` for a contact
    /// on link `l`.
    pub fn contact_positions(&self, q: &Vector) -> Result<Vector, ModelError> {
        let joints = self.joint_positions(q)?;
        let mut x = Vector::zeros(self.num_contacts() * DIM);
        for (i, c) in self.contacts.contacts.iter().enumerate() {
            let a = q[c.link];
            let r = self.params.links[c.link].radius_m;
            let u = along(a);
            let p = joints[c.link] + c.distance_m * u + r * normal_of(u);
            x.fixed_rows_mut::<2>(i * DIM).copy_from(&p);
        }
        Ok(x)
    }

    /// Outward surface normals `n_i = [sin q_l, -cos q_l]`, stacked `nd`.
    pub fn normals(&self, q: &Vector) -> Result<Vector, ModelError> {
        self.check_q(q)?;
        Ok(self.stack_per_contact(|l| normal_of(along(q[l]))))
    }

    /// Surface tangents `c_i = [cos q_l, sin q_l]` (distal direction), stacked `nd`.
    pub fn tangents(&self, q: &Vector) -> Result<Vector, ModelError> {
        self.check_q(q)?;
        Ok(self.stack_per_contact(|l| along(q[l])))
    }

    /// Every contact's normal, tangent and link at `q`
    /// ([`Self::normals`], [`Self::tangents`]).
    pub fn contact_frames(&self, q: &Vector) -> Result<ContactFrames, ModelError> {
        Ok(ContactFrames {
            normals: self.normals(q)?,
            tangents: self.tangents(q)?,
            links: self.contacts.contacts.iter().map(|c| c.link).collect(),
        })
    }

    fn stack_per_contact(&self, f: impl Fn(usize) -> Vector2<f64>) -> Vector {
        let mut out = Vector::zeros(self.num_contacts() * DIM);
        for (i, c) in self.contacts.contacts.iter().enumerate() {
            out.fixed_rows_mut::<2>(i * DIM).copy_from(&f(c.link));
        }
        out
    }

    /// The stacked contact Jacobian `J = dx/dq`, `nd x m` (Eq. 2, 6).
    /// Column `j` of contact `i` on link `l`: `L_j u'(q_j)` for `j < l`,
    /// `d_i u'(q_l) + r_l u(q_l)` for `j = l`, zero beyond.
    pub fn contact_jacobian(&self, q: &Vector) -> Result<Matrix, ModelError> {
        self.check_q(q)?;
        let mut jac = Matrix::zeros(self.num_contacts() * DIM, self.num_links());
        self.fill_contact_jacobian(|j| along(q[j]), &mut jac);
        Ok(jac)
    }

    /// [`Self::contact_jacobian`] at a pose, into `out` (its storage reused),
    /// at the model's contact points (`at` none) or at measured points `at`
    /// (stacked `nd`, as [`Self::contact_jacobian_at`]).
    pub fn contact_jacobian_into(
        &self,
        pose: &Pose,
        at: Option<&Vector>,
        out: &mut Matrix,
    ) -> Result<(), ModelError> {
        self.check_pose(pose)?;
        crate::storage::zeroed(out, self.num_contacts() * DIM, self.num_links());
        self.fill_contact_jacobian(|j| pose.along(j), out);
        if let Some(x) = at {
            self.check_contact_vector("x", x)?;
            self.move_jacobian_to(pose.joints(), x, out);
        }
        Ok(())
    }

    /// Write Eq. 6's non-zero columns into the zero `jac`, from each link's
    /// direction `u(q_j)`.
    fn fill_contact_jacobian(&self, along: impl Fn(usize) -> Vector2<f64>, jac: &mut Matrix) {
        for (i, c) in self.contacts.contacts.iter().enumerate() {
            for j in 0..c.link {
                let col = self.params.links[j].length_m * perp(along(j));
                jac.fixed_view_mut::<2, 1>(i * DIM, j).copy_from(&col);
            }
            let u = along(c.link);
            let col = c.distance_m * perp(u) + self.params.links[c.link].radius_m * u;
            jac.fixed_view_mut::<2, 1>(i * DIM, c.link).copy_from(&col);
        }
    }

    /// Replace each contact's own-link column by `(x_i - p_l)^perp`.
    fn move_jacobian_to(&self, joints: &[Vector2<f64>], x: &Vector, jac: &mut Matrix) {
        for (i, c) in self.contacts.contacts.iter().enumerate() {
            let rel = Vector2::new(x[i * DIM], x[i * DIM + 1]) - joints[c.link];
            jac.fixed_view_mut::<2, 1>(i * DIM, c.link).copy_from(&perp(rel));
        }
    }

    /// The contact Jacobian at measured contact points `x` (stacked `nd`)
    /// instead of the model's: column `j < l` as in
    /// [`contact_jacobian`](Self::contact_jacobian), column `l` the point's
    /// offset from its link's joint turned a quarter turn,
    /// `(x_i - p_l)^perp` (Eq. 6 for a point where it is, not where the
    /// model puts it). At `x = x(q)` it equals `J(q)`.
    pub fn contact_jacobian_at(&self, q: &Vector, x: &Vector) -> Result<Matrix, ModelError> {
        self.check_contact_vector("x", x)?;
        let joints = self.joint_positions(q)?;
        let mut jac = self.contact_jacobian(q)?;
        self.move_jacobian_to(&joints, x, &mut jac);
        Ok(jac)
    }

    /// `d(J(q)^T f)/dq` with `f` held fixed, `m x m`: the term the paper's
    /// constant-Jacobian linearisation drops (Eq. 14-19 hold `J` fixed). Each
    /// contact position depends on each `q_j` through one link direction
    /// only, so the matrix is diagonal: `sum_i f_i^T d^2 x_i / dq_j^2`, with
    /// `d^2 x_i/dq_j^2 = -L_j u(q_j)` for `j < l` and
    /// `-d_i u(q_l) + r_l u'(q_l)` for `j = l`.
    pub fn jacobian_transpose_derivative(&self, q: &Vector, forces_n: &Vector) -> Result<Matrix, ModelError> {
        self.check_q(q)?;
        self.check_contact_vector("forces_n", forces_n)?;
        let mut out = Matrix::zeros(self.num_links(), self.num_links());
        self.add_jacobian_transpose_derivative(|j| along(q[j]), forces_n, 1.0, &mut out);
        Ok(out)
    }

    /// `out += sign d(J(q)^T f)/dq` (its diagonal), `sign` +1 or -1, from
    /// each link's direction `u(q_j)`; `forces_n` checked by the caller.
    pub(crate) fn add_jacobian_transpose_derivative(
        &self,
        along: impl Fn(usize) -> Vector2<f64>,
        forces_n: &Vector,
        sign: f64,
        out: &mut Matrix,
    ) {
        for (i, c) in self.contacts.contacts.iter().enumerate() {
            let f = forces_n.fixed_rows::<2>(i * DIM);
            for j in 0..c.link {
                out[(j, j)] -= sign * (self.params.links[j].length_m * along(j).dot(&f));
            }
            let u = along(c.link);
            let second = -c.distance_m * u + self.params.links[c.link].radius_m * perp(u);
            out[(c.link, c.link)] += sign * second.dot(&f);
        }
    }

    /// For each contact `i` (on link `l`) and link `j`, the second and third
    /// derivatives of `x_i` with respect to `q_j` alone: `(d^2 x_i/dq_j^2,
    /// d^3 x_i/dq_j^3)`, zero for `j > l`. `x_i` depends on `q_j` only
    /// through `L_j u(q_j)` (`j < l`) or `d_i u(q_l) + r_l n(q_l)` (`j = l`),
    /// so these are all its non-zero higher derivatives' building blocks.
    /// `q` must be checked by the caller.
    pub(crate) fn contact_curvature(&self, q: &Vector, i: usize, j: usize) -> (Vector2<f64>, Vector2<f64>) {
        let c = self.contacts.contacts[i];
        let a = q[j];
        if j < c.link {
            let l = self.params.links[j].length_m;
            (-l * along(a), -l * perp(along(a)))
        } else if j == c.link {
            let r = self.params.links[j].radius_m;
            let u = along(a);
            (-c.distance_m * u + r * perp(u), -c.distance_m * perp(u) - r * u)
        } else {
            (Vector2::zeros(), Vector2::zeros())
        }
    }

    /// `g_a (m_j c_j + L_j sum_{k>j} m_k) cos q_j`: `d^2 g_j / dq_j^2 = -`
    /// this, N m/rad^2 (the only non-zero second derivative of gravity).
    pub(crate) fn gravity_curvature(&self, q: &Vector, j: usize) -> f64 {
        self.gravity_moment(j) * q[j].cos()
    }
}
