//! A controller on its beam, open loop against closed loop, in the frequency domain:
//! the natural frequency and damping ratio of each mode in the control band, and the
//! frequency bands where the closed loop amplifies the tip's response to the wind.
//!
//! # The loop
//! The beam in the design's modal realization ([`ControlConfig::beam_realization`],
//! the one the synthesis used, states `ξ = [Ω η; η̇]`) with inputs the wind pressure
//! `p` \[Pa\], one modal force `f_i` per mode and the actuator voltages `u`, and outputs
//! the tip deflection `w_n` \[m\], one modal coordinate `η_i` per mode and the measured
//! deflections `y` (`control.measured`). The closed loop is `u = K y` (the lower LFT,
//! the design's sign convention) with the continuous-time controller; the controller
//! FMU's sampling at the communication step and its saturation are not part of it.
//!
//! # Modes
//! Each mode `i` is looked at through its modal receptance `η_i / f_i`, the mode's
//! response to its own modal force. Its partial fractions ([`lti::residues`]) say which
//! poles carry it: a pole `λ` with residue `R` contributes a peak `|R| / |Re λ|` at
//! `ω = Im λ`. A pole is reported as its frequency `f = |λ| / 2π` and damping ratio
//! `ζ = −Re λ / |λ|`.
//! * Open loop (classical damping: Rayleigh or modal) the receptance is
//!   `1 / (s² + 2ζᵢωᵢ s + ωᵢ²)`: its pole is the mode's, `f` the undamped natural
//!   frequency and `ζ` the modal damping ratio. A mode whose open-loop poles are real
//!   (`ζ ≥ 1`) does not oscillate and is not listed.
//! * Closed loop every pole of the loop may appear; the closed-loop mode is the
//!   oscillatory pole (`Im λ > 0`) with the largest peak, or none when every
//!   oscillatory pole's peak is below [`MIN_OSCILLATORY_SHARE`] of the largest peak
//!   (real poles included).
//!
//! The control band is the design's frequency band, `control.freq_min_hz` to
//! `control.freq_max_hz` (the band of the weights and of the σ̄ plots); its modes are
//! those whose open-loop frequency lies in it.
//!
//! # Amplification
//! `r(f) = |G_cl(j2πf)| / |G_ol(j2πf)|`, the ratio of the closed-loop to the open-loop
//! tip response to the wind pressure. An amplification band is a maximal interval of
//! `r > 1`: found on the design's frequency grid (`control.freq_grid_hz()`), its edges
//! refined by bisection to [`EDGE_RTOL`] in frequency, its peak by golden-section
//! search. Bands whose peak is within [`MIN_EXCESS`] of 1 are not listed: where the
//! controller does not act the ratio is 1 up to round-off.
//!
//! Everything here is eigenvalues and frequency responses of a few dozen states: it
//! takes milliseconds for the default beam.

use crate::design::{ControlConfig, DesignError, Disturbance, Stations};
use lti::freqresp::FreqEvaluator;
use lti::residues::{residues, ResidueError, ResidueOptions, Residues};
use lti::statespace::{StateSpace, StateSpaceError};
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Serialize;
use std::f64::consts::PI;

/// A band is listed when its peak ratio exceeds 1 by more than this (0.1 %): far above
/// the round-off of the ratio (≈ 1e-10 on the default loop), far below any change of
/// the response an engineer would act on.
pub const MIN_EXCESS: f64 = 1e-3;

/// Relative accuracy of the band edges in frequency (bisection stops below it).
pub const EDGE_RTOL: f64 = 1e-9;

/// An oscillatory closed-loop pole whose peak in a mode's receptance is below this
/// share of the largest pole's does not stand for the mode: the mode is then
/// reported as not oscillating in closed loop.
pub const MIN_OSCILLATORY_SHARE: f64 = 1e-3;

/// One pole as an engineer reads it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pole {
    /// Frequency `|λ| / 2π` \[Hz\] (for a lightly damped mode, its natural frequency).
    pub frequency_hz: f64,
    /// Damping ratio `−Re λ / |λ|` [-].
    pub damping_ratio: f64,
}

