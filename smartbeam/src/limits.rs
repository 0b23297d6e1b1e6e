//! Size limits of everything a config or a command line can make large, and the
//! memory check behind them.
//!
//! Each size (wind samples, co-simulation steps, frequency points, resampled record
//! samples, beam states) is checked twice before anything is allocated:
//!
//! 1. against a fixed, documented limit ([`MAX_RECORD_SAMPLES`],
//!    [`MAX_COSIM_STEPS`], [`MAX_FREQ_POINTS`]), far above
//!    any sensible use, so a typo (`duration = 1e12`) is an error naming the key,
//!    the value and the limit instead of an abort in the allocator;
//! 2. against the memory the job would need (an estimate from the sizes, a few
//!    arrays per sample), refused when it is more
//!    than the machine's available memory (`MemAvailable` in `/proc/meminfo`; no
//!    check where that file is missing).
//!
//! The beam's own plausibility ranges, element limit and memory estimate live with
//! the beam config (`fmu_plant::config::BeamConfig::validate` and `check_memory`),
//! which every config load calls.

/// Most samples of a wind or ground-motion record (synthesized or resampled):
/// 10⁸, 28 hours at 1 kHz.
pub const MAX_RECORD_SAMPLES: f64 = 1e8;

/// Most co-simulation steps round(T / h): 10⁸, 28 hours at 1 ms.
pub const MAX_COSIM_STEPS: f64 = 1e8;

/// Most points of the `[control]` frequency grid: 10⁵ (each point costs a dense
/// complex solve of the closed loop).
pub const MAX_FREQ_POINTS: usize = 100_000;

/// The largest plausible wind speed of a record, 150 m/s: above the strongest gust
/// ever measured (113 m/s, Barrow Island 1996). A larger value is a unit or
/// column mix-up, not wind.
pub const MAX_WIND_SPEED: f64 = 150.0;

/// Bytes per sample of a synthesized wind record: the speed (8), the complex
/// spectrum (16), the FFT's scratch (16) and the pressure (8).
pub const WIND_BYTES_PER_SAMPLE: f64 = 48.0;

/// Bytes per resampled record sample: time, speed and the resampled speed (3 × 8),
/// with the same again for the text of the line while it is parsed.
pub const RECORD_BYTES_PER_SAMPLE: f64 = 48.0;

/// A size over its limit or over the available memory.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    /// Over the documented limit.
    #[error("{key} = {value} gives {size} {what}, more than the limit of {limit}")]
    TooLarge {
        /// The key (or option) that sets the size.
        key: String,
        /// Its value.
        value: String,
        /// The size it gives.
        size: f64,
        /// What is counted.
        what: &'static str,
        /// The limit.
        limit: f64,
    },
    /// The estimated memory exceeds what the machine has available.
    #[error("{key} = {value} needs about {need_mb:.0} MB for {what}, more than the {avail_mb:.0} MB available")]
    OutOfMemory {
        /// The key (or option) that sets the size.
        key: String,
        /// Its value.
        value: String,
        /// What the memory is for.
        what: &'static str,
        /// Estimated need \[MB\].
        need_mb: f64,
        /// `MemAvailable` \[MB\].
        avail_mb: f64,
    },
}

/// The machine's available memory in bytes (`MemAvailable`, read by the plant's
/// [`fmu_plant::config::available_memory_bytes`]), `None` where it cannot be read.
pub fn available_memory() -> Option<f64> {
    fmu_plant::config::available_memory_bytes().map(|b| b as f64)
}

/// Checks `size` (of `what`, set by `key = value`) against `limit`, then
/// `size × bytes_each` against the available memory.
pub fn check(
    key: &str,
    value: impl std::fmt::Display,
    size: f64,
    what: &'static str,
    limit: f64,
    bytes_each: f64,
) -> Result<(), LimitError> {
    // NaN sizes are the validators' business, but are refused here too.
    if size.is_nan() || size > limit {
        return Err(LimitError::TooLarge {
            key: key.to_string(),
            value: value.to_string(),
            size,
            what,
            limit,
        });
    }
    check_memory(key, value, size * bytes_each, what, available_memory())
}

/// Refuses `need` bytes when more than `avail` (no check when `avail` is unknown).
pub fn check_memory(
    key: &str,
    value: impl std::fmt::Display,
    need: f64,
    what: &'static str,
    avail: Option<f64>,
) -> Result<(), LimitError> {
    match avail {
        Some(avail) if need > avail => Err(LimitError::OutOfMemory {
            key: key.to_string(),
            value: value.to_string(),
            what,
            need_mb: need / 1e6,
            avail_mb: avail / 1e6,
        }),
        _ => Ok(()),
    }
}
