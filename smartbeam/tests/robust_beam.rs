//! Robustness on the default beam with ±25 % parameter uncertainty.
//!
//! 1. The LFT is exact: closing `P_Δ` with δ reproduces, matrix for matrix,
//!    the generalized plant built from the beam model with the perturbed
//!    parameters (an independent construction).
//! 2. RS/RP margins of the H∞ controller, and a sampled check with ≥ 200
//!    perturbed beams (`Beam::from_config` with perturbed E, ρ, damping, d31)
//!    that must agree with the μ claim: μ_RS < 1 ⇒ no sample unstable, and an
//!    unstable sample ⇒ μ_RS ≥ 1.
//! 3. D-K iteration from the H∞ controller: it keeps the best controller,
//!    improves the complex μ peak, every K-step's γ bounds the μ it reports
//!    (two algorithms: hinfsyn on the fitted-D plant vs the μ descent on the
//!    unscaled loop), and the D-K controller's μ claim agrees with 200
//!    sampled beams.

use std::sync::OnceLock;

use lti::mu::{MuOptions, SweepControl};
use lti::musyn::dk::DStep;
use lti::statespace::StateSpace;
use smartbeam::config::Config;
use smartbeam::design::GeneralizedPlant;
use smartbeam::robust::analysis::{
    analysis_mu_options, analyze, grid_hz, sample_check, RobustReport,
};
use smartbeam::robust::lft::{
    build, close_uncertainty, parameter_delta, perturbed_beam_config, UncertainPlant,
};
use smartbeam::robust::{dk_iteration, DkOptions};

#[test]
fn lft_closed_with_delta_is_the_perturbed_beam() {
    let cfg = Config::default();
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let names: Vec<&str> = up.blocks.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["density", "youngs_modulus", "damping", "d31"]);
    let beam0 = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let w = cfg
        .control
        .weights_for(&cfg.control.beam_realization_physical(&beam0).unwrap())
        .unwrap();
    for deltas in [
        [0.7, -0.4, 0.9, -1.0],
        [-1.0, 1.0, -1.0, 1.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.3, 0.8, -0.6, 0.2],
    ] {
        let closed = close_uncertainty(&up, &parameter_delta(&up, &deltas)).unwrap();
        let bc = perturbed_beam_config(&cfg.beam, &up, &deltas);
        let beam = fmu_plant::Beam::from_config(&bc).unwrap();
        let p = GeneralizedPlant::build(&cfg.control.beam_realization_physical(&beam).unwrap(), &w)
            .packed();
        // Same (physical) state coordinates, so the matrices must agree. The
        // mass loop is solved through (I − ΔD11)⁻¹ with cond ~ cond(M) ~ 1e3,
        // and ‖A‖ ~ 1e8: 1e-9 relative is round-off × conditioning with margin.
        for (name, x, y) in [
            ("A", &closed.a, &p.a),
            ("B", &closed.b, &p.b),
            ("C", &closed.c, &p.c),
            ("D", &closed.d, &p.d),
        ] {
            let rel = (x - y).norm() / y.norm().max(1e-300);
            assert!(rel < 1e-9, "{deltas:?}: {name} differs by {rel:e}");
        }
    }
}

/// The default H∞ controller (`robust`'s starting point) and its analysis on
/// the coarse grid, made once for the tests that read it.
struct HinfAnalysis {
    up: UncertainPlant,
    k: StateSpace,
    grid: Vec<f64>,
    report: RobustReport,
}

fn hinf_analysis() -> &'static HinfAnalysis {
    static ANALYSIS: OnceLock<HinfAnalysis> = OnceLock::new();
    ANALYSIS.get_or_init(|| {
        let cfg = Config::default();
        let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
        let k = smartbeam::robust::workflow::hinf_controller(&cfg.beam, &cfg.control).unwrap();
        let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
        let (grid, opts) = coarse(&cfg, &beam);
        let report = analyze(&up, &k, &grid, &opts, &SweepControl::default()).unwrap();
        HinfAnalysis {
            up,
            k,
            grid,
            report,
        }
    })
}

