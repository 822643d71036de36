//! The fingerprint of the code and data that define a trial
//! (`limb_sim::study::FINGERPRINT`): SHA-256 over the sources of the
//! model, the controller and the simulator (not their 3D modules), the
//! limb files compiled in and the lock file's entries of this crate's
//! dependencies (the physics engine's version; a crate another package of
//! the workspace adds leaves the fingerprint alone), each file's path
//! relative to the workspace and its bytes, in path order. A path that does
//! not exist (the crate built outside its workspace) is left out; cargo
//! re-runs this script when any of them changes.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// What defines a trial, relative to the workspace root (with the lock
/// file's entries of [`PACKAGE`]'s dependencies).
const INPUTS: [&str; 4] =
    ["crates/limb-model/src", "crates/limb-mpc/src", "crates/limb-sim/src", "crates/limb-sim/limbs"];

/// Paths under [`INPUTS`] that define no trial of this crate: the 3D
/// formulation's modules, which the planar world never reaches (the 3D
/// world, `limb-sim3d`, keeps its own records), so that work on them leaves
/// the planar records current.
const EXCLUDED: [&str; 2] = ["crates/limb-model/src/spatial", "crates/limb-mpc/src/spatial"];

/// The package whose dependencies' lock entries are hashed.
const PACKAGE: &str = "limb-sim";

/// The `[[package]]` entries of `lock` (a `Cargo.lock`'s text) that
/// `PACKAGE` depends on, itself included, directly or not, in the file's
/// order. By name: two versions of one crate are both in.
fn dependency_entries(lock: &str) -> String {
    let blocks: Vec<&str> = lock.split("[[package]]").skip(1).collect();
    let name_of = |b: &str| {
        b.lines()
            .find_map(|l| l.strip_prefix("name = \"").and_then(|r| r.strip_suffix('"')))
            .map(str::to_string)
    };
    let deps_of = |b: &str| -> Vec<String> {
        let Some(start) = b.find("dependencies = [") else {
            return Vec::new();
        };
        let rest = &b[start..];
        let end = rest.find(']').unwrap_or(rest.len());
        rest[..end]
            .lines()
            .skip(1)
            .filter_map(|l| {
                l.trim().trim_matches(|c| c == '"' || c == ',').split(' ').next().map(str::to_string)
            })
            .filter(|n| !n.is_empty())
            .collect()
    };
    let mut wanted = std::collections::BTreeSet::from([PACKAGE.to_string()]);
    loop {
        let before = wanted.len();
        for b in &blocks {
            if name_of(b).is_some_and(|n| wanted.contains(&n)) {
                wanted.extend(deps_of(b));
            }
        }
        if wanted.len() == before {
            break;
        }
    }
    blocks.iter().filter(|b| name_of(b).is_some_and(|n| wanted.contains(&n))).copied().collect()
}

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
        .filter(|(name, _)| !EXCLUDED.iter().any(|e| name == e || name.starts_with(&format!("{e}/"))))
        .collect();
    named.sort();
    let lock_path = root.join("Cargo.lock");
    let lock = std::fs::read_to_string(&lock_path).ok().map(|text| dependency_entries(&text));
    if lock.is_some() {
        println!("cargo:rerun-if-changed={}", lock_path.display());
    }
    // Each part with its length first, so that no two inputs hash alike.
    let mut h = Sha256::new();
    for (name, path) in &named {
        let bytes = std::fs::read(path).unwrap_or_default();
        for part in [name.as_bytes(), bytes.as_slice()] {
            h.update((part.len() as u64).to_le_bytes());
            h.update(part);
        }
    }
    if let Some(entries) = &lock {
        for part in [b"Cargo.lock".as_slice(), entries.as_bytes()] {
            h.update((part.len() as u64).to_le_bytes());
            h.update(part);
        }
    }
    let digest: String = h.finalize()[..8].iter().map(|b| format!("{b:02x}")).collect();
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rustc-env=LIMB_SIM_SOURCE_HASH={digest}");
}
