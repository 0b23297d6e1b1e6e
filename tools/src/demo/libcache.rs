//! Reuse of already-built FMU libraries between demo runs.
//!
//! [`crate::export`] builds each FMU's cdylib with
//! `cargo build --release -p <crate> --features fmu-export`. The tools' own
//! feature-less build links a cdylib of the same file name, so cargo relinks the
//! FMU library (10–45 s on two cores) whenever the two builds alternate. The
//! demo therefore keeps each library it has built in
//! `<target>/smartbeam-fmu-cache/<ModelIdentifier>-<key>.so`, where `key` is a
//! SHA-256 over the sources the library is compiled from (the FMU crate and its
//! workspace dependencies `lti`, `fmi2`, `modeldescription`: every file under
//! `src/`, each `Cargo.toml`, plus the workspace `Cargo.toml` and `Cargo.lock`).
//! Any edit to those files changes the key, so a stale library is never reused;
//! the next run builds through cargo and caches the new one. The library is
//! handed to the exporter through its documented override variable
//! (`SMARTBEAM_PLANT_SO` / `SMARTBEAM_CONTROLLER_SO`); a variable the user has
//! set already is left alone.

use crate::export::{build_fmu_library, io, workspace_root, ExportError};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Where an FMU library used by the demo came from.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LibrarySource {
    /// The user's override variable names a prebuilt library.
    UserOverride,
    /// Reused from the cache (sources unchanged since it was built).
    Cached,
    /// Built by cargo in this run (and cached).
    Built,
    /// Built by the exporter itself (workspace sources not found, no caching).
    Uncached,
}

/// One FMU library the demo needs.
#[derive(Debug, Clone, Copy)]
pub struct FmuLibrary {
    /// The cargo package (`fmu-plant`).
    pub crate_name: &'static str,
    /// The FMU's model identifier (`SmartBeamPlant`).
    pub model_identifier: &'static str,
    /// The exporter's override variable (`SMARTBEAM_PLANT_SO`).
    pub env_override: &'static str,
}

/// The plant FMU's library.
pub const PLANT: FmuLibrary = FmuLibrary {
    crate_name: "fmu-plant",
    model_identifier: "SmartBeamPlant",
    env_override: "SMARTBEAM_PLANT_SO",
};

/// The controller FMU's library.
pub const CONTROLLER: FmuLibrary = FmuLibrary {
    crate_name: "fmu-controller",
    model_identifier: "SmartBeamController",
    env_override: "SMARTBEAM_CONTROLLER_SO",
};

/// Workspace crates every FMU library is compiled from, besides its own.
const SHARED_CRATES: [&str; 3] = ["lti", "fmi2", "modeldescription"];

/// Collects the files under `dir` (recursively), sorted, into `out`.
fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), ExportError> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io("reading directory", dir))?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()
        .map_err(io("reading directory", dir))?;
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out)?;
        } else {
            out.push(p);
        }
    }
    Ok(())
}

/// The source key of `lib` in the workspace at `root`: SHA-256 (hex, first 16
/// digits) over the relative path and contents of every source file, or `None`
/// if the sources are not there (e.g. an installed binary).
pub fn source_key(root: &Path, lib: &FmuLibrary) -> Result<Option<String>, ExportError> {
    let mut files = vec![root.join("Cargo.toml"), root.join("Cargo.lock")];
    for c in std::iter::once(lib.crate_name).chain(SHARED_CRATES) {
        let dir = root.join(c);
        if !dir.join("Cargo.toml").is_file() || !dir.join("src").is_dir() {
            return Ok(None);
        }
        files.push(dir.join("Cargo.toml"));
        walk(&dir.join("src"), &mut files)?;
    }
    let mut h = Sha256::new();
    for f in &files {
        if !f.is_file() {
            return Ok(None);
        }
        let rel = f.strip_prefix(root).unwrap_or(f);
        let bytes = std::fs::read(f).map_err(io("reading", f))?;
        h.update(rel.to_string_lossy().as_bytes());
        h.update([0u8]);
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    let d = h.finalize();
    Ok(Some(d.iter().take(8).map(|b| format!("{b:02x}")).collect()))
}

/// The cache directory: `$CARGO_TARGET_DIR` or `<root>/target`, then
/// `smartbeam-fmu-cache`.
pub fn cache_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
        .join("smartbeam-fmu-cache")
}