impl Pole {
    fn of(l: Complex64) -> Pole {
        let r = l.norm();
        Pole {
            frequency_hz: r / (2.0 * PI),
            damping_ratio: if r > 0.0 { -l.re / r } else { 0.0 },
        }
    }
}

/// One mode of the control band, open and closed loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeChange {
    /// The beam's mode number (1 = fundamental), in ascending natural frequency.
    pub mode: usize,
    /// The open-loop pole (the beam's mode).
    pub open: Pole,
    /// The closed-loop pole carrying the mode (`None`: no oscillatory one does).
    pub closed: Option<Pole>,
    /// `r(f)` at the open-loop frequency: the closed-loop over the open-loop tip
    /// response to the wind there.
    pub tip_ratio_at_mode: f64,
}

/// A band where the closed loop amplifies the tip's response to the wind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AmplificationBand {
    /// Lower edge \[Hz\] (the grid's first frequency when `r > 1` there).
    pub low_hz: f64,
    /// Upper edge \[Hz\] (the grid's last frequency when `r > 1` there).
    pub high_hz: f64,
    /// Frequency of the largest ratio in the band \[Hz\].
    pub peak_hz: f64,
    /// The largest ratio `r` in the band.
    pub peak_ratio: f64,
    /// `r > 1` already at the grid's first frequency: the band may extend below.
    pub open_below: bool,
    /// `r > 1` still at the grid's last frequency: the band may extend above.
    pub open_above: bool,
}

/// `r(f)` of one loop, ready to be evaluated at any frequency (the two frequency
/// responses prepared once, [`FreqEvaluator`]).
#[derive(Debug, Clone)]
pub struct TipRatio {
    open: FreqEvaluator,
    closed: FreqEvaluator,
}

impl TipRatio {
    /// `r(f) = |G_cl(j2πf)| / |G_ol(j2πf)|` at `f_hz` \[Hz\].
    pub fn at(&self, f_hz: f64) -> f64 {
        let w = 2.0 * PI * f_hz;
        self.closed.eval(w)[(0, 0)].norm() / self.open.eval(w)[(0, 0)].norm()
    }
}

/// The result of [`analyze`].
#[derive(Debug, Clone, Serialize)]
pub struct LoopAnalysis {
    /// The control band \[Hz\]: `control.freq_min_hz`, `control.freq_max_hz`.
    pub control_band_hz: [f64; 2],
    /// The modes in the control band, ascending.
    pub modes: Vec<ModeChange>,
    /// The amplification bands, ascending.
    pub amplification: Vec<AmplificationBand>,
    /// Frequency of the smallest ratio (the largest reduction) \[Hz\].
    pub min_ratio_hz: f64,
    /// The smallest ratio `r` on the band.
    pub min_ratio: f64,
    /// Points of the frequency grid the bands were searched on.
    pub grid_points: usize,
    /// Ratio of neighbouring grid frequencies minus 1 (the grid's relative spacing).
    pub grid_spacing: f64,
    /// `κ₂` of the closed loop's eigenvector matrix (the residues' conditioning).
    pub closed_loop_condition: f64,
    /// The grid frequencies \[Hz\] (for plotting; not serialized).
    #[serde(skip)]
    pub freq_hz: Vec<f64>,
    /// `r(f)` on the grid (for plotting; not serialized).
    #[serde(skip)]
    pub tip_ratio: Vec<f64>,
    /// `r(f)` at any frequency (for plotting a band in detail; not serialized).
    #[serde(skip)]
    pub ratio: TipRatio,
}

