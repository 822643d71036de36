//! # limb-model
//!
//! The planar (d = 2) serial-chain limb model of Chow & Kemp, "Robotic
//! Repositioning of Human Limbs via Model Predictive Control", Section III.
//!
//! Generalised coordinates are **absolute link angles from the horizontal**
//! (the paper's convention): `q[k]` is the angle of link `k`, 0 pointing
//! distally along the platform, positive lifting. The proximal joint of link
//! 0 (the hip) is at the origin and is the fixed base of the chain.
//!
//! Contents:
//! - [`params`]: [`LimbParams`] and [`LinkParams`], the leg preset, model-error
//!   scaling, validation.
//! - [`anthropometry`]: a leg from body mass, height and sex (de Leva 1996).
//! - [`arm`]: an arm (upper arm, forearm with hand) from the same tables.
//! - [`coords`]: conversion between absolute link angles and relative joint angles.
//! - [`contact`]: [`Contact`] and [`ContactSet`], points on the links' underside.
//! - [`description`]: [`LimbDescription`], a limb as one TOML/JSON file
//!   (links, joints, contacts), from which the parameters and contacts are
//!   derived.
//! - [`points`]: one representation of a set of planar points, the stacked
//!   vector of Eq. 1 ([`points::stack`], [`points::unstack`]).
//! - [`urdf`]: a [`LimbDescription`] from the chain between two links of a
//!   URDF file ([`LimbDescription::from_urdf`]).
//! - [`stiffness`]: [`Stiffness`], the block-diagonal Cartesian stiffness `K`.
//! - [`passive`]: passive joint torques `h(q)` ([`PassiveModel`]).
//! - [`model`]: [`LimbModel`], kinematics, contact Jacobians and gravity.
//! - [`pose`]: [`Pose`], one configuration's kinematics computed once, for
//!   the methods that evaluate several quantities at the same state.
//! - [`linear`]: the linear model `dq/dx_eq` (Eq. 17) and `df/dx_eq` (Eq. 19).
//! - [`equilibrium`]: the quasistatic equilibrium solver (Eq. 6) and the
//!   normal-only support of a configuration.
//! - [`stability`]: static stability of an equilibrium, the smallest
//!   eigenvalue of Eq. 16's exact matrix and its gradient ([`Stability`]).
//! - [`spatial`]: the general formulation in three dimensions
//!   ([`SpatialModel`]: a spatial chain, its contact Jacobian, gravity, the
//!   linear model of Eq. 14-19 and the stability of an equilibrium).
//! - [`error`]: the crate's error type, [`ModelError`].
//!
//! ## Example
//!
//! The paper's leg at its start pose: the normal-only support that holds it
//! (Eq. 6 at rest, `J^T f = g`) and the linear model of Eq. 17:
//!
//! ```
//! use limb_model::{LimbModel, Linearization, Stiffness, Vector};
//!
//! let leg = LimbModel::leg();
//! let q = Vector::from_row_slice(&[0.2, -0.1]);
//! let k = Stiffness::isotropic(2, 1000.0)?;
//! let support = leg.support(&q, &k)?;
//! let residual = leg.contact_jacobian(&q)?.transpose() * &support.forces_n - leg.gravity(&q)?;
//! assert!(residual.amax() < 1e-9);
//! let lin = leg.linearize(&q, &k, &support.forces_n, Linearization::Exact)?;
//! assert_eq!(lin.dq_dxeq.shape(), (2, 4));
//! # Ok::<(), limb_model::ModelError>(())
//! ```

pub mod anthropometry;
pub mod arm;
pub mod check;
pub mod contact;
pub mod coords;
pub mod description;
pub mod equilibrium;
pub mod error;
pub mod linear;
pub mod model;
pub mod params;
pub mod passive;
pub mod points;
pub mod pose;
pub mod spatial;
pub mod stability;
pub mod stiffness;
mod storage;
pub mod urdf;

pub use anthropometry::Sex;
pub use contact::{Contact, ContactFrames, ContactSet};
pub use description::{DistalLoad, EffectorDescription, JointDescription, LimbDescription, LinkDescription};
pub use equilibrium::{EquilibriumOptions, EquilibriumSolution, Support};
pub use error::ModelError;
pub use linear::{LinearModel, Linearization};
pub use model::LimbModel;
pub use params::{LimbParams, LinkParams};
pub use passive::PassiveModel;
pub use pose::Pose;
pub use spatial::{SpatialContact, SpatialLink, SpatialModel, SpatialPose};
pub use stability::{Stability, StabilityScratch};
pub use stiffness::Stiffness;

/// Dynamic-size column vector of `f64` used throughout the crate.
pub type Vector = nalgebra::DVector<f64>;
/// Dynamic-size matrix of `f64` used throughout the crate.
pub type Matrix = nalgebra::DMatrix<f64>;

/// Planar dimension `d` of every contact point and force.
pub const DIM: usize = 2;

/// Standard gravitational acceleration, m/s^2.
pub const STANDARD_GRAVITY_MPS2: f64 = 9.81;
