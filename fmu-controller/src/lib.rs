//! `fmu-controller`: LTI controller runtime and the controller FMU.

/// The controller FMU (C ABI), compiled only with the `fmu-export` feature.
#[cfg(feature = "fmu-export")]
pub mod fmu;
