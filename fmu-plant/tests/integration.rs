//! fmu-plant's integration tests: the beam model against analytic solutions, its config errors and the modal stepper.
//!
//! One test binary for the crate: its modules share one compilation of the
//! dependencies' generic code and one link.

mod beam_model;
mod config_errors;
mod modal_stepping;
