//! Exact zero-order hold of a proportionally damped second-order system, mode by mode.
//!
//! # Problem
//! The system q̈ = −M⁻¹K q − M⁻¹D q̇ + B₂ u (N degrees of freedom, M symmetric positive
//! definite), first-order state x = [q; q̇], the input held over each step. Given its
//! mass-normalized modes Φ (N × N, ΦᵀMΦ = I, ΦᵀKΦ = Ω² = diag(ωᵢ²)) and a damping
//! matrix the modes diagonalize (ΦᵀDΦ = diag(cᵢ), *proportional* damping, e.g. Rayleigh
//! D = αM + βK or modal D = MΦ diag(2ζᵢωᵢ) ΦᵀM), the coordinates η = Ψq, Ψ = ΦᵀM = Φ⁻¹,
//! split the system into N independent oscillators
//!
//! ```text
//! η̈ᵢ + cᵢ η̇ᵢ + ωᵢ² ηᵢ = gᵢ,   g = Ψ B₂ u,
//! ```
//!
//! each with its own closed-form ZOH over h ([`oscillator_zoh`]): the 2×2 transition
//! e^{Aᵢh} and the response Γᵢ = ∫₀ʰ e^{Aᵢs} ds [0; 1] to a unit held force, exact for
//! under-, critically and over-damped modes. One step of [`ModalZohStepper`] is
//! x ← blockdiag(Φ, Φ) · (per-mode update of (Ψq, Ψq̇) with g = G u), G = Ψ B₂: three
//! products with N × N or N × m matrices, O(N² + N m), and a new step size costs O(N)
//! (nothing like the (2N + m)³ exponential of the dense [`crate::discretize::ZohStepper`]).
//! The state stays the physical x, so the stepper is a drop-in for the dense one.
//!
//! # The oscillator's closed forms
//! With σ = c/2, ζ = σ/ω and ρ = h·max|λ| (λ the roots of λ² + cλ + ω²):
//! * ρ ≤ 1: the Taylor series of e^{Ah} and of Γ (30 terms; in the basis [η; η̇/ω] the
//!   matrix Ah has norm ≤ 2ρ, so the truncation error is below 2³⁰/30! ≈ 4e-24);
//! * ζ < 1: e^{Ah} = e^{−σh}[cos(ω_d h) I + sin(ω_d h)/ω_d (A + σI)], ω_d = ω√(1 − ζ²);
//! * ζ ≥ 1, μh ≤ 1 (μ = ω√(ζ² − 1)): the same with cosh, sinh(μh)/μ (= h at ζ = 1);
//! * ζ ≥ 1, μh > 1: the two real exponentials e^{λ_s h}, e^{λ_f h}, λ_f = −(σ + μ),
//!   λ_s = −ω²/(σ + μ) (no cancellation in σ − μ), which never overflow.
//!
//! Γ = [(1 − E₁₁)/ω²; E₁₂] (integrate the oscillator's equation over the step); outside
//! the series regime 1 − E₁₁ is written without cancellation: 2 sin²(ω_d h/2) −
//! C·expm1(−σh) − e^{−σh}σ S (−2 sinh² near critical damping), and from expm1 of both
//! exponents when the over-damped E₁₁ > 1/2.
//!
//! # Modes and checks
//! A symmetric eigensolver's eigenvalues are accurate to ε‖K̃‖ in absolute terms, so
//! the lowest mode's ω₁² only to ε(ω_max/ω₁)² relative (5e-6 for a 200-element beam),
//! while the products K̂ = ΦᵀKΦ are accurate to far less. [`ModalZohStepper::new`]
//! therefore refines the given modes by a first-order perturbation step,
//! Φ ← Φ(I + E), Eᵢⱼ = K̂ᵢⱼ/(K̂ⱼⱼ − K̂ᵢᵢ) (skipped where that is not small: close
//! frequencies), after which the couplings left are second order (repeated while that
//! helps, at most three times), scales the modes to unit modal mass, and takes
//! ωᵢ² = (ΦᵀKΦ)ᵢᵢ, cᵢ = (ΦᵀDΦ)ᵢᵢ in the refined basis. It then checks
//! * that the refined modes diagonalize M and K: every |aᵢⱼ|/√(aᵢᵢaⱼⱼ) ≤ √ε, otherwise
//!   [`ModalZohError::NotDiagonalized`];
//! * that the damping is proportional: in the given basis every
//!   |dᵢⱼ| ≤ τ·max(√(dᵢᵢdⱼⱼ), √(ωᵢωⱼ)), τ = max(√ε, 2ε_Φ), where ε_Φ is how far the
//!   given modes are from diagonalizing M and K (the same measure). Rayleigh damping
//!   αM + βK stays within max(ε_M, ε_K) by Cauchy–Schwarz, modal damping built from the
//!   same modes within rounding, while a damping that is not proportional couples modes
//!   at the level of their damping ratios. Otherwise [`ModalZohError::NotProportional`],
//!   and the caller steps with the dense ZOH instead.
//!
//! The tests compare the stepper with the dense exponential of the same system.

