//! Real Schur form with eigenvalue reordering.
//!
//! Every real square A has an orthogonal Z and a quasi-upper-triangular T with
//!
//! ```text
//! A = Z T Zᵀ,
//! ```
//!
//! T having 1×1 blocks (real eigenvalues) and 2×2 blocks in *standard form*
//! [[a, b], [c, a]] with b·c < 0 (eigenvalues a ± j√(−bc)) on its diagonal.
//! The unordered form comes from a Householder Hessenberg reduction (nalgebra)
//! followed by our Francis double-shift QR (`francis_qr`, the small-bulge
//! algorithm of LAPACK `dlahqr` with its deflation test and exceptional shifts;
//! nalgebra's own `Schur` stalls without converging on the scaled Hamiltonians
//! of the beam's H∞ problem). Each 2×2 block is then standardized by one rotation (the algorithm of LAPACK
//! `dlanv2`, which also splits blocks whose eigenvalues are real).
//!
//! **Reordering** (LAPACK `dtrexc`/`dtrsen` strategy, Bai & Demmel, "On swapping
//! diagonal blocks in real Schur form", Linear Algebra Appl. 186, 1993): two
//! adjacent blocks T11 (p×p), T22 (q×q), p, q ∈ {1, 2}, are exchanged by the
//! orthogonal Q of the QR factorization of [−X; I_q], where X solves the small
//! Sylvester equation T11 X − X T22 = T12 (Kronecker form, Gaussian elimination
//! with complete pivoting and tiny pivots perturbed to eps·‖T‖, as `dlasy2` does).
//! Because T [−X; I] = [−X; I] T22, the span of [−X; I] is invariant and
//! Qᵀ [[T11, T12], [0, T22]] Q = [[T22', *], [0, T11']]. The swap is accepted only if
//! the new lower-left block is below 20·eps·‖block‖ (the weak stability test of
//! Bai–Demmel); it is then set to zero and the 2×2 blocks are re-standardized.
//! `ordered_schur(a, select)` bubbles every selected block to the top, so the first
//! k columns of Z span the invariant subspace of the selected eigenvalues (e.g. the
//! stable subspace of a Hamiltonian for a Riccati equation).

use nalgebra::DMatrix;
use num_complex::Complex64;

/// Errors of the Schur routines.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SchurError {
    /// The matrix is not square.
    #[error("schur: matrix is {rows}x{cols}, expected square")]
    NotSquare {
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
    },
    /// The matrix has NaN or infinite entries.
    #[error("schur: matrix has non-finite entries")]
    NotFinite,
    /// The QR iteration did not converge.
    #[error("schur: QR iteration did not converge for a {n}x{n} matrix")]
    NoConvergence {
        /// Dimension.
        n: usize,
    },
    /// A block swap failed the stability test (eigenvalues too close to separate).
    #[error(
        "schur: swapping the blocks at rows {row} (sizes {p}, {q}) is ill-conditioned \
         (residual {residual:e} relative to the block norm)"
    )]
    SwapRejected {
        /// First row of the leading block.
        row: usize,
        /// Size of the leading block.
        p: usize,
        /// Size of the trailing block.
        q: usize,
        /// Relative size of the block that should be zero.
        residual: f64,
    },
}

/// A real Schur decomposition A = Z T Zᵀ with T in standardized quasi-triangular form.
#[derive(Debug, Clone, PartialEq)]
pub struct RealSchur {
    /// Quasi-upper-triangular factor.
    pub t: DMatrix<f64>,
    /// Orthogonal factor.
    pub z: DMatrix<f64>,
}

impl RealSchur {
    /// Eigenvalues in the order of T's diagonal blocks.
    pub fn eigenvalues(&self) -> Vec<Complex64> {
        schur_eigenvalues(&self.t)
    }
}

