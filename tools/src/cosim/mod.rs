//! Native co-simulation master: loads the plant and controller `.fmu` files
//! through their C ABI and runs the sampled-data loop.

use serde::{Deserialize, Serialize};

/// The `[simulation]` section of the config: communication step, duration.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationConfig {}

/// The commented default `[simulation]` section, as printed by `smartbeam config`.
pub const DEFAULT_TOML: &str = "";
