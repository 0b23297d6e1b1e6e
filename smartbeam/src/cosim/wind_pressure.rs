//! The wind input of the master: a pressure series on a uniform grid, held between
//! samples, and its raised-cosine fade-in.

use std::path::Path;

use crate::wind::{read_record, WindConfig, WindSeries};

use super::CosimError;

/// A uniformly sampled wind pressure p(i·dt) \[Pa\], held (zero order) between
/// samples and after the last one.
#[derive(Debug, Clone, PartialEq)]
pub struct WindPressure {
    /// Sample time \[s\] (> 0).
    pub dt: f64,
    /// Pressure at t = i·dt \[Pa\] (at least one sample).
    pub pressure: Vec<f64>,
}

/// The default fade-in of the wind pressure \[s\]: a dozen periods of the 12 Hz
/// first mode, so the onset excites no free vibration to speak of.
pub const DEFAULT_RAMP: f64 = 1.0;

/// The fade-in factor r(t) = ½(1 − cos(π t / T_r)) for t < T_r, else 1.
pub fn ramp_factor(t: f64, ramp: f64) -> f64 {
    if ramp <= 0.0 || t >= ramp {
        1.0
    } else if t <= 0.0 {
        0.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * t / ramp).cos())
    }
}

impl WindPressure {
    /// Fades the pressure in with [`ramp_factor`] over `ramp` seconds.
    pub fn fade_in(&mut self, ramp: f64) {
        let dt = self.dt;
        for (k, v) in self.pressure.iter_mut().enumerate() {
            *v *= ramp_factor(k as f64 * dt, ramp);
        }
    }

    /// The pressure of a wind-speed record under the `[wind]` settings
    /// (p = ½ ρ_air C_u V|V|, [`crate::wind::WindSeries::pressure`]).
    pub fn from_speed(series: &WindSeries, cfg: &WindConfig) -> WindPressure {
        WindPressure {
            dt: series.dt,
            pressure: series.pressure(cfg),
        }
    }

    /// Reads a measured wind-speed record (any format [`crate::wind::read_record`]
    /// accepts, e.g. `time,speed` or `smartbeam wind`'s CSV), resampled by linear
    /// interpolation at `step` (the communication step, so the master samples
    /// exactly the interpolated record at every t_k), and converts it to pressure.
    pub fn read(path: &Path, step: f64, cfg: &WindConfig) -> Result<WindPressure, CosimError> {
        if !(step.is_finite() && step > 0.0) {
            return Err(CosimError::Spec(format!(
                "step = {step} must be finite and > 0"
            )));
        }
        let series = read_record(path, step, cfg.max_gap)?;
        Ok(WindPressure::from_speed(&series, cfg))
    }

    /// The value of the last sample at or before `t` (the first before the
    /// series starts, the last after it ends). Sample i is at t_i = i·dt; a
    /// relative slack of 1e-12 lets t_k = k h hit the sample at k h despite
    /// round-off (the fmpy master's `zoh_series` uses the same rule).
    pub fn at(&self, t: f64) -> f64 {
        hold_at(self.dt, &self.pressure, t)
    }

    /// The time of the last sample \[s\].
    pub fn end(&self) -> f64 {
        self.pressure.len().saturating_sub(1) as f64 * self.dt
    }
}

/// The sample of `v` (sampled at i·dt) that [`WindPressure::at`] picks at `t`;
/// 0 for no samples. The ground motion's `a_base` is held by the same rule.
pub(crate) fn hold_at(dt: f64, v: &[f64], t: f64) -> f64 {
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    let lim = t + 1e-12 * t.abs().max(1.0);
    if lim < 0.0 {
        return v[0];
    }
    // An estimate, then the exact rule "largest i with i·dt <= lim".
    let mut i = ((lim / dt).floor() as usize).min(n - 1);
    while i > 0 && i as f64 * dt > lim {
        i -= 1;
    }
    while i + 1 < n && (i + 1) as f64 * dt <= lim {
        i += 1;
    }
    v[i]
}