/// Real Schur decomposition with standardized 2×2 blocks (see module doc).
pub fn real_schur(a: &DMatrix<f64>) -> Result<RealSchur, SchurError> {
    let n = a.nrows();
    if !a.is_square() {
        return Err(SchurError::NotSquare {
            rows: n,
            cols: a.ncols(),
        });
    }
    if !a.iter().all(|v| v.is_finite()) {
        return Err(SchurError::NotFinite);
    }
    if n == 0 {
        return Ok(RealSchur {
            t: DMatrix::zeros(0, 0),
            z: DMatrix::zeros(0, 0),
        });
    }
    let (mut z, mut t) = a.clone().hessenberg().unpack();
    for j in 0..n {
        for i in (j + 2)..n {
            t[(i, j)] = 0.0;
        }
    }
    francis_qr(&mut t, &mut z)?;
    // Clean the strictly-below-subdiagonal part (exact zeros in theory).
    for j in 0..n {
        for i in (j + 2)..n {
            t[(i, j)] = 0.0;
        }
    }
    // Standardize all 2×2 blocks.
    let mut j = 0;
    while j + 1 < n {
        if t[(j + 1, j)] != 0.0 {
            standardize_block(&mut t, &mut z, j);
            j += if t[(j + 1, j)] != 0.0 { 2 } else { 1 };
        } else {
            j += 1;
        }
    }
    Ok(RealSchur { t, z })
}

/// Householder vector of LAPACK `dlarfg` for a vector of length 2 or 3:
/// returns (β, τ) and overwrites `v[1..]` with the scaled tail, so that
/// (I − τ [1; v₁..]ᵀ[1; v₁..]) [α; x] = [β; 0].
fn householder3(v: &mut [f64; 3], len: usize) -> (f64, f64) {
    let alpha = v[0];
    let xnorm = if len == 3 {
        v[1].hypot(v[2])
    } else {
        v[1].abs()
    };
    if xnorm == 0.0 {
        return (alpha, 0.0);
    }
    let beta = -alpha.hypot(xnorm).copysign(alpha);
    let tau = (beta - alpha) / beta;
    let scale = 1.0 / (alpha - beta);
    for x in v.iter_mut().take(len).skip(1) {
        *x *= scale;
    }
    (beta, tau)
}

/// Francis double-shift QR on an upper Hessenberg `h` (n×n, column-major),
/// accumulating the orthogonal transformations into `z` (n×n), in place —
/// the small-bulge algorithm of LAPACK `dlahqr` (Wilkinson/Francis shifts,
/// the Ahues–Tisseur deflation test, exceptional shifts after 10 and 20
/// iterations without deflation, search for two small consecutive
/// subdiagonals to start the bulge). On return `h` is quasi-upper-triangular
/// (2×2 blocks not yet standardized).
fn francis_qr(h: &mut DMatrix<f64>, z: &mut DMatrix<f64>) -> Result<(), SchurError> {
    let n = h.nrows();
    if n <= 1 {
        return Ok(());
    }
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / ulp);
    let itmax = 30 * n.max(10);
    let mut kdefl = 0usize;
    // Active window is rows/cols l..=i; eigenvalues below i have converged.
    let mut i = n - 1;
    loop {
        let mut converged = false;
        let mut l = 0usize;
        for _its in 0..=itmax {
            // 1. Small subdiagonal element → split.
            l = split_point(h, l, i, ulp, smlnum);
            if l > 0 {
                h[(l, l - 1)] = 0.0;
            }
            // 2. One or two eigenvalues have converged.
            if l + 1 >= i {
                converged = true;
                break;
            }
            kdefl += 1;
            // 3. Shifts.
            let shifts = double_shifts(h, l, i, kdefl);
            // 4. Start of the bulge.
            let (m, v) = bulge_start(h, l, i, shifts, ulp);
            // 5. Double-shift QR sweep (bulge chase) over rows m..=i.
            bulge_chase(h, z, l, m, i, v);
        }
        if !converged {
            return Err(SchurError::NoConvergence { n });
        }
        kdefl = 0;
        if l == 0 {
            return Ok(());
        }
        i = l - 1;
        if i == 0 {
            return Ok(());
        }
    }
}

/// The row `k ≥ l` of the last negligible subdiagonal element `h[k, k−1]` of the
/// active window `l..=i` (`l` when there is none): below `smlnum`, or small
/// against its neighbours by the conservative test of LAPACK's `dlahqr`.
fn split_point(h: &DMatrix<f64>, l: usize, i: usize, ulp: f64, smlnum: f64) -> usize {
    let mut k = i;
    while k > l {
        let hk = h[(k, k - 1)].abs();
        if hk <= smlnum {
            break;
        }
        let mut tst = h[(k - 1, k - 1)].abs() + h[(k, k)].abs();
        if tst == 0.0 {
            if k >= l + 2 {
                tst += h[(k - 1, k - 2)].abs();
            }
            if k < i {
                tst += h[(k + 1, k)].abs();
            }
        }
        if hk <= ulp * tst {
            let ab = hk.max(h[(k - 1, k)].abs());
            let ba = hk.min(h[(k - 1, k)].abs());
            let d = (h[(k - 1, k - 1)] - h[(k, k)]).abs();
            let aa = h[(k, k)].abs().max(d);
            let bb = h[(k, k)].abs().min(d);
            let s = aa + ab;
            if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                break;
            }
        }
        k -= 1;
    }
    k
}

