//! Wind load: synthetic turbulent wind (Kaimal spectrum), measured-record CSV
//! reading, and the pressure p(t) = 1/2 rho_air C_u V(t)^2 (paper Eq. 48).

use serde::{Deserialize, Serialize};

/// The `[wind]` section of the config.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindConfig {}

/// The commented default `[wind]` section, as printed by `smartbeam config`.
pub const DEFAULT_TOML: &str = "";
