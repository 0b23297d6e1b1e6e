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
    /// `σ_min(I − N_ΔΔ(jω) Δ)` at that point (≈ 0 certifies the singularity);
    /// with a design-mode `P_Δ`, where the vertex is bisected on the full
    /// perturbed plant itself, `|Re λ|/|λ|` of that loop's imaginary-axis pole.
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
/// parameters' lower bound), one pass, and warm stages of 10 and 60 L-BFGS
/// steps. Against a cold start at every grid point (the full cold schedule,
/// each point on its own) these warm stages leave the default beam's H∞ and
/// D-K loops' mixed upper bounds 1.6–1.8 % above it on average and at most
/// 10–13 % (RP); the peaks, which the cold starts near the peak certify,
/// are the cold ones or lower.
pub fn analysis_mu_options() -> MuOptions {
    MuOptions {
        power_iters: 30,
        power_starts: 2,
        phase_points: 12,
        two_pass: false,
        warm_iters: vec![10, 60],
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
        let alpha = first_unstable_scale(hi0, |a| closed(&deltas, a))?;
        best = Some((alpha, deltas));
    }
    let Some((alpha, deltas)) = best else {
        return Ok(None);
    };
    if let Some(tr) = &up.truncation {
        return full_plant_destabilizer(up, tr, k, deltas, alpha_max);
    }
    let pole = least_stable_pole(&closed(&deltas, alpha)?);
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

/// The scale in `(0, hi]` where the loop `closed(α)` (stable at 0, unstable
/// at `hi`) loses stability, from above: 40 halvings, α to 1e-12 relative,
/// the pole within ~1e-9 of the axis.
fn first_unstable_scale(
    hi: f64,
    closed: impl Fn(f64) -> Result<StateSpace, RobustError>,
) -> Result<f64, RobustError> {
    let (mut lo, mut hi) = (0.0, hi);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if closed(mid)?.max_real_pole() < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(hi)
}

/// The pole of `cl` with the largest real part.
fn least_stable_pole(cl: &StateSpace) -> num_complex::Complex64 {
    cl.poles()
        .into_iter()
        .max_by(|a, b| a.re.total_cmp(&b.re))
        .expect("closed loop has states")
}

/// The closed loop of `k` with the full perturbed beam at parameter values
/// `deltas` (per parameter block), built by the beam model itself on every
/// mode with the nominal weights.
fn full_perturbed_loop(
    beam: &fmu_plant::BeamConfig,
    control: &crate::design::ControlConfig,
    up: &UncertainPlant,
    k: &StateSpace,
    deltas: &[f64],
) -> Result<StateSpace, RobustError> {
    let bc = perturbed_beam_config(beam, up, deltas);
    let b = fmu_plant::Beam::from_config(&bc).map_err(|source| RobustError::Model {
        context: format!("perturbed {deltas:?}"),
        source,
    })?;
    let m = control.beam_realization_full(&b)?;
    let w = control.weights_for(&m)?;
    Ok(GeneralizedPlant::build(&m, &w)
        .packed()
        .lft(k, up.lft.nu, up.lft.ny)?)
}

/// The vertex direction the design-mode LFT found, bisected again on the full
/// perturbed plant: a destabilizer of the full plant, or `None` when the
/// full plant stays stable up to `alpha_max` along it. Its `residual` is
/// `|Re λ|/|λ|` of the full loop's imaginary-axis pole.
fn full_plant_destabilizer(
    up: &UncertainPlant,
    tr: &super::lft::Truncation,
    k: &StateSpace,
    deltas: Vec<f64>,
    alpha_max: f64,
) -> Result<Option<Destabilizer>, RobustError> {
    let closed = |a: f64| {
        let sc: Vec<f64> = deltas.iter().map(|d| d * a).collect();
        full_perturbed_loop(&tr.beam, &tr.control, up, k, &sc)
    };
    if closed(alpha_max)?.max_real_pole() < 0.0 {
        return Ok(None);
    }
    let hi = first_unstable_scale(alpha_max, closed)?;
    let pole = least_stable_pole(&closed(hi)?);
    let sc: Vec<f64> = deltas.iter().map(|d| d * hi).collect();
    let mut delta =
        lti::mu::CMatrix::zeros(tr.lft.uncertainty_inputs(), tr.lft.uncertainty_outputs());
    let params = super::lft::parameter_delta(up, &sc);
    delta
        .view_mut((0, 0), (params.nrows(), params.ncols()))
        .copy_from(&params.map(|v| num_complex::Complex64::new(v, 0.0)));
    Ok(Some(Destabilizer {
        deltas,
        alpha: hi,
        frequency_hz: pole.im.abs() / (2.0 * std::f64::consts::PI),
        mu_lower: 1.0 / hi,
        residual: pole.re.abs() / pole.norm(),
        delta,
    }))
}

/// The cover's scalings applied to `N(jω)` (its block's z rows and w
/// columns), or the config error naming the grid point it does not reach.
fn cover_responses(
    up: &UncertainPlant,
    tr: &super::lft::Truncation,
    responses: &mut [lti::mu::CMatrix],
    omega: &[f64],
) -> Result<(), RobustError> {
    use rayon::prelude::*;
    let (z0, w0) = (up.lft.uncertainty_outputs(), up.lft.uncertainty_inputs());
    let scalings: Vec<_> = omega.par_iter().map(|&w| tr.cover.scaling(w)).collect();
    for ((m, &w), sc) in responses.iter_mut().zip(omega).zip(scalings) {
        let Some(sc) = sc else {
            return Err(RobustError::Config {
                key: "freq_max_hz".into(),
                message: format!(
                    "the mu grid reaches {:.1} Hz, where the modes the design model leaves out \
                     (from {:.1} Hz nominally) can resonate under the uncertainty (as low as {:.1} Hz): \
                     keep freq_max_hz below that, raise [control] design_modes, or set model = \"full\"",
                    w / (2.0 * std::f64::consts::PI),
                    tr.cover.first_left_out_hz,
                    tr.cover.lowest_reach_hz
                ),
            });
        };
        for (i, &b) in sc.inputs.iter().enumerate() {
            m.row_mut(z0 + i).scale_mut(b);
        }
        for (j, &a) in sc.outputs.iter().enumerate() {
            m.column_mut(w0 + j).scale_mut(a);
        }
    }
    Ok(())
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
    let lft = up.truncation.as_ref().map_or(&up.lft, |t| &t.lft);
    let n = lft.closed_loop(k)?;
    let full_loop = match &up.truncation {
        Some(tr) => Some(tr.full_plant.lft(k, up.lft.nu, up.lft.ny)?),
        None => None,
    };
    let max_re = full_loop
        .iter()
        .map(|f| f.max_real_pole())
        .fold(n.max_real_pole(), f64::max);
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
    let (nzd, nwd) = (lft.uncertainty_outputs(), lft.uncertainty_inputs());
    let perf = |sys: &StateSpace, z0: usize, w0: usize| {
        sys.subsystem(z0..z0 + up.lft.nz, w0..w0 + up.lft.nw)
    };
    let nominal_perf = match &full_loop {
        Some(f) => perf(f, 0, 0),
        None => perf(&n, nzd, nwd),
    };
    let nominal_performance = lti::hinfnorm::hinfnorm(&nominal_perf)
        .map(|h| h.value)
        .unwrap_or(f64::NAN);
    // N(jω) once per frequency; RS reads its uncertainty block.
    let mut rp_resp = lti::mu::freq_responses(&n, &omega)?;
    // With a cover, a lower bound of the covered problem says nothing of the
    // full plant: the lower bounds come from the full plant itself below.
    let covered_opts;
    let opts = match &up.truncation {
        Some(tr) => {
            cover_responses(up, tr, &mut rp_resp, &omega)?;
            covered_opts = MuOptions {
                lower_bound: false,
                ..opts.clone()
            };
            &covered_opts
        }
        None => opts,
    };
    let rs_resp: Vec<lti::mu::CMatrix> = rp_resp
        .iter()
        .map(|m| m.view((0, 0), (nzd, nwd)).into_owned())
        .collect();
    let mut rp_sweep = mu_sweep_responses(&rp_resp, &omega, &lft.rp_structure()?, opts, ctl)?;
    let rp_s = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let mut rs_sweep = mu_sweep_responses(&rs_resp, &omega, &lft.rs_structure()?, opts, ctl)?;
    let seconds = AnalysisSeconds {
        vertex_search,
        rp_sweep: rp_s,
        rs_sweep: t.elapsed().as_secs_f64(),
    };
    if full_loop.is_some() {
        full_plant_performance_bound(&mut rp_sweep, &nominal_perf, &omega, (nzd, nwd))?;
    }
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
                delta
                    .view_mut((0, 0), (d.delta.nrows(), d.delta.ncols()))
                    .copy_from(&d.delta);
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

/// The RP lower bound of a covered analysis, on the full plant: with the
/// uncertainty at zero, μ_RP(jω) ≥ σ̄(N_zw(jω)) of the full nominal loop
/// `nominal_perf`; the worst Δ is the performance block's rank-one inverse.
fn full_plant_performance_bound(
    sw: &mut MuSweep,
    nominal_perf: &StateSpace,
    omega: &[f64],
    (nzd, nwd): (usize, usize),
) -> Result<(), RobustError> {
    for (i, m) in lti::mu::freq_responses(nominal_perf, omega)?
        .into_iter()
        .enumerate()
    {
        let svd = m.svd(true, true);
        let top = svd.singular_values.imax();
        let s = svd.singular_values[top];
        sw.lower[i] = s;
        if s > sw.worst_lower {
            let (u, vt) = (svd.u.expect("asked for"), svd.v_t.expect("asked for"));
            // Δ_p = v u* / σ̄ makes I − N_zw Δ_p singular
            let dp = vt.row(top).adjoint() * u.column(top).adjoint()
                / num_complex::Complex64::new(s, 0.0);
            let mut delta = lti::mu::CMatrix::zeros(nwd + dp.nrows(), nzd + dp.ncols());
            delta
                .view_mut((nwd, nzd), (dp.nrows(), dp.ncols()))
                .copy_from(&dp);
            sw.worst_lower = s;
            sw.worst_omega = omega[i];
            sw.worst_delta = delta;
        }
    }
    Ok(())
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
    use rayon::prelude::*;
    let np = up.blocks.iter().filter(|b| b.parameter.is_some()).count();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // the δ of every sample first (one random stream), then the plants in parallel
    let all: Vec<Vec<f64>> = (0..samples)
        .map(|s| {
            if np < 12 && s < (1usize << np) {
                (0..np)
                    .map(|i| if (s >> i) & 1 == 1 { 1.0 } else { -1.0 })
                    .collect()
            } else {
                (0..np).map(|_| rng.gen_range(-1.0..=1.0)).collect()
            }
        })
        .collect();
    let loops: Vec<(usize, f64)> = all
        .par_iter()
        .map(|deltas| {
            let cl = full_perturbed_loop(beam, control, up, k, deltas)?;
            Ok((cl.nstates() - k.nstates(), cl.max_real_pole()))
        })
        .collect::<Result<_, RobustError>>()?;
    let mut out = SampleCheck {
        samples: 0,
        plant_states: 0,
        unstable: 0,
        max_real_pole: f64::NEG_INFINITY,
        worst_delta: vec![],
    };
    for (deltas, (states, re)) in all.into_iter().zip(loops) {
        out.plant_states = states;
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

/// With a design-mode LFT, P is the full plant (every mode).
pub fn nominal_norm(up: &UncertainPlant, k: &StateSpace) -> Result<(bool, f64), RobustError> {
    match &up.truncation {
        Some(tr) => Ok(lti::musyn::UncertainLft {
            nominal: tr.full_plant.clone(),
            ..up.lft.clone()
        }
        .nominal_norm(k)?),
        None => Ok(up.lft.nominal_norm(k)?),
    }
}
