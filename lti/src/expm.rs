//! Matrix exponential e^A by scaling and squaring with Padé approximants
//! (Higham, "The scaling and squaring method for the matrix exponential revisited",
//! SIAM J. Matrix Anal. Appl. 26(4), 2005, Algorithm 2.3).
//!
//! The diagonal [m/m] Padé approximant r_m(A) = q_m(A)⁻¹ p_m(A), with
//! p_m(x) = Σ_j b_j x^j and q_m(x) = p_m(−x), is accurate to double precision
//! (backward error ≤ 2⁻⁵³) as long as ‖A‖₁ ≤ θ_m, with
//! θ_3 = 1.50e-2, θ_5 = 2.54e-1, θ_7 = 9.50e-1, θ_9 = 2.10, θ_13 = 5.37.
//! For ‖A‖₁ ≤ θ_9 the smallest admissible m ∈ {3, 5, 7, 9} is used directly;
//! otherwise A is scaled by 2⁻ˢ with s = ⌈log₂(‖A‖₁/θ_13)⌉, r_13 evaluated with
//! the even/odd splitting p_13(A) = V + U (six matrix products), and the result
//! squared s times: e^A = (e^{A/2ˢ})^{2ˢ}.
//!
//! Before that, A is balanced by an exact diagonal similarity of powers of two
//! (`crate::balance`), e^A = D e^{D⁻¹AD} D⁻¹, whenever that reduces ‖A‖₁: for the
//! badly scaled beam models (‖A‖ ~ 1e11 in physical units) this removes most of the
//! squarings that the raw norm would demand, and with them most of the round-off
//! growth. The stiff case ‖A h‖ ≫ 1 remains correct because squaring is exact in
//! exact arithmetic; the attainable accuracy is then governed by the condition of
//! the exponential itself.
//!
//! **Bounded work.** s is computed from ‖A‖₁, so it is finite only if ‖A‖₁ is: a matrix
//! whose entries are finite but whose column sums overflow (‖A‖₁ = inf, e.g. A·h for a
//! step h ≈ 1e298 s) is refused with [`ExpmError::NormOverflow`] instead of asking for
//! 2³¹ squarings. For every finite ‖A‖₁ ≤ f64::MAX < 2¹⁰²⁴, s ≤ ⌈log₂(2¹⁰²⁴/θ₁₃)⌉ =
//! [`MAX_SQUARINGS`] = 1022. The squaring loop also stops early when the result stops
//! changing (r·r = r bit for bit: a stable A scaled by a huge h has decayed to its
//! steady state, further squarings are exact no-ops) or leaves double range (no later
//! squaring can bring it back). The cost is thus at most 1022 + 6 matrix products and
//! one LU solve, whatever the input.

use nalgebra::DMatrix;

use crate::balance::{balance_matrix, norm1};

/// Error of [`try_expm`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExpmError {
    /// The matrix is not square.
    #[error("expm: matrix is {rows}x{cols}, expected a square matrix")]
    NotSquare {
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
    },
    /// An entry of the matrix is NaN or infinite.
    #[error("expm: entry ({row}, {col}) is not finite ({value})")]
    NotFinite {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The value.
        value: f64,
    },
    /// The result over- or underflowed (‖A‖ far too large for double precision).
    #[error("expm: result is not finite (1-norm of the input {norm1:e})")]
    Overflow {
        /// 1-norm of the input.
        norm1: f64,
    },
    /// The entries are finite but ‖A‖₁ (a column sum of magnitudes) overflows, so no
    /// number of squarings can be chosen: e^A is not computable in double precision.
    #[error(
        "expm: the 1-norm of the matrix overflows double precision (largest entry {max_abs:e}); \
         e^A cannot be computed"
    )]
    NormOverflow {
        /// The largest entry magnitude.
        max_abs: f64,
    },
}

/// The most squarings any finite ‖A‖₁ needs: s = ⌈log₂(‖A‖₁/θ₁₃)⌉ with
/// ‖A‖₁ ≤ f64::MAX < 2¹⁰²⁴ and θ₁₃ > 4 (see the module doc).
pub const MAX_SQUARINGS: u32 = 1022;

