//! Riccati solves against closed forms, a SciPy golden value, the Hamiltonian's
//! eigenvectors, badly scaled and lightly damped plants, and the named errors.

use crate::common::m;
use lti::riccati::{care, care_cross, solve_care, RiccatiError};
use nalgebra::{stack, DMatrix};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn scalar_closed_form() {
    // 2 a x − g x² + q = 0, stabilizing root x = (a + √(a² + g q))/g, a − g x < 0.
    for &(a, g, q) in &[
        (1.0, 1.0, 1.0),
        (-2.0, 0.5, 3.0),
        (1e3, 1e-6, 1e2),
        (-1e-3, 4.0, 1e-8),
    ] {
        let s = solve_care(&m(1, 1, &[a]), &m(1, 1, &[g]), &m(1, 1, &[q])).unwrap();
        let want = (a + (a * a + g * q).sqrt()) / g;
        assert!(
            (s.x[(0, 0)] - want).abs() < 1e-13 * want.abs(),
            "{} vs {want}",
            s.x[(0, 0)]
        );
        assert!(s.closed_loop_eigs[0].re < 0.0);
        assert!(s.residual_rel < 1e-14);
    }
}

#[test]
fn double_integrator_lqr_hand_case() {
    // ẍ = u, Q = I, R = 1: X = [[√3, 1], [1, √3]], K = [1, √3] (by hand from the
    // three scalar equations x12² = 1, x11 = x12 x22, 2 x12 + 1 = x22²).
    let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = m(2, 1, &[0.0, 1.0]);
    let sol = care(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[1.0])).unwrap();
    let r3 = 3f64.sqrt();
    let want = m(2, 2, &[r3, 1.0, 1.0, r3]);
    assert!((&sol.care.x - want).norm() < 1e-14);
    assert!((&sol.k - m(1, 2, &[1.0, r3])).norm() < 1e-14);
}

#[test]
fn scipy_golden_value_with_cross_term() {
    // Golden values computed once with the project venv:
    // python -c "import numpy as np, scipy.linalg as sl; A=np.array([[0.,1.],[-2.,-0.3]]);
    //   B=np.array([[0.],[1.]]); Q=np.array([[2.,0.5],[0.5,1.]]); R=np.array([[0.7]]);
    //   S=np.array([[0.1],[0.2]]); np.set_printoptions(precision=17);
    //   print(sl.solve_continuous_are(A,B,Q,R,s=S).ravel().tolist())"
    let a = m(2, 2, &[0.0, 1.0, -2.0, -0.3]);
    let b = m(2, 1, &[0.0, 1.0]);
    let q = m(2, 2, &[2.0, 0.5, 0.5, 1.0]);
    let r = m(1, 1, &[0.7]);
    let s = m(2, 1, &[0.1, 0.2]);
    let sol = care_cross(&a, &b, &q, &r, &s).unwrap();
    let golden = m(2, 2, &GOLDEN_CROSS);
    // scipy's own accuracy is ~1e-15 relative on this well-conditioned case.
    assert!(
        (&sol.care.x - &golden).norm() < 1e-12 * golden.norm(),
        "{}",
        sol.care.x
    );
}

const GOLDEN_CROSS: [f64; 4] = [
    1.8739006482012568,
    0.407878402833892,
    0.407878402833892,
    0.7728481576125694,
];

/// Modal beam-like system: oscillators ω_k with damping ζ, seen through the state
/// scaling T (deflections in 1e-6 m, velocities 1e4).
fn beam_like(ws: &[f64], zeta: f64, scaled: bool) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = 2 * ws.len();
    let t: Vec<f64> = (0..n)
        .map(|i| {
            if !scaled {
                1.0
            } else if i % 2 == 0 {
                1e-6
            } else {
                1e4
            }
        })
        .collect();
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 1);
    let mut c = DMatrix::zeros(1, n);
    for (k, &w) in ws.iter().enumerate() {
        let (p, v) = (2 * k, 2 * k + 1);
        a[(p, v)] = t[v] / t[p];
        a[(v, p)] = -w * w * t[p] / t[v];
        a[(v, v)] = -2.0 * zeta * w;
        b[(v, 0)] = w / t[v];
        c[(0, p)] = w * t[p];
    }
    (a, b, c)
}

#[test]
fn ill_conditioned_scaled_beam_residual() {
    // ‖A‖ ~ 1e10 in the scaled coordinates; the residual must still reach 1e-10.
    let (a, b, c) = beam_like(&[10.0, 60.0, 400.0, 3e3], 0.01, true);
    let q = c.transpose() * &c;
    let sol = care(&a, &b, &q, &m(1, 1, &[1e-2])).unwrap();
    assert!(a.norm() > 1e9);
    assert!(
        sol.care.residual_rel < 1e-10,
        "residual {}",
        sol.care.residual_rel
    );
    assert!(sol.care.closed_loop_eigs.iter().all(|l| l.re < 0.0));
    // Same problem in unscaled coordinates (x = T x_s): X_s = T X T exactly.
    let (a0, b0, c0) = beam_like(&[10.0, 60.0, 400.0, 3e3], 0.01, false);
    let sol0 = care(&a0, &b0, &(c0.transpose() * &c0), &m(1, 1, &[1e-2])).unwrap();
    let n = a.nrows();
    let t: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 1e-6 } else { 1e4 })
        .collect();
    let back = DMatrix::from_fn(n, n, |i, j| sol.care.x[(i, j)] / (t[i] * t[j]));
    assert!((&back - &sol0.care.x).norm() < 1e-8 * sol0.care.x.norm());
}

