//! The `[simulation]` section: communication step and duration, and the step count
//! they give, checked against the size limits.

use serde::{Deserialize, Serialize};

use super::CosimError;

/// The `[simulation]` section of the config: communication step, duration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationConfig {
    /// Communication step h \[s\] of the co-simulation master.
    pub step: f64,
    /// Simulated duration T \[s\].
    pub duration: f64,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        SimulationConfig {
            step: 1e-3,
            duration: 10.0,
        }
    }
}

impl SimulationConfig {
    /// Checks the step and duration and the number of steps against
    /// [`crate::limits::MAX_COSIM_STEPS`]; the error names the key and value.
    pub fn validate(&self) -> Result<(), CosimError> {
        checked_steps(self.step, self.duration, "simulation.")?;
        Ok(())
    }
}

/// N = round(T / h) after checking h > 0, T >= 0 (both finite) and N against
/// [`crate::limits::MAX_COSIM_STEPS`]; `prefix` goes before the key names.
pub(super) fn checked_steps(step: f64, duration: f64, prefix: &str) -> Result<usize, CosimError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(CosimError::Spec(format!(
            "{prefix}step = {step} must be finite and > 0"
        )));
    }
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(CosimError::Spec(format!(
            "{prefix}duration = {duration} must be finite and >= 0"
        )));
    }
    let n = (duration / step).round();
    crate::limits::check(
        &format!("{prefix}duration"),
        duration,
        n,
        "steps",
        crate::limits::MAX_COSIM_STEPS,
        0.0,
    )
    .map_err(|e| CosimError::Spec(format!("{e} (at {prefix}step = {step})")))?;
    Ok(n as usize)
}

/// The commented default `[simulation]` section, as printed by `smartbeam config`.
pub const DEFAULT_TOML: &str = "\
[simulation]
# Communication step h [s] of the co-simulation master (both FMUs discretize
# exactly over it, so it sets the sampling of the controller, not an accuracy).
# 1 ms is ~80 samples per period of the 12 Hz first mode.
step = 0.001
# Simulated duration [s].
duration = 10.0
";
