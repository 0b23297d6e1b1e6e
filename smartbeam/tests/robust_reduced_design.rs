//! Robustness of a reduced design on a mesh where the truncation matters:
//! 8 elements (16 modes), `design_modes = 4`.
//!
//! With `[uncertainty] model = "full"` the uncertain plant `P_Δ` is built
//! from the full FE model in physical coordinates, the controller from the
//! first 4 modes. So:
//!
//! 1. the LFT's nominal loop is the full plant: its H∞ norm equals the one
//!    the synthesis verifies on the full modal realization
//!    (`FullPlantCheck`, a second route through other coordinates);
//! 2. the μ bounds of the reduced-design controller on the full LFT are
//!    ordered (lower ≤ upper at every grid point, the destabilizing vertex's
//!    `1/α` below the upper peak);
//! 3. the sampled check closes the full perturbed plant: its plants have the
//!    full plant's state count, and its least stable sample has the poles of
//!    the full LFT closed with the same δ (the exact LFT, built in physical
//!    coordinates, against the sampled beam's modal realization).
//! 4. The default `model = "design_modes"` LFT (the 4 modes and the cover of
//!    the other 12) bounds the same full plant: its upper bounds lie above
//!    the full LFT's lower bounds at every grid point and close to its upper
//!    bounds at the peaks, its nominal performance is the full plant's, and
//!    its destabilizer is the full LFT's vertex and scale.

use lti::mu::{MuOptions, SweepControl};
use smartbeam::config::Config;
use smartbeam::design::{DesignModes, GeneralizedPlant};
use smartbeam::robust::analysis::{analysis_mu_options, analyze, grid_hz, sample_check};
use smartbeam::robust::lft::{build, close_uncertainty, parameter_delta};
use smartbeam::robust::LftModel;

/// The default config on 8 elements with a 4-mode design model and the
/// full-model uncertain plant.
fn config() -> Config {
    let mut cfg = Config::default();
    cfg.beam.elements = 8;
    cfg.control.design_modes = DesignModes::First(4);
    cfg.uncertainty.model = LftModel::Full;
    cfg
}

/// Asserts `|value − truth| < rel_tol · |truth|`, naming `what` and both numbers.
fn assert_close(value: f64, truth: f64, rel_tol: f64, what: &str) {
    let rel = (value - truth).abs() / truth.abs();
    assert!(
        rel < rel_tol,
        "{what}: {value} vs {truth} (relative {rel:e})"
    );
}

/// A coarse grid up to 500 Hz (4 log points, 7 around each of the first four
/// modes, none over the mode's band: below the 613 Hz the cover of a 4-mode
/// LFT reaches) and light lower-bound options: every scaling certifies an
/// upper bound and every aligned perturbation a lower bound, so the orderings
/// hold for any iteration count.
fn coarse(cfg: &Config, beam: &fmu_plant::Beam) -> (Vec<f64>, MuOptions) {
    let grid = grid_hz(
        1.0,
        500.0,
        4,
        &beam.modes().frequencies_hz,
        cfg.uncertainty.frequency_spread(),
        0,
    );
    let opts = MuOptions {
        power_iters: 12,
        power_starts: 1,
        ..analysis_mu_options()
    };
    (grid, opts)
}

