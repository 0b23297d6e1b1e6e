//! μ-analysis of a controller on the uncertain beam: robust stability (RS),
//! robust performance (RP), and a sampled check with perturbed beam models.
//!
//! `N = F_l(P_Δ, K)` maps `[w_Δ; w] → [z_Δ; z]`. RS: `μ_Δ(N_ΔΔ(jω)) < 1` for
//! all ω ⇔ stable for every modelled perturbation (main loop theorem; N
//! stable). RP: `μ_{diag(Δ, Δ_p)}(N(jω)) < 1` ⇔ RS and `‖N_zw‖∞ < 1` for all
//! perturbations. Margins are `1/peak μ`: the factor by which the modelled
//! uncertainty could grow before the property is lost (upper bound → certain
//! margin, lower bound → margin it cannot exceed).

use lti::mu::{mu_sweep_responses, MuOptions, MuSweep, SweepControl};
use lti::statespace::StateSpace;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::lft::{perturbed_beam_config, UncertainPlant};
use super::RobustError;
use crate::design::GeneralizedPlant;

/// μ summary of one property (RS or RP) over the grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MuSummary {
    /// Peak of the upper bound.
    pub peak_upper: f64,
    /// Peak of the lower bound.
    pub peak_lower: f64,
    /// Frequency \[Hz\] of the upper-bound peak.
    pub peak_frequency_hz: f64,
    /// Guaranteed margin 1/peak_upper (> 1: the property holds).
    pub margin_lower: f64,
    /// Margin it cannot exceed, 1/peak_lower (∞ when no destabilizing Δ was found).
    pub margin_upper: f64,
}

/// A destabilizing parameter perturbation found by a search along the
/// vertices of the parameter box: at `alpha` times the vertex `deltas` the
/// closed loop has a pole on the imaginary axis at `frequency_hz`, so
/// `μ_RS(N_ΔΔ(jω)) ≥ 1/alpha` there (the singular `I − N_ΔΔ Δ` is checked:
/// `residual`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Destabilizer {
    /// The vertex direction δ (±1 per parameter block).
    pub deltas: Vec<f64>,
    /// Smallest scale found at which the loop loses stability.
    pub alpha: f64,
    /// Frequency \[Hz\] of the imaginary-axis pole at `alpha`.
    pub frequency_hz: f64,
    /// The certified lower bound `1/alpha` of the RS μ peak.
    pub mu_lower: f64,
    /// `σ_min(I − N_ΔΔ(jω) Δ)` at that point (≈ 0 certifies the singularity).
    pub residual: f64,
    /// The perturbation `Δ = α Δ(δ)` (nwd × nzd).
    #[serde(skip)]
    pub delta: lti::mu::CMatrix,
}

/// Where one analysis' time went (wall seconds).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct AnalysisSeconds {
    /// [`destabilizing_vertex`].
    pub vertex_search: f64,
    /// The RP μ sweep (with the frequency responses).
    pub rp_sweep: f64,
    /// The RS μ sweep.
    pub rs_sweep: f64,
}

/// Robustness report of one controller.
#[derive(Debug, Clone, Serialize)]
pub struct RobustReport {
    /// Controller order.
    pub controller_order: usize,
    /// Nominal closed loop stable.
    pub nominally_stable: bool,
    /// Nominal performance ‖N_zw‖∞ (the weighted closed loop, γ-like).
    pub nominal_performance: f64,
    /// Robust stability.
    pub rs: MuSummary,
    /// Robust performance.
    pub rp: MuSummary,
    /// The destabilizing vertex perturbation behind the RS lower bound, if
    /// one exists within the admissible scale (every parameter stays positive).
    pub destabilizer: Option<Destabilizer>,
    /// Wall seconds of the analysis' parts: the destabilizing-vertex search,
    /// the RP sweep and the RS sweep.
    pub seconds: AnalysisSeconds,
    /// Grid \[Hz\].
    #[serde(skip)]
    pub freq_hz: Vec<f64>,
    /// RS sweep.
    #[serde(skip)]
    pub rs_sweep: Option<MuSweep>,
    /// RP sweep.
    #[serde(skip)]
    pub rp_sweep: Option<MuSweep>,
}

impl RobustReport {
    /// `mu.csv`: freq_hz, lower, upper (RP), rs_lower, rs_upper.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("freq_hz,lower,upper,rs_lower,rs_upper\n");
        if let (Some(rp), Some(rs)) = (&self.rp_sweep, &self.rs_sweep) {
            for (i, f) in self.freq_hz.iter().enumerate() {
                s += &format!(
                    "{f:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
                    rp.lower[i], rp.upper[i], rs.lower[i], rs.upper[i]
                );
            }
        }
        s
    }
}