use std::sync::Arc;

use nalgebra::{DMatrix, DMatrixView, DVector};

use crate::discretize::{DiscretizeError, StepCache};
use crate::shape::{expect_finite, expect_shape, NonFinite, ShapeMismatch};

/// Error building a [`ModalZohStepper`] or an [`oscillator_zoh`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModalZohError {
    /// A matrix has the wrong shape (`M`, `K`, `D`, `Phi`, `B2`).
    #[error("modal zoh: {0}")]
    DimensionMismatch(#[from] ShapeMismatch),
    /// A matrix or vector entry is NaN or infinite (`M`, `K`, `D`, `Phi` or `B2`).
    #[error("modal zoh: {0}")]
    NotFinite(#[from] NonFinite),
    /// An oscillator with ω ≤ 0, ω² beyond double range, or damping c < 0 or not finite
    /// (for a stepper: beyond rounding).
    #[error(
        "modal zoh: mode {mode} has omega = {omega}, damping c = {c}: needs omega > 0, c >= 0"
    )]
    InvalidMode {
        /// The mode (0-based; 0 for a single oscillator).
        mode: usize,
        /// Its angular frequency.
        omega: f64,
        /// Its damping coefficient c = 2ζω.
        c: f64,
    },
    /// The step is not finite and positive, or h·max|λ| is beyond double range.
    #[error(transparent)]
    Step(#[from] DiscretizeError),
    /// The refined modes still couple through `M` or `K` by more than √ε (an
    /// eigensolver's modes too far from the system's, or repeated frequencies).
    #[error("modal zoh: the modes do not diagonalize {matrix}: coupling {ratio:e} > sqrt(eps)")]
    NotDiagonalized {
        /// `M` or `K`.
        matrix: &'static str,
        /// The largest |aᵢⱼ| / √(aᵢᵢ aⱼⱼ).
        ratio: f64,
    },
    /// ΦᵀDΦ is not diagonal to rounding: the damping couples modes `i` and `j`.
    #[error(
        "modal zoh: the damping couples modes {i} and {j} (|Phi^T D Phi|_ij = {coupling:e}, \
         {ratio:e} of its scale): not proportional damping"
    )]
    NotProportional {
        /// One mode.
        i: usize,
        /// The other.
        j: usize,
        /// The entry (ΦᵀDΦ)ᵢⱼ.
        coupling: f64,
        /// |dᵢⱼ| / max(√(ωᵢωⱼ), √(dᵢᵢdⱼⱼ)), above the tolerance of the module doc.
        ratio: f64,
    },
}

/// The exact ZOH of one oscillator η̈ + c η̇ + ω² η = g over a step h:
/// [η; η̇]⁺ = `ad` [η; η̇] + `gamma` g.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OscillatorZoh {
    /// e^{Ah}, A = [0 1; −ω² −c], row-major.
    pub ad: [[f64; 2]; 2],
    /// ∫₀ʰ e^{As} ds [0; 1].
    pub gamma: [f64; 2],
}

impl OscillatorZoh {
    /// One step of the state `z` = [η, η̇] under the held force `g`.
    pub fn step(&self, z: [f64; 2], g: f64) -> [f64; 2] {
        let a = &self.ad;
        [
            a[0][0] * z[0] + a[0][1] * z[1] + self.gamma[0] * g,
            a[1][0] * z[0] + a[1][1] * z[1] + self.gamma[1] * g,
        ]
    }
}

