//! `fmu-controller`: LTI controller runtime and the controller FMU.
//!
//! - [`file`]: the `controller.json` format ([`ControllerFile`]), written by the
//!   synthesis tools and read by the FMU at instantiation.
//! - [`runtime`]: the sampled-data controller (exact ZOH per communication step,
//!   output saturation, saturation count), FFI-free.
//! - `fmu` (feature `fmu-export`): the FMI 2.0 Co-Simulation C ABI of the
//!   controller FMU, built on the shared `fmi2` crate.

pub mod file;
pub mod runtime;

pub use file::{indexed_names, ControllerFile, ControllerFileError, Provenance};
pub use runtime::{ControllerRuntime, RuntimeError};

/// The controller FMU (C ABI), compiled only with the `fmu-export` feature.
#[cfg(feature = "fmu-export")]
pub mod fmu;
