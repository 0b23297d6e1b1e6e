//! Robustness: uncertainty model (LFT), mu-analysis, D-K iteration, order reduction.

use serde::{Deserialize, Serialize};

/// The `[uncertainty]` section of the config.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintyConfig {}

/// The commented default `[uncertainty]` section, as printed by `smartbeam config`.
pub const DEFAULT_TOML: &str = "";
