//! Real Schur form: backward stability, standardized blocks, reordering of
//! every block-size combination, the cyclic shift, and the errors.

use crate::common::random_matrix;
use lti::schur::{
    block_size, ordered_schur, real_schur, reorder_schur, schur_eigenvalues, RealSchur, SchurError,
};
use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const EPS: f64 = f64::EPSILON;

fn check_decomposition(a: &DMatrix<f64>, s: &RealSchur) {
    let n = a.nrows();
    // Backward stable QR + O(n) rotations: ‖A − Z T Zᵀ‖ ≤ c·n·eps·‖A‖; c = 1e3.
    let rec = (&s.z * &s.t * s.z.transpose() - a).norm() / a.norm().max(1e-300);
    assert!(rec < 1e3 * n as f64 * EPS, "reconstruction {rec}");
    let orth = (s.z.transpose() * &s.z - DMatrix::identity(n, n)).norm();
    assert!(orth < 1e3 * n as f64 * EPS, "orthogonality {orth}");
    // Quasi-triangular with standardized blocks.
    for j in 0..n {
        for i in (j + 2)..n {
            assert_eq!(s.t[(i, j)], 0.0);
        }
    }
    let mut j = 0;
    while j < n {
        if block_size(&s.t, j) == 2 {
            assert_eq!(
                s.t[(j, j)],
                s.t[(j + 1, j + 1)],
                "block {j} not standardized"
            );
            assert!(s.t[(j, j + 1)] * s.t[(j + 1, j)] < 0.0);
            assert!(
                j + 2 >= n || s.t[(j + 2, j + 1)] == 0.0,
                "adjacent 2×2 blocks"
            );
            j += 2;
        } else {
            j += 1;
        }
    }
}

fn sorted(mut v: Vec<Complex64>) -> Vec<Complex64> {
    v.sort_by(|a, b| (a.re, a.im).partial_cmp(&(b.re, b.im)).unwrap());
    v
}

/// The cyclic shift (eigenvalues: the n-th roots of unity, all of modulus
/// one) is the textbook matrix on which Francis shifts alone stall: every
/// shift is 0 and the iteration is a permutation. Only the exceptional
/// shifts get it moving; the result must still be a backward-stable Schur
/// form whose eigenvalues are exp(2πik/n) to round-off.
#[test]
fn cyclic_shift_needs_exceptional_shifts_and_converges() {
    for &n in &[4usize, 7, 12, 25] {
        let mut a = DMatrix::zeros(n, n);
        for i in 1..n {
            a[(i, i - 1)] = 1.0;
        }
        a[(0, n - 1)] = 1.0;
        let s = real_schur(&a).unwrap();
        check_decomposition(&a, &s);
        let got = s.eigenvalues();
        assert_eq!(got.len(), n);
        // Simple eigenvalues of a normal matrix: error ≤ ‖E‖ ~ n·eps. Each
        // root of unity must have its own computed eigenvalue that close.
        for k in 0..n {
            let w = Complex64::from_polar(1.0, 2.0 * std::f64::consts::PI * k as f64 / n as f64);
            let d = got
                .iter()
                .map(|g| (g - w).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                d < 1e2 * n as f64 * EPS,
                "n = {n}: no eigenvalue near {w} ({d:e})"
            );
        }
    }
}

#[test]
fn ordered_schur_on_random_matrices_of_odd_sizes() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for &n in &[1usize, 2, 3, 5, 7, 11, 17, 31] {
        let a = random_matrix(&mut rng, n, n);
        let plain = real_schur(&a).unwrap();
        check_decomposition(&a, &plain);
        let before = sorted(plain.eigenvalues());
        let (s, k) = ordered_schur(&a, |l| l.re < 0.0).unwrap();
        check_decomposition(&a, &s);
        let ev = s.eigenvalues();
        assert_eq!(k, before.iter().filter(|l| l.re < 0.0).count());
        assert!(ev[..k].iter().all(|l| l.re < 0.0) && ev[k..].iter().all(|l| l.re >= 0.0));
        // Eigenvalues preserved: perturbation ≲ eps‖A‖·(eigenvalue condition); for
        // random matrices conditions are modest, 1e-10 leaves room.
        for (x, y) in sorted(ev).iter().zip(before.iter()) {
            assert!((x - y).norm() < 1e-10 * (1.0 + y.norm()), "{x} vs {y}");
        }
        // The leading k columns of Z span an invariant subspace: A Z1 = Z1 T11.
        let z1 = s.z.columns(0, k).clone_owned();
        let t11 = s.t.view((0, 0), (k, k)).clone_owned();
        let inv = (&a * &z1 - &z1 * t11).norm() / a.norm();
        assert!(inv < 1e3 * n as f64 * EPS, "invariance {inv}");
    }
}

