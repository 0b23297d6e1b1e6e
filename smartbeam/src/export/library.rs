//! Where the prebuilt FMU shared libraries are: found from the running program's own
//! path, never from a compile-time path, so an installed `smartbeam` exports without
//! its source tree, cargo or libclang.
//!
//! Two layouts are recognised, next to the executable `<bin>/smartbeam`:
//!
//! ```text
//! install prefix (scripts/install.sh PREFIX)      cargo target directory
//! PREFIX/bin/smartbeam                            target/<profile>/smartbeam
//! PREFIX/lib/smartbeam/linux64/SmartBeamPlant.so  target/<profile>/libfmu_plant_cdylib.so
//! PREFIX/lib/smartbeam/linux64/SmartBeamController.so
//!                                                 target/<profile>/libfmu_controller_cdylib.so
//! ```
//!
//! (test executables live one level down, in `target/<profile>/deps/`, and find the
//! cargo layout above them). The file names come from each FMU's
//! [`fmi2::FmuIdentity`]; one cargo build of the workspace produces the binary and both
//! libraries together, so they always belong to each other.

use std::path::{Path, PathBuf};

use fmi2::identity::PLATFORM;
use fmi2::FmuIdentity;

use super::ExportError;

/// The install layout's library directory relative to the prefix.
pub const INSTALL_LIB_DIR: &str = "lib/smartbeam";

/// The places a library may be, in the order they are tried.
pub fn candidates(identity: &FmuIdentity, exe: &Path) -> Vec<PathBuf> {
    let Some(bin) = exe.parent() else {
        return Vec::new();
    };
    let mut v = Vec::new();
    if let Some(prefix) = bin.parent() {
        v.push(
            prefix
                .join(INSTALL_LIB_DIR)
                .join(PLATFORM)
                .join(identity.binary_file()),
        );
    }
    v.push(bin.join(identity.cargo_cdylib_file()));
    if bin.file_name().is_some_and(|n| n == "deps") {
        if let Some(profile) = bin.parent() {
            v.push(profile.join(identity.cargo_cdylib_file()));
        }
    }
    v
}

/// The prebuilt library of `identity` for the running executable (see the module doc).
pub fn locate(identity: &FmuIdentity) -> Result<PathBuf, ExportError> {
    let exe = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|source| ExportError::Io {
            action: "finding the running executable",
            path: "/proc/self/exe".into(),
            source,
        })?;
    locate_for(identity, &exe)
}

/// [`locate`] for an executable at `exe`.
pub fn locate_for(identity: &FmuIdentity, exe: &Path) -> Result<PathBuf, ExportError> {
    let tried = candidates(identity, exe);
    tried
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .ok_or_else(|| ExportError::LibraryNotFound {
            model_identifier: identity.model_identifier.to_string(),
            tried: tried
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    const ID: FmuIdentity = fmu_plant::fmu::IDENTITY;

    #[test]
    fn install_layout_first_then_cargo_layout() {
        let d = crate::output::ScratchDir::new("test").unwrap();
        let exe = d.path().join("bin/smartbeam");
        assert_eq!(
            candidates(&ID, &exe),
            [
                d.path().join("lib/smartbeam/linux64/SmartBeamPlant.so"),
                d.path().join("bin/libfmu_plant_cdylib.so"),
            ]
        );
        let e = locate_for(&ID, &exe).unwrap_err().to_string();
        assert!(e.contains("SmartBeamPlant"), "{e}");
        assert!(e.contains("lib/smartbeam/linux64/SmartBeamPlant.so"), "{e}");
        std::fs::create_dir_all(d.path().join("bin")).unwrap();
        std::fs::write(d.path().join("bin/libfmu_plant_cdylib.so"), b"x").unwrap();
        assert_eq!(
            locate_for(&ID, &exe).unwrap(),
            d.path().join("bin/libfmu_plant_cdylib.so")
        );
        let inst = d.path().join("lib/smartbeam/linux64");
        std::fs::create_dir_all(&inst).unwrap();
        std::fs::write(inst.join("SmartBeamPlant.so"), b"x").unwrap();
        assert_eq!(
            locate_for(&ID, &exe).unwrap(),
            inst.join("SmartBeamPlant.so")
        );
    }

    #[test]
    fn test_executables_in_deps_find_the_profile_directory() {
        let exe = Path::new("/w/target/release/deps/smartbeam-0123");
        let c = candidates(&ID, exe);
        assert_eq!(
            c.last().unwrap(),
            Path::new("/w/target/release/libfmu_plant_cdylib.so")
        );
    }
}
