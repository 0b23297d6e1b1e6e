//! The spillover margin of a reduced design's left-out modes against a second route.

use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;
use smartbeam::design::synth::verify_on_full_plant;
use smartbeam::design::{synthesize, BeamRealization, DesignModes};
use std::f64::consts::PI;

/// The spillover margin's mode-by-mode ΔG against a second route: the full and
/// the reduced actuator → measurement maps evaluated as state-space systems,
/// subtracted, and the same small-gain loop formed. Both are exact up to
/// rounding through (jν − A)⁻¹ (κ ≲ 1e6 at 12 elements): 1e-6 relative.
#[test]
fn spillover_margin_matches_a_state_space_difference() {
    let mut cfg = smartbeam::config::Config::default();
    cfg.beam.elements = 12;
    cfg.control.design_modes = DesignModes::First(4);
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let d = synthesize(&cfg.control, &beam).unwrap();
    let m = d.model.as_ref().unwrap();
    let full = cfg.control.beam_realization_full(&beam).unwrap();
    let grid = cfg.control.freq_grid_hz();
    let weights = d.weights.as_ref().unwrap();
    let check = verify_on_full_plant(m, &full, weights, &d.controller, &grid).unwrap();
    let (margin, at_hz) = (check.spillover_margin, check.spillover_frequency_hz);
    let reported = d.verification.full_plant.as_ref().unwrap();
    assert_eq!(reported.spillover_margin, margin);
    let yu = |r: &BeamRealization| StateSpace {
        a: r.a.clone(),
        b: r.b.clone(),
        c: r.c.clone(),
        d: r.residual.as_ref().map_or_else(
            || DMatrix::zeros(r.c.nrows(), r.b.ncols()),
            |x| x.c_b.clone(),
        ),
    };
    let (g_n, g_f) = (yu(m), yu(&full));
    let mut omegas: Vec<f64> = grid.iter().map(|f| 2.0 * PI * f).collect();
    let n = full.modes_total;
    omegas.extend((m.modes_kept..n).map(|i| full.a[(i, n + i)]));
    let mut worst = (0.0f64, 0.0);
    for w in omegas {
        let s = Complex64::new(0.0, w);
        let (gn, gf, kk) = (
            g_n.eval(s).unwrap(),
            g_f.eval(s).unwrap(),
            d.controller.eval(s).unwrap(),
        );
        let ny = gn.nrows();
        let sens = (DMatrix::<Complex64>::identity(ny, ny) - &gn * &kk)
            .try_inverse()
            .unwrap();
        let sigma = (&kk * sens * (gf - &gn)).singular_values().max();
        if sigma > worst.0 {
            worst = (sigma, w / (2.0 * PI));
        }
    }
    let second = 1.0 / worst.0;
    assert!(
        (margin - second).abs() <= 1e-6 * second,
        "mode sums {margin} at {at_hz} Hz, state space {second} at {} Hz",
        worst.1
    );
    assert!(margin > 1.0 && reported.max_real_pole < 0.0, "{reported:?}");
}
