//! The smartbeam library's tests: its stages and concerns through their public items,
//! and the design and robust stages end to end on the beam; `common` holds what they share.
//!
//! One test binary for the crate: its modules share one compilation of the
//! dependencies' generic code and one link.

mod columns;
mod common;
mod design_mesh;
mod design_plant;
mod design_synth;
mod ground;
mod ground_record;
mod ground_synthetic;
mod robust_beam;
mod robust_reduced_design;
mod signal_settings;
mod wind;
mod wind_kaimal;
mod wind_record;
