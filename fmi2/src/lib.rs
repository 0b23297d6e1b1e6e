//! `fmi2`: the FMI 2.0 C-ABI layer (Co-Simulation, and Model Exchange for models that
//! offer it) shared by the plant and controller FMUs, and the version-independent
//! machinery the FMI 3.0 layer (`fmi3`) builds on.
//!
//! **Why `fmi3` depends on this crate instead of both depending on a third one.** The
//! parts below the C ABI that do not depend on the standard's version live here once and
//! `fmi3` reuses them: the [`Model`] trait, the state bits of [`state`] (the FMI 3.0
//! states are a superset naming the same lifecycle), the checks of [`variables`], the
//! FMU-state byte format of [`serial`], the log categories and escaping of [`logging`],
//! [`identity`] (names and platform directories of both versions) and the
//! `catch_unwind`/tag discipline of [`abi::guard`]. A separate core crate would move most
//! of this crate into it and leave `fmi2` a shell, for no gain in separation: the FMI 2.0
//! ABI and the shared core change together.
//!
//! Layers (top to bottom):
//! - [`export_fmu2!`] defines the 34 `extern "C"` functions of FMI 2.0 (common +
//!   Co-Simulation) for one model type;
//! - [`abi`] holds their generic bodies: pointer checks, the [`state`] machine,
//!   `catch_unwind`, status escalation, time keeping (`t_{k+1} = t_k + h`, contiguity
//!   checked to [`abi::COMMUNICATION_POINT_ULPS`] ulps of the time), FMU-state snapshots
//!   and the [`serial`] byte format, [`logging`] through the host's callback;
//! - [`variables`] checks every get/set against the model's own description (declared
//!   variable, causality and variability, finite Reals, min/max) before the model sees it;
//! - [`Model`] is what a model implements: its description, variable values by value
//!   reference, initialization, `do_step`, its FMU state as named fields;
//! - [`host`] (feature `import`, like [`import`]) is the importer's side: the callbacks (a C-variadic logger) that the native
//!   master, the fuzz harness and the in-process tests pass to fmi2Instantiate;
//! - [`import`] is the importer itself: an unpacked `.fmu` with its loaded library and
//!   typed calls ([`import::Fmu`], [`import::Slave`]), and the describe hook an exporter
//!   asks a built library for its modelDescription.xml with.
//!
//! This crate holds every `unsafe` block and `extern "C"` item of the workspace; the other
//! crates forbid `unsafe` code.
//!
//! Unsupported optional functions (directional derivatives, input/output derivatives,
//! asynchronous steps) log and return fmi2Error; status queries without a meaning for a
//! synchronous slave return fmi2Discard, as FMI 2.0 §4.2.3 allows.

pub mod abi;
pub mod export;
#[cfg(feature = "import")]
pub mod host;
pub mod identity;
#[cfg(feature = "import")]
pub mod import;
pub mod logging;
pub mod model;
pub mod serial;
pub mod state;
pub mod uri;
pub mod variables;

pub use fmi_sys::fmi2 as sys;
pub use identity::{FmiVersion, FmuIdentity};
pub use logging::LOG_CATEGORIES;
pub use model::{FieldValue, Interfaces, Model, ModelError, StateField};
pub use modeldescription::BaseType;
