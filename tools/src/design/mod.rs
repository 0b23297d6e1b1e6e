//! Control design for the beam: H-infinity weights, the weighted generalized plant
//! (paper Eq. 36-47), synthesis driver and verification.

use serde::{Deserialize, Serialize};

/// The `[control]` section of the config: weights and channel choices.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlConfig {}

/// The commented default `[control]` section, as printed by `smartbeam config`.
pub const DEFAULT_TOML: &str = "";