#[test]
fn near_imaginary_axis_lightly_damped() {
    // ζ = 1e-4 oscillators: A's eigenvalues have |Re λ|/|λ| = 1e-4; with a weak
    // control penalty the Hamiltonian eigenvalues stay close to the axis.
    let (a, b, c) = beam_like(&[1.0, 7.0, 40.0, 250.0, 1500.0], 1e-4, false);
    let q = c.transpose() * &c * 1e-4;
    let sol = care(&a, &b, &q, &m(1, 1, &[1.0])).unwrap();
    assert!(
        sol.care.residual_rel < 1e-10,
        "residual {}",
        sol.care.residual_rel
    );
    assert!(sol.care.closed_loop_eigs.iter().all(|l| l.re < 0.0));
    // A pure undamped oscillator with no state weight: H has eigenvalues ±j.
    let osc = m(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    let err = solve_care(&osc, &DMatrix::identity(2, 2), &DMatrix::zeros(2, 2)).unwrap_err();
    assert!(
        matches!(
            err,
            RiccatiError::EigenvaluesOnImaginaryAxis { count: 4, .. }
        ),
        "{err}"
    );
}

#[test]
fn slow_poles_are_not_flagged_when_the_hamiltonian_norm_is_huge() {
    // Block-diag of a fast mode (ω = 1e5) and a slow weight pole (−1e-3): ‖H‖ ~ 1e10
    // but the slow eigenvalue is far from the axis relative to its own modulus.
    let mut a = DMatrix::zeros(3, 3);
    a[(0, 1)] = 1.0;
    a[(1, 0)] = -1e10;
    a[(1, 1)] = -2.0 * 0.02 * 1e5;
    a[(2, 2)] = -1e-3;
    let g = DMatrix::identity(3, 3) * 1e-2;
    let q = DMatrix::identity(3, 3);
    let sol = solve_care(&a, &g, &q).unwrap();
    assert!(sol.residual_rel < 1e-10, "{}", sol.residual_rel);
    assert!(sol.closed_loop_eigs.iter().any(|l| l.norm() < 1.0));
}

#[test]
fn indefinite_g_hinf_type_against_hamiltonian_eigenvectors() {
    // G = B2B2ᵀ − γ⁻² B1B1ᵀ (indefinite), the X-Riccati of H∞ state feedback.
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let n = 6;
    let a = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0)) - DMatrix::identity(n, n) * 0.5;
    let b1 = DMatrix::from_fn(n, 2, |_, _| rng.gen_range(-1.0..1.0));
    let b2 = DMatrix::from_fn(n, 2, |_, _| rng.gen_range(-1.0..1.0));
    let c1 = DMatrix::from_fn(2, n, |_, _| rng.gen_range(-1.0..1.0));
    let gamma = 5.0;
    let g = &b2 * b2.transpose() - &b1 * b1.transpose() / (gamma * gamma);
    assert!(g.symmetric_eigenvalues().min() < 0.0 && g.symmetric_eigenvalues().max() > 0.0);
    let q = c1.transpose() * &c1;
    let sol = solve_care(&a, &g, &q).unwrap();
    assert!(sol.residual_rel < 1e-12, "{}", sol.residual_rel);
    // Second method, no Schur form involved: the stable eigenvectors
    // [V1; V2] of H = [A, −G; −Q, −Aᵀ] from faer's eigendecomposition give
    // X = V2 V1⁻¹ (complex arithmetic; the imaginary part is round-off).
    #[allow(clippy::toplevel_ref_arg)] // `stack!`: see `lti`'s crate doc
    let h = stack![a, -&g; -&q, -a.transpose()];
    let e = faer::Mat::from_fn(h.nrows(), h.ncols(), |i, j| h[(i, j)])
        .eigen()
        .unwrap();
    let stable: Vec<usize> = (0..2 * n).filter(|&i| e.S()[i].re < 0.0).collect();
    assert_eq!(stable.len(), n);
    let v1 = nalgebra::DMatrix::from_fn(n, n, |i, j| e.U()[(i, stable[j])]);
    let v2 = nalgebra::DMatrix::from_fn(n, n, |i, j| e.U()[(n + i, stable[j])]);
    let xc = v2 * v1.try_inverse().unwrap();
    let xim = xc.map(|z| z.im).norm();
    let xre = xc.map(|z| z.re);
    assert!(xim < 1e-10 * xre.norm(), "imaginary part {xim:e}");
    // Both are accurate to ~cond·eps; the eigenvector basis is the weaker.
    assert!(
        (&xre - &sol.x).norm() < 1e-9 * sol.x.norm(),
        "{}",
        (&xre - &sol.x).norm()
    );
}

#[test]
fn errors_name_the_problem() {
    let a = DMatrix::zeros(2, 2);
    let e = solve_care(
        &a,
        &m(2, 2, &[1.0, 2.0, 0.0, 1.0]),
        &DMatrix::identity(2, 2),
    );
    assert!(matches!(
        e,
        Err(RiccatiError::NotSymmetric { name: "G", .. })
    ));
    let e = solve_care(&a, &DMatrix::identity(3, 3), &DMatrix::identity(2, 2));
    assert!(matches!(
        e,
        Err(RiccatiError::DimensionMismatch(s)) if s.name == "G"
    ));
    let b = m(2, 1, &[0.0, 1.0]);
    let e = care(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[-1.0]));
    assert!(matches!(e, Err(RiccatiError::RNotPositiveDefinite)));
    // Unstabilizable: A = diag(1, −1), B only acts on the stable state, Q = I.
    let a = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    let e = care(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[1.0]));
    assert!(e.is_err(), "unstabilizable system must not give a solution");
}
