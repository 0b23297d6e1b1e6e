//! The modal ZOH against the dense exponential in every regime, the semigroup
//! identity, closed-form special cases, and the modal stepper against the
//! dense one.

use lti::discretize::{zoh, DiscretizeError, ZohStepper};
use lti::modal_zoh::{oscillator_zoh, ModalZohError, ModalZohStepper, OscillatorZoh};
use nalgebra::{DMatrix, DVector, SymmetricEigen};

const EPS: f64 = f64::EPSILON;

/// The oscillator in the basis [η; η̇/ω] (where A h has norm ≤ 2ρ): E and Γ·ω² (the
/// static gain of η is 1/ω²), so errors compare on one scale.
fn scaled(z: &OscillatorZoh, w: f64) -> [f64; 6] {
    [
        z.ad[0][0],
        z.ad[0][1] * w,
        z.ad[1][0] / w,
        z.ad[1][1],
        z.gamma[0] * w * w,
        z.gamma[1] * w,
    ]
}

fn dense(w: f64, c: f64, h: f64) -> OscillatorZoh {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -c]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let z = zoh(&a, &b, h).unwrap();
    OscillatorZoh {
        ad: [[z.ad[(0, 0)], z.ad[(0, 1)]], [z.ad[(1, 0)], z.ad[(1, 1)]]],
        gamma: [z.bd[(0, 0)], z.bd[(1, 0)]],
    }
}

/// Every regime (series, under-damped, near-critical cosh, over-damped exponentials)
/// and both sides of each boundary (ρ = 1, ζ = 1, μh = 1) against the Padé exponential
/// of `discretize::zoh`. Its error is a few ε times the norm of the scaled A h (≤ 2ρ,
/// and ≥ ch for heavy damping: scaling and squaring loses about ε per squaring, one
/// squaring per doubling of the norm); the bound is 64 ε max(1, 2ρ) on each scaled
/// entry.
#[test]
fn oscillator_matches_the_dense_exponential_in_every_regime() {
    let w = 3.0;
    for &zeta in &[
        0.0,
        1e-3,
        0.3,
        0.999_999,
        1.0,
        1.000_001,
        1.2,
        1.0 + 0.5 / 3.0,
        10.0,
        1e4,
    ] {
        for &wh in &[1e-6, 0.3, 0.999, 1.001, 1.7, 2.0, 6.0, 40.0, 700.0] {
            let (c, h) = (2.0 * zeta * w, wh / w);
            let z = oscillator_zoh(w, c, h).unwrap();
            let r = dense(w, c, h);
            let rho = if zeta >= 1.0 {
                (zeta + (zeta * zeta - 1.0).sqrt()) * wh
            } else {
                wh
            };
            let tol = 64.0 * EPS * (2.0 * rho).max(1.0);
            for (k, (a, b)) in scaled(&z, w).iter().zip(scaled(&r, w)).enumerate() {
                assert!(
                    (a - b).abs() <= tol,
                    "zeta {zeta}, w h {wh}, entry {k}: {a:e} vs dense {b:e} (tol {tol:e})"
                );
            }
        }
    }
}

