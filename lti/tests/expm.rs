//! Matrix exponential against closed forms, the Taylor series, the inverse
//! identity, huge norms and the error cases.

use lti::balance::norm1;
use lti::expm::{expm, try_expm, ExpmError};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EPS: f64 = f64::EPSILON;

fn rel_err(x: &DMatrix<f64>, y: &DMatrix<f64>) -> f64 {
    (x - y).norm() / y.norm()
}

#[test]
fn scalar_closed_form() {
    // The condition number of exp at a scalar a is |a|, so the attainable relative
    // error is ~|a|·eps; allow 10× that (squarings add a few ulps each).
    for &a in &[0.0, 1e-3, 0.1, 1.0, -1.0, 7.5, -30.0, 50.0, 300.0] {
        let e = expm(&DMatrix::from_element(1, 1, a))[(0, 0)];
        let exact = f64::exp(a);
        let tol = 10.0 * EPS * f64::max(1.0, f64::abs(a));
        assert!(
            ((e - exact) / exact).abs() <= tol,
            "a = {a}: {e} vs {exact}"
        );
    }
}

/// e^{At} for the damped oscillator ẍ + 2ζω ẋ + ω² x = 0:
/// e^{-ζωt} [cos(ω_d t) I + sin(ω_d t)/ω_d (A + ζω I)], ω_d = ω√(1−ζ²).
fn oscillator_exp(w: f64, z: f64, t: f64) -> DMatrix<f64> {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
    let wd = w * (1.0 - z * z).sqrt();
    let shifted = &a + DMatrix::identity(2, 2) * (z * w);
    (DMatrix::identity(2, 2) * (wd * t).cos() + shifted * ((wd * t).sin() / wd))
        * (-z * w * t).exp()
}

#[test]
fn oscillator_closed_form() {
    // ω t up to 300: error ~ (ω t)·eps relative to the solution's norm (the
    // exponential's condition number for a normal-like 2×2 is ~‖A t‖), plus the
    // ω²-anisotropy of the block; 1e3·ωt·eps is a generous, still meaningful bound.
    for &(w, z, t) in &[
        (1.0, 0.0, 1.0),
        (10.0, 0.05, 0.3),
        (2.0 * std::f64::consts::PI * 50.0, 1e-4, 1.0),
        (1e3, 0.01, 1e-3),
    ] {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]) * t;
        let e = expm(&a);
        let exact = oscillator_exp(w, z, t);
        let tol = 1e3 * (w * t).max(1.0) * EPS;
        assert!(
            rel_err(&e, &exact) <= tol,
            "w={w} z={z} t={t}: {}",
            rel_err(&e, &exact)
        );
    }
}

#[test]
fn inverse_identity_on_random_matrices() {
    // e^A e^{-A} = I; the error is ~ cond(e^A)·eps ≤ e^{2‖A‖} eps, kept small here by
    // ‖A‖ ≈ 1…3 (it exercises the m = 13 path with s ≥ 0).
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for &n in &[1usize, 3, 5, 8, 13] {
        let a = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0)) * (2.0 / (n as f64).sqrt());
        let p = expm(&a) * expm(&(-&a));
        let err = (p - DMatrix::identity(n, n)).norm();
        assert!(err < 1e3 * EPS * n as f64, "n = {n}: {err}");
    }
}

#[test]
fn taylor_series_on_small_norms_covers_every_degree() {
    // For ‖A‖ ≤ 2 the Taylor series summed to 40 terms has truncation error below
    // 2^40/40! ~ 1e-36; the only error left is round-off ~ n·eps·e^{‖A‖}.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let n = 6;
    for &scale in &[1e-3, 0.1, 0.5, 1.5, 3.0] {
        let r = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0));
        let a = &r * (scale / norm1(&r));
        let mut term = DMatrix::identity(n, n);
        let mut sum = term.clone();
        for k in 1..40 {
            term = &term * &a / k as f64;
            sum += &term;
        }
        let err = rel_err(&expm(&a), &sum);
        assert!(err < 50.0 * EPS * n as f64, "‖A‖ = {scale}: {err}");
    }
}

