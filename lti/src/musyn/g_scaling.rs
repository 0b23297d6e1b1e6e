//! G-scalings of the mixed-μ D,G-K step: a fitted odd `g(ω)` per real
//! channel and the stable system that carries it into the K-step.
//!
//! At a level β the mixed upper bound with real positive `D` and real `G`
//! (Young's form) is
//!
//! ```text
//! σ̄((D M D⁻¹/β − jG)(I + G²)^{-1/2}) ≤ 1   ⇒   μ(M) ≤ β.
//! ```
//!
//! For a real system `G(−ω) = −G(ω)` (the conjugate of a certificate at ω
//! certifies −ω), so per channel `g` is odd. A rational `F` with
//! `F(jω) = j g(ω)` is then para-skew (`F~ = −F`) and cannot be stable: the
//! term `jG` cannot be put into a plant as it stands. What can: the right
//! factor `(I + G²)^{-1/2}` is only fixed up to a unitary (phase) factor per
//! channel, and a phase can be chosen that cancels `F`'s unstable poles.
//! With
//!
//! ```text
//! g(ω) = Σ_k a_k · 2 p_k ω/(p_k² + ω²),   F(s) = Σ_k 2 a_k p_k s/(p_k² − s²) = N(s)/(a(s) a(−s)),
//! ```
//!
//! `a(s) = Π (s + p_k)`, let `e(s)` be the Hurwitz spectral factor of the
//! even polynomial `a² a~² − N²` (positive on the jω axis). Then
//!
//! ```text
//! g_h = a a~/e,  T = N/e   (both stable),   |g_h|² = 1/(1 + g²),   T = j g · g_h,
//! ```
//!
//! and `(D M D⁻¹/β − jG) G_h = D M D⁻¹ G_h/β − T`: a stable input filter
//! `g_h` on the channel and a stable additive term `−T` from its w to its z.
//! `[g_h; T]` is inner (`|g_h|² + |T|² = 1`). `g_h` has the right half-plane
//! zeros `p_k`; it sits outside the feedback loop, so the K-step's internal
//! stability is that of the unscaled loop.
//!
//! **A full G on a repeated real block** ([`MatrixGFit`]). For a real
//! system the optimal `G` of a repeated real block `δI_n` is Hermitian with
//! an odd real part and an even imaginary part; at DC it is purely
//! imaginary (`j·`antisymmetric), a part no per-channel `g` can carry. The
//! fit `Γ(ω) = Σ_k [2p_kω S_k + j 2p_k² Q_k]/(p_k² + ω²)` (`S_k` symmetric,
//! `Q_k` antisymmetric) is `F(jω) = jΓ(ω)` for the para-skew
//! `F(s) = Σ_k [C_k/(s + p_k) + C_kᵀ/(s − p_k)]`, `C_k = −p_k(S_k + Q_k)`.
//! The scalar construction's role is then played by the normalized right
//! coprime factorization `F = N M⁻¹` (`M~M + N~N = I`, both stable; one
//! Riccati equation): `M Mᴴ = (I + Γ²)⁻¹` on the jω axis, so `M` is a
//! valid right factor and `(D M D⁻¹/β − jΓ) M = D M D⁻¹ M/β − N`.

use crate::statespace::StateSpace;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// A fitted odd G-scaling `g(ω) = Σ a_k · 2 p_k ω/(p_k² + ω²)`: each term a
/// bump of height `a_k` at `ω = p_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct GFit {
    /// Bump centres `p_k` [rad/s].
    pub poles: Vec<f64>,
    /// Heights `a_k`.
    pub coeffs: Vec<f64>,
}

/// Errors of the G-scaling realization.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GScalingError {
    /// The fit has no terms or a non-positive or non-finite pole or coefficient.
    #[error("G fit is not admissible: {0}")]
    Inadmissible(String),
    /// The realized `[g_h; T]` does not satisfy its defining identities.
    #[error("G-scaling realization lost accuracy: |g_h|² + |T|² − 1 = {0:.3e} at its centre")]
    Inaccurate(f64),
    /// The Riccati equation of a matrix G's coprime factorization failed.
    #[error("matrix G-scaling factorization failed: {0}")]
    Factorization(String),
}