/// At most this many refinement steps of the modes (each squares the coupling; one is
/// enough for an eigensolver's modes).
const REFINEMENTS: usize = 3;

/// A coupling through K this small (1000 ε) needs no refinement.
const REFINED: f64 = 1e3 * f64::EPSILON;

/// I + E, Eᵢⱼ = K̂ᵢⱼ / (K̂ⱼⱼ − K̂ᵢᵢ): the first-order turn of nearly-modal coordinates
/// that diagonalizes K̂ (left out where it is not small, i.e. close frequencies).
fn correction(khat: &DMatrix<f64>) -> DMatrix<f64> {
    let n = khat.nrows();
    let mut e = DMatrix::identity(n, n);
    for j in 0..n {
        for i in 0..n {
            let gap = khat[(j, j)] - khat[(i, i)];
            let kij = 0.5 * (khat[(i, j)] + khat[(j, i)]);
            if i != j && kij.abs() <= 0.1 * gap.abs() {
                e[(i, j)] = kij / gap;
            }
        }
    }
    e
}

/// Number of Taylor terms of the ρ ≤ 1 regime (see the module doc).
const TAYLOR_TERMS: usize = 30;

/// The exact zero-order hold of η̈ + c η̇ + ω² η = g over h (module doc: the four
/// regimes). Errors: [`ModalZohError::Step`] for h ≤ 0 or not finite (or h·max|λ|
/// beyond double range), [`ModalZohError::InvalidMode`] for ω ≤ 0 or c < 0.
pub fn oscillator_zoh(omega: f64, c: f64, h: f64) -> Result<OscillatorZoh, ModalZohError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(DiscretizeError::InvalidStep { h }.into());
    }
    let w2 = omega * omega;
    if !(omega > 0.0 && w2.is_finite() && c >= 0.0 && c.is_finite()) {
        return Err(ModalZohError::InvalidMode { mode: 0, omega, c });
    }
    let sigma = 0.5 * c;
    let zeta = sigma / omega;
    // μ = ω√(ζ² − 1) for ζ ≥ 1; max|λ| = σ + μ there, ω otherwise.
    let mu = if zeta >= 1.0 {
        omega * ((zeta - 1.0) * (zeta + 1.0)).sqrt()
    } else {
        0.0
    };
    let rho = if zeta >= 1.0 {
        (sigma + mu) * h
    } else {
        omega * h
    };
    if !rho.is_finite() {
        return Err(DiscretizeError::StepTooLong { h }.into());
    }
    if rho <= 1.0 {
        return Ok(taylor(w2, c, h));
    }
    let (e11, e12, e22, one_minus_e11) = if zeta < 1.0 || mu * h <= 1.0 {
        // e^{−σh}[C I + S (A + σI)]: C = cos/cosh θ, S = sin θ/ω_d or sinh θ/μ.
        let ex = (-sigma * h).exp();
        let m1 = (-sigma * h).exp_m1();
        let (cc, s, one_minus_c) = if zeta < 1.0 {
            let wd = omega * ((1.0 - zeta) * (1.0 + zeta)).sqrt();
            let th = wd * h;
            let s = if th == 0.0 { h } else { h * (th.sin() / th) };
            (th.cos(), s, 2.0 * (0.5 * th).sin().powi(2))
        } else {
            let th = mu * h;
            let s = if th == 0.0 { h } else { h * (th.sinh() / th) };
            (th.cosh(), s, -2.0 * (0.5 * th).sinh().powi(2))
        };
        let e11 = ex * (cc + sigma * s);
        let e22 = ex * (cc - sigma * s);
        (e11, ex * s, e22, one_minus_c - m1 * cc - ex * sigma * s)
    } else {
        let lf = -(sigma + mu);
        let ls = -w2 / (sigma + mu);
        let (e1, e2) = ((ls * h).exp(), (lf * h).exp());
        let two_mu = 2.0 * mu;
        let e11 = (-lf * e1 + ls * e2) / two_mu;
        let one_minus = if e11 <= 0.5 {
            1.0 - e11
        } else {
            (lf * (ls * h).exp_m1() - ls * (lf * h).exp_m1()) / two_mu
        };
        (
            e11,
            (e1 - e2) / two_mu,
            (ls * e1 - lf * e2) / two_mu,
            one_minus,
        )
    };
    Ok(OscillatorZoh {
        ad: [[e11, e12], [-w2 * e12, e22]],
        gamma: [one_minus_e11 / w2, e12],
    })
}

