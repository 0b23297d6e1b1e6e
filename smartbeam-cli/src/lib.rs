//! The `smartbeam` command-line tool as a library: one thin [`cli`] module per
//! subcommand (each an `Args` and a `run()` that calls the `smartbeam` library and
//! prints), the end-to-end [`demo`], the [`plots`] and the HTML [`report`]: the
//! presentation over the library's stages. The binary (`src/main.rs`) parses the
//! command line and dispatches here.
#![forbid(unsafe_code)]

pub mod cli;
pub mod demo;
pub mod plots;
pub mod report;