#[test]
fn hinf_controller_margins_agree_with_sampled_perturbed_beams() {
    let cfg = Config::default();
    let HinfAnalysis {
        up,
        k,
        grid,
        report: rep,
    } = hinf_analysis();
    // the workflow's starting controller is the nominal design's
    let design = smartbeam::design::synthesize(
        &cfg.control,
        &fmu_plant::Beam::from_config(&cfg.beam).unwrap(),
    )
    .unwrap();
    assert_eq!(&design.controller, k);
    let rs = rep.rs_sweep.as_ref().unwrap();
    let rp = rep.rp_sweep.as_ref().unwrap();
    for i in 0..grid.len() {
        assert!(
            rs.lower[i] <= rs.upper[i] * (1.0 + 1e-9) && rp.lower[i] <= rp.upper[i] * (1.0 + 1e-9)
        );
        // RP includes RS: μ_RP ≥ μ_RS lower bound (a sub-structure).
        assert!(rp.upper[i] >= rs.lower[i] * (1.0 - 1e-9));
    }
    let s = sample_check(&cfg.beam, &cfg.control, up, k, 200, 7).unwrap();
    assert_eq!(s.samples, 200);
    eprintln!(
        "H-inf: RS mu [{:.4}, {:.4}] RP mu [{:.4}, {:.4}] nominal {:.4}; samples unstable {} max Re {:.3e}",
        rep.rs.peak_lower, rep.rs.peak_upper, rep.rp.peak_lower, rep.rp.peak_upper, rep.nominal_performance, s.unstable, s.max_real_pole
    );
    if rep.rs.peak_upper < 1.0 {
        assert_eq!(
            s.unstable, 0,
            "mu claims robust stability but a sampled beam is unstable: {:?}",
            s.worst_delta
        );
    }
    if s.unstable > 0 {
        assert!(rep.rs.peak_upper >= 1.0);
    }
    check_destabilizer(rep, &s);
}

/// A coarse grid and light μ options for the tests: 4 log points per 3
/// decades, 7 points around each mode and 4 over the band it can move to.
/// Fewer descent and power iterations than the CLI: every D/G scaling
/// certifies an upper bound and every aligned perturbation a lower bound,
/// so the assertions hold for any iteration count — only the tightness
/// (not checked here) depends on it.
fn coarse(cfg: &Config, beam: &fmu_plant::Beam) -> (Vec<f64>, MuOptions) {
    let grid = grid_hz(
        1.0,
        1000.0,
        4,
        &beam.modes().frequencies_hz,
        cfg.uncertainty.frequency_spread(),
        4,
    );
    let opts = MuOptions {
        power_iters: 12,
        power_starts: 1,
        ..analysis_mu_options()
    };
    (grid, opts)
}

/// The vertex search must agree with the sampled beams built by the model
/// (whose first 16 samples are the same vertices): when the least stable
/// sample is an unstable vertex, the search finds a destabilizer within the
/// modelled range (α ≤ 1); its Δ makes I − N_ΔΔ Δ singular; and the RS/RP
/// bounds bracket 1/α.
fn check_destabilizer(rep: &smartbeam::robust::RobustReport, s: &smartbeam::robust::SampleCheck) {
    let vertex = s.worst_delta.iter().all(|d| d.abs() == 1.0);
    if s.unstable > 0 && vertex {
        let d = rep
            .destabilizer
            .as_ref()
            .expect("an unstable vertex beam exists, the vertex search must find it");
        assert!(d.alpha <= 1.0 + 1e-9, "alpha {}", d.alpha);
    }
    if let Some(d) = &rep.destabilizer {
        // σ_min(I − MΔ) ~ distance of the pole from the axis (bisection to
        // 1e-12 in α) times the resolvent gain: far below 1.
        assert!(d.residual < 1e-6, "residual {}", d.residual);
        assert!(rep.rs.peak_lower >= d.mu_lower && rep.rp.peak_lower >= d.mu_lower);
        assert!(
            rep.rs.peak_upper >= d.mu_lower * (1.0 - 1e-6),
            "upper {} < lower {}",
            rep.rs.peak_upper,
            d.mu_lower
        );
    }
}

