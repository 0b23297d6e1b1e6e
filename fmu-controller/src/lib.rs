//! `fmu-controller`: LTI controller runtime and the controller FMU.
//!
//! - [`file`](mod@file): the `controller.json` format ([`ControllerFile`]), written by the
//!   synthesis tools and read by the FMU at instantiation.
//! - [`runtime`]: the sampled-data controller (exact ZOH per communication step,
//!   output saturation, saturation count), FFI-free.
//! - [`fmu`]: the controller FMU's model ([`fmu::ControllerModel`], an
//!   [`fmi2::Model`]); its C ABI is one `fmi2::export_fmu2!` call in the thin cdylib
//!   crate `fmu-controller/cdylib`.
#![forbid(unsafe_code)]

pub mod file;
pub mod runtime;

pub use file::{ControllerFile, ControllerFileError, Provenance};
pub use fmu::MEASURED_NODE;
pub use runtime::{ControllerRuntime, RuntimeError};

pub mod fmu;
