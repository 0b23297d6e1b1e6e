//! The `SmartBeamController` FMU's FMI 3.0 shared library: the FMI 3.0 Co-Simulation
//! functions (and the FMI 3.0 packaging hooks) for
//! [`fmu_controller::fmu::ControllerModel`], defined by the `fmi3` layer. The controller
//! offers Co-Simulation only: fmi3InstantiateModelExchange logs why and returns NULL.
//! The FMI 2.0 library (`fmu-controller/cdylib`) stays separate.

fmi3::export_fmu3!(fmu_controller::fmu::ControllerModel);
