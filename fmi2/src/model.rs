//! The one trait a model implements to become an FMU of every interface type and
//! standard version this workspace exports: FMI 2.0 Co-Simulation ([`crate::export_fmu2!`]),
//! FMI 2.0 Model Exchange (same library, when [`Model::INTERFACES`] says so) and FMI 3.0
//! Co-Simulation / Model Exchange (the `fmi3` crate wraps the same trait). The physics is
//! written once; each ABI layer maps its calls onto these methods.
//!
//! Model Exchange is an optional capability: the continuous-state methods
//! ([`Model::continuous_state_count`], [`Model::get_continuous_states`],
//! [`Model::set_continuous_states`], [`Model::get_derivatives`]) and the partial
//! derivatives ([`Model::jacobian`]) default to "not offered", and [`Interfaces`] says
//! what the model offers, so its description and the ABI agree.
//!
//! The `fmi2` layer owns everything FMI-generic (state machine, pointer checks, logging,
//! time keeping, FMU-state snapshots and their byte format, panics) and checks every
//! get/set call against the model's own variable table ([`crate::variables`]): unknown
//! value references, variables that may not be set now (causality and variability),
//! non-finite Reals and values outside the declared `min`/`max` never reach the model,
//! and neither does an empty call (`nvr = 0`). The model owns its variables' values and
//! its physics.

use std::path::Path;

use modeldescription::{BaseType, ModelDescription};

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
        ty: BaseType,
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
    /// The resources are invalid; `source` is the typed reason.
    #[error("resource `{path}`: {source}")]
    InvalidResource {
        /// File concerned.
        path: String,
        /// Why it is refused.
        #[source]
        source: ErrorSource,
    },
    /// The model failed to build or to step; `context` (empty or ending in `: `)
    /// says where, `source` why.
    #[error("{context}{source}")]
    Failed {
        /// Where it failed, e.g. `beam model: `.
        context: &'static str,
        /// The typed reason.
        #[source]
        source: ErrorSource,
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

impl ModelError {
    /// The resource `path` refused for the typed reason `source`.
    pub fn invalid_resource(
        path: impl Into<String>,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        ModelError::InvalidResource {
            path: path.into(),
            source: ErrorSource::new(source),
        }
    }

    /// The model failed at `context` (empty or ending in `: `) for the typed reason
    /// `source`.
    pub fn failed(
        context: &'static str,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        ModelError::Failed {
            context,
            source: ErrorSource::new(source),
        }
    }
}

/// A typed error kept as the source of a [`ModelError`]: shared (the error is
/// `Clone`), shown and compared by its message, its own sources passed on.
#[derive(Debug, Clone)]
pub struct ErrorSource(std::sync::Arc<dyn std::error::Error + Send + Sync>);

impl ErrorSource {
    /// Wraps `e`.
    pub fn new(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        ErrorSource(std::sync::Arc::new(e))
    }
}

impl std::fmt::Display for ErrorSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for ErrorSource {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

impl PartialEq for ErrorSource {
    fn eq(&self, other: &Self) -> bool {
        self.to_string() == other.to_string()
    }
}

/// The value of one [`StateField`]: borrowed from the model, read when a state is
/// serialized and overwritten (in a copy of the model) when one is deserialized.
#[derive(Debug)]
pub enum FieldValue<'a> {
    /// Real numbers (always finite in a live model: the layer refuses non-finite inputs
    /// and the models refuse steps that leave double range).
    Reals(&'a mut [f64]),
    /// A counter.
    Count(&'a mut u64),
}

/// One named part of a model's FMU state (see [`Model::state_fields`]).
#[derive(Debug)]
pub struct StateField<'a> {
    /// The field's name, written into the serialized state and checked on reading.
    pub name: &'static str,
    /// The values.
    pub value: FieldValue<'a>,
}

impl<'a> StateField<'a> {
    /// A field of Real numbers.
    pub fn reals(name: &'static str, values: &'a mut [f64]) -> Self {
        StateField {
            name,
            value: FieldValue::Reals(values),
        }
    }

    /// A one-Real field.
    pub fn real(name: &'static str, value: &'a mut f64) -> Self {
        Self::reals(name, std::slice::from_mut(value))
    }

    /// A counter field.
    pub fn count(name: &'static str, value: &'a mut u64) -> Self {
        StateField {
            name,
            value: FieldValue::Count(value),
        }
    }
}

/// The interface types and optional capabilities a model offers beyond Co-Simulation.
/// The ABI layers refuse what is not offered (fmi2Instantiate of a Model Exchange
/// instance, fmi2GetDirectionalDerivative), and [`crate::FmuIdentity::description_builder_for`]
/// declares exactly this in modelDescription.xml.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Interfaces {
    /// Model Exchange: the importer integrates [`Model::get_derivatives`].
    pub model_exchange: bool,
    /// `providesDirectionalDerivative`: [`Model::jacobian`] gives exact partial
    /// derivatives of derivatives and outputs with respect to states and inputs.
    pub directional_derivatives: bool,
}

impl Interfaces {
    /// Co-Simulation only, no partial derivatives (the default).
    pub const CO_SIMULATION: Interfaces = Interfaces {
        model_exchange: false,
        directional_derivatives: false,
    };
    /// Co-Simulation and Model Exchange, with exact partial derivatives.
    pub const ALL: Interfaces = Interfaces {
        model_exchange: true,
        directional_derivatives: true,
    };
}

fn not_offered(what: &str) -> ModelError {
    ModelError::Other(format!("this model does not offer {what}"))
}

fn not_declared(ty: BaseType) -> ModelError {
    ModelError::Other(format!(
        "the model declares {ty} variables but does not implement their access"
    ))
}

