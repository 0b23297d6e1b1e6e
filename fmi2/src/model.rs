//! The trait a model implements to become an FMI 2.0 Co-Simulation FMU.
//!
//! The `fmi2` layer owns everything FMI-generic (state machine, pointer checks, logging,
//! time keeping, FMU-state snapshots and their byte format, panics); the model owns its
//! variables and physics. Value references are the model's: it validates them and
//! returns [`ModelError::UnknownValueReference`] for ones it does not know.

use std::path::Path;

/// The lifecycle phase in which a setter is called, so the model can refuse e.g. a
/// parameter change after initialization.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After fmi2Instantiate (parameters and start values may be set).
    Instantiated,
    /// Initialization mode (parameters and start values may be set).
    Initialization,
    /// Between steps (only inputs and tunable parameters).
    Stepping,
}

/// The FMI base types, for error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl std::fmt::Display for VarType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        })
    }
}

/// What a model can report as failure; the layer logs it and returns fmi2Error
/// (fmi2Discard for [`ModelError::Discard`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A value reference the model does not have (for this type).
    #[error("unknown {ty} value reference {vr}")]
    UnknownValueReference {
        /// The value reference.
        vr: u32,
        /// The type it was used with.
        ty: VarType,
    },
    /// The variable exists but may not be set now (its causality/variability forbids it).
    #[error("variable `{name}` (vr {vr}) cannot be set {when}")]
    NotSettable {
        /// Variable name.
        name: String,
        /// Value reference.
        vr: u32,
        /// When it was attempted, e.g. "after initialization".
        when: String,
    },
    /// A value out of its allowed range.
    #[error("variable `{name}` = {value}: {reason}")]
    BadValue {
        /// Variable name.
        name: String,
        /// The value given.
        value: String,
        /// Why it is refused.
        reason: String,
    },
    /// The resources could not be read or are invalid.
    #[error("resource `{path}`: {message}")]
    Resource {
        /// File concerned.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A serialized model payload could not be restored.
    #[error("FMU state payload: {0}")]
    State(String),
    /// The model cannot take this step but the instance stays usable (fmi2Discard).
    #[error("step discarded: {0}")]
    Discard(String),
    /// Anything else.
    #[error("{0}")]
    Other(String),
}

/// A model behind the FMI 2.0 Co-Simulation interface. `Clone` is used for
/// fmi2GetFMUstate snapshots and to remember the post-instantiate model for fmi2Reset.
pub trait Model: Clone + Send + 'static {
    /// The FMU's fixed names (model identifier, cdylib crate, resource file).
    const IDENTITY: crate::FmuIdentity;

    /// Creates the model at fmi2Instantiate from its unpacked `resources/` directory
    /// (None if the host gave no location).
    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError>;

    /// The model's GUID, computed from the same variable table that drives get/set
    /// (the value in modelDescription.xml); checked against the host's at instantiate.
    fn guid(&self) -> String;

    /// The full modelDescription.xml text (written at packaging time by loading the
    /// shared library, so the XML comes from the table the binary itself uses).
    fn model_description(&self) -> Result<String, ModelError>;

    /// fmi2SetupExperiment: start time and the optional stop time/tolerance.
    fn setup_experiment(
        &mut self,
        _start_time: f64,
        _stop_time: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), ModelError> {
        Ok(())
    }

    /// fmi2EnterInitializationMode.
    fn enter_initialization(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    /// fmi2ExitInitializationMode: build whatever depends on the parameters.
    fn exit_initialization(&mut self) -> Result<(), ModelError>;

    /// fmi2GetReal for all `vrs` at once (outputs may be computed once per batch).
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ModelError>;

    /// fmi2SetReal; the layer has already refused non-finite values. Must check every
    /// vr before changing anything, so a failed call leaves the model unchanged.
    fn set_real(&mut self, vrs: &[u32], values: &[f64], phase: Phase) -> Result<(), ModelError>;

    /// fmi2GetInteger (default: the model has no Integer variables).
    fn get_integer(&mut self, vrs: &[u32], _values: &mut [i32]) -> Result<(), ModelError> {
        Err(unknown(vrs, VarType::Integer))
    }

    /// fmi2SetInteger (default: no Integer variables).
    fn set_integer(&mut self, vrs: &[u32], _v: &[i32], _p: Phase) -> Result<(), ModelError> {
        Err(unknown(vrs, VarType::Integer))
    }

    /// fmi2GetBoolean (default: no Boolean variables).
    fn get_boolean(&mut self, vrs: &[u32], _values: &mut [bool]) -> Result<(), ModelError> {
        Err(unknown(vrs, VarType::Boolean))
    }

    /// fmi2SetBoolean (default: no Boolean variables).
    fn set_boolean(&mut self, vrs: &[u32], _v: &[bool], _p: Phase) -> Result<(), ModelError> {
        Err(unknown(vrs, VarType::Boolean))
    }

    /// fmi2GetString (default: no String variables).
    fn get_string(&mut self, vrs: &[u32], _values: &mut Vec<String>) -> Result<(), ModelError> {
        Err(unknown(vrs, VarType::String))
    }

    /// fmi2SetString (default: no String variables).
    fn set_string(&mut self, vrs: &[u32], _v: &[String], _p: Phase) -> Result<(), ModelError> {
        Err(unknown(vrs, VarType::String))
    }

    /// One communication step from `t` to `t + h` (h > 0, checked by the layer).
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError>;

    /// The model part of a serialized FMU state (parameters, inputs, states; exact bits).
    fn save_state(&self) -> Vec<u8>;

    /// Restores what [`Model::save_state`] wrote; on error the model must be unchanged.
    fn load_state(&mut self, payload: &[u8]) -> Result<(), ModelError>;
}

/// The error for the first vr of a model without variables of `ty`.
pub fn unknown(vrs: &[u32], ty: VarType) -> ModelError {
    ModelError::UnknownValueReference {
        vr: vrs.first().copied().unwrap_or(0),
        ty,
    }
}
