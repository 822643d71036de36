//! [`Pose`]: the kinematics of one configuration, computed once and read by
//! everything evaluated there (a monitor's checks of one measured state:
//! the contact Jacobian, gravity, the contacts' positions along their links,
//! the stability matrix), instead of each computing the links' directions
//! and the joints' positions again.

use nalgebra::Vector2;

use crate::Vector;
use crate::params::LimbParams;

/// One configuration `q` (absolute link angles, rad) with each link's
/// direction `u(q_j) = [cos q_j, sin q_j]` and the positions of the `m + 1`
/// joints (the base at the origin), m. Built by
/// [`crate::LimbModel::pose_into`], which checks `q`; its storage is reused
/// from one configuration to the next.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Pose {
    q: Vector,
    dirs: Vec<Vector2<f64>>,
    joints: Vec<Vector2<f64>>,
}

/// `u(a) = [cos a, sin a]`, along a link at angle `a`.
pub(crate) fn along(a: f64) -> Vector2<f64> {
    Vector2::new(a.cos(), a.sin())
}

/// `u'` from `u`: `[-u_y, u_x]` (`[-sin a, cos a]` from `[cos a, sin a]`).
pub(crate) fn perp(u: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-u.y, u.x)
}

/// The outward normal of the underside `n` from `u`: `[u_y, -u_x]`
/// (`[sin a, -cos a]`).
pub(crate) fn normal_of(u: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(u.y, -u.x)
}

/// The `m + 1` joint positions into `out`: the base at the origin, then each
/// link's distal end, from the links' directions `dirs`.
pub(crate) fn push_joints(
    params: &LimbParams,
    dirs: impl Iterator<Item = Vector2<f64>>,
    out: &mut Vec<Vector2<f64>>,
) {
    let mut p = Vector2::zeros();
    out.push(p);
    for (link, d) in params.links.iter().zip(dirs) {
        p += link.length_m * d;
        out.push(p);
    }
}

impl Pose {
    /// Fill from `q` for the links of `params` (`q` checked by the caller).
    pub(crate) fn fill(&mut self, params: &LimbParams, q: &Vector) {
        if self.q.len() == q.len() {
            self.q.copy_from(q);
        } else {
            self.q = q.clone();
        }
        self.dirs.clear();
        self.dirs.extend(q.iter().map(|&a| along(a)));
        self.joints.clear();
        push_joints(params, self.dirs.iter().copied(), &mut self.joints);
    }

    /// The configuration, rad.
    pub fn q(&self) -> &Vector {
        &self.q
    }

    /// The number of links.
    pub fn num_links(&self) -> usize {
        self.dirs.len()
    }

    /// `u(q_j) = [cos q_j, sin q_j]`, along link `j` (distally).
    pub fn along(&self, j: usize) -> Vector2<f64> {
        self.dirs[j]
    }

    /// `u'(q_j) = [-sin q_j, cos q_j]`, the derivative of [`Self::along`].
    pub fn along_deriv(&self, j: usize) -> Vector2<f64> {
        perp(self.dirs[j])
    }

    /// `n(q_j) = [sin q_j, -cos q_j]`, the outward normal of link `j`'s
    /// underside.
    pub fn normal(&self, j: usize) -> Vector2<f64> {
        normal_of(self.dirs[j])
    }

    /// The positions of the `m + 1` joints, m.
    pub fn joints(&self) -> &[Vector2<f64>] {
        &self.joints
    }
}
