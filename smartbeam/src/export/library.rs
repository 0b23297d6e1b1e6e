//! Where the prebuilt FMU shared libraries are: found from the running program's own
//! path, never from a compile-time path, so an installed `smartbeam` exports without
//! its source tree, cargo or libclang.
//!
//! Two layouts are recognised, next to the executable `<bin>/smartbeam`; each FMU has an
//! FMI 2.0 library (`fmu-*/cdylib`) and an FMI 3.0 one (`fmu-*/cdylib3`), installed in
//! the directory named as that version's `binaries/` directory is:
//!
//! ```text
//! install prefix (scripts/install.sh PREFIX)             cargo target directory
//! PREFIX/bin/smartbeam                                   target/<triple>/<profile>/smartbeam
//! FMI 2.0
//! PREFIX/lib/smartbeam/linux64/SmartBeamPlant.so         target/<triple>/<profile>/libfmu_plant_cdylib.so
//! PREFIX/lib/smartbeam/linux64/SmartBeamController.so    target/<triple>/<profile>/libfmu_controller_cdylib.so
//! PREFIX/lib/smartbeam/win64/SmartBeamPlant.dll          target/cross/x86_64-pc-windows-gnu/<profile>/fmu_plant_cdylib.dll
//! PREFIX/lib/smartbeam/win64/SmartBeamController.dll     target/cross/x86_64-pc-windows-gnu/<profile>/fmu_controller_cdylib.dll
//! FMI 3.0
//! PREFIX/lib/smartbeam/x86_64-linux/SmartBeamPlant.so    target/<triple>/<profile>/libfmu_plant_cdylib3.so
//! PREFIX/lib/smartbeam/x86_64-linux/SmartBeamController.so
//!                                                        target/<triple>/<profile>/libfmu_controller_cdylib3.so
//! PREFIX/lib/smartbeam/x86_64-windows/SmartBeamPlant.dll target/cross/x86_64-pc-windows-gnu/<profile>/fmu_plant_cdylib3.dll
//! PREFIX/lib/smartbeam/x86_64-windows/SmartBeamController.dll
//!                                                        target/cross/x86_64-pc-windows-gnu/<profile>/fmu_controller_cdylib3.dll
//! ```
//!
//! The libraries of the platform the tool runs on sit beside it; those of the other
//! platforms come from the cross build (scripts/build.sh), whose cargo target directory
//! is `target/cross/` (test executables live one level down, in `<profile>/deps/`, and
//! find the cargo layout above them). The file names come from each FMU's
//! [`fmi2::FmuIdentity`], the [`FmiVersion`] and the [`Platform`]; the one product build
//! makes the binary and every library together, so they always belong to each other.

use std::path::{Path, PathBuf};

use fmi2::identity::{FmiVersion, Platform};
use fmi2::FmuIdentity;

use super::ExportError;

/// The install layout's library directory relative to the prefix.
pub const INSTALL_LIB_DIR: &str = "lib/smartbeam";

/// The cargo target directory of the cross build, below the main target directory.
pub const CROSS_TARGET_DIR: &str = "cross";

/// The places `platform`'s FMI `version` library may be, in the order they are tried.
pub fn candidates(
    identity: &FmuIdentity,
    version: FmiVersion,
    platform: Platform,
    exe: &Path,
) -> Vec<PathBuf> {
    let Some(bin) = exe.parent() else {
        return Vec::new();
    };
    let mut v = Vec::new();
    if let Some(prefix) = bin.parent() {
        v.push(
            prefix
                .join(INSTALL_LIB_DIR)
                .join(version.platform_dir(platform))
                .join(identity.binary_file(platform)),
        );
    }
    let file = identity.cargo_cdylib_file_for(version, platform);
    let profile_dir = if bin.file_name().is_some_and(|n| n == "deps") {
        bin.parent()
    } else {
        Some(bin)
    };
    if platform == Platform::HOST {
        v.push(bin.join(&file));
        if let Some(profile_dir) = profile_dir.filter(|p| *p != bin) {
            v.push(profile_dir.join(&file));
        }
    } else if let Some((profile_dir, profile)) = profile_dir.and_then(|p| Some((p, p.file_name()?)))
    {
        // target/<triple>/<profile> (the product build) or target/<profile> (a plain
        // cargo build): the cross build's directory is below `target/`.
        for target in profile_dir.ancestors().skip(1).take(2) {
            v.push(
                target
                    .join(CROSS_TARGET_DIR)
                    .join(platform.rust_target())
                    .join(profile)
                    .join(&file),
            );
        }
    }
    v
}

/// The platforms whose FMI 2.0 libraries of every identity in `identities` are found
/// for the running executable, in [`Platform::ALL`] order.
pub fn available_platforms(identities: &[FmuIdentity]) -> Vec<Platform> {
    Platform::ALL
        .into_iter()
        .filter(|&p| identities.iter().all(|id| locate(id, p).is_ok()))
        .collect()
}

/// The prebuilt FMI 2.0 `platform` library of `identity` for the running executable:
/// [`locate_version`] for [`FmiVersion::Fmi2`].
pub fn locate(identity: &FmuIdentity, platform: Platform) -> Result<PathBuf, ExportError> {
    locate_version(identity, FmiVersion::Fmi2, platform)
}

/// The prebuilt FMI `version` `platform` library of `identity` for the running
/// executable (see the module doc).
pub fn locate_version(
    identity: &FmuIdentity,
    version: FmiVersion,
    platform: Platform,
) -> Result<PathBuf, ExportError> {
    let exe = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|source| ExportError::Io {
            action: "finding the running executable",
            path: "/proc/self/exe".into(),
            source,
        })?;
    locate_for(identity, version, platform, &exe)
}

/// [`locate_version`] for an executable at `exe`.
pub fn locate_for(
    identity: &FmuIdentity,
    version: FmiVersion,
    platform: Platform,
    exe: &Path,
) -> Result<PathBuf, ExportError> {
    let tried = candidates(identity, version, platform, exe);
    tried
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .ok_or_else(|| ExportError::LibraryNotFound {
            model_identifier: identity.model_identifier.to_string(),
            version,
            platform,
            tried: tried
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        })
}
