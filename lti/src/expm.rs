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
