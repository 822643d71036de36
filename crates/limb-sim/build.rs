//! The fingerprint of the code and data that define a planar trial
//! (`limb_sim::study::FINGERPRINT`): `limb_fingerprint::PLANAR`, whose doc
//! lists its inputs.

fn main() {
    let hash = limb_fingerprint::PLANAR.hash_for_cargo();
    println!("cargo:rustc-env=LIMB_SIM_SOURCE_HASH={hash}");
}
