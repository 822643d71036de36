//! The build whose code defines a 3D trial ([`FINGERPRINT`]), which each
//! of the 3D studies' records carries (`crate::records`).

/// The build whose code defines a 3D trial: the package version and a hash
/// of the model's, the controller's, the planar simulator's and this
/// crate's sources and the locked versions of their dependencies
/// (`limb_fingerprint::SPATIAL`, hashed by `crates/limb-sim3d/build.rs`).
pub const FINGERPRINT: &str = concat!(env!("CARGO_PKG_VERSION"), "+", env!("LIMB_SIM3D_SOURCE_HASH"));
