//! The smartbeam library's integration tests: the design and robust stages on the beam.
//!
//! One test binary for the crate: its modules share one compilation of the
//! dependencies' generic code and one link.

mod design_mesh;
mod design_plant;
mod design_synth;
mod robust_beam;
mod robust_reduced_design;
