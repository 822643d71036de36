//! Which contact points each effector holds ([`SpatialEffectors`]).
//!
//! A point contact cannot hold a limb's roll about its long axis (the
//! smallest stability of the spatial leg on point pads is its roll,
//! `limb_model::spatial`'s tests); a pad is therefore modelled as a patch,
//! two or more contact points across its face
//! ([`limb_model::SpatialModel::with_contacts`]), all held by one effector.
//! The points of one effector move together: the QP's decision variable is
//! one displacement per effector, and the pad's limits (Eq. 12, 13) and
//! cost terms (Eq. 8, 9) act on the pad's resultant force.

use limb_model::spatial::DIM3;

use crate::Matrix;
use crate::error::MpcError;

/// The effector that holds each contact point, effectors numbered from 0
/// with at least one point each.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpatialEffectors {
    of_contact: Vec<usize>,
    count: usize,
}

impl SpatialEffectors {
    /// Every contact point its own effector (the paper's point contacts).
    pub fn one_per_contact(contacts: usize) -> Self {
        Self { of_contact: (0..contacts).collect(), count: contacts }
    }

    /// Contact `i` held by effector `of_contact[i]`; every effector from 0
    /// to the largest index must hold at least one point.
    pub fn new(of_contact: Vec<usize>) -> Result<Self, MpcError> {
        let count = of_contact.iter().max().map_or(0, |&e| e + 1);
        if let Some(e) = (0..count).find(|e| !of_contact.contains(e)) {
            return Err(MpcError::InvalidParameter {
                field: "effectors".into(),
                reason: format!("effector {e} holds no contact point (effectors are numbered from 0)"),
            });
        }
        Ok(Self { of_contact, count })
    }

    /// `points` contact points per effector, in order: contacts
    /// `points e .. points (e + 1)` are effector `e`'s (the order
    /// [`limb_model::SpatialModel::with_contacts`] gets from splitting each
    /// pad into a patch).
    pub fn patches(effectors: usize, points: usize) -> Result<Self, MpcError> {
        if points == 0 {
            return Err(MpcError::InvalidParameter {
                field: "points".into(),
                reason: "a pad needs at least one contact point".into(),
            });
        }
        Self::new((0..effectors * points).map(|i| i / points).collect())
    }

    /// That these effectors hold `model`'s contact points, as many as it
    /// has (the one check of the controller, the monitor and the holding
    /// test).
    pub fn check_for(&self, model: &limb_model::SpatialModel) -> Result<(), MpcError> {
        if self.num_contacts() == model.num_contacts() {
            return Ok(());
        }
        Err(MpcError::InvalidParameter {
            field: "effectors".into(),
            reason: format!(
                "hold {} contact points, the model has {}",
                self.num_contacts(),
                model.num_contacts()
            ),
        })
    }

    /// How many effectors.
    pub fn num_effectors(&self) -> usize {
        self.count
    }

    /// How many contact points.
    pub fn num_contacts(&self) -> usize {
        self.of_contact.len()
    }

    /// The effector that holds contact `i`.
    pub fn effector_of(&self, contact: usize) -> usize {
        self.of_contact[contact]
    }

    /// The contact points effector `e` holds, ascending.
    pub fn contacts_of(&self, e: usize) -> impl Iterator<Item = usize> + '_ {
        self.of_contact.iter().enumerate().filter(move |&(_, &o)| o == e).map(|(i, _)| i)
    }

    /// The contact points' Cartesian stiffness (`3n x 3n`, N/m) when each
    /// effector's isotropic stiffness `effector_n_per_m[e]` is shared
    /// equally by its points: a spring of `k / p` at each of its `p` points.
    /// Its resultant on a translation of the pad is the effector's `k`; on a
    /// turn of the pad it adds the rotational stiffness of the points'
    /// spread (`k w^2 / 4` about the axis between two points `w` apart):
    /// a pad that the robot holds in orientation as well as in position,
    /// as a Cartesian impedance of pose does.
    pub fn shared_stiffness(&self, effector_n_per_m: &[f64]) -> Result<Matrix, MpcError> {
        if effector_n_per_m.len() != self.count {
            return Err(MpcError::InvalidParameter {
                field: "effector_n_per_m".into(),
                reason: format!(
                    "needs one stiffness per effector ({}), got {}",
                    self.count,
                    effector_n_per_m.len()
                ),
            });
        }
        for (e, &k) in effector_n_per_m.iter().enumerate() {
            limb_model::check::positive(format!("effector_n_per_m[{e}]"), k)?;
        }
        let n = self.num_contacts();
        let mut k = Matrix::zeros(DIM3 * n, DIM3 * n);
        for i in 0..n {
            let e = self.of_contact[i];
            let share = effector_n_per_m[e] / self.contacts_of(e).count() as f64;
            for a in 0..DIM3 {
                k[(DIM3 * i + a, DIM3 * i + a)] = share;
            }
        }
        Ok(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_effector_without_a_point_is_refused() {
        let err = SpatialEffectors::new(vec![0, 2]).unwrap_err().to_string();
        assert!(err.contains("effectors") && err.contains("effector 1"), "{err}");
        assert!(SpatialEffectors::patches(2, 0).unwrap_err().to_string().contains("points"));
    }

    #[test]
    fn patches_share_their_effectors_stiffness() {
        let e = SpatialEffectors::patches(2, 2).unwrap();
        assert_eq!((e.num_effectors(), e.num_contacts()), (2, 4));
        assert_eq!(e.contacts_of(1).collect::<Vec<_>>(), vec![2, 3]);
        let k = e.shared_stiffness(&[1000.0, 500.0]).unwrap();
        assert_eq!((k[(0, 0)], k[(5, 5)], k[(6, 6)], k[(11, 11)]), (500.0, 500.0, 250.0, 250.0));
        assert!(e.shared_stiffness(&[1000.0]).unwrap_err().to_string().contains("effector_n_per_m"));
        assert!(e.shared_stiffness(&[1000.0, -1.0]).unwrap_err().to_string().contains("effector_n_per_m[1]"));
    }
}
