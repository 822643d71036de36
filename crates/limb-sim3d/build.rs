//! The fingerprint of the code that defines a 3D trial
//! (`limb_sim3d::fingerprint::FINGERPRINT`): `limb_fingerprint::SPATIAL`,
//! whose doc lists its inputs.

fn main() {
    let hash = limb_fingerprint::SPATIAL.hash_for_cargo();
    println!("cargo:rustc-env=LIMB_SIM3D_SOURCE_HASH={hash}");
}