/// The two shifts `(re₁, im₁, re₂, im₂)` of a sweep over `l..=i`: exceptional
/// ones every 10th (`kdefl`) iteration without deflation, else the eigenvalues
/// of the trailing 2×2 block (two real ones: the one closer to `h[i, i]`, twice).
fn double_shifts(h: &DMatrix<f64>, l: usize, i: usize, kdefl: usize) -> (f64, f64, f64, f64) {
    let (h11, h12, h21, h22);
    if kdefl.is_multiple_of(20) {
        let s = h[(i, i - 1)].abs() + h[(i - 1, i - 2)].abs();
        h11 = 0.75 * s + h[(i, i)];
        h12 = -0.4375 * s;
        h21 = s;
        h22 = h11;
    } else if kdefl.is_multiple_of(10) {
        let s = h[(l + 1, l)].abs() + h[(l + 2, l + 1)].abs();
        h11 = 0.75 * s + h[(l, l)];
        h12 = -0.4375 * s;
        h21 = s;
        h22 = h11;
    } else {
        h11 = h[(i - 1, i - 1)];
        h21 = h[(i, i - 1)];
        h12 = h[(i - 1, i)];
        h22 = h[(i, i)];
    }
    let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
    if s == 0.0 {
        return (0.0, 0.0, 0.0, 0.0);
    }
    let (a, b, c, d) = (h11 / s, h12 / s, h21 / s, h22 / s);
    let tr = (a + d) / 2.0;
    let det = (a - tr) * (d - tr) - b * c;
    let rtdisc = det.abs().sqrt();
    if det >= 0.0 {
        (tr * s, rtdisc * s, tr * s, -rtdisc * s)
    } else {
        // Two real shifts: use the one closer to h22 twice.
        let (r1, r2) = (tr + rtdisc, tr - rtdisc);
        let r = if (r1 - d).abs() <= (r2 - d).abs() {
            r1
        } else {
            r2
        };
        (r * s, 0.0, r * s, 0.0)
    }
}

