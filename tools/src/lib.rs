//! `smartbeam`: the library behind the `smartbeam` command-line tool.
//!
//! Each concern is a module; `cli::*` holds one thin `Args` + `run()` per
//! subcommand that calls into the others.
#![forbid(unsafe_code)]

pub mod cli;
pub(crate) mod columns;
pub mod config;
pub mod cosim;
pub mod coupling;
pub mod demo;
pub mod design;
pub mod export;
pub mod ground;
pub mod limits;
pub mod model;
pub mod output;
pub mod plots;
pub mod report;
pub mod robust;
pub(crate) mod settings;
#[cfg(test)]
mod welch;
pub mod wind;