/// The ρ ≤ 1 regime: e^{Ah} = Σ (Ah)ᵏ/k!, Γ = h Σ (Ah)ᵏ e₂/(k+1)!, by columns.
fn taylor(w2: f64, c: f64, h: f64) -> OscillatorZoh {
    let mul = |v: [f64; 2]| [h * v[1], h * (-w2 * v[0] - c * v[1])];
    let (mut v, mut w) = ([1.0, 0.0], [0.0, 1.0]); // (Ah)ᵏ e₁ / k!, (Ah)ᵏ e₂ / k!
    let (mut col1, mut col2, mut gamma) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    for k in 0..TAYLOR_TERMS {
        let g = 1.0 / (k as f64 + 1.0); // (Ah)ᵏ e₂/(k+1)! = w_k/(k+1)
        for r in 0..2 {
            col1[r] += v[r];
            col2[r] += w[r];
            gamma[r] += w[r] * g;
        }
        let next = 1.0 / (k as f64 + 1.0);
        v = mul(v).map(|x| x * next);
        w = mul(w).map(|x| x * next);
    }
    OscillatorZoh {
        ad: [[col1[0], col2[0]], [col1[1], col2[1]]],
        gamma: [h * gamma[0], h * gamma[1]],
    }
}

/// The per-mode pairs of one step size.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalZoh {
    /// The step h.
    pub h: f64,
    /// One [`OscillatorZoh`] per mode.
    pub modes: Vec<OscillatorZoh>,
}

/// The modal ZOH stepper x ← x(t + h) of q̈ = −M⁻¹K q − M⁻¹D q̇ + B₂ u, x = [q; q̇]
/// (see the module doc), with a per-step-size cache like
/// [`crate::discretize::ZohStepper`]'s. Cloning is cheap: the matrices are shared.
#[derive(Debug, Clone)]
pub struct ModalZohStepper {
    /// Φ, N × N.
    phi: Arc<DMatrix<f64>>,
    /// Ψ = ΦᵀM = Φ⁻¹, N × N.
    psi: Arc<DMatrix<f64>>,
    /// G = Ψ B₂, N × m.
    g: Arc<DMatrix<f64>>,
    omega: Arc<[f64]>,
    /// cᵢ = (ΦᵀDΦ)ᵢᵢ.
    damping: Arc<[f64]>,
    /// The per-mode pairs of the last step sizes.
    cache: StepCache<ModalZoh>,
    /// Scratch: the modal coordinates [η η̇] (N × 2), the modal forces, the next x.
    eta: DMatrix<f64>,
    force: DVector<f64>,
    next: DVector<f64>,
}