#[test]
fn swaps_of_every_block_size_combination() {
    // Hand-built standardized T with blocks (2, 1, 2, 1) and a random orthogonal Z:
    // reverse the order by selection and check each 1×1/2×2 combination.
    let mut t = DMatrix::from_row_slice(
        6,
        6,
        &[
            -1.0, 2.0, 0.3, 0.5, -0.2, 0.7, //
            -0.5, -1.0, 0.1, 0.2, 0.4, -0.3, //
            0.0, 0.0, 3.0, 1.0, 0.6, 0.2, //
            0.0, 0.0, 0.0, 0.5, 4.0, -0.8, //
            0.0, 0.0, 0.0, -1.0, 0.5, 0.9, //
            0.0, 0.0, 0.0, 0.0, 0.0, -2.0,
        ],
    );
    let t0 = t.clone();
    let mut z = DMatrix::identity(6, 6);
    let k = reorder_schur(&mut t, &mut z, |l| l.re < -1.5 || l.re > 2.0).unwrap();
    assert_eq!(k, 2);
    let ev = schur_eigenvalues(&t);
    assert!((ev[0].re - 3.0).abs() < 1e-14 && (ev[1].re + 2.0).abs() < 1e-14);
    let s = RealSchur {
        t: t.clone(),
        z: z.clone(),
    };
    check_decomposition(&t0, &s);
    // Now move the 2×2 (0.5 ± 2j) block first, then the (−1 ± 1j) block.
    let k = reorder_schur(&mut t, &mut z, |l| l.im > 1.5).unwrap();
    assert_eq!(k, 2);
    let ev = schur_eigenvalues(&t);
    assert!(
        (ev[0] - Complex64::new(0.5, 2.0)).norm() < 1e-13,
        "{:?}",
        ev
    );
    check_decomposition(&t0, &RealSchur { t, z });
}

#[test]
fn complex_pairs_and_nearly_equal_eigenvalues() {
    // Block-diagonal with lightly damped pairs (ζ = 1e-4) and nearly equal real
    // eigenvalues (1 and 1 + 1e-9), hidden by a random orthogonal similarity.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = 9;
    let mut d = DMatrix::zeros(n, n);
    for (k, &w) in [1.0, 3.0, 50.0].iter().enumerate() {
        let z = 1e-4;
        d[(2 * k, 2 * k + 1)] = 1.0;
        d[(2 * k + 1, 2 * k)] = -w * w;
        d[(2 * k + 1, 2 * k + 1)] = -2.0 * z * w;
    }
    d[(6, 6)] = 1.0;
    d[(7, 7)] = 1.0 + 1e-9;
    d[(8, 8)] = -0.5;
    // No coupling between them: their condition numbers stay ~1, so they are
    // computed to ~eps·‖A‖ ≈ 5e-13, well inside their 1e-9 gap.
    let q = random_matrix(&mut rng, n, n).qr().q();
    let a = &q * &d * q.transpose();
    let (s, k) = ordered_schur(&a, |l| l.re < 0.0).unwrap();
    check_decomposition(&a, &s);
    assert_eq!(k, 7);
    let ev = s.eigenvalues();
    for l in &ev[..k] {
        assert!(l.re < 0.0);
    }
    // The ζ = 1e-4 pair at ω = 50 keeps Re λ = −5e-3 to ~eps‖A‖·cond ≈ 1e-11.
    assert!(ev
        .iter()
        .any(|l| (l - Complex64::new(-5e-3, 50.0 * (1.0f64 - 1e-8).sqrt())).norm() < 1e-9));
    // Selecting one of two nearly equal eigenvalues must still work (or refuse
    // with a clear error, never a silent wrong answer).
    match ordered_schur(&a, |l| l.re > 1.0 + 5e-10) {
        Ok((s2, k2)) => {
            check_decomposition(&a, &s2);
            assert_eq!(k2, 1);
        }
        Err(e) => assert!(matches!(e, SchurError::SwapRejected { .. })),
    }
}

#[test]
fn errors() {
    assert!(matches!(
        real_schur(&DMatrix::zeros(2, 3)),
        Err(SchurError::NotSquare { .. })
    ));
    let mut a = DMatrix::zeros(2, 2);
    a[(0, 1)] = f64::INFINITY;
    assert!(matches!(real_schur(&a), Err(SchurError::NotFinite)));
    assert_eq!(real_schur(&DMatrix::zeros(0, 0)).unwrap().t.nrows(), 0);
}
