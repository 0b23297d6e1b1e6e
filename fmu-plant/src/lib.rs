//! `fmu-plant`: the smart-beam finite-element model and the plant FMU's model
//! ([`fmu::PlantFmu`], an [`fmi2::Model`]), all FFI-free.
//!
//! The FMI symbols themselves are defined by the thin cdylib crate
//! `fmu-plant/cdylib` (one `fmi2::export_fmu2!` call), so the `smartbeam` tool links
//! this crate and `fmu-controller` side by side without clashing C symbols.
//!
//! # The model API
//! * [`config::BeamConfig`]: the `[beam]` section (geometry, materials, patch
//!   layout in metres, mesh, damping), validated, with a stable
//!   [`config_hash`](config::BeamConfig::config_hash).
//! * [`Beam::from_config`] builds the Hermite Euler–Bernoulli model; accessors
//!   give M, K, D, the actuator force vectors per volt, wind/base loads, sensor
//!   maps, [`Beam::modes`], the paper's matrices [`Beam::state_space`] and the
//!   plant FMU's system [`Beam::plant_system`]:
//!
//! ```text
//! inputs  = [u (n_a) ; p_wind ; d (2n) ; a_base]            V, Pa, N | N·m, m/s²
//! outputs = [w (n) ; psi (n) ; v_sensor (n_s) ; base_shear ; base_moment]
//! ```
//! with x = [q; q̇], q = [w₁, ψ₁, …, wₙ, ψₙ]; names from
//! [`Beam::plant_input_names`] / [`Beam::plant_output_names`].
#![forbid(unsafe_code)]

pub mod beam;
pub mod config;

pub use beam::{Beam, BeamStateSpace, ModelError, Modes};
pub use config::{BeamConfig, ConfigError};

pub mod fmu;