/// D-K options of these tests: order-1 D fits (and one G bump per real
/// channel in a mixed step, one pole beside the constant in a full-G step),
/// 1 % stopping rule, on the grid `grid_hz`.
fn dk_options(grid_hz: &[f64], mu: &MuOptions, max_iterations: usize, d_step: DStep) -> DkOptions {
    DkOptions {
        max_iterations,
        fit_order: 1,
        min_improvement: 0.01,
        patience: 1,
        omega: grid_hz
            .iter()
            .map(|f| 2.0 * std::f64::consts::PI * f)
            .collect(),
        gamma_tol: 1e-3,
        mu: mu.clone(),
        d_step,
        g_fit_order: 1,
    }
}

#[test]
fn dk_iteration_improves_on_the_hinf_controller() {
    let cfg = Config::default();
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let design = smartbeam::design::synthesize(
        &cfg.control,
        &fmu_plant::Beam::from_config(&cfg.beam).unwrap(),
    )
    .unwrap();
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let (grid, mu) = coarse(&cfg, &beam);
    let dk = dk_iteration(
        &up.lft,
        &design.controller,
        &dk_options(&grid, &mu, 2, DStep::Complex),
        &smartbeam::robust::Silent,
        &std::sync::atomic::AtomicBool::new(false),
        false,
    )
    .unwrap()
    .result;
    for it in &dk.iterations {
        eprintln!("{it:?}");
    }
    let it0 = &dk.iterations[0];
    // Iteration 0 is the H∞ controller: its nominal norm is the verified one.
    assert_eq!(it0.controller_order, design.controller.nstates());
    assert!((it0.gamma / design.verification.closed_loop_norm - 1.0).abs() < 1e-6);
    // Best kept.
    let min = dk
        .iterations
        .iter()
        .map(|i| i.mu_peak)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(dk.mu_peak, min);
    assert_eq!(dk.iterations[dk.best].mu_peak, min);
    // sup_ω μ_diag(N) ≤ sup_ω σ̄(D_fit N D_fit⁻¹) ≤ γ (phases of a diagonal D
    // do not change σ̄), up to the descent's stopping error.
    for (prev, it) in dk.iterations.iter().zip(&dk.iterations[1..]) {
        assert!(it.mu_peak <= it.gamma * 1.01, "{it:?}");
        // The fitted D is one more diagonal scaling of the previous loop, so
        // its scaled peak cannot undercut that loop's optimised diagonal-D
        // bound (up to the same stopping error).
        assert!(it.fit_scaled_peak >= prev.mu_peak * 0.99, "{prev:?} {it:?}");
        assert!(it.fit_passes >= 1);
        // the order is the plant's plus one state per fitted z- and w-scaling
        assert!(it.controller_order > it0.controller_order);
    }
    // The first D-step's fits, refined against the scaled loop, bring the
    // H∞ loop scaled by them within 5 % of its diagonal-D μ peak (least
    // squares alone left it 20 % above on the CLI grid: 2.72 vs 2.26).
    assert!(
        dk.iterations[1].fit_scaled_peak <= 1.05 * it0.mu_peak,
        "{:?}",
        dk.iterations[1]
    );
    // One K-step already removes a large part of the H∞ controller's excess
    // μ (measured 2.24 -> 1.25 on the CLI grid): require at least 25 %.
    assert!(
        dk.mu_peak < 0.75 * it0.mu_peak,
        "{} vs {}",
        dk.mu_peak,
        it0.mu_peak
    );
    // The D-K controller: its analysis and 200 sampled beams must agree.
    let rep = analyze(&up, &dk.controller, &grid, &mu, &SweepControl::default()).unwrap();
    let s = sample_check(&cfg.beam, &cfg.control, &up, &dk.controller, 200, 7).unwrap();
    eprintln!(
        "D-K: RS mu [{:.4}, {:.4}] RP mu [{:.4}, {:.4}] nominal {:.4}; samples unstable {}",
        rep.rs.peak_lower,
        rep.rs.peak_upper,
        rep.rp.peak_lower,
        rep.rp.peak_upper,
        rep.nominal_performance,
        s.unstable
    );
    if rep.rs.peak_upper < 1.0 {
        assert_eq!(s.unstable, 0, "{:?}", s.worst_delta);
    }
    if s.unstable > 0 {
        assert!(rep.rs.peak_upper >= 1.0);
    }
    check_destabilizer(&rep, &s);
}

