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
