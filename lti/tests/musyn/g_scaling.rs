//! G-scalings: the realizations are inner, stable and carry `jG`; the odd and
//! the Hermitian fits recover their own families.

use lti::freqresp::log_grid;
use lti::musyn::g_scaling::{fit_hermitian, fit_odd, GFit, MatrixGFit};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;

fn at(sys: &StateSpace, w: f64) -> (Complex64, Complex64) {
    let h = sys.eval(Complex64::new(0.0, w)).unwrap();
    (h[(0, 0)], h[(1, 0)])
}

/// The defining identities on a grid three decades wide, for one, two and
/// three bumps of either sign and widely spread centres.
#[test]
fn realization_is_inner_stable_and_carries_jg() {
    let cases = [
        GFit {
            poles: vec![100.0],
            coeffs: vec![0.8],
        },
        GFit {
            poles: vec![3.0, 2000.0],
            coeffs: vec![-1.5, 0.4],
        },
        GFit {
            poles: vec![10.0, 60.0, 900.0],
            coeffs: vec![0.3, -2.0, 5.0],
        },
    ];
    for f in &cases {
        let sys = f.realize().unwrap();
        assert_eq!(sys.nstates(), 2 * f.poles.len());
        assert!(sys.is_stable());
        for w in log_grid(0.1, 1e5, 61) {
            let (gh, t) = at(&sys, w);
            let g = f.value(w);
            // |g_h|² = 1/(1 + g²) and T = j g g_h, to round-off of the
            // degree-2k polynomial arithmetic (O(1) coefficients)
            assert!(
                (gh.norm_sqr() * (1.0 + g * g) - 1.0).abs() < 1e-10,
                "{w}: {gh}"
            );
            assert!((t - Complex64::new(0.0, g) * gh).norm() < 1e-10, "{w}: {t}");
        }
    }
}

/// The fit recovers bumps whose centres are among the candidates, and
/// reports a negligible G as none.
#[test]
fn odd_fit_recovers_its_own_family() {
    let omega = log_grid(1.0, 1e4, 120);
    let truth = GFit {
        poles: vec![10f64.powf(1.5), 1000.0],
        coeffs: vec![0.7, -0.2],
    };
    let g: Vec<f64> = omega.iter().map(|&w| truth.value(w)).collect();
    let cands = log_grid(1.0, 1e4, 17);
    let f = fit_odd(&omega, &g, &vec![1.0; omega.len()], &cands, 2).unwrap();
    for (p, a) in f.poles.iter().zip(&f.coeffs) {
        let (tp, ta) = truth
            .poles
            .iter()
            .zip(&truth.coeffs)
            .min_by(|x, y| (x.0 / p).ln().abs().total_cmp(&(y.0 / p).ln().abs()))
            .unwrap();
        assert!(
            (p / tp - 1.0).abs() < 1e-3 && (a - ta).abs() < 1e-9,
            "{p} {a}"
        );
    }
    let tiny: Vec<f64> = g.iter().map(|v| v * 1e-4).collect();
    assert!(fit_odd(&omega, &tiny, &vec![1.0; omega.len()], &cands, 2).is_none());
}

/// A random-looking but reproducible fit: `S_k` symmetric, `Q_k`
/// antisymmetric, entries O(`scale`).
fn matrix_fit(n: usize, poles: &[f64], scale: f64, seed: u64) -> MatrixGFit {
    let mut state = seed;
    let mut rnd = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * scale
    };
    let mut sym = vec![];
    let mut skew = vec![];
    for _ in poles {
        let r = DMatrix::from_fn(n, n, |_, _| rnd());
        sym.push((&r + r.transpose()) * 0.5);
        let r = DMatrix::from_fn(n, n, |_, _| rnd());
        skew.push((&r - r.transpose()) * 0.5);
    }
    let r = DMatrix::from_fn(n, n, |_, _| rnd());
    MatrixGFit {
        poles: poles.to_vec(),
        skew0: (&r - r.transpose()) * 0.5,
        sym,
        skew,
    }
}

/// `[M; N]` is stable, inner (`M*M + N*N = I`), and carries the fit
/// (`N = jΓ M`) on six decades, for 1–16 channels, one to three poles,
/// entries up to O(30) (`Γ` Hermitian, odd real and even imaginary part
/// by construction, checked too).
#[test]
fn matrix_realization_is_an_inner_coprime_factorization() {
    for (n, poles, scale) in [
        (1usize, vec![50.0], 2.0),
        (4, vec![8.0, 700.0], 5.0),
        (16, vec![100.0], 30.0),
        (8, vec![3.0, 60.0, 2000.0], 1.0),
        (6, vec![], 20.0),
    ] {
        let f = matrix_fit(n, &poles, scale, n as u64 + 7);
        let sys = f.realize().unwrap();
        assert_eq!(sys.nstates(), 2 * n * poles.len());
        assert_eq!((sys.noutputs(), sys.ninputs()), (2 * n, n));
        assert!(sys.is_stable());
        for w in log_grid(0.1, 1e5, 41) {
            let g = f.value(w);
            assert!((&g - g.adjoint()).norm() < 1e-12 * (1.0 + g.norm()));
            let gm = f.value(-w);
            assert!((gm.map(|v| v.re) + g.map(|v| v.re)).norm() < 1e-12 * (1.0 + g.norm()));
            assert!((gm.map(|v| v.im) - g.map(|v| v.im)).norm() < 1e-12 * (1.0 + g.norm()));
            let h = sys.eval(Complex64::new(0.0, w)).unwrap();
            let (m, nn) = (h.rows(0, n).into_owned(), h.rows(n, n).into_owned());
            // round-off of a Riccati solution with ‖Γ‖ up to ~1e3: 1e-9
            let inner = (m.adjoint() * &m + nn.adjoint() * &nn - DMatrix::identity(n, n)).norm();
            assert!(inner < 1e-9, "n {n} w {w}: inner {inner:e}");
            let carry = (&nn - &g * Complex64::new(0.0, 1.0) * &m).norm();
            assert!(carry < 1e-9 * (1.0 + g.norm()), "n {n} w {w}: {carry:e}");
        }
    }
}

/// The least-squares fit recovers a two-pole matrix G whose poles are
/// among the candidates, and reports a negligible one as none.
#[test]
fn hermitian_fit_recovers_its_own_family() {
    let omega = log_grid(1.0, 1e4, 120);
    let cands = log_grid(1.0, 1e4, 13);
    let truth = matrix_fit(5, &[cands[4], cands[9]], 3.0, 11);
    let g: Vec<DMatrix<Complex64>> = omega.iter().map(|&w| truth.value(w)).collect();
    let f = fit_hermitian(&omega, &g, &vec![1.0; omega.len()], &cands, 2).unwrap();
    assert_eq!(f.poles, truth.poles);
    let (fs, ts) = (
        f.sym.iter().chain(&f.skew).chain([&f.skew0]),
        truth.sym.iter().chain(&truth.skew).chain([&truth.skew0]),
    );
    for (a, b) in fs.zip(ts) {
        assert!((a - b).norm() < 1e-9 * b.norm(), "{:e}", (a - b).norm());
    }
    let tiny: Vec<DMatrix<Complex64>> = g.iter().map(|m| m * Complex64::new(1e-5, 0.0)).collect();
    assert!(fit_hermitian(&omega, &tiny, &vec![1.0; omega.len()], &cands, 2).is_none());
}