/// The semigroup identities E(2h) = E(h)², Γ(2h) = (I + E(h)) Γ(h), exact for the exact
/// map, hold to a few ε in the scaled basis across the regime boundaries: h and 2h
/// are in different regimes (ρ = 0.7 → 1.4, μh = 0.6 → 1.2).
#[test]
fn two_half_steps_are_one_step_across_regimes() {
    let w = 5.0;
    for &(zeta, wh) in &[
        (0.2, 0.7),
        (1.0, 0.7),
        (1.0 + 1e-9, 0.7),
        (1.3, 0.6 / (1.3f64 * 1.3 - 1.0).sqrt()),
        (4.0, 0.6 / (15.0f64).sqrt()),
        (0.5, 3.0),
    ] {
        let (c, h) = (2.0 * zeta * w, wh / w);
        let one = oscillator_zoh(w, c, h).unwrap();
        let two = oscillator_zoh(w, c, 2.0 * h).unwrap();
        let a = &one.ad;
        let sq = [
            [
                a[0][0] * a[0][0] + a[0][1] * a[1][0],
                a[0][0] * a[0][1] + a[0][1] * a[1][1],
            ],
            [
                a[1][0] * a[0][0] + a[1][1] * a[1][0],
                a[1][0] * a[0][1] + a[1][1] * a[1][1],
            ],
        ];
        let g = one.step(one.gamma, 0.0);
        let composed = OscillatorZoh {
            ad: sq,
            gamma: [g[0] + one.gamma[0], g[1] + one.gamma[1]],
        };
        for (k, (x, y)) in scaled(&two, w).iter().zip(scaled(&composed, w)).enumerate() {
            assert!(
                (x - y).abs() <= 32.0 * EPS,
                "zeta {zeta}, w h {wh}, entry {k}: {x:e} vs {y:e}"
            );
        }
    }
}

/// Closed-form special cases the dense exponential can only approach: an undamped
/// mode over a whole number of periods returns to its start (E = I, Γ = 0 up to the
/// rounding of 2π), critical damping gives e^{−ωh}(1 + ωh), and a long step ends at
/// the static response 1/ω² with E → 0.
#[test]
fn oscillator_special_cases() {
    let w = 2.0;
    let h = 3.0 * std::f64::consts::TAU / w;
    let z = oscillator_zoh(w, 0.0, h).unwrap();
    // sin(6π) in double is ~6π·ε, so E is I to that and Γ₁ = 2 sin²(3π)/ω² to its square.
    let d = 8.0 * std::f64::consts::PI * EPS;
    assert!((z.ad[0][0] - 1.0).abs() <= d * d && (z.ad[1][1] - 1.0).abs() <= d * d);
    assert!(z.ad[0][1].abs() <= d / w && z.gamma[1].abs() <= d / w);
    assert!(z.gamma[0].abs() <= d * d / (w * w), "{}", z.gamma[0]);

    for &wh in &[0.5, 1.5, 30.0] {
        let z = oscillator_zoh(w, 2.0 * w, wh / w).unwrap();
        let e = (-wh).exp();
        let tol = 8.0 * EPS;
        assert!((z.ad[0][0] - e * (1.0 + wh)).abs() <= tol);
        assert!((z.ad[0][1] * w - e * wh).abs() <= tol);
        assert!((z.gamma[0] * w * w - (1.0 - e * (1.0 + wh))).abs() <= tol);
    }

    for &zeta in &[0.05, 1.0, 3.0] {
        // ω h = 10⁴: the slowest decay exponent, ω h · min(ζ, 1/(ζ + √(ζ²−1))), is ≥ 500
        // and e^{−500} ≈ 7e-218.
        let z = oscillator_zoh(w, 2.0 * zeta * w, 1e4 / w).unwrap();
        assert!((z.gamma[0] * w * w - 1.0).abs() <= 2.0 * EPS);
        assert!(z.ad.iter().flatten().all(|v| v.abs() < 1e-100));
    }
    assert!(matches!(
        oscillator_zoh(w, 0.1, 0.0),
        Err(ModalZohError::Step(DiscretizeError::InvalidStep { .. }))
    ));
    assert!(matches!(
        oscillator_zoh(0.0, 0.1, 0.1),
        Err(ModalZohError::InvalidMode { .. })
    ));
    assert!(matches!(
        oscillator_zoh(1.0, -0.1, 0.1),
        Err(ModalZohError::InvalidMode { .. })
    ));
}