impl GFit {
    /// `g(ω)`.
    pub fn value(&self, w: f64) -> f64 {
        self.poles
            .iter()
            .zip(&self.coeffs)
            .map(|(&p, &a)| a * 2.0 * p * w / (p * p + w * w))
            .sum()
    }

    /// The stable SISO-in, two-out system `[g_h; T]` (see the module doc),
    /// with `2·len` states.
    pub fn realize(&self) -> Result<StateSpace, GScalingError> {
        let k = self.poles.len();
        if k == 0
            || k != self.coeffs.len()
            || self.poles.iter().any(|p| !(p.is_finite() && *p > 0.0))
            || self.coeffs.iter().any(|a| !a.is_finite())
        {
            return Err(GScalingError::Inadmissible(format!(
                "poles {:?}, coefficients {:?}",
                self.poles, self.coeffs
            )));
        }
        // work in s̃ = s/ω_c (ω_c the geometric mean of the poles): the
        // polynomial coefficients then stay O(1) for poles within decades
        let wc = (self.poles.iter().map(|p| p.ln()).sum::<f64>() / k as f64).exp();
        let pn: Vec<f64> = self.poles.iter().map(|p| p / wc).collect();
        let cn: Vec<f64> = pn
            .iter()
            .zip(&self.coeffs)
            .map(|(p, a)| 2.0 * a * p)
            .collect();
        // polynomials in z = s̃² (ascending coefficients)
        let a2 = pn
            .iter()
            .fold(vec![1.0], |acc, &p| poly_mul(&acc, &[p * p, -1.0]));
        let mut n = vec![0.0; k];
        for (i, &c) in cn.iter().enumerate() {
            let term = pn
                .iter()
                .enumerate()
                .filter(|&(l, _)| l != i)
                .fold(vec![c], |acc, (_, &p)| poly_mul(&acc, &[p * p, -1.0]));
            n = poly_add(&n, &term);
        }
        // q(z) = a2(z)² − z n(z)², monic of degree 2k
        let q = poly_add(
            &poly_mul(&a2, &a2),
            &poly_mul(&[0.0, -1.0], &poly_mul(&n, &n)),
        );
        let roots = monic_roots(&q);
        // e(s̃) = Π (s̃ − s̃_i), s̃_i = −√z_i in the open left half plane
        // (q > 0 on z ≤ 0, so no root is on the negative real axis)
        let e = roots
            .iter()
            .fold(vec![Complex64::new(1.0, 0.0)], |acc, z| {
                cpoly_mul(&acc, &[z.sqrt(), Complex64::new(1.0, 0.0)])
            })
            .into_iter()
            .map(|c| c.re)
            .collect::<Vec<f64>>();
        // numerators in s̃: a a~ = a2(s̃²), N = s̃ n(s̃²)
        let num_gh = in_s_squared(&a2, 0);
        let num_t = in_s_squared(&n, 1);
        let sys = controllable_form(&e, &[num_gh, num_t], wc);
        let at = |w: f64| {
            sys.eval(Complex64::new(0.0, w))
                .map(|h| (h[(0, 0)], h[(1, 0)]))
        };
        let (gh, t) = at(wc).ok_or(GScalingError::Inaccurate(f64::NAN))?;
        let res = gh.norm_sqr() + t.norm_sqr() - 1.0;
        let jg_gh = Complex64::new(0.0, self.value(wc)) * gh;
        if !(res.abs() < 1e-8 && (t - jg_gh).norm() < 1e-8) {
            return Err(GScalingError::Inaccurate(res));
        }
        Ok(sys)
    }
}

fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut r = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