fn summary(sw: &MuSweep, freq_hz: &[f64]) -> MuSummary {
    let pu = sw.peak_upper();
    let pl = sw.peak_lower();
    MuSummary {
        peak_upper: pu,
        peak_lower: pl,
        peak_frequency_hz: freq_hz[sw.peak_index],
        margin_lower: if pu > 0.0 { 1.0 / pu } else { f64::INFINITY },
        margin_upper: if pl > 0.0 { 1.0 / pl } else { f64::INFINITY },
    }
}

/// `N = F_l(P_Δ, K)`.
pub fn closed_loop(up: &UncertainPlant, k: &StateSpace) -> Result<StateSpace, RobustError> {
    Ok(up.lft.closed_loop(k)?)
}

/// The μ grid: `n` log-spaced points, the nominal natural frequencies with
/// points at ±2, ±5, ±10 % around each, and `per_mode` log-spaced points over
/// `[f·spread.0, f·spread.1]` for each mode f: the band the mode can move to
/// under the parameter uncertainty, where real-parameter μ peaks sharply.
pub fn grid_hz(
    lo: f64,
    hi: f64,
    n: usize,
    modes_hz: &[f64],
    spread: (f64, f64),
    per_mode: usize,
) -> Vec<f64> {
    let mut g = lti::freqresp::log_grid(lo, hi, n);
    for &f in modes_hz {
        for k in [-0.10, -0.05, -0.02, 0.0, 0.02, 0.05, 0.10] {
            g.push(f * (1.0 + k));
        }
        if per_mode >= 2 {
            g.extend(lti::freqresp::log_grid(
                f * spread.0,
                f * spread.1,
                per_mode,
            ));
        }
    }
    g.retain(|&x| x >= lo && x <= hi);
    g.sort_by(|a, b| a.total_cmp(b));
    g.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    g
}

/// Options of the analysis μ computations: the defaults with a lighter
/// lower-bound search (the sweep also re-tries each frequency's neighbour's
/// perturbation, and the destabilizing-vertex search supplies the real
/// parameters' lower bound).
pub fn analysis_mu_options() -> MuOptions {
    MuOptions {
        power_iters: 30,
        power_starts: 2,
        phase_points: 12,
        two_pass: false,
        ..Default::default()
    }
}

/// Grid points of the two sweeps of [`analyze`] times the progress ticks
/// per point: the length of a progress bar fed by its [`SweepControl`].
pub fn analysis_ticks(grid_points: usize) -> u64 {
    2 * (grid_points as u64 + 1) * lti::mu::TICKS_PER_POINT
}

/// Searches the vertices of the parameter box for the smallest scale α at
/// which `F_l(F_u(P_Δ, α Δ(δ)), K)` is unstable (bisection between the stable
/// α = 0 and an unstable α ≤ α_max, where α_max keeps every parameter
/// `p₀(1 + α δ r)` positive with margin). Real-parameter μ at a fixed
/// frequency is discontinuous, so a power iteration rarely finds this; the
/// state-space search gives the RS lower bound its frequency and Δ.
pub fn destabilizing_vertex(
    up: &UncertainPlant,
    k: &StateSpace,
) -> Result<Option<Destabilizer>, RobustError> {
    let np = up.blocks.iter().filter(|b| b.parameter.is_some()).count();
    if np == 0 || np > 10 {
        return Ok(None);
    }
    let rmax = up
        .blocks
        .iter()
        .filter(|b| b.parameter.is_some())
        .map(|b| b.relative)
        .fold(0.0, f64::max);
    let alpha_max = 0.9 / rmax;
    let closed = |deltas: &[f64], a: f64| -> Result<StateSpace, RobustError> {
        let sc: Vec<f64> = deltas.iter().map(|d| d * a).collect();
        let p = super::lft::close_uncertainty(up, &super::lft::parameter_delta(up, &sc))?;
        Ok(p.lft(k, up.lft.nu, up.lft.ny)?)
    };
    let mut best: Option<(f64, Vec<f64>)> = None;
    for v in 0..(1usize << np) {
        let deltas: Vec<f64> = (0..np)
            .map(|i| if (v >> i) & 1 == 1 { 1.0 } else { -1.0 })
            .collect();
        let hi0 = best.as_ref().map_or(alpha_max, |(a, _)| *a);
        if closed(&deltas, hi0)?.max_real_pole() < 0.0 {
            continue;
        }
        let (mut lo, mut hi) = (0.0, hi0);
        // 40 halvings: α to 1e-12 relative, the pole within ~1e-9 of the axis
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if closed(&deltas, mid)?.max_real_pole() < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        best = Some((hi, deltas));
    }
    let Some((alpha, deltas)) = best else {
        return Ok(None);
    };
    let cl = closed(&deltas, alpha)?;
    let pole = cl
        .poles()
        .into_iter()
        .max_by(|a, b| a.re.total_cmp(&b.re))
        .expect("closed loop has states");
    let omega = pole.im.abs();
    let n = closed_loop(up, k)?;
    let m = lti::mu::freq_response(
        &n.subsystem(
            0..up.lft.uncertainty_outputs(),
            0..up.lft.uncertainty_inputs(),
        ),
        omega,
    )?;
    let sc: Vec<f64> = deltas.iter().map(|d| d * alpha).collect();
    let delta = super::lft::parameter_delta(up, &sc).map(|v| num_complex::Complex64::new(v, 0.0));
    let i = lti::mu::CMatrix::identity(m.nrows(), m.nrows());
    let residual = lti::mu::sigma_min(&(i - &m * &delta));
    Ok(Some(Destabilizer {
        deltas,
        alpha,
        frequency_hz: omega / (2.0 * std::f64::consts::PI),
        mu_lower: 1.0 / alpha,
        residual,
        delta,
    }))
}

