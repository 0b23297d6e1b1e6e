//! Balanced truncation against independent truths: closed-form Hankel
//! singular values, a Kronecker-product Lyapunov solve, the Glover/Enns error
//! bound checked by a dense frequency sweep, and preservation of unstable poles;
//! the round-off residual of the Lyapunov solve, and the refusal of a pole on
//! the imaginary axis.

use lti::reduction::{
    balanced_truncation, hankel_singular_values, lyap_stable, stable_unstable_split,
    truncation_error, ReductionError, Target,
};
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn sigma_max_at(sys: &StateSpace, w: f64) -> f64 {
    let n = sys.nstates();
    let to_c = |m: &DMatrix<f64>| m.map(|x| Complex64::new(x, 0.0));
    let mut r = -to_c(&sys.a);
    for i in 0..n {
        r[(i, i)] += Complex64::new(0.0, w);
    }
    let g = to_c(&sys.c) * r.lu().solve(&to_c(&sys.b)).unwrap() + to_c(&sys.d);
    g.singular_values().iter().cloned().fold(0.0, f64::max)
}

fn difference(a: &StateSpace, b: &StateSpace) -> StateSpace {
    let (na, nb) = (a.nstates(), b.nstates());
    let mut aa = DMatrix::zeros(na + nb, na + nb);
    aa.view_mut((0, 0), (na, na)).copy_from(&a.a);
    aa.view_mut((na, na), (nb, nb)).copy_from(&b.a);
    let mut bb = DMatrix::zeros(na + nb, a.ninputs());
    bb.rows_mut(0, na).copy_from(&a.b);
    bb.rows_mut(na, nb).copy_from(&b.b);
    let mut cc = DMatrix::zeros(a.noutputs(), na + nb);
    cc.columns_mut(0, na).copy_from(&a.c);
    cc.columns_mut(na, nb).copy_from(&(-&b.c));
    StateSpace::new(aa, bb, cc, &a.d - &b.d).unwrap()
}

/// Stable modal system with well separated lightly damped modes.
fn modal_system(rng: &mut ChaCha8Rng, nmodes: usize, p: usize, m: usize) -> StateSpace {
    let n = 2 * nmodes;
    let mut a = DMatrix::zeros(n, n);
    for k in 0..nmodes {
        let w = 1.5f64.powi(k as i32 * 2) * rng.gen_range(0.9..1.1);
        let z = 0.02;
        a[(2 * k, 2 * k + 1)] = w;
        a[(2 * k + 1, 2 * k)] = -w;
        a[(2 * k + 1, 2 * k + 1)] = -2.0 * z * w;
    }
    // A random similarity makes the realization non-normal and unbalanced.
    let t = DMatrix::from_fn(
        n,
        n,
        |i, j| if i == j { 2.0 } else { 0.0 } + rng.gen_range(-0.5..0.5),
    );
    let ti = t.clone().try_inverse().unwrap();
    let b = DMatrix::from_fn(n, m, |_, _| rng.gen_range(-1.0..1.0));
    let c = DMatrix::from_fn(p, n, |_, _| rng.gen_range(-1.0..1.0));
    StateSpace::new(
        &ti * a * &t,
        ti * b,
        c * t,
        DMatrix::from_element(p, m, 0.1),
    )
    .unwrap()
}