/// A model behind the FMI interfaces (see the module doc). `Clone` is used for FMU-state
/// snapshots and to remember the post-instantiate model for fmi2Reset / fmi3Reset.
/// Value references are those of the FMI 2.0 description (one per scalar); the FMI 3.0
/// layer maps its array variables onto them.
pub trait Model: Clone + Send + 'static {
    /// The FMU's fixed names (model identifier, cdylib crate, resource file).
    const IDENTITY: crate::FmuIdentity;

    /// The interface types and capabilities offered beyond Co-Simulation (default:
    /// none).
    const INTERFACES: Interfaces = Interfaces::CO_SIMULATION;

    /// Creates the model at fmi2Instantiate from its unpacked `resources/` directory
    /// (None if the host gave no location).
    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError>;

    /// The model description, built from the same variable table that drives the
    /// model's get/set. The layer checks every call against its variables, compares its
    /// GUID with the host's at fmi2Instantiate, and the packaging hook writes it as
    /// modelDescription.xml (so XML, checks and binary cannot disagree).
    fn description(&self) -> &ModelDescription;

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

    /// fmi2GetReal for all `vrs` at once (outputs may be computed once per batch). Every
    /// vr is a declared Real; the layer refuses a non-finite value it returns.
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ModelError>;

    /// fmi2SetReal. Every vr is a declared Real that may be set now and every value is
    /// finite and within the declared min/max (the layer checked). On error the model
    /// must be unchanged.
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ModelError>;

    /// fmi2GetInteger (checked as [`Model::get_real`]; default: none declared).
    fn get_integer(&mut self, _vrs: &[u32], _values: &mut [i32]) -> Result<(), ModelError> {
        Err(not_declared(BaseType::Integer))
    }

    /// fmi2SetInteger (checked as [`Model::set_real`]; default: none declared).
    fn set_integer(&mut self, _vrs: &[u32], _values: &[i32]) -> Result<(), ModelError> {
        Err(not_declared(BaseType::Integer))
    }

    /// fmi2GetBoolean (default: none declared).
    fn get_boolean(&mut self, _vrs: &[u32], _values: &mut [bool]) -> Result<(), ModelError> {
        Err(not_declared(BaseType::Boolean))
    }

    /// fmi2SetBoolean (default: none declared).
    fn set_boolean(&mut self, _vrs: &[u32], _values: &[bool]) -> Result<(), ModelError> {
        Err(not_declared(BaseType::Boolean))
    }

    /// fmi2GetString (default: none declared).
    fn get_string(&mut self, _vrs: &[u32], _values: &mut Vec<String>) -> Result<(), ModelError> {
        Err(not_declared(BaseType::String))
    }

    /// fmi2SetString (default: none declared).
    fn set_string(&mut self, _vrs: &[u32], _values: &[String]) -> Result<(), ModelError> {
        Err(not_declared(BaseType::String))
    }

    /// One communication step from `t` to `t + h` (h > 0 and t, t + h finite, checked by
    /// the layer). On error the model must be unchanged.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError>;

    /// The model's part of an FMU state (parameters, inputs, states, counters) as named
    /// fields. The one list serves both directions ([`crate::serial`]): serializing reads
    /// the fields, deserializing overwrites them in a copy of the model, which is then
    /// handed to [`Model::state_restored`]. Lengths must not depend on the values.
    fn state_fields(&mut self) -> Vec<StateField<'_>>;

    /// Model Exchange: the number of continuous states (0 when not offered).
    fn continuous_state_count(&self) -> usize {
        0
    }

    /// Model Exchange: the current time of the importer's integrator (fmi2SetTime).
    fn set_time(&mut self, _t: f64) -> Result<(), ModelError> {
        Ok(())
    }

    /// Model Exchange: writes the continuous states x into `x`
    /// (`x.len() == continuous_state_count()`, checked by the layer).
    fn get_continuous_states(&mut self, _x: &mut [f64]) -> Result<(), ModelError> {
        Err(not_offered("Model Exchange (continuous states)"))
    }

    /// Model Exchange: sets the continuous states (length checked, every value finite).
    /// On error the model must be unchanged.
    fn set_continuous_states(&mut self, _x: &[f64]) -> Result<(), ModelError> {
        Err(not_offered("Model Exchange (continuous states)"))
    }

    /// Model Exchange: the state derivatives dx/dt at the current time, states and
    /// inputs (length checked; the layer refuses a non-finite value).
    fn get_derivatives(&mut self, _dx: &mut [f64]) -> Result<(), ModelError> {
        Err(not_offered("Model Exchange (state derivatives)"))
    }

    /// Model Exchange: the nominal values of the continuous states (default 1.0 each).
    fn get_nominals_of_continuous_states(
        &mut self,
        nominals: &mut [f64],
    ) -> Result<(), ModelError> {
        nominals.fill(1.0);
        Ok(())
    }

    /// The partial derivatives ∂unknowns/∂knowns at the current point as a row-major
    /// block, `out[i * knowns.len() + j] = ∂ unknowns[i] / ∂ knowns[j]`. Unknowns are
    /// Real value references of state derivatives and outputs, knowns of states and
    /// inputs (every vr is a declared Real, checked by the layer). The layer forms
    /// directional (J·v) and adjoint (vᵀ·J) derivatives from the block.
    fn jacobian(
        &mut self,
        _unknowns: &[u32],
        _knowns: &[u32],
        _out: &mut [f64],
    ) -> Result<(), ModelError> {
        Err(not_offered("directional derivatives"))
    }

    /// Called on the copy whose [`Model::state_fields`] were just overwritten by a
    /// deserialized state: check cross-field rules and rebuild derived data. On error the
    /// copy is dropped and the state refused.
    fn state_restored(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
}
