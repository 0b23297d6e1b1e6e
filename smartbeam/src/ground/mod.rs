//! Ground motion for shaking a building model that carries the beam: a seeded
//! synthetic accelerogram (Clough–Penzien / Kanai–Tajimi filtered white noise
//! with an intensity envelope, [`synthesize`]) or a recorded one (PEER NGA
//! `.AT2` or a time/acceleration CSV, [`read_record`]).
//!
//! A [`GroundMotion`] is the absolute ground acceleration a_g(t) [m/s²] on a
//! uniform grid starting at t = 0; the building model applies it as uniform
//! support excitation (see `examples/smartbeam_building.py`).

mod record;
mod synthetic;

pub use record::{parse_at2, parse_csv, read_record};
pub use synthetic::{
    clough_penzien_highpass, envelope, filter, kanai_tajimi, stationary, synthesize, target_psd,
};

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Standard gravity g₀ [m/s²]: the unit "g" of accelerograms.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The `[ground_motion]` section of the config (defaults and their reasons in
/// the printed config, [`DEFAULT_TOML`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroundMotionConfig {
    /// A recorded motion (PEER `.AT2` or CSV) to use instead of the synthetic one.
    pub record: Option<PathBuf>,
    /// Peak ground acceleration of the synthetic record \[g\].
    pub pga_g: f64,
    /// Duration of the synthetic record \[s\].
    pub duration: f64,
    /// Sample time \[s\] (and resampling step of an irregular CSV record).
    pub sample_time: f64,
    /// Kanai–Tajimi site frequency f_g \[Hz\].
    pub site_frequency: f64,
    /// Kanai–Tajimi site damping ζ_g [-].
    pub site_damping: f64,
    /// Clough–Penzien high-pass frequency f_f \[Hz\]; 0 = pure Kanai–Tajimi.
    pub highpass_frequency: f64,
    /// Clough–Penzien high-pass damping ζ_f [-].
    pub highpass_damping: f64,
    /// Envelope rise time t₁ \[s\].
    pub rise_time: f64,
    /// End t₂ of the envelope's strong-motion plateau \[s\].
    pub strong_motion_end: f64,
    /// Envelope decay rate c after t₂ [1/s].
    pub decay_rate: f64,
    /// Seed of the white noise.
    pub seed: u64,
}

impl Default for GroundMotionConfig {
    fn default() -> Self {
        GroundMotionConfig {
            record: None,
            pga_g: 0.1,
            duration: 20.0,
            sample_time: 0.005,
            site_frequency: 2.5,
            site_damping: 0.6,
            highpass_frequency: 0.25,
            highpass_damping: 0.6,
            rise_time: 2.0,
            strong_motion_end: 8.0,
            decay_rate: 0.5,
            seed: 7,
        }
    }
}

/// The commented default `[ground_motion]` section, as printed by `smartbeam config`.
pub const DEFAULT_TOML: &str = include_str!("default.toml");

