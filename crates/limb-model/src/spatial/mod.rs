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

mod kinematics;
mod linear;
mod statics;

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

    /// The link each joint coordinate turns (whose proximal joint it is a
    /// coordinate of), one per coordinate.
    pub fn coordinate_links(&self) -> &[usize] {
        &self.dof_link
    }

    /// The gravitational acceleration, m/s^2, in the world frame.
    pub fn gravity_mps2(&self) -> [f64; 3] {
        self.gravity_mps2.into()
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
}
