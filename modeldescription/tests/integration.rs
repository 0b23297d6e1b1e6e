//! modeldescription's integration tests: the builder, writer and reader against the FMI schemas, fmpy and the standard's tables.
//!
//! One test binary for the crate: its modules share one compilation of the
//! dependencies' generic code and one link.

mod fmi3;
mod fmpy_check;
mod roundtrip;
mod support;
mod validation;
mod xml;
