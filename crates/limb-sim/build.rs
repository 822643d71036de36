//! The fingerprint of the code and data that define a trial
//! (`limb_sim::study::FINGERPRINT`): SHA-256 over the sources of the
//! model, the controller and the simulator, the limb files compiled in and
//! the lock file (the physics engine's version), each file's path relative
//! to the workspace and its bytes, in path order. A path that does not
//! exist (the crate built outside its workspace) is left out; cargo re-runs
//! this script when any of them changes.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// What defines a trial, relative to the workspace root.
const INPUTS: [&str; 5] = [
    "crates/limb-model/src",
    "crates/limb-mpc/src",
    "crates/limb-sim/src",
    "crates/limb-sim/limbs",
    "Cargo.lock",
];

fn files(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_file() {
        out.push(path.to_path_buf());
    } else if let Ok(entries) = std::fs::read_dir(path) {
        for e in entries.flatten() {
            files(&e.path(), out);
        }
    }
}

fn main() {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    let root = Path::new(&manifest).join("../..");
    let mut all = Vec::new();
    for input in INPUTS {
        let path = root.join(input);
        if path.exists() {
            println!("cargo:rerun-if-changed={}", path.display());
            files(&path, &mut all);
        }
    }
    let mut named: Vec<(String, PathBuf)> = all
        .into_iter()
        .map(|p| (p.strip_prefix(&root).unwrap_or(&p).to_string_lossy().replace('\\', "/"), p))
        .collect();
    named.sort();
    // Each part with its length first, so that no two inputs hash alike.
    let mut h = Sha256::new();
    for (name, path) in &named {
        let bytes = std::fs::read(path).unwrap_or_default();
        for part in [name.as_bytes(), bytes.as_slice()] {
            h.update((part.len() as u64).to_le_bytes());
            h.update(part);
        }
    }
    let digest: String = h.finalize()[..8].iter().map(|b| format!("{b:02x}")).collect();
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rustc-env=LIMB_SIM_SOURCE_HASH={digest}");
}
