//! Robustness on the default beam with ±25 % parameter uncertainty.
//!
//! 1. The LFT is exact: closing `P_Δ` with δ reproduces, matrix for matrix,
//!    the generalized plant built from the beam model with the perturbed
//!    parameters (an independent construction).
//! 2. RS/RP margins of the H∞ controller, and a sampled check with ≥ 200
//!    perturbed beams (`Beam::from_config` with perturbed E, ρ, damping, d31)
//!    that must agree with the μ claim: μ_RS < 1 ⇒ no sample unstable, and an
//!    unstable sample ⇒ μ_RS ≥ 1.

use lti::mu::MuOptions;
use smartbeam::config::Config;
use smartbeam::design::GeneralizedPlant;
use smartbeam::robust::analysis::{analysis_mu_options, analyze, grid_hz, sample_check};
use smartbeam::robust::lft::{build, close_uncertainty, parameter_delta, perturbed_beam_config};

#[test]
fn lft_closed_with_delta_is_the_perturbed_beam() {
    let cfg = Config::default();
    let up = build(&cfg).unwrap();
    let names: Vec<&str> = up.blocks.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["density", "youngs_modulus", "damping", "d31"]);
    let beam0 = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let w = cfg
        .control
        .weights_for(&cfg.control.beam_lti_physical(&beam0).unwrap())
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
        let p =
            GeneralizedPlant::build(&cfg.control.beam_lti_physical(&beam).unwrap(), &w).packed();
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

#[test]
fn hinf_controller_margins_agree_with_sampled_perturbed_beams() {
    let cfg = Config::default();
    let up = build(&cfg).unwrap();
    let design = smartbeam::design::synthesize(&cfg).unwrap();
    let k = design.controller;
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    // 4 log points per 3 decades plus 7 around each mode (where μ peaks).
    let grid = grid_hz(1.0, 1000.0, 4, &beam.modes().frequencies_hz);
    // Fewer descent and power iterations than the CLI: every D/G scaling
    // certifies an upper bound and every aligned perturbation a lower bound,
    // so the assertions below hold for any iteration count — only the
    // tightness (not checked here) depends on it.
    let opts = MuOptions {
        upper_iters: 10,
        temperatures: vec![10.0, 1e-3],
        power_iters: 12,
        power_starts: 1,
        ..analysis_mu_options()
    };
    let rep = analyze(&up, &k, &grid, &opts).unwrap();
    let rs = rep.rs_sweep.as_ref().unwrap();
    let rp = rep.rp_sweep.as_ref().unwrap();
    for i in 0..grid.len() {
        assert!(
            rs.lower[i] <= rs.upper[i] * (1.0 + 1e-9) && rp.lower[i] <= rp.upper[i] * (1.0 + 1e-9)
        );
        // RP includes RS: μ_RP ≥ μ_RS lower bound (a sub-structure).
        assert!(rp.upper[i] >= rs.lower[i] * (1.0 - 1e-9));
    }
    let s = sample_check(&cfg, &up, &k, 200, 7).unwrap();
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
}
