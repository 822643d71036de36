//! The fingerprint of the code that defines a 3D trial
//! (`limb_sim3d::fingerprint::FINGERPRINT`): `limb_fingerprint` over the
//! sources of the model, the controller, the planar simulator (whose
//! harm definitions and sensor errors the 3D trial reads) and this crate,
//! and the lock file's entries of this crate's dependencies (the physics
//! engine's version).

fn main() {
    let hash = limb_fingerprint::Inputs {
        folders: &[
            "crates/limb-model/src",
            "crates/limb-mpc/src",
            "crates/limb-sim/src",
            "crates/limb-sim/limbs",
            "crates/limb-sim3d/src",
        ],
        excluded: &[],
        package: "limb-sim3d",
    }
    .hash_for_cargo();
    println!("cargo:rustc-env=LIMB_SIM3D_SOURCE_HASH={hash}");
}
