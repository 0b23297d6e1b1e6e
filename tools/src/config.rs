//! The whole smartbeam configuration file: one TOML file with a section per
//! concern. Every field has a documented default; unknown keys are errors.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// A complete smartbeam configuration.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The beam: geometry, materials, patches, mesh, damping, loads.
    pub beam: fmu_plant::config::BeamConfig,
    /// The H-infinity design: weights, channels, tolerances.
    pub control: crate::design::ControlConfig,
    /// The uncertainty model for mu-analysis and D-K iteration.
    pub uncertainty: crate::robust::UncertaintyConfig,
    /// The wind load.
    pub wind: crate::wind::WindConfig,
    /// Ground motion for building co-simulation.
    pub ground_motion: crate::ground::GroundMotionConfig,
    /// Co-simulation settings.
    pub simulation: crate::cosim::SimulationConfig,
}

/// Error loading a configuration file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    /// The file could not be read.
    #[error("cannot read config file `{path}`: {source}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML for a smartbeam config (unknown key, wrong type, ...).
    #[error("config file `{path}`: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message (names the key and line).
        message: String,
    },
    /// The `[beam]` section has an invalid value (the error names key and value).
    #[error("config file `{path}`: {error}")]
    Beam {
        /// The file.
        path: String,
        /// The validation error.
        error: fmu_plant::config::ConfigError,
    },
}

impl Config {
    /// Parses a config from TOML text and validates the `[beam]` section;
    /// `source` names the text in errors.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self, ConfigFileError> {
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigFileError::Parse {
            path: source.to_string(),
            message: e.to_string(),
        })?;
        cfg.beam.validate().map_err(|e| ConfigFileError::Beam {
            path: source.to_string(),
            error: e,
        })?;
        Ok(cfg)
    }

    /// Reads a config file, or the defaults when `path` is `None`.
    pub fn load(path: Option<&Path>) -> Result<Self, ConfigFileError> {
        match path {
            None => Ok(Config::default()),
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|e| ConfigFileError::Read {
                    path: p.display().to_string(),
                    source: e,
                })?;
                Self::from_toml_str(&text, &p.display().to_string())
            }
        }
    }

    /// The default configuration as commented TOML (what `smartbeam config` prints).
    pub fn default_toml() -> String {
        [
            "# smartbeam configuration. Every key is optional; omitted keys take the\n# defaults shown here.\n",
            fmu_plant::config::DEFAULT_TOML,
            crate::design::DEFAULT_TOML,
            crate::robust::DEFAULT_TOML,
            crate::wind::DEFAULT_TOML,
            crate::ground::DEFAULT_TOML,
            crate::cosim::DEFAULT_TOML,
        ]
        .join("\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The commented defaults printed by `smartbeam config` must parse back to
    /// exactly `Config::default()`: the documentation cannot drift from the code.
    #[test]
    fn printed_defaults_are_the_defaults() {
        let parsed = Config::from_toml_str(&Config::default_toml(), "default").unwrap();
        assert_eq!(parsed, Config::default());
    }

    #[test]
    fn unknown_top_level_key_is_named() {
        let e = Config::from_toml_str("[bream]\nx = 1\n", "f.toml").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("bream") && msg.contains("f.toml"), "{msg}");
    }

    #[test]
    fn invalid_beam_value_names_file_key_and_value() {
        let e = Config::from_toml_str("[beam]\nlength = -2.0\n", "g.toml").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("g.toml") && msg.contains("beam.length") && msg.contains("-2"),
            "{msg}"
        );
    }
}
