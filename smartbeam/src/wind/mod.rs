//! Wind load: a turbulent wind-speed record V(t) — synthetic (Kaimal spectrum,
//! spectral representation with random phases) or measured (CSV) — and the
//! pressure on the beam (paper Eq. 48):
//!
//! ```text
//! p(t) = 1/2 rho_air C_u V(t) |V(t)|,   C_u = 1.5, rho_air = 1.225 kg/m^3
//! ```
//!
//! (V |V| keeps the sign of a reversed flow; for any realistic record V > 0
//! and this is 1/2 rho C_u V^2.)

mod kaimal;
mod record;

pub use kaimal::{captured_variance, kaimal_cdf, kaimal_psd, synthesize};
pub use record::read_record;

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `[wind]` section of the config.
///
/// Defaults describe a coastal Mediterranean site (the paper's record is from
/// Estavromenos, Heraklion, Crete, which we do not have): about 6 m/s mean
/// speed at 15 % turbulence intensity, Kaimal length scale 150 m, and the
/// demo's 60 s at 1 kHz.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindConfig {
    /// A measured record (CSV: time, speed) to use instead of the synthetic series.
    pub record: Option<PathBuf>,
    /// Mean wind speed U [m/s].
    pub mean_speed: f64,
    /// Turbulence intensity sigma_u / U [-].
    pub turbulence_intensity: f64,
    /// Kaimal integral length scale L_u \[m\].
    pub length_scale: f64,
    /// Duration of the synthetic record \[s\].
    pub duration: f64,
    /// Sample time of the record (and resampling step of a measured one) \[s\].
    pub sample_time: f64,
    /// Seed of the random phases (same seed, same record).
    pub seed: u64,
    /// Air density rho_air [kg/m^3].
    pub air_density: f64,
    /// Pressure coefficient C_u [-] (paper Eq. 48).
    pub pressure_coefficient: f64,
    /// Longest gap between samples of a measured record that is interpolated over \[s\].
    pub max_gap: f64,
}

impl Default for WindConfig {
    fn default() -> Self {
        WindConfig {
            record: None,
            mean_speed: 6.0,
            turbulence_intensity: 0.15,
            length_scale: 150.0,
            duration: 60.0,
            sample_time: 0.001,
            seed: 42,
            air_density: 1.225,
            pressure_coefficient: 1.5,
            max_gap: 1.0,
        }
    }
}

/// The commented default `[wind]` section, as printed by `smartbeam config`.
pub const DEFAULT_TOML: &str = include_str!("default.toml");

/// Error generating or reading a wind record.
#[derive(Debug, thiserror::Error)]
pub enum WindError {
    /// A `[wind]` setting is out of range.
    #[error("wind.{key} = {value}: {reason}")]
    InvalidSetting {
        /// The key in the `[wind]` section.
        key: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// Writing an output file failed (names the output, not a record).
    #[error(transparent)]
    Write(#[from] crate::output::OutputError),
    /// The record file could not be read.
    #[error("wind record `{path}`: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The record file's content is unusable.
    #[error("wind record `{path}`{}: {message}", line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Record {
        /// The file.
        path: String,
        /// The 1-based line, where one is to blame.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
}

impl WindConfig {
    /// Checks every setting; the error names the key and value.
    pub fn validate(&self) -> Result<(), WindError> {
        crate::settings::check_signal_settings(
            &[
                ("length_scale", self.length_scale),
                ("duration", self.duration),
                ("sample_time", self.sample_time),
                ("air_density", self.air_density),
                ("pressure_coefficient", self.pressure_coefficient),
                ("max_gap", self.max_gap),
            ],
            &[
                ("mean_speed", self.mean_speed),
                ("turbulence_intensity", self.turbulence_intensity),
            ],
            self.sample_time,
            self.duration,
        )
        .map_err(|e| WindError::InvalidSetting {
            key: e.key,
            value: e.value.to_string(),
            reason: e.reason,
        })?;
        Ok(())
    }

    /// Standard deviation sigma_u = I U of the turbulent speed [m/s].
    pub fn sigma(&self) -> f64 {
        self.turbulence_intensity * self.mean_speed
    }

    /// The pressure coefficient times air density over two: p = factor V|V|.
    pub fn pressure_factor(&self) -> f64 {
        0.5 * self.air_density * self.pressure_coefficient
    }
}

/// A uniformly sampled wind-speed record starting at t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct WindSeries {
    /// Sample time \[s\].
    pub dt: f64,
    /// Wind speed at t = k dt [m/s].
    pub speed: Vec<f64>,
}

impl WindSeries {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.speed.len()
    }

    /// True when the record has no samples.
    pub fn is_empty(&self) -> bool {
        self.speed.is_empty()
    }

    /// Time of sample `k` \[s\].
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }

    /// Duration covered by the samples, (len - 1) dt \[s\].
    pub fn duration(&self) -> f64 {
        self.len().saturating_sub(1) as f64 * self.dt
    }

    /// Wind pressure p = 1/2 rho_air C_u V|V| at every sample \[Pa\] (Eq. 48).
    pub fn pressure(&self, cfg: &WindConfig) -> Vec<f64> {
        let f = cfg.pressure_factor();
        self.speed.iter().map(|v| f * v * v.abs()).collect()
    }

    /// Writes `time [s],speed [m/s],pressure [Pa]` to `path` atomically
    /// ([`crate::output::write_atomic_with`]), streamed sample by sample.
    pub fn write_csv(&self, path: &Path, cfg: &WindConfig) -> Result<(), WindError> {
        use std::io::Write as _;
        let f = cfg.pressure_factor();
        Ok(crate::output::write_atomic_with(path, |w| {
            w.write_all(b"time [s],speed [m/s],pressure [Pa]\n")?;
            for (k, v) in self.speed.iter().enumerate() {
                writeln!(w, "{},{},{}", self.time(k), v, f * v * v.abs())?;
            }
            Ok(())
        })?)
    }
}

/// The wind record the config asks for: the measured record when
/// `wind.record` is set (resampled at `sample_time`), else the synthetic one.
pub fn load(cfg: &WindConfig) -> Result<WindSeries, WindError> {
    cfg.validate()?;
    match &cfg.record {
        Some(path) => read_record(path, cfg.sample_time, cfg.max_gap),
        None => synthesize(cfg),
    }
}
