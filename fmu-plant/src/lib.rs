//! `fmu-plant`: the smart-beam finite-element model (FFI-free library) and,
//! behind the `fmu-export` feature, the plant FMU's C ABI.
//!
//! The FMI symbols are only compiled with `--features fmu-export` so that the
//! `smartbeam` tool can link this crate and `fmu-controller` side by side.

pub mod beam;
pub mod config;

pub use beam::{Beam, BeamStateSpace, ModelError, Modes};
pub use config::{BeamConfig, ConfigError};

/// The plant FMU (C ABI), compiled only with the `fmu-export` feature.
#[cfg(feature = "fmu-export")]
pub mod fmu;
