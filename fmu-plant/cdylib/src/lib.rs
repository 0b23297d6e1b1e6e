//! The `SmartBeamPlant` FMU's shared library: the 34 FMI 2.0 Co-Simulation functions
//! (and the packaging hook) for [`fmu_plant::fmu::PlantFmu`], defined by the shared
//! `fmi2` layer. Nothing else lives here: the model is in `fmu-plant`, the C-ABI
//! plumbing in `fmi2`. `smartbeam export` packs this library as
//! `binaries/linux64/SmartBeamPlant.so`, and its Windows build (`x86_64-pc-windows-gnu`) as
//! `binaries/win64/SmartBeamPlant.dll`.
//!
//! The crate does not forbid `unsafe` code as the others do: `export_fmu2!` expands to
//! the `extern "C"` functions and their pointer handling here, in this crate.

fmi2::export_fmu2!(fmu_plant::fmu::PlantFmu);
