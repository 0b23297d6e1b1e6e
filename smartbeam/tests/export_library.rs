//! Where the FMU libraries are found: the install layout before cargo's, the
//! cross-compiled Windows libraries, test executables in `deps`, the FMI 3.0 ones.

use fmi2::FmuIdentity;
use smartbeam::export::library::{candidates, locate_for};
use smartbeam::export::{FmiVersion, Platform};
use std::path::{Path, PathBuf};

const ID: FmuIdentity = fmu_plant::fmu::IDENTITY;

#[test]
fn install_layout_first_then_cargo_layout() {
    let d = smartbeam::output::ScratchDir::new("test").unwrap();
    let exe = d.path().join("bin/smartbeam");
    assert_eq!(
        candidates(&ID, FmiVersion::Fmi2, Platform::Linux64, &exe),
        [
            d.path().join("lib/smartbeam/linux64/SmartBeamPlant.so"),
            d.path().join("bin/libfmu_plant_cdylib.so"),
        ]
    );
    let e = locate_for(&ID, FmiVersion::Fmi2, Platform::Linux64, &exe)
        .unwrap_err()
        .to_string();
    assert!(e.contains("SmartBeamPlant"), "{e}");
    assert!(e.contains("lib/smartbeam/linux64/SmartBeamPlant.so"), "{e}");
    std::fs::create_dir_all(d.path().join("bin")).unwrap();
    std::fs::write(d.path().join("bin/libfmu_plant_cdylib.so"), b"x").unwrap();
    assert_eq!(
        locate_for(&ID, FmiVersion::Fmi2, Platform::Linux64, &exe).unwrap(),
        d.path().join("bin/libfmu_plant_cdylib.so")
    );
    let inst = d.path().join("lib/smartbeam/linux64");
    std::fs::create_dir_all(&inst).unwrap();
    std::fs::write(inst.join("SmartBeamPlant.so"), b"x").unwrap();
    assert_eq!(
        locate_for(&ID, FmiVersion::Fmi2, Platform::Linux64, &exe).unwrap(),
        inst.join("SmartBeamPlant.so")
    );
    let e = locate_for(&ID, FmiVersion::Fmi2, Platform::Win64, &exe)
        .unwrap_err()
        .to_string();
    assert!(e.contains("lib/smartbeam/win64/SmartBeamPlant.dll"), "{e}");
    assert!(e.contains("--platform linux64"), "{e}");
}

#[test]
fn windows_libraries_come_from_the_cross_target_directory() {
    let exe = Path::new("/w/target/x86_64-unknown-linux-gnu/release/smartbeam");
    assert_eq!(
        candidates(&ID, FmiVersion::Fmi2, Platform::Win64, exe),
        [
            PathBuf::from("/w/target/x86_64-unknown-linux-gnu/lib/smartbeam/win64/SmartBeamPlant.dll"),
            PathBuf::from("/w/target/x86_64-unknown-linux-gnu/cross/x86_64-pc-windows-gnu/release/fmu_plant_cdylib.dll"),
            PathBuf::from("/w/target/cross/x86_64-pc-windows-gnu/release/fmu_plant_cdylib.dll"),
        ]
    );
    let test_exe = Path::new("/w/target/x86_64-unknown-linux-gnu/release/deps/smartbeam-0123");
    assert!(
        candidates(&ID, FmiVersion::Fmi2, Platform::Win64, test_exe).contains(&PathBuf::from(
            "/w/target/cross/x86_64-pc-windows-gnu/release/fmu_plant_cdylib.dll"
        ))
    );
}

#[test]
fn test_executables_in_deps_find_the_profile_directory() {
    let exe = Path::new("/w/target/release/deps/smartbeam-0123");
    let c = candidates(&ID, FmiVersion::Fmi2, Platform::Linux64, exe);
    assert_eq!(
        c.last().unwrap(),
        Path::new("/w/target/release/libfmu_plant_cdylib.so")
    );
}

/// The FMI 3.0 libraries: installed under the FMI 3.0 platform tuples, built by the
/// cdylib3 crates into the same cargo directories as the FMI 2.0 ones.
#[test]
fn fmi3_libraries_in_both_layouts() {
    let v = FmiVersion::Fmi3;
    let d = smartbeam::output::ScratchDir::new("test").unwrap();
    let exe = d.path().join("bin/smartbeam");
    assert_eq!(
        candidates(&ID, v, Platform::Linux64, &exe),
        [
            d.path()
                .join("lib/smartbeam/x86_64-linux/SmartBeamPlant.so"),
            d.path().join("bin/libfmu_plant_cdylib3.so"),
        ]
    );
    assert_eq!(
        candidates(&ID, v, Platform::Win64, &exe)[0],
        d.path()
            .join("lib/smartbeam/x86_64-windows/SmartBeamPlant.dll")
    );
    // only the FMI 2.0 library built: the FMI 3.0 one is still missing, by name
    std::fs::create_dir_all(d.path().join("bin")).unwrap();
    std::fs::write(d.path().join("bin/libfmu_plant_cdylib.so"), b"x").unwrap();
    let e = locate_for(&ID, v, Platform::Linux64, &exe).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("FMI 3.0"), "{text}");
    assert!(text.contains("libfmu_plant_cdylib3.so"), "{text}");
    assert!(
        text.contains("lib/smartbeam/x86_64-linux/SmartBeamPlant.so"),
        "{text}"
    );
    let inst = d.path().join("lib/smartbeam/x86_64-linux");
    std::fs::create_dir_all(&inst).unwrap();
    std::fs::write(inst.join("SmartBeamPlant.so"), b"x").unwrap();
    assert_eq!(
        locate_for(&ID, v, Platform::Linux64, &exe).unwrap(),
        inst.join("SmartBeamPlant.so")
    );
    // the FMI 2.0 lookup is not satisfied by the FMI 3.0 install directory
    assert_eq!(
        locate_for(&ID, FmiVersion::Fmi2, Platform::Linux64, &exe).unwrap(),
        d.path().join("bin/libfmu_plant_cdylib.so")
    );
    let exe = Path::new("/w/target/x86_64-unknown-linux-gnu/release/smartbeam");
    assert_eq!(
        candidates(&ID, v, Platform::Win64, exe)[1..],
        [
            PathBuf::from("/w/target/x86_64-unknown-linux-gnu/cross/x86_64-pc-windows-gnu/release/fmu_plant_cdylib3.dll"),
            PathBuf::from("/w/target/cross/x86_64-pc-windows-gnu/release/fmu_plant_cdylib3.dll"),
        ]
    );
    let c = candidates(
        &ID,
        v,
        Platform::Linux64,
        Path::new("/w/target/release/deps/t-01"),
    );
    assert_eq!(
        c.last().unwrap(),
        Path::new("/w/target/release/libfmu_plant_cdylib3.so")
    );
}