/// The row `m` where the sweep's bulge starts (two consecutive small
/// subdiagonal elements, else `l`) and the first column of the double-shift
/// polynomial there, scaled to unit 1-norm.
fn bulge_start(
    h: &DMatrix<f64>,
    l: usize,
    i: usize,
    (rt1r, rt1i, rt2r, rt2i): (f64, f64, f64, f64),
    ulp: f64,
) -> (usize, [f64; 3]) {
    let mut v = [0.0f64; 3];
    let mut m = i - 2;
    loop {
        let h21s0 = h[(m + 1, m)];
        let s = (h[(m, m)] - rt2r).abs() + rt2i.abs() + h21s0.abs();
        let h21s = h21s0 / s;
        v[0] = h21s * h[(m, m + 1)] + (h[(m, m)] - rt1r) * ((h[(m, m)] - rt2r) / s)
            - rt1i * (rt2i / s);
        v[1] = h21s * (h[(m, m)] + h[(m + 1, m + 1)] - rt1r - rt2r);
        v[2] = h21s * h[(m + 2, m + 1)];
        let s = v[0].abs() + v[1].abs() + v[2].abs();
        for x in v.iter_mut() {
            *x /= s;
        }
        if m == l {
            break;
        }
        let h00 = h[(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
        let h11 =
            v[0].abs() * (h[(m - 1, m - 1)].abs() + h[(m, m)].abs() + h[(m + 1, m + 1)].abs());
        if h00 <= ulp * h11 {
            break;
        }
        m -= 1;
    }
    (m, v)
}

/// The double-shift QR sweep over rows `m..=i` of the window `l..=i`: the
/// bulge started by `v` is chased down by 3×3 (last: 2×2) Householder
/// reflectors, applied to `h` and accumulated into `z`.
fn bulge_chase(
    h: &mut DMatrix<f64>,
    z: &mut DMatrix<f64>,
    l: usize,
    m: usize,
    i: usize,
    mut v: [f64; 3],
) {
    let n = h.nrows();
    for k in m..i {
        let nr = 3.min(i - k + 1);
        if k > m {
            for (r, x) in v.iter_mut().enumerate().take(nr) {
                *x = h[(k + r, k - 1)];
            }
        }
        let (beta, t1) = householder3(&mut v, nr);
        if k > m {
            h[(k, k - 1)] = beta;
            h[(k + 1, k - 1)] = 0.0;
            if k + 2 <= i {
                h[(k + 2, k - 1)] = 0.0;
            }
        } else if m > l {
            // Equivalent to negating h[k, k−1], robust to underflow of v.
            h[(k, k - 1)] *= 1.0 - t1;
        }
        let v2 = v[1];
        let t2 = t1 * v2;
        if nr == 3 {
            let v3 = v[2];
            let t3 = t1 * v3;
            for j in k..n {
                let sum = h[(k, j)] + v2 * h[(k + 1, j)] + v3 * h[(k + 2, j)];
                h[(k, j)] -= sum * t1;
                h[(k + 1, j)] -= sum * t2;
                h[(k + 2, j)] -= sum * t3;
            }
            for j in 0..=(k + 3).min(i) {
                let sum = h[(j, k)] + v2 * h[(j, k + 1)] + v3 * h[(j, k + 2)];
                h[(j, k)] -= sum * t1;
                h[(j, k + 1)] -= sum * t2;
                h[(j, k + 2)] -= sum * t3;
            }
            for j in 0..n {
                let sum = z[(j, k)] + v2 * z[(j, k + 1)] + v3 * z[(j, k + 2)];
                z[(j, k)] -= sum * t1;
                z[(j, k + 1)] -= sum * t2;
                z[(j, k + 2)] -= sum * t3;
            }
        } else {
            for j in k..n {
                let sum = h[(k, j)] + v2 * h[(k + 1, j)];
                h[(k, j)] -= sum * t1;
                h[(k + 1, j)] -= sum * t2;
            }
            for j in 0..=i {
                let sum = h[(j, k)] + v2 * h[(j, k + 1)];
                h[(j, k)] -= sum * t1;
                h[(j, k + 1)] -= sum * t2;
            }
            for j in 0..n {
                let sum = z[(j, k)] + v2 * z[(j, k + 1)];
                z[(j, k)] -= sum * t1;
                z[(j, k + 1)] -= sum * t2;
            }
        }
    }
}

/// Size (1 or 2) of the diagonal block of quasi-triangular `t` starting at row `j`.
pub fn block_size(t: &DMatrix<f64>, j: usize) -> usize {
    if j + 1 < t.nrows() && t[(j + 1, j)] != 0.0 {
        2
    } else {
        1
    }
}

/// Eigenvalues of a standardized quasi-triangular matrix, in diagonal-block order
/// (a complex pair as a + j·ω, a − j·ω).
pub fn schur_eigenvalues(t: &DMatrix<f64>) -> Vec<Complex64> {
    let n = t.nrows();
    let mut out = Vec::with_capacity(n);
    let mut j = 0;
    while j < n {
        if block_size(t, j) == 2 {
            let (re, im) = block_eig(t, j);
            out.push(Complex64::new(re, im));
            out.push(Complex64::new(re, -im));
            j += 2;
        } else {
            out.push(Complex64::new(t[(j, j)], 0.0));
            j += 1;
        }
    }
    out
}

/// (Re, |Im|) of the eigenvalues of the 2×2 block at row j. For a standardized block
/// a ± j√|bc|; computed from the trace and determinant otherwise.
fn block_eig(t: &DMatrix<f64>, j: usize) -> (f64, f64) {
    let (a, b, c, d) = (t[(j, j)], t[(j, j + 1)], t[(j + 1, j)], t[(j + 1, j + 1)]);
    let p = 0.5 * (a - d);
    let disc = p * p + b * c;
    let re = 0.5 * (a + d);
    if disc < 0.0 {
        (re, (-disc).sqrt())
    } else {
        (re, 0.0)
    }
}

/// Applies the rotation R = [[cs, −sn], [sn, cs]] as T ← Rᵀ T R on rows/columns
/// (j, j+1) and Z ← Z R.
fn apply_rotation(t: &mut DMatrix<f64>, z: &mut DMatrix<f64>, j: usize, cs: f64, sn: f64) {
    let n = t.nrows();
    for k in 0..n {
        let (x, y) = (t[(j, k)], t[(j + 1, k)]);
        t[(j, k)] = cs * x + sn * y;
        t[(j + 1, k)] = -sn * x + cs * y;
    }
    for k in 0..n {
        let (x, y) = (t[(k, j)], t[(k, j + 1)]);
        t[(k, j)] = cs * x + sn * y;
        t[(k, j + 1)] = -sn * x + cs * y;
    }
    for k in 0..z.nrows() {
        let (x, y) = (z[(k, j)], z[(k, j + 1)]);
        z[(k, j)] = cs * x + sn * y;
        z[(k, j + 1)] = -sn * x + cs * y;
    }
}

/// Standardizes the 2×2 block at rows (j, j+1) (LAPACK `dlanv2` logic): either
/// upper triangular with real eigenvalues, or equal diagonal with b·c < 0.
fn standardize_block(t: &mut DMatrix<f64>, z: &mut DMatrix<f64>, j: usize) {
    let (mut a, mut b, mut c, mut d) = (t[(j, j)], t[(j, j + 1)], t[(j + 1, j)], t[(j + 1, j + 1)]);
    let eps = f64::EPSILON;
    let (cs, sn);
    if c == 0.0 {
        return;
    } else if b == 0.0 {
        // Swap rows and columns.
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && b.signum() != c.signum() {
        return;
    } else {
        let temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let zz = p / scale * p + bcmax / scale * bcmis;
        if zz >= 4.0 * eps {
            // Real eigenvalues: triangularize.
            let zq = p + (scale.sqrt() * zz.sqrt()).copysign(p);
            a = d + zq;
            d -= bcmax / zq * bcmis;
            let tau = c.hypot(zq);
            cs = zq / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex or nearly equal real eigenvalues: make the diagonal equal.
            let sigma = b + c;
            let tau = sigma.hypot(temp);
            let mut cs1 = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            let mut sn1 = -(p / (tau * cs1)) * if sigma >= 0.0 { 1.0 } else { -1.0 };
            let aa = a * cs1 + b * sn1;
            let bb = -a * sn1 + b * cs1;
            let cc = c * cs1 + d * sn1;
            let dd = -c * sn1 + d * cs1;
            a = aa * cs1 + cc * sn1;
            b = bb * cs1 + dd * sn1;
            c = -aa * sn1 + cc * cs1;
            d = -bb * sn1 + dd * cs1;
            let mid = 0.5 * (a + d);
            a = mid;
            d = mid;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // Real eigenvalues after all: triangularize.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = (sab * sac).copysign(c);
                        let tau2 = 1.0 / (b + c).abs().sqrt();
                        a = mid + p;
                        d = mid - p;
                        b -= c;
                        c = 0.0;
                        let cs2 = sab * tau2;
                        let sn2 = sac * tau2;
                        let tmp = cs1 * cs2 - sn1 * sn2;
                        sn1 = cs1 * sn2 + sn1 * cs2;
                        cs1 = tmp;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let tmp = cs1;
                    cs1 = -sn1;
                    sn1 = tmp;
                }
            }
            cs = cs1;
            sn = sn1;
        }
    }
    apply_rotation(t, z, j, cs, sn);
    t[(j, j)] = a;
    t[(j, j + 1)] = b;
    t[(j + 1, j)] = c;
    t[(j + 1, j + 1)] = d;
}

/// Solves the (pq)×(pq) system T11 X − X T22 = T12 by Gaussian elimination with
/// complete pivoting, perturbing pivots below `smin` (as LAPACK `dlasy2`).
pub(crate) fn small_sylvester(
    t11: &DMatrix<f64>,
    t22: &DMatrix<f64>,
    t12: &DMatrix<f64>,
    smin: f64,
) -> DMatrix<f64> {
    let (p, q) = (t11.nrows(), t22.nrows());
    let k = p * q;
    // vec (column-major): (I_q ⊗ T11 − T22ᵀ ⊗ I_p) vec X = vec T12.
    let mut m = DMatrix::<f64>::zeros(k, k);
    for jq in 0..q {
        for ip in 0..p {
            let row = jq * p + ip;
            for kp in 0..p {
                m[(row, jq * p + kp)] += t11[(ip, kp)];
            }
            for kq in 0..q {
                m[(row, kq * p + ip)] -= t22[(kq, jq)];
            }
        }
    }
    let mut rhs: Vec<f64> = (0..k).map(|r| t12[(r % p, r / p)]).collect();
    let mut colperm: Vec<usize> = (0..k).collect();
    for s in 0..k {
        // Complete pivoting.
        let (mut bi, mut bj, mut bv) = (s, s, -1.0);
        for i in s..k {
            for j in s..k {
                if m[(i, j)].abs() > bv {
                    bv = m[(i, j)].abs();
                    bi = i;
                    bj = j;
                }
            }
        }
        m.swap_rows(s, bi);
        rhs.swap(s, bi);
        m.swap_columns(s, bj);
        colperm.swap(s, bj);
        if m[(s, s)].abs() < smin {
            m[(s, s)] = smin;
        }
        for i in (s + 1)..k {
            let f = m[(i, s)] / m[(s, s)];
            if f != 0.0 {
                for j in s..k {
                    m[(i, j)] -= f * m[(s, j)];
                }
                rhs[i] -= f * rhs[s];
            }
        }
    }
    let mut y = vec![0.0; k];
    for s in (0..k).rev() {
        let mut v = rhs[s];
        for j in (s + 1)..k {
            v -= m[(s, j)] * y[j];
        }
        y[s] = v / m[(s, s)];
    }
    let mut x = DMatrix::zeros(p, q);
    for (s, &c) in colperm.iter().enumerate() {
        x[(c % p, c / p)] = y[s];
    }
    x
}

/// Full Householder QR of a small k×q matrix: returns the k×k orthogonal Q.
fn full_q(mut m: DMatrix<f64>) -> DMatrix<f64> {
    let (k, q) = m.shape();
    let mut qm = DMatrix::identity(k, k);
    for c in 0..q.min(k - 1) {
        let x = m.view((c, c), (k - c, 1)).clone_owned();
        let alpha = x.norm();
        if alpha == 0.0 {
            continue;
        }
        let mut v = x;
        let sgn = if v[0] >= 0.0 { 1.0 } else { -1.0 };
        v[0] += sgn * alpha;
        let vn2 = v.norm_squared();
        if vn2 == 0.0 {
            continue;
        }
        // m ← H m on rows c.., Q ← Q H on columns c.. with H = I − 2 v vᵀ/‖v‖².
        for j in 0..q {
            let dot: f64 = (0..k - c).map(|i| v[i] * m[(c + i, j)]).sum();
            let f = 2.0 * dot / vn2;
            for i in 0..k - c {
                m[(c + i, j)] -= f * v[i];
            }
        }
        for r in 0..k {
            let dot: f64 = (0..k - c).map(|i| qm[(r, c + i)] * v[i]).sum();
            let f = 2.0 * dot / vn2;
            for i in 0..k - c {
                qm[(r, c + i)] -= f * v[i];
            }
        }
    }
    qm
}

/// Swaps the adjacent diagonal blocks of sizes `p` (at row `j`) and `q` (at row
/// `j + p`) of the standardized quasi-triangular `t`, updating `z` (see module doc).
pub fn swap_blocks(
    t: &mut DMatrix<f64>,
    z: &mut DMatrix<f64>,
    j: usize,
    p: usize,
    q: usize,
) -> Result<(), SchurError> {
    let n = t.nrows();
    let k = p + q;
    assert!(j + k <= n && (1..=2).contains(&p) && (1..=2).contains(&q));
    let blk = t.view((j, j), (k, k)).clone_owned();
    let t11 = blk.view((0, 0), (p, p)).clone_owned();
    let t12 = blk.view((0, p), (p, q)).clone_owned();
    let t22 = blk.view((p, p), (q, q)).clone_owned();
    let bnorm = blk.amax().max(f64::MIN_POSITIVE);
    let eps = f64::EPSILON;
    let smin = (eps * bnorm).max(f64::MIN_POSITIVE / eps);
    let x = small_sylvester(&t11, &t22, &t12, smin);
    let mut mm = DMatrix::zeros(k, q);
    mm.view_mut((0, 0), (p, q)).copy_from(&(-x));
    for i in 0..q {
        mm[(p + i, i)] = 1.0;
    }
    let qm = full_q(mm);
    let swapped = qm.transpose() * &blk * &qm;
    let resid = swapped.view((q, 0), (p, q)).amax() / bnorm;
    let fro = blk.norm().max(f64::MIN_POSITIVE);
    if swapped.view((q, 0), (p, q)).norm() > 20.0 * eps * fro {
        return Err(SchurError::SwapRejected {
            row: j,
            p,
            q,
            residual: resid,
        });
    }
    // Apply to the full T (rows j..j+k right of the block; columns j..j+k
    // above it) and to Z, in place: no allocation per swap (a Riccati
    // solution of order n needs ~n²/4 swaps).
    let mut tmp = [0.0f64; 4];
    for c in (j + k)..n {
        for (r, v) in tmp.iter_mut().enumerate().take(k) {
            *v = t[(j + r, c)];
        }
        for r in 0..k {
            let mut acc = 0.0;
            for (s, v) in tmp.iter().enumerate().take(k) {
                acc += qm[(s, r)] * v;
            }
            t[(j + r, c)] = acc;
        }
    }
    let right_multiply = |m: &mut DMatrix<f64>, rows: usize| {
        let mut tmp = [0.0f64; 4];
        for row in 0..rows {
            for (r, v) in tmp.iter_mut().enumerate().take(k) {
                *v = m[(row, j + r)];
            }
            for r in 0..k {
                let mut acc = 0.0;
                for (s, v) in tmp.iter().enumerate().take(k) {
                    acc += v * qm[(s, r)];
                }
                m[(row, j + r)] = acc;
            }
        }
    };
    right_multiply(t, j);
    let nz = z.nrows();
    right_multiply(z, nz);
    let mut newblk = swapped;
    newblk.view_mut((q, 0), (p, q)).fill(0.0);
    t.view_mut((j, j), (k, k)).copy_from(&newblk);
    // Zero the junk inside the new blocks' lower parts and re-standardize.
    if q == 2 {
        standardize_block(t, z, j);
    } else if k > 1 {
        t[(j + 1, j)] = 0.0;
    }
    if p == 2 {
        standardize_block(t, z, j + q);
    }
    // A 1×1 block on top of the result has no subdiagonal entry besides the new one.
    Ok(())
}

/// Reorders the standardized real Schur form (t, z) in place so that the
/// eigenvalues for which `select` is true come first; returns their count k (the
/// first k columns of z then span their invariant subspace). For a complex pair
/// `select` sees the eigenvalue with positive imaginary part.
pub fn reorder_schur(
    t: &mut DMatrix<f64>,
    z: &mut DMatrix<f64>,
    select: impl Fn(Complex64) -> bool,
) -> Result<usize, SchurError> {
    let n = t.nrows();
    let mut ks = 0;
    let mut i = 0;
    while i < n {
        let bs = block_size(t, i);
        let ev = if bs == 2 {
            let (re, im) = block_eig(t, i);
            Complex64::new(re, im)
        } else {
            Complex64::new(t[(i, i)], 0.0)
        };
        if select(ev) {
            let mut pos = i;
            let cur = bs;
            while pos > ks {
                let prev = if pos >= 2 && t[(pos - 1, pos - 2)] != 0.0 {
                    2
                } else {
                    1
                };
                let start = pos - prev;
                swap_blocks(t, z, start, prev, cur)?;
                pos = start;
                // A 2×2 block may have split into two real eigenvalues on
                // re-standardizing: move its two 1×1 blocks separately from here on.
                if cur == 2 && block_size(t, pos) == 1 {
                    break;
                }
            }
            if cur == 2 && block_size(t, pos) == 1 && pos > ks {
                // Rare: finish moving the split pair one 1×1 block at a time.
                for off in 0..2 {
                    let mut pp = pos + off;
                    while pp > ks + off {
                        let prev = if pp >= 2 && t[(pp - 1, pp - 2)] != 0.0 {
                            2
                        } else {
                            1
                        };
                        swap_blocks(t, z, pp - prev, prev, 1)?;
                        pp -= prev;
                    }
                }
            }
            ks += bs;
        }
        i += bs;
    }
    Ok(ks)
}

/// Real Schur form with the selected eigenvalues on top: returns the decomposition
/// and the number k of selected eigenvalues.
pub fn ordered_schur(
    a: &DMatrix<f64>,
    select: impl Fn(Complex64) -> bool,
) -> Result<(RealSchur, usize), SchurError> {
    let mut s = real_schur(a)?;
    let k = reorder_schur(&mut s.t, &mut s.z, select)?;
    Ok((s, k))
}