/// μ-analysis (RS and RP) of controller `k` on `up` over `freq_hz` (plus the
/// frequency of the destabilizing vertex perturbation, if any). The RS and RP
/// lower bounds include that perturbation's `1/α` (it is in both
/// structures, with the performance block zero).
pub fn analyze(
    up: &UncertainPlant,
    k: &StateSpace,
    freq_hz: &[f64],
    opts: &MuOptions,
    ctl: &SweepControl<'_>,
) -> Result<RobustReport, RobustError> {
    let n = closed_loop(up, k)?;
    let max_re = n.max_real_pole();
    if max_re >= 0.0 {
        return Err(RobustError::NominallyUnstable { max_re });
    }
    let t = std::time::Instant::now();
    let destabilizer = destabilizing_vertex(up, k)?;
    let vertex_search = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let mut freq_hz = freq_hz.to_vec();
    if let Some(d) = &destabilizer {
        freq_hz.push(d.frequency_hz);
        freq_hz.sort_by(|a, b| a.total_cmp(b));
    }
    let freq_hz = &freq_hz[..];
    let omega: Vec<f64> = freq_hz
        .iter()
        .map(|f| 2.0 * std::f64::consts::PI * f)
        .collect();
    let (nzd, nwd) = (up.lft.uncertainty_outputs(), up.lft.uncertainty_inputs());
    let nperf = n.subsystem(nzd..nzd + up.lft.nz, nwd..nwd + up.lft.nw);
    let nominal_performance = lti::hinfnorm::hinfnorm(&nperf)
        .map(|h| h.value)
        .unwrap_or(f64::NAN);
    // N(jω) once per frequency; RS reads its uncertainty block.
    let rp_resp = lti::mu::freq_responses(&n, &omega)?;
    let rs_resp: Vec<lti::mu::CMatrix> = rp_resp
        .iter()
        .map(|m| m.view((0, 0), (nzd, nwd)).into_owned())
        .collect();
    let mut rp_sweep = mu_sweep_responses(&rp_resp, &omega, &up.lft.rp_structure()?, opts, ctl)?;
    let rp_s = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let mut rs_sweep = mu_sweep_responses(&rs_resp, &omega, &up.lft.rs_structure()?, opts, ctl)?;
    let seconds = AnalysisSeconds {
        vertex_search,
        rp_sweep: rp_s,
        rs_sweep: t.elapsed().as_secs_f64(),
    };
    // An RP certificate restricted to the uncertainty rows/columns is an RS
    // certificate (D, G block diagonal), so RS ≤ the RP upper bound pointwise;
    // and a destabilizing Δ (performance block 0) bounds both from below.
    for i in 0..omega.len() {
        rs_sweep.upper[i] = rs_sweep.upper[i].min(rp_sweep.upper[i]);
    }
    if let Some(d) = &destabilizer {
        let i = freq_hz
            .iter()
            .position(|&f| f == d.frequency_hz)
            .expect("frequency added above");
        for (sw, rows, cols) in [
            (&mut rs_sweep, nwd, nzd),
            (&mut rp_sweep, nwd + up.lft.nw, nzd + up.lft.nz),
        ] {
            sw.lower[i] = sw.lower[i].max(d.mu_lower);
            if d.mu_lower > sw.worst_lower {
                let mut delta = lti::mu::CMatrix::zeros(rows, cols);
                delta.view_mut((0, 0), (nwd, nzd)).copy_from(&d.delta);
                sw.worst_lower = d.mu_lower;
                sw.worst_omega = omega[i];
                sw.worst_delta = delta;
            }
        }
    }
    for sw in [&mut rs_sweep, &mut rp_sweep] {
        sw.peak_index = (0..sw.upper.len())
            .max_by(|&a, &b| sw.upper[a].total_cmp(&sw.upper[b]))
            .unwrap_or(0);
    }
    Ok(RobustReport {
        controller_order: k.nstates(),
        nominally_stable: true,
        nominal_performance,
        rs: summary(&rs_sweep, freq_hz),
        rp: summary(&rp_sweep, freq_hz),
        destabilizer,
        seconds,
        freq_hz: freq_hz.to_vec(),
        rs_sweep: Some(rs_sweep),
        rp_sweep: Some(rp_sweep),
    })
}

