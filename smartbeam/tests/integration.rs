//! The smartbeam library's tests: its stages and concerns through their public items,
//! and the design and robust stages end to end on the beam; `common` holds what they share.
//!
//! One test binary for the crate: its modules share one compilation of the
//! dependencies' generic code and one link, and the library is compiled once, not
//! again in test mode (`[lib] test = false`).

mod analysis;
mod columns;
mod common;
mod config;
mod cosim;
mod cosim_summary;
mod coupling;
mod design_error;
mod design_mesh;
mod design_plant;
mod design_spillover;
mod design_stations;
mod design_synth;
mod design_weights;
mod export_docs;
mod export_library;
mod export_package;
mod export_ssp;
mod ground;
mod ground_record;
mod ground_synthetic;
mod limits;
mod output;
mod robust_beam;
mod robust_config;
mod robust_reduced_design;
mod robust_truncation;
mod signal_settings;
mod wind;
mod wind_kaimal;
mod wind_record;
