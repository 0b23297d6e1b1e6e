//! The error type of the native master.

use std::path::PathBuf;

use crate::wind::WindError;
use fmi2::import::ImportError;

/// Error of the native master.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    /// Loading or calling an FMU failed.
    #[error(transparent)]
    Import(#[from] ImportError),
    /// The wind record is unreadable or malformed.
    #[error(transparent)]
    Wind(#[from] WindError),
    /// The ground-motion record is unreadable or malformed.
    #[error(transparent)]
    Ground(#[from] crate::ground::GroundMotionError),
    /// An input record ends before the co-simulation does.
    #[error(
        "the {what} record ends at t = {end} s, before the co-simulation's end at {stop} s: \
         pass a shorter --duration, or --hold-last to hold its last value"
    )]
    ShortRecord {
        /// Which record (`wind`, `ground-motion`).
        what: &'static str,
        /// Its last sample's time \[s\].
        end: f64,
        /// t_0 + T \[s\].
        stop: f64,
    },
    /// An FMU given in the other's place.
    #[error("{option} `{path}` is a {found} FMU, not a {expected} FMU (swapped --plant and --controller?)")]
    WrongFmu {
        /// The option it was given to.
        option: &'static str,
        /// The FMU.
        path: PathBuf,
        /// Its model name.
        found: String,
        /// What that option takes.
        expected: &'static str,
    },
    /// A start value given for a variable the FMU does not have.
    #[error("{model} has no variable named `{name}`; its Real parameters and inputs are: {valid}")]
    UnknownStart {
        /// The name given.
        name: String,
        /// The FMU's model name.
        model: String,
        /// The names it has, comma separated.
        valid: String,
    },
    /// The two FMUs do not fit together.
    #[error("cannot couple {plant} and {controller}: {source}")]
    Mismatch {
        /// The plant FMU.
        plant: PathBuf,
        /// The controller FMU.
        controller: PathBuf,
        /// What does not match.
        source: crate::coupling::CouplingError,
    },
    /// An FMU refused a start value given by name (`--plant-set`, `--controller-set`).
    #[error("setting {name} = {value}: {source}")]
    Start {
        /// The variable name given.
        name: String,
        /// The value given.
        value: f64,
        /// The FMU's refusal.
        source: Box<ImportError>,
    },
    /// A bad step, duration or start value.
    #[error("co-simulation setup: {0}")]
    Spec(String),
    /// The record would not fit in the memory available.
    #[error("co-simulation setup: {0}")]
    Memory(#[source] crate::limits::LimitError),
    /// Writing the CSV failed.
    #[error(transparent)]
    Write(#[from] crate::output::OutputError),
    /// Writing a streamed record failed (reported as a [`CosimError::Write`] of
    /// the file by [`super::run_to_csv`]).
    #[error("writing the co-simulation record: {0}")]
    Io(#[source] std::io::Error),
}