impl ModalZohStepper {
    /// A stepper from the mass `m`, stiffness `k` and damping `d` (N × N), approximate
    /// mass-normalized modes `phi` (N × N, columns; a symmetric eigensolver's), and the
    /// acceleration input matrix `b2` (N × m: q̈ = … + B₂ u); keeps the pairs of the last
    /// `capacity` step sizes (at least one). Checks shapes and finiteness, refines the
    /// modes (module doc), and checks that they diagonalize M, K and `d`.
    pub fn new(
        m: &DMatrix<f64>,
        k: &DMatrix<f64>,
        d: &DMatrix<f64>,
        phi: &DMatrix<f64>,
        b2: &DMatrix<f64>,
        capacity: usize,
    ) -> Result<Self, ModalZohError> {
        let n = m.nrows();
        expect_shape("M", m, n, n)?;
        expect_shape("K", k, n, n)?;
        expect_shape("D", d, n, n)?;
        expect_shape("Phi", phi, n, n)?;
        expect_shape("B2", b2, n, b2.ncols())?;
        expect_finite("M", m)?;
        expect_finite("K", k)?;
        expect_finite("D", d)?;
        expect_finite("Phi", phi)?;
        expect_finite("B2", b2)?;
        // How well the given modes diagonalize M, K and D.
        // Products through matrixmultiply's blocked kernel (Φᵀ copied once), not tr_mul's
        // column dot products.
        let phit = phi.transpose();
        let k0 = &phit * (k * phi);
        let m0 = &phit * (m * phi);
        let d0 = &phit * (d * phi);
        let coupling_k = coupling(&k0);
        let given = coupling(&m0).max(coupling_k);
        let tol = f64::EPSILON.sqrt().max(2.0 * given);
        check_damping(&d0, &m0, &k0, tol)?;
        // Perturbation steps Φ ← Φ (I + E) while they improve the coupling through K.
        let mut phi = phi.clone();
        let (mut khat, mut worst) = (k0, coupling_k);
        for _ in 0..REFINEMENTS {
            if worst <= REFINED {
                break;
            }
            let next = &phi * correction(&khat);
            let knext = next.transpose() * (k * &next);
            let c = coupling(&knext);
            if c.is_nan() || c >= worst {
                break;
            }
            let stalled = c > 0.1 * worst;
            (phi, khat, worst) = (next, knext, c);
            if stalled {
                break;
            }
        }
        // Unit modal masses: each column scaled by 1/√(φᵢᵀMφᵢ).
        let phit = phi.transpose();
        let mut psi = &phit * m;
        for i in 0..n {
            let mi = psi.row(i).dot(&phi.column(i).transpose());
            let s = 1.0 / mi.sqrt();
            phi.column_mut(i).scale_mut(s);
            psi.row_mut(i).scale_mut(s);
            for j in 0..n {
                khat[(i, j)] *= s;
                khat[(j, i)] *= s;
            }
        }
        let mhat = &psi * &phi;
        let dhat = &phi.transpose() * (d * &phi);
        for (name, mat) in [("M", &mhat), ("K", &khat)] {
            let ratio = coupling(mat);
            if ratio.is_nan() || ratio > f64::EPSILON.sqrt() {
                return Err(ModalZohError::NotDiagonalized {
                    matrix: name,
                    ratio,
                });
            }
        }
        let mut omega = Vec::with_capacity(n);
        let mut damping = Vec::with_capacity(n);
        let cmax = (0..n).map(|i| dhat[(i, i)].abs()).fold(0.0, f64::max);
        for i in 0..n {
            let (w, c) = (khat[(i, i)].sqrt(), dhat[(i, i)]);
            // A negative damping beyond rounding of the largest is no damping matrix.
            if !(w > 0.0 && (w * w).is_finite()) || c < -tol * cmax {
                return Err(ModalZohError::InvalidMode {
                    mode: i,
                    omega: w,
                    c,
                });
            }
            omega.push(w);
            damping.push(c.max(0.0));
        }
        let g = &psi * b2;
        Ok(ModalZohStepper {
            phi: Arc::new(phi),
            psi: Arc::new(psi),
            g: Arc::new(g),
            omega: omega.into(),
            damping: damping.into(),
            cache: StepCache::new(capacity),
            eta: DMatrix::zeros(n, 2),
            force: DVector::zeros(n),
            next: DVector::zeros(2 * n),
        })
    }

    /// Number of states 2N.
    pub fn nstates(&self) -> usize {
        2 * self.phi.nrows()
    }

    /// Number of inputs m.
    pub fn ninputs(&self) -> usize {
        self.g.ncols()
    }

    /// The modes' angular frequencies ωᵢ.
    pub fn omega(&self) -> &[f64] {
        &self.omega
    }

    /// The modes' damping coefficients cᵢ = (ΦᵀDΦ)ᵢᵢ = 2ζᵢωᵢ.
    pub fn damping(&self) -> &[f64] {
        &self.damping
    }

    /// The step sizes whose pairs are cached, most recently used first.
    pub fn cached_steps(&self) -> Vec<f64> {
        self.cache.steps()
    }

    /// The per-mode pairs for step `h`: from the cache (moved to the front), or computed
    /// and cached (evicting the least recently used).
    pub fn discretization(&mut self, h: f64) -> Result<Arc<ModalZoh>, DiscretizeError> {
        let (omega, damping) = (&self.omega, &self.damping);
        self.cache.get_or_make(h, || {
            let modes = omega
                .iter()
                .zip(damping.iter())
                .map(|(&w, &c)| match oscillator_zoh(w, c, h) {
                    Ok(z) => Ok(z),
                    Err(ModalZohError::Step(e)) => Err(e),
                    // ω and c were checked in `new`: only the step can be wrong.
                    Err(_) => Err(DiscretizeError::InvalidStep { h }),
                })
                .collect::<Result<Vec<_>, _>>()?;
            Ok(ModalZoh { h, modes })
        })
    }