/// A raised cancellation flag stops the analysis and the D-K iteration at
/// their first grid point with `Cancelled` (what Ctrl-C raises in the CLI),
/// and the workflow returns it unchanged.
#[test]
fn cancellation_stops_analysis_and_dk() {
    use smartbeam::robust::RobustError;
    use std::sync::atomic::AtomicBool;
    let cfg = Config::default();
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let k = smartbeam::robust::workflow::hinf_controller(&cfg.beam, &cfg.control).unwrap();
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let (grid, opts) = coarse(&cfg, &beam);
    let cancel = AtomicBool::new(true);
    let ctl = SweepControl {
        progress: None,
        cancel: Some(&cancel),
    };
    let e = analyze(&up, &k, &grid, &opts, &ctl).unwrap_err();
    assert!(matches!(e, RobustError::Cancelled), "{e}");
    let dko = dk_options(&grid, &opts, 2, DStep::Complex);
    for keep_best in [false, true] {
        let e = dk_iteration(
            &up.lft,
            &k,
            &dko,
            &smartbeam::robust::Silent,
            &cancel,
            keep_best,
        )
        .unwrap_err();
        assert!(matches!(e, lti::musyn::MusynError::Cancelled), "{e}");
    }
    let e = smartbeam::robust::run(
        &cfg.beam,
        &cfg.control,
        &cfg.uncertainty,
        Some(k),
        &smartbeam::robust::RobustRequest::default(),
        &smartbeam::robust::Silent,
        &cancel,
    )
    .unwrap_err();
    assert!(matches!(e, RobustError::Cancelled), "{e}");
}

/// The D-step's check of its fits, `σ̄(D(jω) N(jω) D(jω)⁻¹)` evaluated
/// pointwise from the fitted scalings, must equal the frequency response of
/// the closed loop built the other way, by state-space interconnection:
/// `F_l(P_D, K)` with `P_D = diag(D_z, I) P_Δ diag(D_w⁻¹, I)`. The two agree
/// because the scalings act on the Δ channels only; the tolerance is
/// round-off of a ~230-state resolvent (well-conditioned away from the
/// poles, which are damped): 1e-8 relative.
#[test]
fn fitted_scaled_loop_matches_the_scaled_plant_interconnection() {
    use lti::mu::{freq_response, sigma_max, Block};
    use lti::musyn::dk::{scaled_plant, scaled_sigma, ChannelScalings};
    use lti::musyn::rational_fit::fit_magnitude;
    let cfg = Config::default();
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let k = smartbeam::robust::workflow::hinf_controller(&cfg.beam, &cfg.control).unwrap();
    let omega = lti::freqresp::log_grid(2.0 * std::f64::consts::PI, 6e3, 40);
    // distinct first-order scalings per channel: |d| = a (ω² + z²)^½ / (ω² + p²)^½
    let mut c = 0usize;
    let ds: ChannelScalings = up
        .blocks
        .iter()
        .map(|b| {
            let nch = match b.block {
                Block::Full { .. } => 1,
                _ => b.block.z_dim(),
            };
            (0..nch)
                .map(|_| {
                    c += 1;
                    let (a, z, p) = (
                        0.5 + 0.1 * c as f64,
                        10.0 * c as f64,
                        300.0 + 20.0 * c as f64,
                    );
                    let mag: Vec<f64> = omega
                        .iter()
                        .map(|w| a * ((w * w + z * z) / (w * w + p * p)).sqrt())
                        .collect();
                    fit_magnitude(&omega, &mag, 1).system
                })
                .collect()
        })
        .collect();
    let n = up.lft.system.lft(&k, up.lft.nu, up.lft.ny).unwrap();
    let resp: Vec<_> = omega
        .iter()
        .map(|&w| freq_response(&n, w).unwrap())
        .collect();
    // no G: the complex D step's scaled loop, whatever the level
    let no_g: lti::musyn::dk::GScalings = ds
        .iter()
        .map(|d| lti::musyn::dk::BlockG::Channels(vec![None; d.len()]))
        .collect();
    let pointwise = scaled_sigma(&up.lft, (&ds, &no_g), 1.0, &resp, &omega);
    let scaled = scaled_plant(&up.lft, (&ds, &no_g), 1.0)
        .unwrap()
        .lft(&k, up.lft.nu, up.lft.ny)
        .unwrap();
    for (i, &w) in omega.iter().enumerate() {
        let m = freq_response(&scaled, w).unwrap();
        let rows = up.lft.uncertainty_outputs() + up.lft.nz;
        let cols = up.lft.uncertainty_inputs() + up.lft.nw;
        let direct = sigma_max(&m.view((0, 0), (rows, cols)).into_owned());
        assert!(
            (pointwise[i] / direct - 1.0).abs() < 1e-8,
            "{w} rad/s: {} vs {direct}",
            pointwise[i]
        );
    }
}

