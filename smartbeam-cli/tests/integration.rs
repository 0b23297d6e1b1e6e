//! The smartbeam tool's tests: the installed command line, run as a user runs it
//! (`cli_*`), and the presentation code of its library (plots, report, the demo's
//! comparisons, error printing).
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
mod demo_robust;
mod errors;
mod plots;
mod report;