    /// One step x ← x(t + h) with `u` held. On any error (bad h, a new state that is not
    /// finite) `x` is unchanged.
    ///
    /// # Panics
    /// If `x` or `u` do not have 2N and m entries (a programming error).
    pub fn step(
        &mut self,
        x: &mut DVector<f64>,
        u: &DVector<f64>,
        h: f64,
    ) -> Result<(), DiscretizeError> {
        assert_eq!(
            x.len(),
            self.nstates(),
            "ModalZohStepper::step: state length"
        );
        assert_eq!(
            u.len(),
            self.ninputs(),
            "ModalZohStepper::step: input length"
        );
        let n = self.phi.nrows();
        if n == 0 {
            return if h.is_finite() && h > 0.0 {
                Ok(())
            } else {
                Err(DiscretizeError::InvalidStep { h })
            };
        }
        let z = self.discretization(h)?;
        // [η η̇] = Ψ [q q̇]: x, stored [q; q̇], is the N × 2 matrix [q q̇].
        let xq = DMatrixView::from_slice(x.as_slice(), n, 2);
        self.eta.gemm(1.0, &*self.psi, &xq, 0.0);
        self.force.gemv(1.0, &*self.g, u, 0.0);
        for (i, mode) in z.modes.iter().enumerate() {
            let [e, ed] = mode.step([self.eta[(i, 0)], self.eta[(i, 1)]], self.force[i]);
            self.eta[(i, 0)] = e;
            self.eta[(i, 1)] = ed;
        }
        {
            let mut next = nalgebra::DMatrixViewMut::from_slice(self.next.as_mut_slice(), n, 2);
            next.gemm(1.0, &*self.phi, &self.eta, 0.0);
        }
        if !self.next.iter().all(|v| v.is_finite()) {
            return Err(DiscretizeError::StateOverflow { h });
        }
        std::mem::swap(x, &mut self.next);
        Ok(())
    }
}

/// The largest off-diagonal coupling |aᵢⱼ| / √(|aᵢᵢ aⱼⱼ|) of a matrix in modal
/// coordinates (0 for a diagonal one; an off-diagonal entry beside a zero diagonal counts
/// as infinite).
fn coupling(a: &DMatrix<f64>) -> f64 {
    let n = a.nrows();
    let mut worst = 0.0f64;
    for j in 0..n {
        for i in 0..j {
            let aij = 0.5 * (a[(i, j)] + a[(j, i)]);
            if aij != 0.0 {
                worst = worst.max(aij.abs() / (a[(i, i)] * a[(j, j)]).abs().sqrt());
            }
        }
    }
    worst
}

/// Whether the modal damping `dm` = ΦᵀDΦ is diagonal to `tol` (module doc): each
/// |dᵢⱼ| ≤ tol · max(√(dᵢᵢdⱼⱼ), √(ωᵢωⱼ)), ωᵢ² = K̂ᵢᵢ/M̂ᵢᵢ.
fn check_damping(
    dm: &DMatrix<f64>,
    mm: &DMatrix<f64>,
    km: &DMatrix<f64>,
    tol: f64,
) -> Result<(), ModalZohError> {
    let n = dm.nrows();
    let w: Vec<f64> = (0..n)
        .map(|i| (km[(i, i)] / mm[(i, i)]).abs().sqrt())
        .collect();
    for j in 0..n {
        for i in 0..j {
            let coupling = 0.5 * (dm[(i, j)] + dm[(j, i)]);
            let cc = (dm[(i, i)].max(0.0) * dm[(j, j)].max(0.0)).sqrt();
            let scale = (w[i] * w[j]).sqrt().max(cc);
            let ratio = coupling.abs() / scale;
            if ratio.is_nan() || ratio > tol {
                return Err(ModalZohError::NotProportional {
                    i,
                    j,
                    coupling,
                    ratio,
                });
            }
        }
    }
    Ok(())
}
