//! The scalar results of one co-simulation run, as the demo reports them and a sweep
//! tabulates them: peak and RMS tip deflection, peak actuator voltage, the time at
//! the voltage limit, the controller's saturation count and the peak base shear.

use serde::Serialize;

use super::CosimResult;

/// Relative margin under `u_max` at which an output counts as saturated (the
/// controller FMU clips at exactly ±u_max, so a saturated sample equals it up to
/// the last bits of the comparison).
pub const SATURATION_RTOL: f64 = 1e-12;

/// The summary of one run (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunSummary {
    /// Peak |w| of the last node (the tip) \[m\].
    pub tip_peak: f64,
    /// RMS of w at the tip \[m\].
    pub tip_rms: f64,
    /// Peak |u| over all actuators \[V\] (0 without a controller).
    pub peak_voltage: f64,
    /// Time during which at least one actuator sat at ±u_max \[s\].
    pub saturation_time: f64,
    /// The controller FMU's `saturation_count` at the end (0 without one).
    pub saturation_count: f64,
    /// Peak |base_shear| \[N\].
    pub base_shear_peak: f64,
}

/// The peak and RMS of a run's tip deflection and its peak actuator voltage:
/// the part of [`RunSummary`] the demo's robust comparison tabulates too.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipPeaks {
    /// Peak |w| of the tip \[m\].
    pub tip_peak: f64,
    /// RMS of w at the tip \[m\].
    pub tip_rms: f64,
    /// Peak |u| over all actuators \[V\] (0 without any).
    pub peak_voltage: f64,
}

impl TipPeaks {
    /// The peaks of the tip signal `tip` and of the actuator signals `u`
    /// (one vector per actuator).
    pub fn of(tip: &[f64], u: &[Vec<f64>]) -> TipPeaks {
        let (tip_peak, tip_rms) = peak_rms(tip);
        let peak_voltage = u.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        TipPeaks {
            tip_peak,
            tip_rms,
            peak_voltage,
        }
    }
}

impl RunSummary {
    /// Summarizes `r` (recorded with communication step `h`); `u_max` is the
    /// controller's voltage limit (ignored without a controller).
    pub fn of(r: &CosimResult, h: f64, u_max: f64) -> RunSummary {
        let n_nodes = r.columns.iter().filter(|c| c.starts_with("w[")).count();
        let tip = r.column(&format!("w[{n_nodes}]")).unwrap_or_default();
        let u: Vec<Vec<f64>> = r
            .columns
            .iter()
            .filter(|c| c.starts_with("controller.u[") || (c.starts_with("u[")))
            .filter_map(|c| r.column(c))
            .collect();
        let TipPeaks {
            tip_peak,
            tip_rms,
            peak_voltage,
        } = TipPeaks::of(&tip, &u);
        let limit = u_max * (1.0 - SATURATION_RTOL);
        let saturated = (0..r.rows)
            .filter(|&k| u.iter().any(|ui| ui[k].abs() >= limit))
            .count();
        let saturation_count = r
            .column("saturation_count")
            .and_then(|c| c.last().copied())
            .unwrap_or(0.0);
        let base_shear_peak = peak_rms(&r.column("base_shear").unwrap_or_default()).0;
        RunSummary {
            tip_peak,
            tip_rms,
            peak_voltage,
            saturation_time: saturated as f64 * h,
            saturation_count,
            base_shear_peak,
        }
    }
}

/// Peak |x| and RMS of a signal.
pub fn peak_rms(x: &[f64]) -> (f64, f64) {
    if x.is_empty() {
        return (0.0, 0.0);
    }
    let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let rms = (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    (peak, rms)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_and_rms_of_a_sine() {
        let x: Vec<f64> = (0..1000)
            .map(|k| 2.0 * (std::f64::consts::TAU * k as f64 / 1000.0).sin())
            .collect();
        let (p, r) = peak_rms(&x);
        assert!((p - 2.0).abs() < 1e-12);
        // RMS of A sin over whole periods is A / sqrt(2) exactly (discrete orthogonality).
        assert!((r - 2.0 / 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn summary_of_a_small_record() {
        // w[2] is the tip; u[1] hits the 10 V limit in rows 1 and 2.
        let columns = [
            "time",
            "p_wind",
            "w[1]",
            "w[2]",
            "base_shear",
            "u[1]",
            "saturation_count",
        ];
        let data = vec![
            0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, //
            0.1, 0.0, 0.1, 3.0, -2.0, 10.0, 1.0, //
            0.2, 0.0, 0.1, -4.0, 0.5, -10.0, 2.0, //
            0.3, 0.0, 0.1, 0.0, 0.0, 5.0, 2.0,
        ];
        let r = CosimResult {
            columns: columns.iter().map(|s| s.to_string()).collect(),
            data,
            rows: 4,
            loop_seconds: 0.0,
        };
        let s = RunSummary::of(&r, 0.1, 10.0);
        assert_eq!(s.tip_peak, 4.0);
        assert_eq!(s.tip_rms, (25.0f64 / 4.0).sqrt());
        assert_eq!(s.peak_voltage, 10.0);
        assert!((s.saturation_time - 0.2).abs() < 1e-15);
        assert_eq!(s.saturation_count, 2.0);
        assert_eq!(s.base_shear_peak, 2.0);
    }
}
