//! H∞ norm against closed forms and dense frequency sweeps.

use crate::common::m;
use lti::freqresp::{logspace, FreqEvaluator};
use lti::hinfnorm::{hinf_norm, hinfnorm, HinfNormError, HinfNormOptions};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// First order with feedthrough: G = d + c b/(s − a) with a < 0. |G(jω)|² =
/// d² + (cb)²/(a² + ω²) − 2 d cb a/(a² + ω²) is monotone in ω, so the norm is
/// max(|G(0)|, |d|) = max(|d − cb/a|, |d|).
#[test]
fn first_order_with_feedthrough() {
    for &(a, b, c, d) in &[
        (-2.0, 1.0, 3.0, 0.5),
        (-1.0, 1.0, 1.0, -2.0),
        (-10.0, 4.0, -1.0, 0.0),
    ] {
        let sys =
            StateSpace::new(m(1, 1, &[a]), m(1, 1, &[b]), m(1, 1, &[c]), m(1, 1, &[d])).unwrap();
        let want = (d - c * b / a).abs().max(d.abs());
        let r = hinfnorm(&sys).unwrap();
        // Default rel_tol 1e-6: lower ≤ ‖G‖ ≤ upper = lower(1 + 2e-6).
        assert!(
            r.lower <= want * (1.0 + 1e-14) && want <= r.upper * (1.0 + 1e-14),
            "{r:?} vs {want}"
        );
        assert!((r.value - want).abs() <= 2e-6 * want);
    }
}

/// ω_n²/(s² + 2ζω_n s + ω_n²): peak 1/(2ζ√(1 − ζ²)) at ω_n√(1 − 2ζ²).
#[test]
fn lightly_damped_second_order_peak() {
    for &(zeta, wn) in &[(0.01, 1.0), (0.001, 1e4), (0.3, 50.0)] {
        let sys = StateSpace::new(
            m(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]),
            m(2, 1, &[0.0, wn * wn]),
            m(1, 2, &[1.0, 0.0]),
            m(1, 1, &[0.0]),
        )
        .unwrap();
        let want = 1.0 / (2.0 * zeta * (1.0f64 - zeta * zeta).sqrt());
        let r = hinf_norm(
            &sys,
            &HinfNormOptions {
                rel_tol: 1e-9,
                ..HinfNormOptions::default()
            },
        )
        .unwrap();
        // Hamiltonian eigenvalues near the peak are a double pair (error
        // ~ sqrt(eps)·‖H‖ in ω but only ~eps relative in σ̄ since dσ̄/dω = 0):
        // the bound bracket of 2e-9 plus evaluation round-off ~1e-12·peak.
        assert!(
            (r.value - want).abs() <= 2e-9 * want,
            "ζ={zeta}: {} vs {want}",
            r.value
        );
        let wpk = wn * (1.0 - 2.0 * zeta * zeta).sqrt();
        // σ̄ is flat at the peak: |Δω|/ω ~ sqrt(tol/ (curvature)) ≲ 1e-3·ζ.
        assert!(
            (r.peak_frequency - wpk).abs() <= 1e-3 * wn,
            "{} vs {wpk}",
            r.peak_frequency
        );
    }
}

/// A random stable MIMO system of `k` lightly damped modes plus real poles.
fn random_mimo(rng: &mut ChaCha8Rng, k: usize, nin: usize, nout: usize) -> StateSpace {
    let n = 2 * k + 2;
    let mut a = DMatrix::zeros(n, n);
    for i in 0..k {
        let w = 10f64.powf(rng.gen_range(-1.0..2.0));
        let z = rng.gen_range(0.005..0.3);
        a[(2 * i, 2 * i)] = -z * w;
        a[(2 * i + 1, 2 * i + 1)] = -z * w;
        a[(2 * i, 2 * i + 1)] = w * (1.0 - z * z).sqrt();
        a[(2 * i + 1, 2 * i)] = -w * (1.0 - z * z).sqrt();
    }
    a[(n - 2, n - 2)] = -0.5;
    a[(n - 1, n - 1)] = -30.0;
    let t = DMatrix::from_fn(
        n,
        n,
        |i, j| if i == j { 1.0 } else { 0.0 } + 0.2 * rng.gen_range(-1.0..1.0),
    );
    let ti = t.clone().try_inverse().unwrap();
    StateSpace::new(
        &ti * a * &t,
        &ti * DMatrix::from_fn(n, nin, |_, _| rng.gen_range(-1.0..1.0)),
        DMatrix::from_fn(nout, n, |_, _| rng.gen_range(-1.0..1.0)) * &t,
        DMatrix::from_fn(nout, nin, |_, _| rng.gen_range(-0.3..0.3)),
    )
    .unwrap()
}

/// Dense sweep: max σ̄ on a log grid, refined around the best point until the
/// local spacing is below 1e-7 relative (σ̄ is smooth, so the sweep value
/// approaches the sup from below to ~1e-12 relative).
fn sweep(sys: &StateSpace) -> f64 {
    let ev = FreqEvaluator::new(sys);
    let mut ws = logspace(-3.0, 3.0, 4000);
    ws.push(0.0);
    let (mut best, mut wb) = (0.0f64, 0.0f64);
    for &w in &ws {
        let s = ev.sigma_max(w);
        if s > best {
            best = s;
            wb = w;
        }
    }
    let mut h = (wb * 0.01).max(1e-3);
    while h > 1e-9 * wb.max(1e-3) {
        for k in -20..=20 {
            let w = (wb + h * k as f64 / 10.0).max(0.0);
            let s = ev.sigma_max(w);
            if s > best {
                best = s;
                wb = w;
            }
        }
        h /= 5.0;
    }
    best.max(ev.sigma_max(1e9))
}

