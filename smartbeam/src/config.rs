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
    #[error("config file `{path}`: {source}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's error (names the key and line).
        source: toml::de::Error,
    },
    /// The `[beam]` section has an invalid value (the error names key and value).
    #[error("config file `{path}`: {error}")]
    Beam {
        /// The file.
        path: String,
        /// The validation error.
        error: fmu_plant::config::ConfigError,
    },
    /// Another section has an invalid value or a size over its limit (the
    /// message names key, value and limit).
    #[error("config file `{path}`: {source}")]
    Invalid {
        /// The file (and the command line, when options overrode it).
        path: String,
        /// The section's validation error (it names key, value and limit).
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// How a config's source is named in errors: its file, or `<defaults>`.
pub fn source_name(path: Option<&Path>) -> String {
    path.map(|p| p.display().to_string())
        .unwrap_or_else(|| "<defaults>".into())
}

/// [`source_name`] for a config some of whose values came from command-line options.
pub fn source_with_options(path: Option<&Path>) -> String {
    format!("{} with the command-line options", source_name(path))
}

impl Config {
    /// Parses a config from TOML text and validates every section
    /// ([`Config::validate`]); `source` names the text in errors.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self, ConfigFileError> {
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigFileError::Parse {
            path: source.to_string(),
            source: e,
        })?;
        cfg.validate(source)?;
        Ok(cfg)
    }

    /// Validates every section and checks every size against its limit and the
    /// available memory ([`crate::limits`]), so that every command refuses a bad
    /// value anywhere in the file, whichever sections it uses. Commands call it
    /// again after applying their command-line options; `source` names the config
    /// in errors ([`source_name`], [`source_with_options`]).
    pub fn validate(&self, source: &str) -> Result<(), ConfigFileError> {
        use crate::limits::{self, check};
        let invalid = |e: Box<dyn std::error::Error + Send + Sync>| ConfigFileError::Invalid {
            path: source.to_string(),
            source: e,
        };
        // The beam's ranges, element limit and memory estimate are the plant's own.
        self.beam
            .validate()
            .and_then(|()| self.beam.check_memory())
            .map_err(|e| ConfigFileError::Beam {
                path: source.to_string(),
                error: e,
            })?;
        self.control.validate().map_err(|e| invalid(e.into()))?;
        check(
            "control.freq_points",
            self.control.freq_points,
            self.control.freq_points as f64,
            "frequency points",
            limits::MAX_FREQ_POINTS as f64,
            0.0,
        )
        .map_err(|e| invalid(e.into()))?;
        self.control
            .weights
            .check_shapes()
            .map_err(|e| invalid(e.into()))?;
        self.uncertainty.validate().map_err(|e| invalid(e.into()))?;
        self.wind.validate().map_err(|e| invalid(e.into()))?;
        let w = &self.wind;
        // A record's size is checked when it is read (wind::read_record).
        if w.record.is_none() {
            check(
                "wind.duration",
                w.duration,
                (w.duration / w.sample_time).round() + 1.0,
                "samples at wind.sample_time",
                limits::MAX_RECORD_SAMPLES,
                limits::WIND_BYTES_PER_SAMPLE,
            )
            .map_err(|e| invalid(e.into()))?;
        }
        self.ground_motion
            .validate()
            .map_err(|e| invalid(e.into()))?;
        let g = &self.ground_motion;
        if g.record.is_none() {
            check(
                "ground_motion.duration",
                g.duration,
                (g.duration / g.sample_time).round() + 1.0,
                "samples at ground_motion.sample_time",
                limits::MAX_RECORD_SAMPLES,
                limits::WIND_BYTES_PER_SAMPLE,
            )
            .map_err(|e| invalid(e.into()))?;
        }
        self.simulation.validate().map_err(|e| invalid(e.into()))?;
        Ok(())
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

    /// Content hash of the whole configuration, every section: hex SHA-256 of its
    /// canonical JSON (fields in declaration order, shortest round-trip floats), as
    /// [`fmu_plant::config::BeamConfig::config_hash`] is of the `[beam]` section alone.
    /// Equal configs hash equal whatever file, key order or comments they came from.
    pub fn config_hash(&self) -> String {
        use sha2::{Digest, Sha256};
        let json = serde_json::to_string(self).unwrap_or_default();
        Sha256::digest(json.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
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