/// Padé 13 coefficients b_0 … b_13 (Higham 2005, Table 10.4 of "Functions of Matrices").
const B13: [f64; 14] = [
    64_764_752_532_480_000.0,
    32_382_376_266_240_000.0,
    7_771_770_303_897_600.0,
    1_187_353_796_428_800.0,
    129_060_195_264_000.0,
    10_559_470_521_600.0,
    670_442_572_800.0,
    33_522_128_640.0,
    1_323_241_920.0,
    40_840_800.0,
    960_960.0,
    16_380.0,
    182.0,
    1.0,
];
const B9: [f64; 10] = [
    17_643_225_600.0,
    8_821_612_800.0,
    2_075_673_600.0,
    302_702_400.0,
    30_270_240.0,
    2_162_160.0,
    110_880.0,
    3_960.0,
    90.0,
    1.0,
];
const B7: [f64; 8] = [
    17_297_280.0,
    8_648_640.0,
    1_995_840.0,
    277_200.0,
    25_200.0,
    1_512.0,
    56.0,
    1.0,
];
const B5: [f64; 6] = [30_240.0, 15_120.0, 3_360.0, 420.0, 30.0, 1.0];
const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
/// θ_m for m = 3, 5, 7, 9, 13 (Higham 2005, Table 2.3).
const THETA: [f64; 5] = [
    1.495_585_217_958_292e-2,
    2.539_398_330_063_23e-1,
    9.504_178_996_162_932e-1,
    2.097_847_961_257_068,
    5.371_920_351_148_152,
];

/// Matrix exponential e^A (see module doc for the algorithm).
///
/// # Panics
/// If `a` is not square. Non-finite entries, or a 1-norm that overflows, give a NaN
/// matrix; use [`try_expm`] for an error instead of either.
pub fn expm(a: &DMatrix<f64>) -> DMatrix<f64> {
    assert!(
        a.is_square(),
        "expm: matrix is {}x{}, expected square",
        a.nrows(),
        a.ncols()
    );
    if !a.iter().all(|v| v.is_finite()) {
        return DMatrix::from_element(a.nrows(), a.ncols(), f64::NAN);
    }
    expm_finite(a).unwrap_or_else(|_| DMatrix::from_element(a.nrows(), a.ncols(), f64::NAN))
}

