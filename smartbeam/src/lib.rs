//! `smartbeam`: the stages of the smartbeam workflow as a library.
//!
//! Each stage or concern is a module taking its own config section and returning typed
//! results: [`config`], [`model`], [`design`], [`analysis`] (a controller on its beam,
//! open against closed loop), [`robust`], [`wind`], [`ground`],
//! [`export`], [`cosim`] (with [`coupling`], the wiring rule of the two FMUs) and
//! [`output`], the one writer of every file. The command-line tool (`smartbeam-cli`)
//! and the Python extension are thin layers over it; nothing here parses arguments,
//! draws progress bars or plots.
#![forbid(unsafe_code)]

pub mod analysis;
pub mod columns;
pub mod config;
pub mod cosim;
pub mod coupling;
pub mod design;
pub mod export;
pub mod ground;
pub mod limits;
pub mod model;
pub mod output;
pub mod robust;
pub(crate) mod settings;
pub mod wind;
