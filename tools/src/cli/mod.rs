//! One module per `smartbeam` subcommand: an `Args` struct (clap) and a `run()`.

pub mod config;
pub mod cosim;
pub mod demo;
pub mod export;
pub mod ground_motion;
pub mod model;
pub mod robust;
pub mod synth;
pub mod weights;
pub mod wind;