/// Error generating or reading a ground motion.
#[derive(Debug, thiserror::Error)]
pub enum GroundMotionError {
    /// A `[ground_motion]` setting is out of range.
    #[error("ground_motion.{key} = {value}: {reason}")]
    InvalidSetting {
        /// The key in the `[ground_motion]` section.
        key: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// A record file could not be read.
    #[error("ground-motion file `{path}`: {error}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error (in the message, so not also a `source`).
        error: std::io::Error,
    },
    /// The CSV could not be written.
    #[error(transparent)]
    Write(#[from] crate::output::OutputError),
    /// The record file's content is unusable.
    #[error("ground-motion record `{path}`{}: {message}", line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Record {
        /// The file.
        path: String,
        /// The 1-based line, where one is to blame.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
}

impl GroundMotionConfig {
    /// Checks every setting; the error names the key and value.
    pub fn validate(&self) -> Result<(), GroundMotionError> {
        let bad = |key, value: f64, reason| {
            Err(GroundMotionError::InvalidSetting {
                key,
                value: value.to_string(),
                reason,
            })
        };
        crate::settings::check_signal_settings(
            &[
                ("pga_g", self.pga_g),
                ("duration", self.duration),
                ("sample_time", self.sample_time),
                ("site_frequency", self.site_frequency),
                ("site_damping", self.site_damping),
                ("highpass_damping", self.highpass_damping),
            ],
            &[
                ("highpass_frequency", self.highpass_frequency),
                ("rise_time", self.rise_time),
                ("strong_motion_end", self.strong_motion_end),
                ("decay_rate", self.decay_rate),
            ],
            self.sample_time,
            self.duration,
        )
        .map_err(|e| GroundMotionError::InvalidSetting {
            key: e.key,
            value: e.value.to_string(),
            reason: e.reason,
        })?;
        let nyquist = 0.5 / self.sample_time;
        if self.site_frequency >= nyquist {
            return bad(
                "site_frequency",
                self.site_frequency,
                "must be below the Nyquist frequency 1 / (2 sample_time)",
            );
        }
        if self.highpass_frequency >= self.site_frequency {
            return bad(
                "highpass_frequency",
                self.highpass_frequency,
                "must be below site_frequency (it removes the content under the site band)",
            );
        }
        if self.strong_motion_end < self.rise_time {
            return bad(
                "strong_motion_end",
                self.strong_motion_end,
                "must not be before rise_time",
            );
        }
        if self.rise_time >= self.duration {
            return bad("rise_time", self.rise_time, "must be shorter than duration");
        }
        Ok(())
    }

    /// The peak ground acceleration [m/s²].
    pub fn pga(&self) -> f64 {
        self.pga_g * STANDARD_GRAVITY
    }
}

/// A uniformly sampled absolute ground acceleration starting at t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundMotion {
    /// Sample time \[s\].
    pub dt: f64,
    /// Acceleration at t = k dt [m/s²].
    pub accel: Vec<f64>,
}

impl GroundMotion {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.accel.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.accel.is_empty()
    }

    /// Time of sample `k` \[s\].
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }

    /// Duration covered, (len − 1) dt \[s\].
    pub fn duration(&self) -> f64 {
        self.len().saturating_sub(1) as f64 * self.dt
    }

    /// Peak absolute acceleration [m/s²].
    pub fn pga(&self) -> f64 {
        self.accel.iter().fold(0.0, |m, a| m.max(a.abs()))
    }

    /// Root mean square acceleration [m/s²].
    pub fn rms(&self) -> f64 {
        let n = self.len().max(1) as f64;
        (self.accel.iter().map(|a| a * a).sum::<f64>() / n).sqrt()
    }

    /// Arias intensity I_A = π/(2g) ∫ a² dt [m/s] (trapezoidal rule).
    pub fn arias_intensity(&self) -> f64 {
        let sq: Vec<f64> = self.accel.iter().map(|a| a * a).collect();
        let integral = match sq.len() {
            0 | 1 => 0.0,
            n => self.dt * (sq.iter().sum::<f64>() - 0.5 * (sq[0] + sq[n - 1])),
        };
        std::f64::consts::PI / (2.0 * STANDARD_GRAVITY) * integral
    }

    /// Writes `time [s],acceleration [m/s^2]` to `path` atomically
    /// ([`crate::output::write_atomic_with`], streamed sample by sample), numbers in
    /// shortest round-trip form.
    pub fn write_csv(&self, path: &Path) -> Result<(), GroundMotionError> {
        use std::io::Write as _;
        Ok(crate::output::write_atomic_with(path, |w| {
            w.write_all(b"time [s],acceleration [m/s^2]\n")?;
            for (k, a) in self.accel.iter().enumerate() {
                writeln!(w, "{},{}", self.time(k), a)?;
            }
            Ok(())
        })?)
    }
}

/// The ground motion the config asks for: the record when
/// `ground_motion.record` is set, else the synthetic accelerogram.
pub fn load(cfg: &GroundMotionConfig) -> Result<GroundMotion, GroundMotionError> {
    cfg.validate()?;
    match &cfg.record {
        Some(path) => read_record(path, cfg.sample_time),
        None => synthesize(cfg),
    }
}