#[test]
fn first_order_hankel_singular_value_is_closed_form() {
    // G = b c / (s + a): P = b²/2a, Q = c²/2a, σ = |bc|/2a.
    let (a, b, c) = (3.0, 2.0, -5.0);
    let sys = StateSpace::new(
        DMatrix::from_element(1, 1, -a),
        DMatrix::from_element(1, 1, b),
        DMatrix::from_element(1, 1, c),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    let hsv = hankel_singular_values(&sys).unwrap();
    assert_eq!(hsv.len(), 1);
    assert!((hsv[0] - (b * c).abs() / (2.0 * a)).abs() < 1e-14);
}

#[test]
fn hankel_singular_values_match_a_kronecker_lyapunov_solve() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let sys = modal_system(&mut rng, 3, 2, 2);
    let n = sys.nstates();
    // Independent Gramians: (I⊗A + A⊗I) vec(P) = −vec(BBᵀ).
    let kron = |a: &DMatrix<f64>| {
        let mut k = DMatrix::zeros(n * n, n * n);
        for i in 0..n {
            for j in 0..n {
                for p in 0..n {
                    // (I ⊗ A): block (i,i) = A; (A ⊗ I): block (i,j) = a_ij I
                    for q in 0..n {
                        if i == j {
                            k[(i * n + p, j * n + q)] += a[(p, q)];
                        }
                    }
                    k[(i * n + p, j * n + p)] += a[(i, j)];
                }
            }
        }
        k
    };
    let solve = |a: &DMatrix<f64>, w: &DMatrix<f64>| {
        let v = DMatrix::from_fn(n * n, 1, |k, _| -w[(k % n, k / n)]);
        let x = kron(a).lu().solve(&v).unwrap();
        DMatrix::from_fn(n, n, |i, j| x[(j * n + i, 0)])
    };
    let p = solve(&sys.a, &(&sys.b * sys.b.transpose()));
    let q = solve(&sys.a.transpose(), &(sys.c.transpose() * &sys.c));
    let p2 = lyap_stable(&sys.a, &(&sys.b * sys.b.transpose())).unwrap();
    assert!((&p - &p2).norm() < 1e-10 * p.norm());
    let mut truth: Vec<f64> = (&p * &q)
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re.max(0.0).sqrt())
        .collect();
    truth.sort_by(|a, b| b.total_cmp(a));
    let hsv = hankel_singular_values(&sys).unwrap();
    for (h, t) in hsv.iter().zip(&truth) {
        // eig(PQ) squares the conditioning; 1e-8 relative to σ₁ is its round-off level.
        assert!((h - t).abs() < 1e-8 * truth[0], "{h} vs {t}");
    }
}

#[test]
fn truncation_error_is_within_twice_the_discarded_tail() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let sys = modal_system(&mut rng, 5, 2, 3);
    let grid: Vec<f64> = (0..3000)
        .map(|k| 10f64.powf(-2.0 + 5.0 * k as f64 / 2999.0))
        .collect();
    for r in [2, 4, 6, 8] {
        let red = balanced_truncation(&sys, Target::Order(r)).unwrap();
        assert_eq!(red.system.nstates(), r);
        let err = difference(&sys, &red.system);
        let peak = grid
            .iter()
            .map(|&w| sigma_max_at(&err, w))
            .fold(0.0, f64::max);
        let tail: f64 = red.hankel_singular_values[r..].iter().sum();
        // Glover's bound σ_{r+1} ≤ ‖G − G_r‖∞ ≤ 2 Σ_{i>r} σᵢ. The sweep can only
        // underestimate the peak, so the upper check is exact; for the lower
        // one we allow the grid's 0.4 % spacing times the resonance sharpness
        // (ζ = 0.02: a 2 % miss at most).
        assert!(
            peak <= 2.0 * tail * (1.0 + 1e-9),
            "r={r}: {peak} > {}",
            2.0 * tail
        );
        assert!(
            peak >= 0.98 * red.hankel_singular_values[r],
            "r={r}: {peak} < σ_r+1"
        );
        assert!((red.error_bound - 2.0 * tail).abs() < 1e-12 * tail.max(1e-300));
        assert!(red.system.is_stable());
    }
    // The error-bound target picks the smallest admissible order.
    let hsv = hankel_singular_values(&sys).unwrap();
    let e = 2.0 * hsv[5..].iter().sum::<f64>() * 1.0001;
    let red = balanced_truncation(&sys, Target::ErrorBound(e)).unwrap();
    assert_eq!(red.system.nstates(), 5);
    assert!(balanced_truncation(&sys, Target::ErrorBound(-1.0)).is_err());
    assert!(balanced_truncation(&sys, Target::Order(11)).is_err());
}