fn cpoly_mul(a: &[Complex64], b: &[Complex64]) -> Vec<Complex64> {
    let mut r = vec![Complex64::new(0.0, 0.0); a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

fn poly_add(a: &[f64], b: &[f64]) -> Vec<f64> {
    (0..a.len().max(b.len()))
        .map(|i| a.get(i).unwrap_or(&0.0) + b.get(i).unwrap_or(&0.0))
        .collect()
}

/// `p(s²)·s^shift` as a polynomial in s.
fn in_s_squared(p: &[f64], shift: usize) -> Vec<f64> {
    let mut r = vec![0.0; 2 * p.len() - 1 + shift];
    for (i, c) in p.iter().enumerate() {
        r[2 * i + shift] = *c;
    }
    r
}

/// Roots of a monic polynomial (ascending coefficients, last = 1): companion
/// eigenvalues, each polished by Newton steps on the polynomial itself.
fn monic_roots(p: &[f64]) -> Vec<Complex64> {
    let m = p.len() - 1;
    let comp = DMatrix::from_fn(m, m, |i, j| {
        if i + 1 == j {
            1.0
        } else if i == m - 1 {
            -p[j] / p[m]
        } else {
            0.0
        }
    });
    let horner = |z: Complex64| {
        let (mut v, mut d) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
        for &c in p.iter().rev() {
            d = d * z + v;
            v = v * z + c;
        }
        (v, d)
    };
    comp.complex_eigenvalues()
        .iter()
        .map(|&z0| {
            let mut z = z0;
            for _ in 0..5 {
                let (v, d) = horner(z);
                if d.norm() == 0.0 {
                    break;
                }
                let step = v / d;
                z -= step;
                if step.norm() <= 1e-15 * z.norm() {
                    break;
                }
            }
            z
        })
        .collect()
}

/// `[num_i(s̃)/e(s̃)]` (e monic, deg num_i ≤ deg e) in controllable canonical
/// form, un-normalised to s = ω_c s̃.
fn controllable_form(e: &[f64], nums: &[Vec<f64>], wc: f64) -> StateSpace {
    let m = e.len() - 1;
    let a = DMatrix::from_fn(m, m, |i, j| {
        if i + 1 == j {
            wc
        } else if i == m - 1 {
            -e[j] * wc
        } else {
            0.0
        }
    });
    let mut b = DMatrix::zeros(m, 1);
    b[(m - 1, 0)] = wc;
    let mut c = DMatrix::zeros(nums.len(), m);
    let mut d = DMatrix::zeros(nums.len(), 1);
    for (r, num) in nums.iter().enumerate() {
        let lead = num.get(m).copied().unwrap_or(0.0);
        d[(r, 0)] = lead;
        for j in 0..m {
            c[(r, j)] = num.get(j).copied().unwrap_or(0.0) - lead * e[j];
        }
    }
    StateSpace::new(a, b, c, d).expect("consistent shapes")
}

/// Every increasing index subset of `0..n` with at most `order` elements,
/// the empty one first, by size.
fn subsets(n: usize, order: usize) -> Vec<Vec<usize>> {
    let mut all: Vec<Vec<usize>> = vec![vec![]];
    let mut last: Vec<Vec<usize>> = vec![vec![]];
    for _ in 0..order.min(n) {
        last = last
            .iter()
            .flat_map(|s| {
                let from = s.last().map_or(0, |l| l + 1);
                (from..n).map(move |i| {
                    let mut t = s.clone();
                    t.push(i);
                    t
                })
            })
            .collect();
        all.extend(last.iter().cloned());
    }
    all
}

/// `Σ_k wt_k r_k²` over the grid: the weighted least-squares cost of a fit, from its
/// squared residual `sq_residual(ω_k, g_k)` at each sample.
fn weighted_cost<T>(
    omega: &[f64],
    g: &[T],
    weights: &[f64],
    sq_residual: impl Fn(f64, &T) -> f64,
) -> f64 {
    omega
        .iter()
        .zip(g)
        .zip(weights)
        .map(|((&w, gk), &wt)| wt * sq_residual(w, gk))
        .sum()
}

/// The least-cost fit of a search over pole subsets (the first of equal costs).
struct BestFit<F> {
    best: Option<(f64, F)>,
}

impl<F> Default for BestFit<F> {
    fn default() -> Self {
        Self { best: None }
    }
}

impl<F> BestFit<F> {
    /// Keeps `fit` when its cost is finite and below the best so far.
    fn offer(&mut self, cost: f64, fit: F) {
        if cost.is_finite() && self.best.as_ref().is_none_or(|(c, _)| cost < *c) {
            self.best = Some((cost, fit));
        }
    }

    /// The best fit, unless it is negligible: its largest modulus `modulus(fit, ω)` on
    /// the grid below 1e-3 (the channel then needs no G).
    fn significant(self, omega: &[f64], modulus: impl Fn(&F, f64) -> f64) -> Option<F> {
        let (_, fit) = self.best?;
        let peak = omega.iter().map(|&w| modulus(&fit, w)).fold(0.0, f64::max);
        (peak >= 1e-3).then_some(fit)
    }
}

/// Fits the odd `g` samples at `omega` (weights `weights`) by at most
/// `order` bumps with centres chosen among `candidates` (weighted linear
/// least squares for each subset; the best subset wins). `None` when the
/// best fit is negligible (`|g| < 1e-3` everywhere on the grid): the channel
/// then needs no G.
pub fn fit_odd(
    omega: &[f64],
    g: &[f64],
    weights: &[f64],
    candidates: &[f64],
    order: usize,
) -> Option<GFit> {
    let basis = |p: f64, w: f64| 2.0 * p * w / (p * p + w * w);
    let mut best = BestFit::default();
    for s in subsets(candidates.len(), order).iter().skip(1) {
        let k = s.len();
        let mut ata = DMatrix::<f64>::zeros(k, k);
        let mut atb = DVector::<f64>::zeros(k);
        for ((&w, &gv), &wt) in omega.iter().zip(g).zip(weights) {
            for (i, &ci) in s.iter().enumerate() {
                let bi = basis(candidates[ci], w);
                atb[i] += wt * bi * gv;
                for (j, &cj) in s.iter().enumerate() {
                    ata[(i, j)] += wt * bi * basis(candidates[cj], w);
                }
            }
        }
        let Some(x) = ata.cholesky().map(|c| c.solve(&atb)) else {
            continue;
        };
        let fit = GFit {
            poles: s.iter().map(|&i| candidates[i]).collect(),
            coeffs: x.iter().copied().collect(),
        };
        let cost = weighted_cost(omega, g, weights, |w, &gv| (fit.value(w) - gv).powi(2));
        best.offer(cost, fit);
    }
    best.significant(omega, |fit, w| fit.value(w).abs())
}

/// A fitted full G-scaling of one repeated real block of `n` channels,
/// `Γ(ω) = jQ₀ + Σ_k [2p_kω S_k + j 2p_k² Q_k]/(p_k² + ω²)` (see the module
/// doc): Hermitian, odd real part, even imaginary part, as a real system's
/// G is. The constant `jQ₀` (the feedthrough `−Q₀` of `F`) costs no states.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixGFit {
    /// Pole centres `p_k` [rad/s] (may be empty: a constant G).
    pub poles: Vec<f64>,
    /// Antisymmetric `Q₀` (n × n): the constant imaginary part.
    pub skew0: DMatrix<f64>,
    /// Symmetric `S_k` (n × n), the odd real part's coefficients.
    pub sym: Vec<DMatrix<f64>>,
    /// Antisymmetric `Q_k` (n × n), the even imaginary part's coefficients.
    pub skew: Vec<DMatrix<f64>>,
}

impl MatrixGFit {
    /// Number of channels n.
    pub fn size(&self) -> usize {
        self.skew0.nrows()
    }

    /// `Γ(ω)` (n × n Hermitian).
    pub fn value(&self, w: f64) -> DMatrix<Complex64> {
        let mut g = self.skew0.map(|v| Complex64::new(0.0, v));
        for ((&p, sk), qk) in self.poles.iter().zip(&self.sym).zip(&self.skew) {
            let den = p * p + w * w;
            let (b, e) = (2.0 * p * w / den, 2.0 * p * p / den);
            g += sk.map(|v| Complex64::new(b * v, 0.0)) + qk.map(|v| Complex64::new(0.0, e * v));
        }
        g
    }

    /// The stable n-in, 2n-out system `[M; N]`, the normalized right coprime
    /// factorization of `F` with `F(jω) = jΓ(ω)` (`2·n·len` states): `M` is
    /// the input filter and `N` the additive term of the scaled plant. With
    /// `F = (A, B, C, D)`, `R = I + DᵀD`, `R̃ = I + DDᵀ` and X the stabilizing
    /// solution of `Ãᵀ X + X Ã − X B R⁻¹ Bᵀ X + Cᵀ R̃⁻¹ C = 0`
    /// (`Ã = A − B R⁻¹ Dᵀ C`), `L = −R⁻¹(BᵀX + DᵀC)`:
    /// `M = (A + BL, B R^{-1/2}, L, R^{-1/2})`, `N = (A + BL, B R^{-1/2}, C + DL, D R^{-1/2})`.
    #[allow(clippy::toplevel_ref_arg)]
    pub fn realize(&self) -> Result<StateSpace, GScalingError> {
        let (n, k) = (self.size(), self.poles.len());
        let ok = |m: &DMatrix<f64>| m.shape() == (n, n) && m.iter().all(|v| v.is_finite());
        if n == 0
            || self.sym.len() != k
            || self.skew.len() != k
            || self.poles.iter().any(|p| !(p.is_finite() && *p > 0.0))
            || !self
                .sym
                .iter()
                .chain(&self.skew)
                .chain([&self.skew0])
                .all(ok)
        {
            return Err(GScalingError::Inadmissible(format!(
                "matrix G fit with {k} poles {:?} on {n} channels",
                self.poles
            )));
        }
        // in s̃ = s/ω_c the state matrix is O(1) for poles within decades
        let wc = match k {
            0 => 1.0,
            _ => (self.poles.iter().map(|p| p.ln()).sum::<f64>() / k as f64).exp(),
        };
        let ns = 2 * n * k;
        let mut a = DMatrix::<f64>::zeros(ns, ns);
        let mut b = DMatrix::<f64>::zeros(ns, n);
        let mut c = DMatrix::<f64>::zeros(n, ns);
        for (i, ((&p, sk), qk)) in self.poles.iter().zip(&self.sym).zip(&self.skew).enumerate() {
            let ck = (sk + qk) * (-p);
            for (half, pole, ckh) in [(0, -p, ck.clone()), (1, p, ck.transpose())] {
                let o = (2 * i + half) * n;
                for r in 0..n {
                    a[(o + r, o + r)] = pole / wc;
                    b[(o + r, r)] = 1.0;
                }
                // C (s I − A)⁻¹ B = C (s̃ I − A/ω_c)⁻¹ B/ω_c
                c.view_mut((0, o), (n, n)).copy_from(&(ckh / wc));
            }
        }
        let d = -&self.skew0;
        let r = DMatrix::<f64>::identity(n, n) + d.transpose() * &d;
        let rt = DMatrix::<f64>::identity(n, n) + &d * d.transpose();
        let (r_inv, rt_inv) = (
            r.clone()
                .try_inverse()
                .ok_or(GScalingError::Inaccurate(f64::NAN))?,
            rt.try_inverse()
                .ok_or(GScalingError::Inaccurate(f64::NAN))?,
        );
        let r_isqrt = {
            let e = r.symmetric_eigen();
            let mut v = e.eigenvectors.clone();
            for (j, &l) in e.eigenvalues.iter().enumerate() {
                v.column_mut(j).scale_mut(1.0 / l.sqrt());
            }
            v * e.eigenvectors.transpose()
        };
        let at = &a - &b * &r_inv * d.transpose() * &c;
        let care = crate::riccati::solve_care(
            &at,
            &(&b * &r_inv * b.transpose()),
            &(c.transpose() * &rt_inv * &c),
        )
        .map_err(|e| GScalingError::Factorization(e.to_string()))?;
        let l = -&r_inv * (b.transpose() * &care.x + d.transpose() * &c);
        let ac = (&a + &b * &l) * wc;
        let cout = nalgebra::stack![l; &c + &d * &l];
        let dout = nalgebra::stack![r_isqrt; &d * &r_isqrt];
        let sys = StateSpace::new(ac, &b * &r_isqrt * wc, cout, dout).expect("consistent shapes");
        // self-check at the centre: [M; N] is inner and N = jΓ M
        let h = sys
            .eval(Complex64::new(0.0, wc))
            .ok_or(GScalingError::Inaccurate(f64::NAN))?;
        let (m, nn) = (h.rows(0, n).into_owned(), h.rows(n, n).into_owned());
        let inner = (m.adjoint() * &m + nn.adjoint() * &nn - DMatrix::identity(n, n)).norm();
        let jg = self.value(wc) * Complex64::new(0.0, 1.0);
        let carry = (&nn - jg * &m).norm() / (1.0 + nn.norm());
        if !(inner < 1e-8 && carry < 1e-8) {
            return Err(GScalingError::Inaccurate(inner.max(carry)));
        }
        Ok(sys)
    }
}

/// Fits Hermitian samples `g[i] = Γ(omega[i])` (n × n, weights `weights`)
/// by a [`MatrixGFit`] with at most `order` poles chosen among `candidates`
/// and the constant `jQ₀` (every entry by weighted linear least squares for
/// each subset, the empty one included; the subset with the lowest weighted
/// Frobenius error wins). `None` when the best fit is negligible (every
/// entry below 1e-3 on the grid).
pub fn fit_hermitian(
    omega: &[f64],
    g: &[DMatrix<Complex64>],
    weights: &[f64],
    candidates: &[f64],
    order: usize,
) -> Option<MatrixGFit> {
    let n = g.first()?.nrows();
    let nc = candidates.len();
    // basis functions: odd b_c (index c), even e_c (index c) and the constant
    // (even index nc)
    let odd = |c: usize, w: f64| {
        let p = candidates[c];
        2.0 * p * w / (p * p + w * w)
    };
    let even = |c: usize, w: f64| match c == nc {
        true => 1.0,
        false => {
            let p = candidates[c];
            2.0 * p * p / (p * p + w * w)
        }
    };
    let gram = |f: &dyn Fn(usize, f64) -> f64, m: usize| {
        DMatrix::from_fn(m, m, |i, j| {
            omega
                .iter()
                .zip(weights)
                .map(|(&w, &wt)| wt * f(i, w) * f(j, w))
                .sum::<f64>()
        })
    };
    let (gram_odd, gram_even) = (gram(&odd, nc), gram(&even, nc + 1));
    // rhs[c][(i, j)]: Σ wt·b_c·Re Γ_ij (i ≤ j), Σ wt·e_c·Im Γ_ji (i > j)
    let rhs: Vec<DMatrix<f64>> = (0..=nc)
        .map(|c| {
            DMatrix::from_fn(n, n, |i, j| {
                omega
                    .iter()
                    .zip(g)
                    .zip(weights)
                    .map(|((&w, gk), &wt)| match (i <= j, c == nc) {
                        (true, true) => 0.0,
                        (true, false) => wt * odd(c, w) * gk[(i, j)].re,
                        (false, _) => wt * even(c, w) * gk[(j, i)].im,
                    })
                    .sum::<f64>()
            })
        })
        .collect();
    let mut best = BestFit::default();
    for s in &subsets(nc, order) {
        let kk = s.len();
        let se: Vec<usize> = std::iter::once(nc).chain(s.iter().copied()).collect();
        let sub = |m: &DMatrix<f64>, idx: &[usize]| {
            DMatrix::from_fn(idx.len(), idx.len(), |i, j| m[(idx[i], idx[j])])
        };
        let co = sub(&gram_odd, s).cholesky();
        let Some(ce) = sub(&gram_even, &se).cholesky() else {
            continue;
        };
        if kk > 0 && co.is_none() {
            continue;
        }
        let mut skew0 = DMatrix::<f64>::zeros(n, n);
        let mut sym = vec![DMatrix::<f64>::zeros(n, n); kk];
        let mut skew = vec![DMatrix::<f64>::zeros(n, n); kk];
        for i in 0..n {
            for j in 0..n {
                if i <= j {
                    if let Some(co) = &co {
                        let x = co.solve(&DVector::from_fn(kk, |l, _| rhs[s[l]][(i, j)]));
                        for l in 0..kk {
                            sym[l][(i, j)] = x[l];
                            sym[l][(j, i)] = x[l];
                        }
                    }
                } else {
                    // Im Γ_ji = q₀[j, i] + Σ e_l Q_l[j, i], all antisymmetric
                    let x = ce.solve(&DVector::from_fn(kk + 1, |l, _| rhs[se[l]][(i, j)]));
                    skew0[(j, i)] = x[0];
                    skew0[(i, j)] = -x[0];
                    for l in 0..kk {
                        skew[l][(j, i)] = x[l + 1];
                        skew[l][(i, j)] = -x[l + 1];
                    }
                }
            }
        }
        let fit = MatrixGFit {
            poles: s.iter().map(|&i| candidates[i]).collect(),
            skew0,
            sym,
            skew,
        };
        let cost = weighted_cost(omega, g, weights, |w, gk| {
            (fit.value(w) - gk).norm_squared()
        });
        best.offer(cost, fit);
    }
    best.significant(omega, |fit, w| {
        fit.value(w).iter().map(|v| v.norm()).fold(0.0, f64::max)
    })
}
