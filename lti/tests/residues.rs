//! Partial-fraction residues against analytic ones and the frequency response,
//! and the refusals (defective, non-finite).

use lti::freqresp::FreqEvaluator;
use lti::residues::{residues, ResidueError, ResidueOptions, Residues};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn siso(a: &[f64], b: &[f64], c: &[f64]) -> StateSpace {
    let n = b.len();
    StateSpace::new(
        DMatrix::from_row_slice(n, n, a),
        DMatrix::from_row_slice(n, 1, b),
        DMatrix::from_row_slice(1, n, c),
        DMatrix::zeros(1, 1),
    )
    .unwrap()
}

/// The residue of the term at `pole` (the one nearest to it).
fn at(r: &Residues, pole: Complex64) -> (Complex64, Complex64) {
    let j = (0..r.poles.len())
        .min_by(|&x, &y| {
            (r.poles[x] - pole)
                .norm()
                .total_cmp(&(r.poles[y] - pole).norm())
        })
        .unwrap();
    (r.poles[j], r.entry(j, 0, 0))
}

#[test]
fn two_real_poles_have_the_analytic_residues() {
    // 1/((s+1)(s+2)) = 1/(s+1) − 1/(s+2), in companion form.
    let sys = siso(&[0.0, 1.0, -2.0, -3.0], &[0.0, 1.0], &[1.0, 0.0]);
    let r = residues(&sys, &ResidueOptions::default()).unwrap();
    assert_eq!(r.poles.len(), 2);
    for (pole, want) in [(-1.0, 1.0), (-2.0, -1.0)] {
        let (l, res) = at(&r, Complex64::new(pole, 0.0));
        // eigenvalues and residues of a 2×2 companion matrix with κ(V) ≈ 5:
        // a few ulps each
        assert!((l - pole).norm() < 1e-14, "{l}");
        assert!((res - want).norm() < 1e-14, "{res} vs {want}");
    }
}

#[test]
fn a_damped_oscillator_has_residue_one_over_two_j_omega_d() {
    // 1/(s² + 2ζω s + ω²): poles −ζω ± jω_d, residue ±1/(2jω_d) at the upper/lower one.
    let (w, z): (f64, f64) = (75.0, 0.02);
    let wd = w * (1.0 - z * z).sqrt();
    let sys = siso(&[0.0, 1.0, -w * w, -2.0 * z * w], &[0.0, 1.0], &[1.0, 0.0]);
    let r = residues(&sys, &ResidueOptions::default()).unwrap();
    let (l, res) = at(&r, Complex64::new(-z * w, wd));
    let want = Complex64::new(0.0, -1.0 / (2.0 * wd));
    // |λ| = 75, ‖A‖ ≈ 5.6e3 before balancing: eigenvalue error ≲ 1e-13 relative
    assert!((l - Complex64::new(-z * w, wd)).norm() < 1e-12 * w, "{l}");
    assert!((res - want).norm() < 1e-12 * want.norm(), "{res} vs {want}");
}

#[test]
fn partial_fractions_reproduce_the_frequency_response() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for &(n, m, p) in &[(1, 1, 1), (5, 2, 3), (12, 3, 2), (30, 1, 4)] {
        let mut g = |r, c| DMatrix::from_fn(r, c, |_, _| rng.gen_range(-1.0..1.0));
        let a = g(n, n) - DMatrix::identity(n, n) * 1.5;
        let sys = StateSpace::new(a, g(n, m), g(p, n), g(p, m)).unwrap();
        let r = residues(&sys, &ResidueOptions::default()).unwrap();
        assert_eq!(r.poles.len(), n);
        let ev = FreqEvaluator::new(&sys);
        for &w in &[0.0, 0.3, 1.0, 4.0, 30.0] {
            let s = Complex64::new(0.0, w);
            let want = ev.eval(w);
            let got = r.strictly_proper_at(s) + sys.d.map(|d| Complex64::new(d, 0.0));
            // both sides carry ≈ n·eps·κ errors; κ(V) of a random matrix is ≲ 1e3
            let err = (&got - &want).norm() / (1.0 + want.norm());
            assert!(err < 1e-10 * r.condition.max(1.0), "n={n} ω={w}: {err:e}");
        }
    }
}

#[test]
fn a_jordan_block_is_refused() {
    // [[−1, 1], [0, −1]]: one eigenvector only.
    let sys = siso(&[-1.0, 1.0, 0.0, -1.0], &[0.0, 1.0], &[1.0, 0.0]);
    match residues(&sys, &ResidueOptions::default()) {
        Err(ResidueError::Defective { condition, .. }) => assert!(condition > 1e10),
        other => panic!("{other:?}"),
    }
}

#[test]
fn no_states_no_terms_and_non_finite_is_refused() {
    let empty = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 1),
        DMatrix::zeros(1, 0),
        DMatrix::from_element(1, 1, 2.0),
    )
    .unwrap();
    let r = residues(&empty, &ResidueOptions::default()).unwrap();
    assert!(r.poles.is_empty() && r.condition == 1.0);
    assert_eq!(
        r.strictly_proper_at(Complex64::new(0.0, 1.0)).shape(),
        (1, 1)
    );
    let bad = siso(&[f64::NAN], &[1.0], &[1.0]);
    assert_eq!(
        residues(&bad, &ResidueOptions::default()),
        Err(ResidueError::NotFinite)
    );
}
