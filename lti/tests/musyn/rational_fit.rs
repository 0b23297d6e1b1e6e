//! Rational D fits: exact recovery of first and second order, a resonant
//! shape, weights, and the order-zero log mean.

use lti::freqresp::log_grid;
use lti::mu::freq_response;
use lti::musyn::rational_fit::{fit_magnitude, fit_magnitude_weighted, inverse};
use lti::statespace::StateSpace;

/// |k Π(jω + zᵢ)/(jω + pᵢ)| in closed form (independent of the realization).
fn analytic(k: f64, z: &[f64], p: &[f64], w: f64) -> f64 {
    let f = |c: &[f64]| c.iter().map(|c| (w * w + c * c).sqrt()).product::<f64>();
    k * f(z) / f(p)
}

/// `|d(jω)|` of a SISO fit (NaN where the response fails).
fn magnitude(sys: &StateSpace, w: f64) -> f64 {
    freq_response(sys, w)
        .map(|m| m[(0, 0)].norm())
        .unwrap_or(f64::NAN)
}

fn real_poles(sys: &StateSpace) -> Vec<f64> {
    let mut v: Vec<f64> = sys.poles().iter().map(|p| -p.re).collect();
    v.sort_by(f64::total_cmp);
    v
}

#[test]
fn recovers_first_and_second_order_scalings_exactly() {
    let omega = log_grid(1.0, 1e4, 80);
    // d(s) = 3 (s + 10)/(s + 300): |d| from 0.1 to 3.
    let mag: Vec<f64> = omega
        .iter()
        .map(|&w| analytic(3.0, &[10.0], &[300.0], w))
        .collect();
    let f = fit_magnitude(&omega, &mag, 1);
    assert_eq!(f.order, 1);
    // exact data, well-posed 3-parameter problem: LM converges to round-off
    assert!(f.max_log_error < 1e-7, "{}", f.max_log_error);
    assert!((real_poles(&f.system)[0] / 300.0 - 1.0).abs() < 1e-6);
    assert!((real_poles(&inverse(&f.system))[0] / 10.0 - 1.0).abs() < 1e-6);
    // Second order, corners 5, 50, 400, 2000 rad/s.
    let (z, p) = ([5.0, 2000.0], [50.0, 400.0]);
    let mag2: Vec<f64> = omega.iter().map(|&w| analytic(0.5, &z, &p, w)).collect();
    let f2 = fit_magnitude(&omega, &mag2, 2);
    assert_eq!(f2.order, 2);
    assert!(f2.max_log_error < 1e-6, "{}", f2.max_log_error);
    let (pp, zz) = (real_poles(&f2.system), real_poles(&inverse(&f2.system)));
    for (got, want) in pp.iter().chain(&zz).zip(p.iter().chain(&z)) {
        assert!((got / want - 1.0).abs() < 1e-4, "{got} vs {want}");
    }
}

#[test]
fn resonant_shape_is_approximated_stably_and_better_than_a_constant() {
    // |d| with a lightly damped pole pair: not representable by real
    // corners; the fit must stay stable and minimum phase and beat order 0.
    let omega = log_grid(1.0, 1e4, 80);
    let mag: Vec<f64> = omega
        .iter()
        .map(|&w| {
            let den = ((4e6 - w * w).powi(2) + (400.0 * w).powi(2)).sqrt();
            0.5 * ((2e4 - w * w).powi(2) + (300.0 * w).powi(2)).sqrt() / den * 4e6 / 2e4
        })
        .collect();
    let f2 = fit_magnitude(&omega, &mag, 2);
    let f0 = fit_magnitude(&omega, &mag, 0);
    assert!(f2.system.is_stable() && inverse(&f2.system).is_stable());
    assert!(
        f2.max_log_error < 0.5 * f0.max_log_error,
        "{} vs {}",
        f2.max_log_error,
        f0.max_log_error
    );
}

#[test]
fn weights_let_the_fit_ignore_unimportant_samples() {
    let omega = log_grid(1.0, 1e4, 60);
    let mut mag: Vec<f64> = omega
        .iter()
        .map(|&w| analytic(2.0, &[30.0], &[3.0], w))
        .collect();
    let mut weights = vec![1.0; omega.len()];
    for k in [5, 6, 40] {
        mag[k] *= 50.0;
        weights[k] = 1e-6;
    }
    let f = fit_magnitude_weighted(&omega, &mag, &weights, 1);
    assert_eq!(f.order, 1);
    for (k, &w) in omega.iter().enumerate() {
        if weights[k] == 1.0 {
            let e = (magnitude(&f.system, w) / mag[k]).ln().abs();
            assert!(e < 1e-3, "sample {k}: {e}");
        }
    }
}

#[test]
fn order_zero_is_the_log_mean() {
    let omega = [1.0, 10.0, 100.0];
    let f = fit_magnitude(&omega, &[1.0, 4.0, 16.0], 0);
    assert_eq!(f.order, 0);
    assert!((f.system.d[(0, 0)] - 4.0).abs() < 1e-12);
    assert!((f.max_log_error - 4f64.ln()).abs() < 1e-12);
}
