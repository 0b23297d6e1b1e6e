//! `fmi3`: the FMI 3.0 C ABI (Co-Simulation, and Model Exchange for models that offer
//! it) over the same [`fmi2::Model`] trait and the same machinery as the FMI 2.0 layer.
//!
//! Nothing below the C ABI is duplicated: the instance, the guard (pointer tag, state
//! machine, `catch_unwind`, logging, error escalation), the variable checks, the
//! FMU-state snapshots and their byte format, stepping and the Model Exchange and
//! partial-derivative bodies are `fmi2`'s, called with this version's function table
//! ([`state::Func3`]), logger callback (`fmi3LogMessageCallback`) and instance data
//! ([`arrays::Arrays`]).
//!
//! Layers (top to bottom):
//! - [`export_fmu3!`] defines the `extern "C"` functions FMI 3.0 requires of a
//!   Co-Simulation and Model Exchange FMU for one model type, plus the packaging hooks;
//! - [`abi`] holds their bodies: the instantiate functions, the typed get/set of array
//!   variables (each 3.0 value reference expanded into the model's 2.0 scalars, `nValues`
//!   checked), `time` as a readable variable, the per-element variable dependencies and
//!   the refusals of what is not offered;
//! - [`arrays`] is the map from 3.0 variables to 2.0 scalars, built from
//!   [`modeldescription::fmi3::from_fmi2`], so the 3.0 XML and the ABI agree;
//! - [`state`] is the FMI 3.0 state table;
//! - [`host`] is the importer's logger callback, and [`import`] (feature `import`) the
//!   FMI 3.0 Co-Simulation importer over the FMI 2.0 importer's shared parts
//!   (`fmi2::import`: unpacking, library loading, the log sink, the traits a master
//!   drives either version through).
//!
//! Not offered, refused with fmi3Error and a log message: Scheduled Execution
//! (fmi3InstantiateScheduledExecution returns NULL), event mode in Co-Simulation,
//! intermediate updates, clocks, structural parameters (configuration mode), output
//! derivatives, fmi3EvaluateDiscreteStates, and value types no variable has.

pub mod abi;
pub mod arrays;
pub mod export;
pub mod host;
#[cfg(feature = "import")]
pub mod import;
pub mod state;

pub use fmi_sys::fmi3 as sys;
