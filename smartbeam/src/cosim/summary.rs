//! The scalar results of one co-simulation run, as the demo reports them and a sweep
//! tabulates them: peak and RMS tip deflection, peak actuator voltage, the time at
//! the voltage limit, the controller's saturation count, and the peak and RMS of the
//! support reactions.
//!
//! The reactions are the plant FMU's outputs `base_shear` and `base_moment`, both
//! computed by the plant from the clamped rows of the FE equations
//! (`fmu_plant::beam`): the load the beam puts into its support, at the clamped end
//! x = 0 on the beam axis, the force positive in +w and the moment positive in the +ψ
//! sense. A static load along +w gives positive values: a tip force P gives (P, P L), a
//! uniform pressure p on the width b gives (p b L, p b L²/2). Peaks are of |·|, RMS
//! over every recorded row, as for the tip.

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
    /// RMS of base_shear \[N\].
    pub base_shear_rms: f64,
    /// Peak |base_moment| \[N·m\].
    pub base_moment_peak: f64,
    /// RMS of base_moment \[N·m\].
    pub base_moment_rms: f64,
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
        let nc = r.columns.len().max(1);
        let mut acc = SummaryAccumulator::new(&r.columns, h, u_max);
        for row in r.data.chunks(nc).take(r.rows) {
            acc.push(row);
        }
        acc.finish()
    }
}

/// [`RunSummary`] computed row by row, as a record streams past (the CLI's `cosim`
/// writes its CSV without keeping the record); gives exactly [`RunSummary::of`].
#[derive(Debug, Clone)]
pub struct SummaryAccumulator {
    tip: Option<usize>,
    u: Vec<usize>,
    count: Option<usize>,
    shear: Option<usize>,
    moment: Option<usize>,
    h: f64,
    limit: f64,
    rows: usize,
    tip_peak: f64,
    tip_sq: f64,
    peak_voltage: f64,
    saturated: usize,
    saturation_count: f64,
    shear_peak_sq: (f64, f64),
    moment_peak_sq: (f64, f64),
}

impl SummaryAccumulator {
    /// An accumulator for rows of `columns`, recorded with step `h`, against the
    /// voltage limit `u_max`.
    pub fn new(columns: &[String], h: f64, u_max: f64) -> SummaryAccumulator {
        let find = |name: &str| columns.iter().position(|c| c == name);
        let n_nodes = columns.iter().filter(|c| c.starts_with("w[")).count();
        SummaryAccumulator {
            tip: find(&format!("w[{n_nodes}]")),
            u: (0..columns.len())
                .filter(|&j| {
                    columns[j].starts_with("controller.u[") || columns[j].starts_with("u[")
                })
                .collect(),
            count: find("saturation_count"),
            shear: find("base_shear"),
            moment: find("base_moment"),
            h,
            limit: u_max * (1.0 - SATURATION_RTOL),
            rows: 0,
            tip_peak: 0.0,
            tip_sq: 0.0,
            peak_voltage: 0.0,
            saturated: 0,
            saturation_count: 0.0,
            shear_peak_sq: (0.0, 0.0),
            moment_peak_sq: (0.0, 0.0),
        }
    }

    /// Adds one row.
    pub fn push(&mut self, row: &[f64]) {
        self.rows += 1;
        if let Some(j) = self.tip {
            self.tip_peak = self.tip_peak.max(row[j].abs());
            self.tip_sq += row[j] * row[j];
        }
        let mut saturated = false;
        for &j in &self.u {
            self.peak_voltage = self.peak_voltage.max(row[j].abs());
            saturated |= row[j].abs() >= self.limit;
        }
        self.saturated += usize::from(saturated);
        if let Some(j) = self.count {
            self.saturation_count = row[j];
        }
        for (col, acc) in [
            (self.shear, &mut self.shear_peak_sq),
            (self.moment, &mut self.moment_peak_sq),
        ] {
            if let Some(j) = col {
                acc.0 = acc.0.max(row[j].abs());
                acc.1 += row[j] * row[j];
            }
        }
    }

    /// The summary of the rows pushed.
    pub fn finish(&self) -> RunSummary {
        let rms = |col: Option<usize>, sq: f64| match (col, self.rows) {
            (Some(_), n) if n > 0 => (sq / n as f64).sqrt(),
            _ => 0.0,
        };
        RunSummary {
            tip_peak: self.tip_peak,
            tip_rms: rms(self.tip, self.tip_sq),
            peak_voltage: self.peak_voltage,
            saturation_time: self.saturated as f64 * self.h,
            saturation_count: self.saturation_count,
            base_shear_peak: self.shear_peak_sq.0,
            base_shear_rms: rms(self.shear, self.shear_peak_sq.1),
            base_moment_peak: self.moment_peak_sq.0,
            base_moment_rms: rms(self.moment, self.moment_peak_sq.1),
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
