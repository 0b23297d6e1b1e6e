//! The plant FMU library's in-process C-ABI tests: Co-Simulation, Model Exchange and misuse.
//!
//! One test binary for the crate: its modules share one compilation of the
//! dependencies' generic code and one link.

// The misuse checks shared with the other FMU libraries' tests (its macros first).
#[macro_use]
#[path = "../../../fmi2/tests/support/hardening.rs"]
mod support;

mod fmu_abi;
mod hardening;
mod model_exchange;