/// Makes sure the exporter will find an up-to-date library for `lib` without
/// running cargo when the sources have not changed; returns where it came from.
///
/// Sets `lib.env_override` for this process to the cached library (unless the
/// user set it). Call it before other threads that read the environment start.
pub fn prepare(lib: &FmuLibrary) -> Result<LibrarySource, ExportError> {
    if std::env::var_os(lib.env_override).is_some() {
        return Ok(LibrarySource::UserOverride);
    }
    let root = workspace_root();
    let Some(key) = source_key(&root, lib)? else {
        return Ok(LibrarySource::Uncached);
    };
    let dir = cache_dir(&root);
    let cached = dir.join(format!("{}-{key}.so", lib.model_identifier));
    let source = if cached.is_file() {
        LibrarySource::Cached
    } else {
        std::fs::create_dir_all(&dir).map_err(io("creating directory", &dir))?;
        let tmp = dir.join(format!(
            ".{}-{key}.so.tmp-{}",
            lib.model_identifier,
            std::process::id()
        ));
        let built = build_fmu_library(lib.crate_name, lib.env_override, &tmp);
        if built.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        built?;
        std::fs::rename(&tmp, &cached).map_err(io("renaming into", &cached))?;
        prune(&dir, lib, &cached);
        LibrarySource::Built
    };
    std::env::set_var(lib.env_override, &cached);
    Ok(source)
}

/// Removes older cached libraries of the same FMU (best effort).
fn prune(dir: &Path, lib: &FmuLibrary, keep: &Path) {
    let prefix = format!("{}-", lib.model_identifier);
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p != keep && name.starts_with(&prefix) && name.ends_with(".so") {
                let _ = std::fs::remove_file(p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fake_workspace(dir: &Path) {
        std::fs::write(dir.join("Cargo.toml"), "[workspace]").unwrap();
        std::fs::write(dir.join("Cargo.lock"), "lock").unwrap();
        for c in ["fmu-plant", "lti", "fmi2", "modeldescription"] {
            std::fs::create_dir_all(dir.join(c).join("src/sub")).unwrap();
            std::fs::write(dir.join(c).join("Cargo.toml"), c).unwrap();
            std::fs::write(dir.join(c).join("src/lib.rs"), "// lib").unwrap();
            std::fs::write(dir.join(c).join("src/sub/m.rs"), "// m").unwrap();
        }
    }

    /// The key is stable, changes with any source edit (also deep in src/ and
    /// in a shared crate), and is absent without the sources.
    #[test]
    fn key_tracks_every_source_file() {
        let d = tempfile::tempdir().unwrap();
        let root = d.path();
        fake_workspace(root);
        let k0 = source_key(root, &PLANT).unwrap().unwrap();
        assert_eq!(k0.len(), 16);
        assert_eq!(source_key(root, &PLANT).unwrap().unwrap(), k0);
        std::fs::write(root.join("fmi2/src/sub/m.rs"), "// m2").unwrap();
        let k1 = source_key(root, &PLANT).unwrap().unwrap();
        assert_ne!(k1, k0);
        std::fs::write(root.join("Cargo.lock"), "lock2").unwrap();
        assert_ne!(source_key(root, &PLANT).unwrap().unwrap(), k1);
        // a file moved between names with the same bytes changes the key too
        std::fs::rename(root.join("lti/src/sub/m.rs"), root.join("lti/src/sub/n.rs")).unwrap();
        let k2 = source_key(root, &PLANT).unwrap().unwrap();
        std::fs::rename(root.join("lti/src/sub/n.rs"), root.join("lti/src/sub/m.rs")).unwrap();
        assert_ne!(source_key(root, &PLANT).unwrap().unwrap(), k2);
        // the controller crate is missing from this fake workspace
        assert_eq!(source_key(root, &CONTROLLER).unwrap(), None);
    }

    #[test]
    fn prune_keeps_only_the_current_library() {
        let d = tempfile::tempdir().unwrap();
        let keep = d.path().join("SmartBeamPlant-aaaa.so");
        for f in [
            "SmartBeamPlant-aaaa.so",
            "SmartBeamPlant-bbbb.so",
            "SmartBeamController-cccc.so",
        ] {
            std::fs::write(d.path().join(f), b"x").unwrap();
        }
        prune(d.path(), &PLANT, &keep);
        let mut left: Vec<String> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            ["SmartBeamController-cccc.so", "SmartBeamPlant-aaaa.so"]
        );
    }
}
