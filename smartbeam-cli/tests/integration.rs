//! The smartbeam tool's integration tests: the installed command line, run as a user runs it.
//!
//! One test binary for the crate: its modules share one compilation of the
//! dependencies' generic code and one link.

mod cli_cosim_fmi3;
mod cli_limits;
mod cli_model;
mod cli_outputs;
mod cli_readme;
mod cli_robust;
mod cli_workflow;
mod common;
