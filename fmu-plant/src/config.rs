//! The beam configuration (the `[beam]` section of a smartbeam TOML file).

use serde::{Deserialize, Serialize};

/// Beam geometry, materials, patches, mesh, damping and loads.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BeamConfig {}

/// The commented default `[beam]` section, as printed by `smartbeam config`.
pub const DEFAULT_TOML: &str = "";