/// Matrix exponential e^A with input validation: errors for non-square or
/// non-finite input and for a result that overflows.
pub fn try_expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, ExpmError> {
    if !a.is_square() {
        return Err(ExpmError::NotSquare {
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    if let Some((row, col, value)) = crate::shape::first_non_finite(a) {
        return Err(ExpmError::NotFinite { row, col, value });
    }
    let e = expm_finite(a)?;
    if !e.iter().all(|v| v.is_finite()) {
        return Err(ExpmError::Overflow { norm1: norm1(a) });
    }
    Ok(e)
}

/// e^A for a matrix with finite entries (balanced when that lowers the norm).
fn expm_finite(a: &DMatrix<f64>) -> Result<DMatrix<f64>, ExpmError> {
    let n = a.nrows();
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let bal = balance_matrix(a);
    let (nrm_bal, nrm) = (norm1(&bal.a), norm1(a));
    let use_bal = nrm_bal < nrm;
    let e = if use_bal {
        expm_unbalanced(&bal.a, nrm_bal)?
    } else {
        expm_unbalanced(a, nrm)?
    };
    Ok(if use_bal {
        // e^A = D e^Â D⁻¹: entry (i, j) times d_i / d_j (exact, powers of two).
        DMatrix::from_fn(n, n, |i, j| e[(i, j)] * bal.scale[i] / bal.scale[j])
    } else {
        e
    })
}

/// Evaluates Σ_k coef[k] · P_k, where P_k are given matrix powers (P_0 = I implicit).
fn lincomb(n: usize, c0: f64, terms: &[(f64, &DMatrix<f64>)]) -> DMatrix<f64> {
    let mut s = DMatrix::from_diagonal_element(n, n, c0);
    for (c, p) in terms {
        s += *p * *c;
    }
    s
}

/// e^A by Padé approximation and scaling and squaring; `nrm` = ‖A‖₁.
fn expm_unbalanced(a: &DMatrix<f64>, nrm: f64) -> Result<DMatrix<f64>, ExpmError> {
    let n = a.nrows();
    if !nrm.is_finite() {
        return Err(ExpmError::NormOverflow { max_abs: a.amax() });
    }
    // Small norms: a low-degree approximant without scaling.
    if nrm <= THETA[3] {
        let a2 = a * a;
        let (u, v) = if nrm <= THETA[0] {
            let b = &B3;
            let u = a * lincomb(n, b[1], &[(b[3], &a2)]);
            let v = lincomb(n, b[0], &[(b[2], &a2)]);
            (u, v)
        } else if nrm <= THETA[1] {
            let b = &B5;
            let a4 = &a2 * &a2;
            let u = a * lincomb(n, b[1], &[(b[3], &a2), (b[5], &a4)]);
            let v = lincomb(n, b[0], &[(b[2], &a2), (b[4], &a4)]);
            (u, v)
        } else if nrm <= THETA[2] {
            let b = &B7;
            let a4 = &a2 * &a2;
            let a6 = &a4 * &a2;
            let u = a * lincomb(n, b[1], &[(b[3], &a2), (b[5], &a4), (b[7], &a6)]);
            let v = lincomb(n, b[0], &[(b[2], &a2), (b[4], &a4), (b[6], &a6)]);
            (u, v)
        } else {
            let b = &B9;
            let a4 = &a2 * &a2;
            let a6 = &a4 * &a2;
            let a8 = &a6 * &a2;
            let u = a * lincomb(
                n,
                b[1],
                &[(b[3], &a2), (b[5], &a4), (b[7], &a6), (b[9], &a8)],
            );
            let v = lincomb(
                n,
                b[0],
                &[(b[2], &a2), (b[4], &a4), (b[6], &a6), (b[8], &a8)],
            );
            (u, v)
        };
        return Ok(pade_solve(u, v));
    }
    // Scaling and squaring with r_13; s ≤ MAX_SQUARINGS for the finite nrm checked above.
    let s = ((nrm / THETA[4]).log2().ceil()).clamp(0.0, f64::from(MAX_SQUARINGS)) as u32;
    let f = 0.5f64.powi(s as i32);
    // Powers of the scaled matrix (f is a power of two, so (fA)² = f²A² exactly, without
    // the overflow of A² or the underflow of f² that s > 537 would bring).
    let a1 = a * f;
    let a2 = &a1 * &a1;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let b = &B13;
    let inner_u = lincomb(n, 0.0, &[(b[13], &a6), (b[11], &a4), (b[9], &a2)]);
    let u = &a1 * (&a6 * inner_u + lincomb(n, b[1], &[(b[7], &a6), (b[5], &a4), (b[3], &a2)]));
    let inner_v = lincomb(n, 0.0, &[(b[12], &a6), (b[10], &a4), (b[8], &a2)]);
    let v = &a6 * inner_v + lincomb(n, b[0], &[(b[6], &a6), (b[4], &a4), (b[2], &a2)]);
    let mut r = pade_solve(u, v);
    for _ in 0..s {
        let next = &r * &r;
        // A fixed point stays one (the remaining squarings are exact no-ops), and a
        // non-finite entry never becomes finite again: both end the loop early.
        let done = next == r || !next.iter().all(|v| v.is_finite());
        r = next;
        if done {
            break;
        }
    }
    Ok(r)
}

/// r_m = (V − U)⁻¹ (V + U). q_m(A) = V − U is well conditioned for ‖A‖ ≤ θ_m
/// (Higham 2005, §2), so LU with partial pivoting suffices.
fn pade_solve(u: DMatrix<f64>, v: DMatrix<f64>) -> DMatrix<f64> {
    let p = &v + &u;
    let q = v - u;
    let n = p.nrows();
    q.lu()
        .solve(&p)
        .unwrap_or_else(|| DMatrix::from_element(n, n, f64::NAN))
}

#[cfg(test)]
mod tests {
    use super::*;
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
            let a =
                DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0)) * (2.0 / (n as f64).sqrt());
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
}