/// Why [`analyze`] failed.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The beam realization could not be built (names the `[control]` key).
    #[error(transparent)]
    Design(#[from] DesignError),
    /// The controller does not fit the beam's measured and actuator channels.
    #[error(
        "loop analysis: the controller has {found_inputs} inputs and {found_outputs} outputs, \
         the beam {measured} measured deflections and {actuators} actuators"
    )]
    Controller {
        /// Controller inputs.
        found_inputs: usize,
        /// Controller outputs.
        found_outputs: usize,
        /// Measured deflections of the beam (`control.measured`).
        measured: usize,
        /// Actuators of the beam.
        actuators: usize,
    },
    /// Closing the loop failed.
    #[error("loop analysis: {0}")]
    Loop(#[from] StateSpaceError),
    /// The closed loop is not stable: no frequency response to compare.
    #[error("loop analysis: the closed loop is unstable (a pole has real part {max_real:e})")]
    Unstable {
        /// The largest real part of the closed-loop poles.
        max_real: f64,
    },
    /// The partial fractions of a loop could not be formed.
    #[error("loop analysis, {which} loop: {source}")]
    Residues {
        /// `open` or `closed`.
        which: &'static str,
        /// The kernel's error.
        source: ResidueError,
    },
}

/// The beam of [`analyze`] with inputs `[p, f₁ … f_nm, u]` and outputs
/// `[w_tip, η₁ … η_nm, y]` (see the module doc).
struct LoopPlant {
    plant: StateSpace,
    /// Modes `nm` of the realization.
    modes: usize,
    /// Actuators (the inputs `u`).
    actuators: usize,
    /// Measured deflections (the outputs `y`).
    measured: usize,
}

/// The [`LoopPlant`] of `beam` in the design's realization of `control`; an error when
/// the controller `k` does not fit its measured and actuator channels.
fn loop_plant(
    beam: &fmu_plant::Beam,
    control: &ControlConfig,
    k: &StateSpace,
) -> Result<LoopPlant, AnalysisError> {
    let tip = beam.n_nodes();
    let m = ControlConfig {
        disturbance: Disturbance::Wind,
        regulated: Stations::Nodes(vec![tip]),
        ..control.clone()
    }
    .beam_realization_full(beam)?;
    let (na, ny) = (m.b.ncols(), m.c.nrows());
    if k.ninputs() != ny || k.noutputs() != na {
        return Err(AnalysisError::Controller {
            found_inputs: k.ninputs(),
            found_outputs: k.noutputs(),
            measured: ny,
            actuators: na,
        });
    }
    let nm = m.a.nrows() / 2;
    // Modal force i enters η̈ᵢ (state nm + i); ξᵢ = ωᵢ ηᵢ is mode i's displacement up to
    // a constant factor, which no pole's share within channel i depends on.
    let mut b = DMatrix::zeros(2 * nm, 1 + nm + na);
    b.column_mut(0).copy_from(&m.g.column(0));
    let mut c = DMatrix::zeros(1 + nm + ny, 2 * nm);
    c.row_mut(0).copy_from(&m.j.row(0));
    for i in 0..nm {
        b[(nm + i, 1 + i)] = 1.0;
        c[(1 + i, i)] = 1.0;
    }
    b.columns_mut(1 + nm, na).copy_from(&m.b);
    c.rows_mut(1 + nm, ny).copy_from(&m.c);
    let d = DMatrix::zeros(1 + nm + ny, 1 + nm + na);
    Ok(LoopPlant {
        plant: StateSpace::new(m.a.clone(), b, c, d)?,
        modes: nm,
        actuators: na,
        measured: ny,
    })
}

/// The loop closed with `k` (inputs `[p, f]`, outputs `[w_tip, η]`); an error when it
/// is not stable.
fn stable_closed_loop(l: &LoopPlant, k: &StateSpace) -> Result<StateSpace, AnalysisError> {
    let closed = l.plant.lft(k, l.actuators, l.measured)?;
    let max_real = closed.max_real_pole();
    if max_real.is_nan() || max_real >= 0.0 {
        return Err(AnalysisError::Unstable { max_real });
    }
    Ok(closed)
}