/// A chain of `n` masses and springs (fixed at one end), lumped masses 1..n kg and
/// springs 10ᵏ-graded so the frequencies spread over decades like a beam's, its
/// modes from the symmetric eigenproblem L⁻¹KL⁻ᵀ (M = LLᵀ).
fn chain(n: usize) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, Vec<f64>) {
    let mut m = DMatrix::zeros(n, n);
    let mut k = DMatrix::zeros(n, n);
    for i in 0..n {
        m[(i, i)] = 1.0 + i as f64;
        let s = 10f64.powi(i as i32);
        k[(i, i)] += s;
        if i + 1 < n {
            let s1 = 10f64.powi(i as i32 + 1);
            k[(i, i)] += s1;
            k[(i, i + 1)] -= s1;
            k[(i + 1, i)] -= s1;
        }
    }
    let l = m.clone().cholesky().unwrap().l();
    let li = l.clone().try_inverse().unwrap();
    let kt = &li * &k * li.transpose();
    let e = SymmetricEigen::new(0.5 * (&kt + kt.transpose()));
    let phi = li.transpose() * &e.eigenvectors;
    let omega = e.eigenvalues.iter().map(|l| l.sqrt()).collect();
    (m, k, phi, omega)
}

/// The modal stepper against the dense `ZohStepper` of the same A = [0 I; −M⁻¹K
/// −M⁻¹D], B = [0; B₂] over 300 steps of mixed sizes and inputs, for Rayleigh damping
/// (light and over-damped high modes) and modal damping with per-mode ζ up to 5.
/// Both are exact maps of the same system, so they differ by rounding only: per step
/// the dense exponential's ~ε per squaring (log₂ of the balanced ‖A h‖ ≈ ω_max h of
/// them) and the modes' ~ε, adding up at most linearly over the steps (the maps are
/// contractive); and in both the lowest ω² carries the absolute rounding ε ω_max² of
/// the stiffness, a relative ε κ, κ = (ω_max/ω_min)², which drifts the slowest mode's
/// phase by ε κ ω_min t. Tolerance: 8 ε (max(1, ω_max h) · steps + κ max(1, ω_min T))
/// of the state's largest value, per block (q, then q̇), T the time run.
///
/// The modes handed over are the eigensolver's turned by 1e-6 (Φ (I + 1e-6 S), S
/// antisymmetric): the error of a fine beam mesh's lowest modes, which the stepper's
/// refinement takes back to second order (1e-12, inside the tolerance).
#[test]
fn modal_stepper_matches_the_dense_stepper() {
    let n = 5;
    let (m, k, exact, omega) = chain(n);
    let s = DMatrix::from_fn(n, n, |i, j| {
        ((i as f64 - j as f64) * 0.7 + 0.1 * (i * j) as f64).sin() * 1e-6
    });
    let phi = &exact * (DMatrix::identity(n, n) + (&s - s.transpose()));
    let wmax = omega.iter().cloned().fold(0.0, f64::max);
    let mut b2 = DMatrix::zeros(n, 2);
    let minv = m.clone().try_inverse().unwrap();
    b2.set_column(0, &(&minv * DVector::from_element(n, 1.0)));
    b2[(n - 1, 1)] = 1.0 / m[(n - 1, n - 1)];
    let zetas = [0.02, 0.7, 1.0, 2.0, 5.0];
    let mphi = &m * &exact;
    let modal = &mphi
        * DMatrix::from_diagonal(&DVector::from_iterator(
            n,
            (0..n).map(|i| 2.0 * zetas[i] * omega[i]),
        ))
        * mphi.transpose();
    for d in [&m * 0.05 + &k * 2e-4, modal] {
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 0), (n, n)).copy_from(&(-(&minv * &k)));
        a.view_mut((n, n), (n, n)).copy_from(&(-(&minv * &d)));
        let mut b = DMatrix::zeros(2 * n, 2);
        b.view_mut((n, 0), (n, 2)).copy_from(&b2);
        let mut dense = ZohStepper::new(a, b, 4).unwrap();
        let mut modal = ModalZohStepper::new(&m, &k, &d, &phi, &b2, 4).unwrap();
        let (mut xd, mut xm) = (DVector::zeros(2 * n), DVector::zeros(2 * n));
        xd[0] = 1e-3;
        xm[0] = 1e-3;
        let hs = [1e-3, 2.5e-2, 0.3];
        let steps = 300;
        let (mut max_q, mut max_v, mut err_q, mut err_v) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for s in 0..steps {
            let h = hs[s % 3];
            let u = DVector::from_vec(vec![(s as f64 * 0.37).sin(), (s % 7) as f64 - 3.0]);
            dense.step(&mut xd, &u, h).unwrap();
            modal.step(&mut xm, &u, h).unwrap();
            for i in 0..n {
                max_q = max_q.max(xd[i].abs());
                max_v = max_v.max(xd[n + i].abs());
                err_q = err_q.max((xd[i] - xm[i]).abs());
                err_v = err_v.max((xd[n + i] - xm[n + i]).abs());
            }
        }
        let wmin = omega.iter().cloned().fold(f64::INFINITY, f64::min);
        let time: f64 = (0..steps).map(|s| hs[s % 3]).sum();
        let kappa = (wmax / wmin).powi(2);
        let tol =
            8.0 * EPS * ((wmax * hs[2]).max(1.0) * steps as f64 + kappa * (wmin * time).max(1.0));
        assert!(err_q <= tol * max_q, "q: {err_q:e} of {max_q:e}");
        assert!(err_v <= tol * max_v, "v: {err_v:e} of {max_v:e}");
        assert_eq!(modal.cached_steps(), vec![0.3, 2.5e-2, 1e-3]);
    }
}