#[test]
fn stiff_badly_scaled_beam_like_block() {
    // Block-diagonal modal model (ω from 10 to 1e5 rad/s, ζ = 1 %) seen through the
    // state scaling T = diag(1e-6, 1e4, …): A = T⁻¹ M T has ‖A h‖ ~ 1e7, but
    // e^{Ah} = T⁻¹ e^{Mh} T exactly, with e^{Mh} known blockwise in closed form.
    let ws = [10.0, 300.0, 8e3, 1e5];
    let h = 1e-3;
    let n = 2 * ws.len();
    let mut m = DMatrix::zeros(n, n);
    let mut exact_m = DMatrix::zeros(n, n);
    for (k, &w) in ws.iter().enumerate() {
        let blk = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * 0.01 * w]);
        m.view_mut((2 * k, 2 * k), (2, 2)).copy_from(&blk);
        exact_m
            .view_mut((2 * k, 2 * k), (2, 2))
            .copy_from(&oscillator_exp(w, 0.01, h));
    }
    let t: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 1e-6 } else { 1e4 })
        .collect();
    let a = DMatrix::from_fn(n, n, |i, j| m[(i, j)] * t[j] / t[i]) * h;
    assert!(norm1(&a) > 1e6);
    let e = expm(&a);
    // Undo the scaling and compare blockwise, each block relative to its own norm:
    // ‖M h‖ per block is ≤ ω² h, the exponential's condition ~ ω h ≤ 100, so
    // 1e4·eps·ωh is the theory-sized bound.
    let back = DMatrix::from_fn(n, n, |i, j| e[(i, j)] * t[i] / t[j]);
    for (k, &w) in ws.iter().enumerate() {
        let got = back.view((2 * k, 2 * k), (2, 2)).clone_owned();
        let want = exact_m.view((2 * k, 2 * k), (2, 2)).clone_owned();
        let err = rel_err(&got, &want);
        assert!(err < 1e4 * EPS * (w * h).max(1.0), "ω = {w}: {err}");
    }
    // Off-diagonal blocks are exactly zero in theory; round-off leaves them tiny.
    let mut off = back.clone();
    for k in 0..ws.len() {
        off.view_mut((2 * k, 2 * k), (2, 2)).fill(0.0);
    }
    assert!(
        off.norm() < 1e-10 * exact_m.norm(),
        "coupling {}",
        off.norm()
    );
}

/// The work is bounded for any finite input (an infinite ‖A‖₁ would ask for 2³¹
/// squarings). Exact truths at huge scales: for A = [[−1, 1], [0, 0]]·h, e^A =
/// [[e^{−h}, 1 − e^{−h}], [0, 1]] → [[0, 1], [0, 1]] exactly once e^{−h} underflows; a
/// scalar −f64::MAX needs the maximal 1022 squarings and gives e^{−MAX} = 0. Run on a
/// thread with a 60 s hang detector (the answers take microseconds).
#[test]
fn huge_norms_finish_and_stay_exact() {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut out = Vec::new();
        for &h in &[1e3, 1e20, 1e150, 1e300, f64::MAX] {
            let a = DMatrix::from_row_slice(2, 2, &[-h, h, 0.0, 0.0]);
            out.push((h, try_expm(&a)));
        }
        let overflowing = DMatrix::from_row_slice(2, 2, &[-1e308, 1e308, -1e308, 0.0]);
        let _ = tx.send((
            out,
            try_expm(&overflowing),
            expm(&DMatrix::from_element(1, 1, -f64::MAX)),
        ));
    });
    let (out, over, scalar) = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("expm did not finish within 60 s");
    // x = 1 − e^{−h/2ᵏ} is multiplied by (1 + e^{−h/2ᵏ}) at each squaring, with one
    // rounding each, and stops changing (x·(1 + ρ) rounds to x) once ρ < ε/2: only the
    // ≲ 55 squarings with ρ ≥ ε/2 add error, ≤ ε each, so 64ε bounds it.
    let want = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 1.0]);
    for (h, e) in out {
        match e {
            Ok(e) => assert!((&e - &want).amax() <= 64.0 * EPS, "h = {h:e}: {e}"),
            // ‖A‖₁ = 2h overflows for h ≥ f64::MAX/2.
            Err(ExpmError::NormOverflow { .. }) => assert!(2.0 * h == f64::INFINITY),
            Err(e) => panic!("h = {h:e}: {e}"),
        }
    }
    assert!(matches!(over, Err(ExpmError::NormOverflow { .. })));
    assert_eq!(scalar[(0, 0)], 0.0);
}

#[test]
fn errors_and_edge_cases() {
    assert!(matches!(
        try_expm(&DMatrix::zeros(2, 3)),
        Err(ExpmError::NotSquare { rows: 2, cols: 3 })
    ));
    let mut a = DMatrix::zeros(2, 2);
    a[(1, 0)] = f64::NAN;
    assert!(matches!(
        try_expm(&a),
        Err(ExpmError::NotFinite { row: 1, col: 0, .. })
    ));
    assert!(expm(&a).iter().all(|v| v.is_nan()));
    assert!(matches!(
        try_expm(&DMatrix::from_element(1, 1, 1e3)),
        Err(ExpmError::Overflow { .. })
    ));
    assert_eq!(expm(&DMatrix::zeros(0, 0)).nrows(), 0);
    // Finite entries whose column sum overflows: no squaring count exists.
    let huge = DMatrix::from_row_slice(2, 2, &[1e308, 0.0, 1e308, 0.0]);
    assert!(matches!(
        try_expm(&huge),
        Err(ExpmError::NormOverflow { max_abs }) if max_abs == 1e308
    ));
    assert!(expm(&huge).iter().all(|v| v.is_nan()));
    assert_eq!(expm(&DMatrix::zeros(3, 3)), DMatrix::identity(3, 3));
    // Nilpotent: e^N = I + N + N²/2 exactly.
    let nil = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 2.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0]);
    let want = DMatrix::identity(3, 3) + &nil + &nil * &nil * 0.5;
    assert!(rel_err(&expm(&nil), &want) < 10.0 * EPS);
}