/// The partial fractions of the loop `sys`, named `which` (`open`, `closed`) in errors.
fn loop_residues(sys: &StateSpace, which: &'static str) -> Result<Residues, AnalysisError> {
    residues(sys, &ResidueOptions::default())
        .map_err(|source| AnalysisError::Residues { which, source })
}

/// The modes among the `nm` of the loop whose open-loop pole oscillates at a frequency
/// in `band` \[Hz\], with their closed-loop pole and the ratio `r` there.
fn band_modes(
    open: &Residues,
    closed: &Residues,
    nm: usize,
    band: [f64; 2],
    ratio: &TipRatio,
) -> Vec<ModeChange> {
    let mut modes = Vec::new();
    for i in 0..nm {
        // Without an oscillatory pole (ζ ≥ 1) the mode is not listed.
        let Some(l_open) = dominant(open, i) else {
            continue;
        };
        let open = Pole::of(l_open);
        if open.frequency_hz < band[0] || open.frequency_hz > band[1] {
            continue;
        }
        let closed = dominant(closed, i).map(Pole::of);
        modes.push(ModeChange {
            mode: i + 1,
            open,
            closed,
            tip_ratio_at_mode: ratio.at(open.frequency_hz),
        });
    }
    modes
}

/// The frequency \[Hz\] and value of the smallest ratio: the grid's smallest `tip_ratio`
/// on `freq_hz`, refined by golden-section search between its neighbours where that
/// finds a smaller one; NaN on an empty grid.
fn smallest_ratio(freq_hz: &[f64], tip_ratio: &[f64], ratio: &TipRatio) -> (f64, f64) {
    let (kmin, _) = tip_ratio
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .unwrap_or((0, &f64::NAN));
    if freq_hz.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let lo = freq_hz[kmin.saturating_sub(1)];
    let hi = freq_hz[(kmin + 1).min(freq_hz.len() - 1)];
    let f = golden(lo, hi, |f| ratio.at(f));
    let r = ratio.at(f);
    if r < tip_ratio[kmin] {
        (f, r)
    } else {
        (freq_hz[kmin], tip_ratio[kmin])
    }
}

/// Analyzes the controller `k` (`u = K y`, inputs the deflections `control.measured`,
/// outputs the actuator voltages) on `beam` (see the module doc).
pub fn analyze(
    beam: &fmu_plant::Beam,
    control: &ControlConfig,
    k: &StateSpace,
) -> Result<LoopAnalysis, AnalysisError> {
    let l = loop_plant(beam, control, k)?;
    let nm = l.modes;
    let open = l.plant.subsystem(0..1 + nm, 0..1 + nm);
    let closed = stable_closed_loop(&l, k)?;
    let open_r = loop_residues(&open, "open")?;
    let closed_r = loop_residues(&closed, "closed")?;

    let tip = TipRatio {
        open: FreqEvaluator::new(&open.subsystem(0..1, 0..1)),
        closed: FreqEvaluator::new(&closed.subsystem(0..1, 0..1)),
    };
    let band = [control.freq_min_hz, control.freq_max_hz];
    let modes = band_modes(&open_r, &closed_r, nm, band, &tip);

    let freq_hz = control.freq_grid_hz();
    let tip_ratio: Vec<f64> = freq_hz.iter().map(|&f| tip.at(f)).collect();
    let amplification = bands(&freq_hz, &tip_ratio, &|f| tip.at(f));
    let (min_ratio_hz, min_ratio) = smallest_ratio(&freq_hz, &tip_ratio, &tip);
    let grid_spacing = if freq_hz.len() > 1 {
        freq_hz[1] / freq_hz[0] - 1.0
    } else {
        0.0
    };
    Ok(LoopAnalysis {
        control_band_hz: band,
        modes,
        amplification,
        min_ratio_hz,
        min_ratio,
        grid_points: freq_hz.len(),
        grid_spacing,
        closed_loop_condition: closed_r.condition,
        freq_hz,
        tip_ratio,
        ratio: tip,
    })
}