/// A damper between the first mass and the ground alone is not proportional: the
/// modes do not diagonalize it, and the stepper refuses it naming two modes.
#[test]
fn non_proportional_damping_is_refused() {
    let n = 4;
    let (m, k, phi, _) = chain(n);
    let mut d = DMatrix::zeros(n, n);
    d[(0, 0)] = 3.0;
    let b2 = DMatrix::zeros(n, 1);
    let e = ModalZohStepper::new(&m, &k, &d, &phi, &b2, 2).unwrap_err();
    assert!(matches!(e, ModalZohError::NotProportional { .. }), "{e}");
    // Rayleigh and zero damping pass.
    let rayleigh = &m * 0.1 + &k * 1e-3;
    assert!(ModalZohStepper::new(&m, &k, &rayleigh, &phi, &b2, 2).is_ok());
    assert!(ModalZohStepper::new(&m, &k, &DMatrix::zeros(n, n), &phi, &b2, 2).is_ok());
    let short = phi.columns(0, n - 1).into_owned();
    assert!(matches!(
        ModalZohStepper::new(&m, &k, &d, &short, &b2, 2),
        Err(ModalZohError::DimensionMismatch(_))
    ));
    // Vectors that are not modes at all (the identity) are refused, not refined.
    let e = ModalZohStepper::new(&m, &k, &rayleigh, &DMatrix::identity(n, n), &b2, 2);
    assert!(e.is_err());
}

/// A step whose result leaves double range, or a bad h, is refused with the state kept.
#[test]
fn stepper_refuses_overflow_and_bad_steps() {
    let n = 3;
    let (m, k, phi, _) = chain(n);
    let b2 = DMatrix::from_element(n, 1, 1.0);
    let mut st = ModalZohStepper::new(&m, &k, &(&k * 1e-3), &phi, &b2, 2).unwrap();
    let mut x = DVector::from_element(2 * n, 1e300);
    let before = x.clone();
    let u = DVector::from_element(1, 1e308);
    assert_eq!(
        st.step(&mut x, &u, 0.1).unwrap_err(),
        DiscretizeError::StateOverflow { h: 0.1 }
    );
    for h in [0.0, -1.0, f64::NAN] {
        assert!(st.step(&mut x, &u, h).is_err());
    }
    assert_eq!(x, before);
}