/// The mixed D,G-K step's scaled plant is what its formula says: closed with
/// a controller, `σ̄(F_l(P_DG, K)(jω))` equals
/// `σ̄((D N D⁻¹/β − jG)(I + G²)^{-1/2})` computed pointwise from the closed
/// loop `N` and the fits' values (two independent routes: state-space
/// interconnection of the realized `[g_h; T]` versus complex arithmetic on
/// `g(ω)`; for a matrix G, the coprime factors `[M; N]` versus the
/// Hermitian `(I + Γ²)^{-1/2}` of `Γ(ω)`). Arbitrary smooth D fits; on the
/// density and damping blocks a full two-pole matrix G, on the others one G
/// bump of varying sign per channel.
#[test]
fn mixed_scaled_plant_matches_the_pointwise_scaling() {
    use lti::musyn::dk::{scaled_plant, scaled_sigma, BlockG, ChannelScalings, GScalings};
    use lti::musyn::g_scaling::{GFit, MatrixGFit};
    use lti::musyn::rational_fit::fit_magnitude;
    use nalgebra::DMatrix;
    let cfg = Config::default();
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let k = smartbeam::robust::workflow::hinf_controller(&cfg.beam, &cfg.control).unwrap();
    let omega = lti::freqresp::log_grid(2.0, 2e4, 25);
    let mut seed = 0u32;
    let mut next = || {
        seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12_345);
        (seed >> 8) as f64 / (1u32 << 24) as f64
    };
    let (mut ds, mut gs): (ChannelScalings, GScalings) = (vec![], vec![]);
    for (i, b) in up.blocks.iter().enumerate() {
        let n = b.block.z_dim();
        let (mut d, mut g) = (vec![], vec![]);
        for c in 0..n {
            let (lo, hi) = (0.2 + next(), 10f64.powf(3.0 * next()));
            let mag: Vec<f64> = omega
                .iter()
                .map(|w| lo * ((w * w + hi * hi) / (w * w + 100.0)).sqrt())
                .collect();
            d.push(fit_magnitude(&omega, &mag, 1).system);
            g.push((c % 3 != 2).then(|| GFit {
                poles: vec![10f64.powf(1.0 + 2.5 * next())],
                coeffs: vec![2.0 * next() - 1.0],
            }));
        }
        ds.push(d);
        if i % 2 == 0 {
            let poles = vec![10f64.powf(1.0 + next()), 10f64.powf(2.5 + next())];
            let mut rnd = |_: usize, _: usize| 2.0 * next() - 1.0;
            let (mut sym, mut skew) = (vec![], vec![]);
            for _ in &poles {
                let r = DMatrix::from_fn(n, n, &mut rnd);
                sym.push((&r + r.transpose()) * 0.5);
                let r = DMatrix::from_fn(n, n, &mut rnd);
                skew.push((&r - r.transpose()) * 0.5);
            }
            let r = DMatrix::from_fn(n, n, &mut rnd);
            let skew0 = (&r - r.transpose()) * 0.5;
            gs.push(BlockG::Matrix(Some(MatrixGFit {
                poles,
                skew0,
                sym,
                skew,
            })));
        } else {
            gs.push(BlockG::Channels(g));
        }
    }
    assert!(matches!(gs[0], BlockG::Matrix(Some(_))));
    let beta = 0.8;
    let n = smartbeam::robust::analysis::closed_loop(&up, &k).unwrap();
    let resp = lti::mu::freq_responses(&n, &omega).unwrap();
    let want = scaled_sigma(&up.lft, (&ds, &gs), beta, &resp, &omega);
    let pdg = scaled_plant(&up.lft, (&ds, &gs), beta).unwrap();
    let loop_dg = pdg.lft(&k, up.lft.nu, up.lft.ny).unwrap();
    let got = lti::mu::freq_responses(&loop_dg, &omega).unwrap();
    for ((w, g), s) in omega.iter().zip(&got).zip(&want) {
        let sv = beta * lti::mu::sigma_max(g);
        // both routes are backward stable on matrices of norm O(10): the
        // difference is round-off amplified by the D fits' range (≤ 1e4)
        assert!((sv / s - 1.0).abs() < 1e-9, "{w} rad/s: {sv} vs {s}");
    }
}

