//! The fingerprint of the code and data that define a study's trials, for
//! a build script to compile into its crate: SHA-256 over the files under
//! some folders of the workspace (each file's path relative to the
//! workspace and its bytes, in path order, some folders left out) and the
//! lock file's entries of one package's dependencies (the physics engine's
//! version; a crate another package of the workspace adds leaves it
//! alone). A record a study writes carries it, and a report refuses
//! records of another build: the numbers on a page are of the code beside
//! it.
//!
//! ```no_run
//! // build.rs
//! let hash = limb_fingerprint::SPATIAL.hash_for_cargo();
//! println!("cargo:rustc-env=LIMB_SIM3D_SOURCE_HASH={hash}");
//! ```
//!
//! What defines each kind of trial is written here once: [`PLANAR`] and
//! [`SPATIAL`].

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// What a fingerprint is taken over.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    /// Folders (or files), relative to the workspace root.
    pub folders: &'a [&'a str],
    /// Paths under `folders` left out (a folder and everything in it).
    pub excluded: &'a [&'a str],
    /// The package whose dependencies' lock entries are hashed (itself
    /// included, its dependencies' dependencies too).
    pub package: &'a str,
}

/// What defines a planar trial (`limb_sim::study::FINGERPRINT`): the
/// model's, the controller's and the simulator's sources and the limb files
/// compiled in, but not the 3D modules, which the planar world never
/// reaches; the lock entries of limb-sim's dependencies.
pub const PLANAR: Inputs<'static> = Inputs {
    folders: &[
        "crates/limb-model/src",
        "crates/limb-mpc/src",
        "crates/limb-sim/src",
        "crates/limb-sim/limbs",
    ],
    excluded: &["crates/limb-model/src/spatial", "crates/limb-mpc/src/spatial"],
    package: "limb-sim",
};

/// What defines a 3D trial (`limb_sim3d::fingerprint::FINGERPRINT`): the
/// model's and the controller's sources (the 3D modules and the shared
/// ones they use: the active set, the solver, the safety types, the
/// follower), the planar simulator's (whose harm definitions and sensor
/// errors the 3D trial reads) and limb-sim3d's; the lock entries of
/// limb-sim3d's dependencies (the physics engine's version). The pages
/// written from the records (`limb-report`) define no trial and are not
/// among them.
pub const SPATIAL: Inputs<'static> = Inputs {
    folders: &[
        "crates/limb-model/src",
        "crates/limb-mpc/src",
        "crates/limb-sim/src",
        "crates/limb-sim/limbs",
        "crates/limb-sim3d/src",
    ],
    excluded: &[],
    package: "limb-sim3d",
};

impl Inputs<'_> {
    /// The fingerprint, 16 hex digits (the first 8 bytes of the SHA-256),
    /// of these inputs in the workspace at `root`. A path that does not
    /// exist (a crate built outside its workspace) is left out.
    pub fn hash(&self, root: &Path) -> String {
        let mut all = Vec::new();
        for folder in self.folders {
            files(&root.join(folder), &mut all);
        }
        let mut named: Vec<(String, PathBuf)> = all
            .into_iter()
            .map(|p| (p.strip_prefix(root).unwrap_or(&p).to_string_lossy().replace('\\', "/"), p))
            .filter(|(name, _)| {
                !self.excluded.iter().any(|e| name == e || name.starts_with(&format!("{e}/")))
            })
            .collect();
        named.sort();
        // Each part with its length first, so that no two inputs hash alike.
        let mut h = Sha256::new();
        let mut part = |bytes: &[u8]| {
            h.update((bytes.len() as u64).to_le_bytes());
            h.update(bytes);
        };
        for (name, path) in &named {
            part(name.as_bytes());
            part(&std::fs::read(path).unwrap_or_default());
        }
        if let Ok(lock) = std::fs::read_to_string(root.join("Cargo.lock")) {
            part(b"Cargo.lock");
            part(dependency_entries(&lock, self.package).as_bytes());
        }
        h.finalize()[..8].iter().map(|b| format!("{b:02x}")).collect()
    }

    /// [`Self::hash`] in the workspace of the crate whose build script
    /// calls it (two folders above `CARGO_MANIFEST_DIR`), telling cargo to
    /// run the script again when any input changes.
    pub fn hash_for_cargo(&self) -> String {
        let manifest = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
        let root = Path::new(&manifest).join("../..");
        for input in self.folders.iter().chain(&["Cargo.lock"]) {
            let path = root.join(input);
            if path.exists() {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
        println!("cargo:rerun-if-changed=build.rs");
        self.hash(&root)
    }
}

/// The `[[package]]` entries of `lock` (a `Cargo.lock`'s text) that
/// `package` depends on, itself included, directly or not, in the file's
/// order. By name: two versions of one crate are both in.
pub fn dependency_entries(lock: &str, package: &str) -> String {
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
    let mut wanted = BTreeSet::from([package.to_string()]);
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;

    const LOCK: &str = r#"
[[package]]
name = "a"
dependencies = [
 "b",
 "c 1.0.0",
]

[[package]]
name = "b"

[[package]]
name = "c"
version = "1.0.0"
dependencies = [
 "d",
]

[[package]]
name = "d"

[[package]]
name = "e"
"#;

    #[test]
    fn a_package_s_entries_are_its_own_and_its_dependencies_transitively() {
        let got = dependency_entries(LOCK, "a");
        for name in ["\"a\"", "\"b\"", "\"c\"", "\"d\""] {
            assert!(got.contains(&format!("name = {name}")), "{name} missing");
        }
        assert!(!got.contains("name = \"e\""), "an unrelated crate is in");
        assert_eq!(dependency_entries(LOCK, "b").trim(), "name = \"b\"");
    }

    #[test]
    fn the_hash_follows_the_files_bytes_and_names_and_skips_what_is_excluded() {
        let root = std::env::temp_dir().join(format!("limb-fingerprint-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(root.join("src/skip")).unwrap();
        std::fs::write(root.join("src/a.rs"), "one").unwrap();
        std::fs::write(root.join("src/skip/b.rs"), "two").unwrap();
        let inputs = Inputs { folders: &["src"], excluded: &["src/skip"], package: "x" };
        let first = inputs.hash(&root);
        assert_eq!(first.len(), 16);
        std::fs::write(root.join("src/skip/b.rs"), "changed").unwrap();
        assert_eq!(inputs.hash(&root), first, "an excluded file changed the hash");
        std::fs::write(root.join("src/a.rs"), "One").unwrap();
        let second = inputs.hash(&root);
        assert_ne!(second, first, "a byte of an input left the hash alike");
        std::fs::rename(root.join("src/a.rs"), root.join("src/c.rs")).unwrap();
        assert_ne!(inputs.hash(&root), second, "a renamed input left the hash alike");
        let _ = std::fs::remove_dir_all(&root);
    }
}
