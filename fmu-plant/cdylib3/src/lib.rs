//! The `SmartBeamPlant` FMU's FMI 3.0 shared library: the FMI 3.0 Co-Simulation and
//! Model Exchange functions (and the FMI 3.0 packaging hooks) for
//! [`fmu_plant::fmu::PlantFmu`], defined by the `fmi3` layer. The FMI 2.0 library
//! (`fmu-plant/cdylib`) stays separate, so each exports one version's symbols.
//! `smartbeam export --fmi 3` packs this library as
//! `binaries/x86_64-linux/SmartBeamPlant.so`.

fmi3::export_fmu3!(fmu_plant::fmu::PlantFmu);