/// One D-K step with `d_step` from the H∞ controller on the coarse grid,
/// and (with `lower`) the RP μ lower bound of the H∞ loop on that grid's
/// points (the analysis also evaluates the destabilizing vertex's own
/// frequency, off this grid, where a sharp resonance peak can exceed every
/// grid point).
fn one_step_from_hinf(d_step: DStep, lower: bool) -> (lti::musyn::dk::DkResult, Option<f64>) {
    let cfg = Config::default();
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let k = smartbeam::robust::workflow::hinf_controller(&cfg.beam, &cfg.control).unwrap();
    let (grid, mu) = coarse(&cfg, &beam);
    let dk = dk_iteration(
        &up.lft,
        &k,
        &dk_options(&grid, &mu, 1, d_step),
        &smartbeam::robust::Silent,
        &std::sync::atomic::AtomicBool::new(false),
        false,
    )
    .unwrap()
    .result;
    eprintln!("{:?}\n{:?}", dk.iterations[0], dk.iterations[1]);
    let lower = lower.then(|| {
        let sw = hinf_analysis().report.rp_sweep.as_ref().unwrap();
        let on_grid = |w: f64| {
            grid.iter()
                .any(|f| (2.0 * std::f64::consts::PI * f / w - 1.0).abs() < 1e-12)
        };
        sw.omega
            .iter()
            .zip(&sw.lower)
            .filter(|(&w, _)| on_grid(w))
            .map(|(_, &l)| l)
            .fold(0.0, f64::max)
    });
    (dk, lower)
}

/// One mixed D,G-K step from the H∞ controller (coarse grid). The old
/// controller is feasible for the K-step's scaled plant, so the K-step's
/// β₀·γ is at most the old loop's fitted scaled peak (up to the off-grid
/// excess and the γ tolerance), the G filters add states, and the run keeps
/// the best controller. Whether the step lowers μ depends on the fits: on
/// this grid it does not (0.933 → 0.955), on the CLI grid it does
/// (1.29 → 0.94); the README gives the
/// measured comparison with the complex D-K iteration.
#[test]
fn mixed_dg_k_step_is_bounded_by_its_fitted_start() {
    let (dk, _) = one_step_from_hinf(DStep::Mixed, false);
    let (it0, it1) = (&dk.iterations[0], &dk.iterations[1]);
    assert!(it1.gamma <= it1.fit_scaled_peak * 1.05, "{it1:?}");
    // the fitted G filters add 2 states per real channel with a G
    assert!(it1.controller_order > it0.controller_order);
    assert_eq!(dk.mu_peak, it0.mu_peak.min(it1.mu_peak));
    // the kept controller is iteration 0 or 1, and its μ is what was measured
    let kept = &dk.iterations[dk.best];
    assert_eq!(kept.mu_peak, dk.mu_peak);
}

/// One full-G D,G-K step from the H∞ controller (coarse grid). Its objective
/// is an upper bound of the mixed μ (the fitted D with the best G at every
/// point), so it can never be below the analysis' lower bound of the same
/// loop; the old controller is feasible for the K-step's scaled plant, so
/// β₁·γ is at most the fitted scaled peak (up to the off-grid excess and
/// the γ tolerance); the matrix G filters add states; the best is kept.
#[test]
fn full_g_k_step_objective_bounds_the_mixed_mu_and_gamma_its_start() {
    let (dk, lower) = one_step_from_hinf(DStep::MixedFullG, true);
    let lower = lower.unwrap();
    let (it0, it1) = (&dk.iterations[0], &dk.iterations[1]);
    assert!(
        it0.mu_peak >= lower * (1.0 - 1e-9),
        "{} < {lower}",
        it0.mu_peak
    );
    assert!(it1.gamma <= it1.fit_scaled_peak * 1.05, "{it1:?}");
    assert!(it1.controller_order > it0.controller_order);
    assert_eq!(dk.mu_peak, it0.mu_peak.min(it1.mu_peak));
}