#[test]
fn random_mimo_vs_dense_sweep() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..6 {
        let sys = random_mimo(&mut rng, 6, 3, 2);
        let tol = 1e-6;
        let r = hinf_norm(
            &sys,
            &HinfNormOptions {
                rel_tol: tol,
                ..HinfNormOptions::default()
            },
        )
        .unwrap();
        let sw = sweep(&sys);
        // sweep ≤ ‖G‖ ≤ upper, and the sweep (refined to 1e-9 in ω) reaches
        // the peak to ~1e-10 relative: sweep ≤ upper and lower ≤ sweep(1 + 1e-9).
        assert!(
            sw <= r.upper * (1.0 + 1e-12),
            "sweep {sw} > upper {}",
            r.upper
        );
        assert!(
            r.lower <= sw * (1.0 + 1e-9),
            "lower {} > sweep {sw}",
            r.lower
        );
        assert!(r.upper <= sw * (1.0 + 2.0 * tol + 1e-9));
    }
}

/// Beam-like scaling: ‖A‖ ~ 1e10 (a stiff mode at 1e5 rad/s written in
/// displacement units of 1e-6 m), a slow weight pole at 0.5 rad/s where the
/// peak sits. A jω-axis test relative to ‖H‖ would call the slow
/// Hamiltonian eigenvalues imaginary at every γ and never terminate
/// correctly; per-eigenvalue relative tests get the closed form.
#[test]
fn badly_scaled_peak_at_slow_pole() {
    let w = 1e5;
    let s = 1e-6;
    // States: [x (scaled displacement), v, xw (slow weight)].
    let a = m(
        3,
        3,
        &[
            0.0,
            s,
            0.0,
            -w * w / s,
            -2.0 * 0.05 * w,
            0.0,
            0.0,
            0.0,
            -0.5,
        ],
    );
    let b = m(3, 1, &[0.0, 1.0, 1.0]);
    // Output = 1e-3·x/s (tiny stiff mode) + slow weight state.
    let c = m(1, 3, &[1e-3 / s * 1e-6, 0.0, 1.0]);
    let sys = StateSpace::new(a.clone(), b, c, m(1, 1, &[0.0])).unwrap();
    assert!(a.norm() > 1e9);
    // G(s) = 1e-9/(s² + 2ζws + w²) + 1/(s + 0.5): peak at ω = 0 where
    // G(0) = 1e-9/w² + 2 = 2 + 1e-19.
    let r = hinfnorm(&sys).unwrap();
    assert!((r.value - 2.0).abs() <= 2e-6 * 2.0, "{r:?}");
    assert!(r.peak_frequency < 1e-2);
}

#[test]
fn errors_and_degenerate_cases() {
    let unstable = StateSpace::new(
        m(2, 2, &[0.0, 1.0, -1.0, 0.0]),
        m(2, 1, &[0.0, 1.0]),
        m(1, 2, &[1.0, 0.0]),
        m(1, 1, &[0.0]),
    )
    .unwrap();
    assert!(matches!(
        hinfnorm(&unstable),
        Err(HinfNormError::Unstable { .. })
    ));
    let bad = HinfNormOptions {
        rel_tol: 0.0,
        ..HinfNormOptions::default()
    };
    assert!(matches!(
        hinf_norm(&unstable, &bad),
        Err(HinfNormError::BadOption { .. })
    ));
    // Static gain: the norm is σ̄(D).
    let st = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 2),
        DMatrix::zeros(2, 0),
        m(2, 2, &[3.0, 0.0, 0.0, 4.0]),
    )
    .unwrap();
    assert_eq!(hinfnorm(&st).unwrap().value, 4.0);
}

fn ss1(a: f64, b: f64, c: f64, d: f64) -> StateSpace {
    StateSpace::new(
        DMatrix::from_element(1, 1, a),
        DMatrix::from_element(1, 1, b),
        DMatrix::from_element(1, 1, c),
        DMatrix::from_element(1, 1, d),
    )
    .unwrap()
}

#[test]
fn first_order_low_pass() {
    // 2/(s+4): peak |G(0)| = 0.5 at ω = 0.
    let r = hinfnorm(&ss1(-4.0, 2.0, 1.0, 0.0)).unwrap();
    assert!(
        r.lower <= 0.5 * (1.0 + 1e-14) && 0.5 <= r.upper * (1.0 + 1e-14),
        "{r:?}"
    );
    assert!((r.value - 0.5).abs() <= 2e-6 * 0.5);
    assert_eq!(r.peak_frequency, 0.0);
}

#[test]
fn unstable_is_error() {
    assert!(matches!(
        hinfnorm(&ss1(1.0, 1.0, 1.0, 0.0)),
        Err(HinfNormError::Unstable { .. })
    ));
    assert!(matches!(
        hinfnorm(&ss1(0.0, 1.0, 1.0, 0.0)),
        Err(HinfNormError::Unstable { .. })
    ));
}
