//! Frequency response against the direct formula `C (jωI − A)⁻¹ B + D`
//! (dense complex LU per frequency, an independent algorithm) and a
//! first-order closed form; the ends and ratio of the log-spaced grid.

use lti::freqresp::{freqresp, logspace, sigma_max, FreqEvaluator};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random stable, lightly damped MIMO system with badly scaled states:
/// `k` modal 2×2 blocks `[−ζω, ω; −ω, −ζω]`, mixed by a random similarity and
/// scaled by `diag(10^e)` with `e ∈ [−3, 3]`.
fn random_system(rng: &mut ChaCha8Rng, k: usize, m: usize, p: usize) -> StateSpace {
    let n = 2 * k;
    let mut a = DMatrix::zeros(n, n);
    for i in 0..k {
        let w = 10f64.powf(rng.gen_range(-1.0..2.0));
        let z = rng.gen_range(0.01..0.2);
        a[(2 * i, 2 * i)] = -z * w;
        a[(2 * i + 1, 2 * i + 1)] = -z * w;
        a[(2 * i, 2 * i + 1)] = w;
        a[(2 * i + 1, 2 * i)] = -w;
    }
    let mix = DMatrix::from_fn(
        n,
        n,
        |i, j| if i == j { 1.0 } else { 0.0 } + 0.3 * rng.gen_range(-1.0..1.0) / (n as f64).sqrt(),
    );
    let s: Vec<f64> = (0..n)
        .map(|_| 10f64.powf(rng.gen_range(-3.0..3.0)))
        .collect();
    let sm = DMatrix::from_fn(n, n, |i, j| mix[(i, j)] * s[j]);
    let smi = sm.clone().try_inverse().unwrap();
    let a = &smi * a * &sm;
    let b = &smi * DMatrix::from_fn(n, m, |_, _| rng.gen_range(-1.0..1.0));
    let c = DMatrix::from_fn(p, n, |_, _| rng.gen_range(-1.0..1.0)) * &sm;
    let d = DMatrix::from_fn(p, m, |_, _| rng.gen_range(-0.1..0.1));
    StateSpace::new(a, b, c, d).unwrap()
}

fn direct(sys: &StateSpace, w: f64) -> DMatrix<Complex64> {
    let n = sys.nstates();
    let ac = sys.a.map(|v| Complex64::new(v, 0.0));
    let m = DMatrix::from_diagonal_element(n, n, Complex64::new(0.0, w)) - ac;
    let x = m
        .lu()
        .solve(&sys.b.map(|v| Complex64::new(v, 0.0)))
        .unwrap();
    sys.c.map(|v| Complex64::new(v, 0.0)) * x + sys.d.map(|v| Complex64::new(v, 0.0))
}

#[test]
fn matches_direct_formula_on_random_mimo() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..3 {
        let sys = random_system(&mut rng, 10, 3, 2);
        let ws = logspace(-2.0, 3.0, 60);
        let g = freqresp(&sys, &ws);
        let sv = sigma_max(&sys, &ws);
        for (k, &w) in ws.iter().enumerate() {
            let want = direct(&sys, w);
            let err = (&g[k] - &want).norm();
            // Both are backward stable: error ~ n·eps·cond(jωI − A)·‖B‖‖C‖;
            // with the 1e±3 state scaling and ζ ≥ 0.01 that is well below
            // 1e-8 of the response itself.
            assert!(
                err <= 1e-8 * want.norm().max(1e-300),
                "ω={w}: err {err} vs |G| {}",
                want.norm()
            );
            let s_want = want.singular_values().max();
            assert!((sv[k] - s_want).abs() <= 1e-8 * s_want);
        }
    }
}

#[test]
fn logspace_ends_and_ratio() {
    let w = logspace(-1.0, 2.0, 4);
    let want = [0.1, 1.0, 10.0, 100.0];
    for (a, b) in w.iter().zip(want) {
        assert!((a - b).abs() <= 1e-14 * b);
    }
    assert!(logspace(0.0, 1.0, 0).is_empty());
    assert_eq!(logspace(1.0, 3.0, 1), vec![10.0]);
}

#[test]
fn first_order_closed_form() {
    // G(s) = 3/(s+2) + 0.5: G(jω) = 3(2 − jω)/(4 + ω²) + 0.5.
    let sys = StateSpace::new(
        DMatrix::from_element(1, 1, -2.0),
        DMatrix::from_element(1, 1, 3.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 0.5),
    )
    .unwrap();
    for &w in &[0.0, 0.3, 2.0, 50.0] {
        let g = FreqEvaluator::new(&sys).eval(w)[(0, 0)];
        let want = Complex64::new(6.0 / (4.0 + w * w) + 0.5, -3.0 * w / (4.0 + w * w));
        assert!((g - want).norm() < 1e-15 * 4.0, "{g} vs {want}");
    }
}