/// Result of the sampled stability check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampleCheck {
    /// Number of perturbed plants.
    pub samples: usize,
    /// States of each sampled generalized plant: every mode of the FE model
    /// (the full perturbed plant, not the reduced design model) and the weights.
    pub plant_states: usize,
    /// How many closed loops were unstable.
    pub unstable: usize,
    /// Largest closed-loop pole real part over all samples.
    pub max_real_pole: f64,
    /// The δ vector (per uncertainty block) of the least stable sample.
    pub worst_delta: Vec<f64>,
}

/// Closes `k` with `samples` perturbed beams built by the beam model itself
/// (the 2^p vertices of the parameter box first, then uniform random δ),
/// with the nominal weights. Each sampled plant keeps every mode of its FE
/// model ([`ControlConfig::beam_realization_full`](crate::design::ControlConfig::beam_realization_full)):
/// the check is on the full perturbed plant, whatever `design_modes` the
/// controller was designed with (a truncated mode can be the one that goes unstable).
pub fn sample_check(
    beam: &fmu_plant::BeamConfig,
    control: &crate::design::ControlConfig,
    up: &UncertainPlant,
    k: &StateSpace,
    samples: usize,
    seed: u64,
) -> Result<SampleCheck, RobustError> {
    let np = up.blocks.iter().filter(|b| b.parameter.is_some()).count();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = SampleCheck {
        samples: 0,
        plant_states: 0,
        unstable: 0,
        max_real_pole: f64::NEG_INFINITY,
        worst_delta: vec![],
    };
    let nominal_model = {
        let beam = fmu_plant::Beam::from_config(beam).map_err(|source| RobustError::Model {
            context: "nominal".into(),
            source,
        })?;
        control.beam_realization_full(&beam)?
    };
    let w = control.weights_for(&nominal_model)?;
    for s in 0..samples {
        let deltas: Vec<f64> = if np < 12 && s < (1usize << np) {
            (0..np)
                .map(|i| if (s >> i) & 1 == 1 { 1.0 } else { -1.0 })
                .collect()
        } else {
            (0..np).map(|_| rng.gen_range(-1.0..=1.0)).collect()
        };
        let bc = perturbed_beam_config(beam, up, &deltas);
        let beam = fmu_plant::Beam::from_config(&bc).map_err(|source| RobustError::Model {
            context: format!("sample {s}"),
            source,
        })?;
        let m = control.beam_realization_full(&beam)?;
        let p = GeneralizedPlant::build(&m, &w).packed();
        out.plant_states = p.nstates();
        let cl = p.lft(k, up.lft.nu, up.lft.ny)?;
        let re = cl.max_real_pole();
        out.samples += 1;
        if re >= 0.0 {
            out.unstable += 1;
        }
        if re > out.max_real_pole {
            out.max_real_pole = re;
            out.worst_delta = deltas;
        }
    }
    Ok(out)
}

/// Nominal weighted-performance H∞ norm of `F_l(P, K)` (P nominal, no Δ channels).
pub fn nominal_norm(up: &UncertainPlant, k: &StateSpace) -> Result<(bool, f64), RobustError> {
    Ok(up.lft.nominal_norm(k)?)
}