#[test]
fn reduced_design_is_analysed_and_sampled_on_the_full_plant() {
    let cfg = config();
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let ndof = beam.n_dof();
    let design = smartbeam::design::synthesize(&cfg.control, &beam).unwrap();
    let full = design
        .verification
        .full_plant
        .clone()
        .expect("4 of 16 modes kept: the design is verified on the full model");
    assert_eq!((full.modes_kept, full.modes_total), (4, ndof));
    let k = design.controller;
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let reduced_states = design.plant.nstates();
    let full_states = GeneralizedPlant::build(
        &cfg.control.beam_realization_full(&beam).unwrap(),
        &cfg.control
            .weights_for(&cfg.control.beam_realization_full(&beam).unwrap())
            .unwrap(),
    )
    .nstates();
    assert_eq!(up.lft.nominal.nstates(), full_states);
    assert_eq!(full_states - reduced_states, 2 * (ndof - 4));

    let (grid, opts) = coarse(&cfg, &beam);
    let rep = analyze(&up, &k, &grid, &opts, &SweepControl::default()).unwrap();
    // 1. Both norms are hinfnorm results within (1 + 2·1e-6) of the true norm
    // of the same transfer function; 1e-5 leaves room for the round-off of the
    // physical coordinates (‖A‖ ~ ω_max², cond(M) ~ 1e3).
    assert_close(
        rep.nominal_performance,
        full.closed_loop_norm,
        1e-5,
        "nominal performance on the LFT vs on the full modal model",
    );
    // 2. Certified bounds are ordered at every point.
    let (rs, rp) = (
        rep.rs_sweep.as_ref().unwrap(),
        rep.rp_sweep.as_ref().unwrap(),
    );
    for i in 0..rep.freq_hz.len() {
        assert!(
            rs.lower[i] <= rs.upper[i] * (1.0 + 1e-9),
            "RS at {} Hz: lower {} > upper {}",
            rep.freq_hz[i],
            rs.lower[i],
            rs.upper[i]
        );
        assert!(
            rp.lower[i] <= rp.upper[i] * (1.0 + 1e-9),
            "RP at {} Hz: lower {} > upper {}",
            rep.freq_hz[i],
            rp.lower[i],
            rp.upper[i]
        );
        assert!(rp.upper[i] >= rs.lower[i] * (1.0 - 1e-9));
    }
    assert!(rep.rs.peak_upper >= rep.rs.peak_lower * (1.0 - 1e-9));
    if let Some(d) = &rep.destabilizer {
        assert!(d.residual < 1e-6, "residual {}", d.residual);
        assert!(rep.rs.peak_upper >= d.mu_lower * (1.0 - 1e-6));
    }

    // 3. The sampled check: the 16 vertices and 8 random points.
    let s = sample_check(&cfg.beam, &cfg.control, &up, &k, 24, 3).unwrap();
    assert_eq!(s.samples, 24);
    assert_eq!(s.plant_states, full_states);
    let closed = close_uncertainty(&up, &parameter_delta(&up, &s.worst_delta)).unwrap();
    let cl = closed.lft(&k, up.lft.nu, up.lft.ny).unwrap();
    let re = cl.max_real_pole();
    // The least stable pole is a low mode's (|λ| ≤ 2π·1000 Hz); a backward
    // stable eigensolver moves it by ~eps·‖A‖·κ, with ‖A‖ ≤ 1e10 on this
    // mesh in physical coordinates: 1e-3 absolute is far above that and far
    // below the ~0.1 to 10 rad/s of the low modes' damping.
    assert!(
        (re - s.max_real_pole).abs() < 1e-3 * (1.0 + s.max_real_pole.abs()),
        "least stable sample {:?}: max Re pole {} on the sampled beam, {} on the full LFT",
        s.worst_delta,
        s.max_real_pole,
        re
    );
    if rep.rs.peak_upper < 1.0 {
        assert_eq!(s.unstable, 0, "μ_RS < 1 but a sampled beam is unstable");
    }
    if s.unstable > 0 {
        assert!(rep.rs.peak_upper >= 1.0);
    }
    eprintln!(
        "8 elements, 4 design modes: RS mu [{:.4}, {:.4}] RP mu [{:.4}, {:.4}]; nominal {:.4} (full check {:.4}); \
         samples unstable {} of {}, max Re {:.4e} (LFT {:.4e}); {} grid points",
        rep.rs.peak_lower,
        rep.rs.peak_upper,
        rep.rp.peak_lower,
        rep.rp.peak_upper,
        rep.nominal_performance,
        full.closed_loop_norm,
        s.unstable,
        s.samples,
        s.max_real_pole,
        re,
        rep.freq_hz.len()
    );

    // 4. The design-mode LFT on the same grid.
    let covered = build(
        &cfg.beam,
        &cfg.control,
        &smartbeam::robust::UncertaintyConfig {
            model: LftModel::DesignModes,
            ..cfg.uncertainty.clone()
        },
    )
    .unwrap();
    assert!(covered.truncation.is_some());
    let c = analyze(&covered, &k, &grid, &opts, &SweepControl::default()).unwrap();
    assert_close(
        c.nominal_performance,
        rep.nominal_performance,
        1e-5,
        "nominal performance, covered vs exact LFT",
    );
    // the same grid, each with the destabilizer's frequency: two bisections of
    // the same full plant's pole in two realizations, 1e-9 apart
    assert_eq!(c.freq_hz.len(), rep.freq_hz.len());
    for (a, b) in c.freq_hz.iter().zip(&rep.freq_hz) {
        assert!((a - b).abs() <= 1e-9 * b, "{a} vs {b}");
    }
    let (crs, crp) = (c.rs_sweep.as_ref().unwrap(), c.rp_sweep.as_ref().unwrap());
    for i in 0..c.freq_hz.len() {
        let f = c.freq_hz[i];
        assert!(crs.upper[i] >= rs.lower[i] * (1.0 - 1e-9), "RS at {f} Hz");
        assert!(crp.upper[i] >= rp.lower[i] * (1.0 - 1e-9), "RP at {f} Hz");
        assert!(crs.lower[i] <= crs.upper[i] * (1.0 + 1e-9), "RS at {f} Hz");
        assert!(crp.lower[i] <= crp.upper[i] * (1.0 + 1e-9), "RP at {f} Hz");
    }
    let (cd, ed) = (
        c.destabilizer.as_ref().unwrap(),
        rep.destabilizer.as_ref().unwrap(),
    );
    assert_eq!(cd.deltas, ed.deltas);
    assert!(
        (cd.alpha - ed.alpha).abs() < 1e-9 * ed.alpha,
        "{} vs {}",
        cd.alpha,
        ed.alpha
    );
    eprintln!(
        "design-mode LFT: RS mu [{:.4}, {:.4}] RP mu [{:.4}, {:.4}]",
        c.rs.peak_lower, c.rs.peak_upper, c.rp.peak_lower, c.rp.peak_upper
    );
    // useful, not just valid: the cover adds little where μ peaks
    assert!(c.rs.peak_upper <= 1.05 * rep.rs.peak_upper);
    assert!(c.rp.peak_upper <= 1.05 * rep.rp.peak_upper);
}
