//! `modeldescription`: FMI 2.0 and 3.0 `modelDescription.xml` as Rust types, with a validating
//! builder, a deterministic writer, a reader and a content-derived GUID.
//!
//! * [`types`] — the element tree ([`ModelDescription`], [`ScalarVariable`], …);
//! * [`builder`] — [`ModelDescriptionBuilder`]: add units, variables (`u[1]..u[n]` arrays
//!   via [`ModelDescriptionBuilder::add_array`]), derive `ModelStructure`, set the GUID,
//!   validate;
//! * [`validate`] — the FMI 2.0 §2.2.7 causality × variability × initial table and the
//!   §2.2.8 ModelStructure rules, reported as [`MdError`];
//! * [`guid`] — SHA-256 of the canonical content, formatted `{8-4-4-4-12}`;
//! * [`write`](mod@write) / [`read`] — quick-xml writer (schema element order, round-trippable reals)
//!   and reader ([`ReadError`] names element and attribute);
//! * [`fmi3`] — the FMI 3.0 schema: element tree, writer, reader, the 3.0 rules, the
//!   instantiation token, and [`fmi3::from_fmi2`], the 3.0 form (with arrays) of a 2.0
//!   description.
//!
//! The FMU crates build their description from the same value-reference table that drives
//! their `fmi2Get*/fmi2Set*`, embed the GUID in the binary, and check it at
//! `fmi2Instantiate`.
#![forbid(unsafe_code)]

pub mod builder;
pub mod error;
pub mod fmi3;
pub mod guid;
pub mod read;
pub mod types;
pub mod validate;
pub mod write;

pub use builder::{array_names, ModelDescriptionBuilder};
pub use error::{MdError, ReadError, StructureList};
pub use read::fmi_version;
pub use types::*;
pub use write::format_real;