/// The oscillatory pole (`Im λ > 0`) carrying the largest peak `|R| / |Re λ|` of channel
/// (1 + i, 1 + i); `None` when that peak is below [`MIN_OSCILLATORY_SHARE`] of the largest
/// of all poles, real ones included (an overdamped mode, whose complex poles are other
/// modes' and carry round-off only).
fn dominant(r: &Residues, i: usize) -> Option<Complex64> {
    let peak =
        |j: usize| r.entry(j, 1 + i, 1 + i).norm() / r.poles[j].re.abs().max(f64::MIN_POSITIVE);
    let best = |oscillatory: bool| {
        (0..r.poles.len())
            .filter(|&j| !oscillatory || r.poles[j].im > 0.0)
            .map(|j| (r.poles[j], peak(j)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    };
    let all = best(false)?.1;
    best(true)
        .filter(|o| o.1 >= MIN_OSCILLATORY_SHARE * all)
        .map(|o| o.0)
}

/// The amplification bands of `r` sampled as `ratio` on `f` (see the module doc).
/// Public so that the tests check the bands' edges and peaks on a ratio of their own.
pub fn bands(f: &[f64], r: &[f64], ratio: &dyn Fn(f64) -> f64) -> Vec<AmplificationBand> {
    let n = f.len();
    let mut out = Vec::new();
    let mut k = 0;
    while k < n {
        if r[k].is_nan() || r[k] <= 1.0 {
            k += 1;
            continue;
        }
        let start = k;
        while k < n && r[k] > 1.0 {
            k += 1;
        }
        let end = k - 1;
        let low_hz = if start == 0 {
            f[0]
        } else {
            crossing(f[start - 1], f[start], ratio)
        };
        let high_hz = if end == n - 1 {
            f[n - 1]
        } else {
            crossing(f[end + 1], f[end], ratio)
        };
        let kp = (start..=end)
            .max_by(|&a, &b| r[a].total_cmp(&r[b]))
            .unwrap_or(start);
        let fp = golden(
            f[kp.saturating_sub(1)].max(low_hz),
            f[(kp + 1).min(n - 1)].min(high_hz),
            |x| -ratio(x),
        );
        let rp = ratio(fp);
        let (peak_hz, peak_ratio) = if rp > r[kp] { (fp, rp) } else { (f[kp], r[kp]) };
        if peak_ratio > 1.0 + MIN_EXCESS {
            out.push(AmplificationBand {
                low_hz,
                high_hz,
                peak_hz,
                peak_ratio,
                open_below: start == 0,
                open_above: end == n - 1,
            });
        }
    }
    out
}

/// The frequency between `outside` (`r ≤ 1`) and `inside` (`r > 1`) where `r` crosses
/// 1, by bisection in log frequency to [`EDGE_RTOL`]; the point returned is the last
/// inside one.
fn crossing(mut outside: f64, mut inside: f64, ratio: &dyn Fn(f64) -> f64) -> f64 {
    while (inside / outside - 1.0).abs() > EDGE_RTOL {
        let mid = (outside * inside).sqrt();
        if ratio(mid) > 1.0 {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    inside
}

/// The minimizer of `g` on `[lo, hi]` by golden-section search in log frequency
/// (`g` unimodal there), to [`EDGE_RTOL`].
fn golden(lo: f64, hi: f64, g: impl Fn(f64) -> f64) -> f64 {
    let phi = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (lo.ln(), hi.ln());
    let mut x1 = b - phi * (b - a);
    let mut x2 = a + phi * (b - a);
    let (mut g1, mut g2) = (g(x1.exp()), g(x2.exp()));
    while (b - a).abs() > EDGE_RTOL {
        if g1 < g2 {
            b = x2;
            x2 = x1;
            g2 = g1;
            x1 = b - phi * (b - a);
            g1 = g(x1.exp());
        } else {
            a = x1;
            x1 = x2;
            g1 = g2;
            x2 = a + phi * (b - a);
            g2 = g(x2.exp());
        }
    }
    ((a + b) / 2.0).exp()
}