#[test]
fn unstable_poles_are_kept_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let stable = modal_system(&mut rng, 4, 1, 1);
    // Add an unstable oscillatory pair 0.3 ± 2j and an unstable real pole 1.5.
    let n = stable.nstates() + 3;
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (8, 8)).copy_from(&stable.a);
    a[(8, 8)] = 0.3;
    a[(8, 9)] = 2.0;
    a[(9, 8)] = -2.0;
    a[(9, 9)] = 0.3;
    a[(10, 10)] = 1.5;
    let t = DMatrix::from_fn(
        n,
        n,
        |i, j| if i == j { 3.0 } else { 0.0 } + rng.gen_range(-0.5..0.5),
    );
    let ti = t.clone().try_inverse().unwrap();
    let b = DMatrix::from_fn(n, 1, |_, _| rng.gen_range(-1.0..1.0));
    let c = DMatrix::from_fn(1, n, |_, _| rng.gen_range(-1.0..1.0));
    let sys = StateSpace::new(&ti * a * &t, ti * b, c * t, DMatrix::zeros(1, 1)).unwrap();
    let (gs, gu) = stable_unstable_split(&sys).unwrap();
    assert_eq!((gs.nstates(), gu.nstates()), (8, 3));
    let red = balanced_truncation(&sys, Target::Order(6)).unwrap();
    assert_eq!(red.unstable, 3);
    assert_eq!(red.system.nstates(), 6);
    let poles = red.system.a.complex_eigenvalues();
    for want in [
        Complex64::new(0.3, 2.0),
        Complex64::new(0.3, -2.0),
        Complex64::new(1.5, 0.0),
    ] {
        let d = poles
            .iter()
            .map(|p| (p - want).norm())
            .fold(f64::INFINITY, f64::min);
        // the split is a similarity with cond(T) ~ 10; 1e-10 is round-off × cond.
        assert!(d < 1e-10, "unstable pole {want} moved by {d}");
    }
    assert!(poles.iter().filter(|p| p.re > 0.0).count() == 3);
    // The error of the unstable system still obeys the bound (difference of the stable parts).
    // (G_u cancels in the transfer function, so G − G_r is evaluated directly on jω.)
    let err = difference(&sys, &red.system);
    let grid: Vec<f64> = (0..1500)
        .map(|k| 10f64.powf(-2.0 + 4.0 * k as f64 / 1499.0))
        .collect();
    let peak = grid
        .iter()
        .map(|&w| sigma_max_at(&err, w))
        .fold(0.0, f64::max);
    assert!(
        peak <= red.error_bound * (1.0 + 1e-6) + 1e-12,
        "{peak} > {}",
        red.error_bound
    );
    // The actual error of an unstable system is defined (the state-space
    // difference is not stable): it is the H∞ norm of the stable parts'
    // difference, so the dense sweep of G − G_r on jω (a second route, its
    // 1500 points missing the exact peak by at most a little) is at most it,
    // and close below it.
    let actual = truncation_error(&sys, &red).unwrap();
    assert!(actual.is_finite() && actual <= red.error_bound * (1.0 + 1e-9));
    assert!(
        peak <= actual * (1.0 + 1e-9) && peak >= actual * 0.98,
        "sweep {peak} vs norm {actual}"
    );
    assert!(balanced_truncation(&sys, Target::Order(2)).is_err());
}

#[test]
fn lyapunov_residual_is_round_off() {
    let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -3.0, -1.0, 1.0, 0.5, 0.0, -4.0]);
    let w = DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 1.0]);
    let x = lyap_stable(&a, &w).unwrap();
    let r = &a * &x + &x * a.transpose() + &w;
    assert!(
        r.norm() < 1e-13 * (a.norm() * x.norm() + w.norm()),
        "{}",
        r.norm()
    );
}

#[test]
fn imaginary_axis_pole_is_an_error() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    let sys = StateSpace::new(
        a,
        DMatrix::from_element(2, 1, 1.0),
        DMatrix::from_element(1, 2, 1.0),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    assert_eq!(
        balanced_truncation(&sys, Target::Order(1)).unwrap_err(),
        ReductionError::ImaginaryAxisPole
    );
}
