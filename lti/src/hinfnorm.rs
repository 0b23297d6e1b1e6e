//! H∞ norm ‖G‖∞ = sup_ω σ̄(G(jω)) of a stable continuous-time system by the
//! Hamiltonian imaginary-axis algorithm of Boyd–Balakrishnan (1990) and
//! Bruinsma–Steinbuch (1990).
//!
//! For γ > σ̄(D) let `R = DᵀD − γ²I` and form the Hamiltonian
//!
//! ```text
//! H(γ) = [ A − B R⁻¹ Dᵀ C            −B R⁻¹ Bᵀ          ]
//!        [ −Cᵀ C + Cᵀ D R⁻¹ Dᵀ C     −(A − B R⁻¹ Dᵀ C)ᵀ ]
//! ```
//!
//! (Bruinsma–Steinbuch's matrix up to the similarity `diag(I, γI)`):
//! `jω` is an eigenvalue of `H(γ)` iff γ is a singular value
//! of `G(jω)`. The iteration keeps a lower bound `γ_lb` (an attained value of
//! σ̄), tests `γ = (1 + 2·tol)·γ_lb`: if `H(γ)` has no imaginary eigenvalue then
//! ‖G‖∞ < γ and we stop; otherwise the imaginary eigenvalues `jω_1 < … < jω_k`
//! split the axis and σ̄ at the midpoints of the intervals raises `γ_lb`
//! (quadratic convergence). Between two consecutive crossings where σ̄ > γ some
//! midpoint exceeds γ, so "no midpoint exceeds γ" also proves ‖G‖∞ ≤ γ; spurious
//! extra crossings (round-off) only add split points, they never invalidate
//! the bound.
//!
//! Numerics for badly scaled plants (‖A‖ ~ 1e10 with slow poles near 1 rad/s):
//! the state space is balanced first and the Hamiltonian is balanced again
//! before its QR eigenvalue computation; an eigenvalue λ counts as imaginary
//! when `|Re λ| ≤ tol_imag·|λ|`, relative to its own modulus (a threshold
//! relative to ‖H‖ would flag every slow stable pole as imaginary).

use crate::dense;
use crate::freqresp::FreqEvaluator;
use crate::statespace::StateSpace;
use nalgebra::{stack, DMatrix};
use num_complex::Complex64;

/// How many of the least damped poles seed the initial lower bound.
const MAX_POLE_PROBES: usize = 40;

/// Error computing an H∞ norm.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HinfNormError {
    /// A has an eigenvalue with non-negative real part: the H∞ norm is infinite
    /// (or not defined for the L∞ norm we compute).
    #[error("H-infinity norm: system is not stable, eigenvalue {re} + {im}j of A")]
    Unstable {
        /// Real part of the offending eigenvalue.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// The eigenvalue computation (QR iteration) did not converge.
    #[error("H-infinity norm: eigenvalue computation of the {what} did not converge")]
    EigenFailure {
        /// Which matrix.
        what: &'static str,
    },
    /// The bisection did not converge in the iteration budget.
    #[error(
        "H-infinity norm: no convergence after {iterations} iterations (bounds {lower}..{upper})"
    )]
    NoConvergence {
        /// Iterations done.
        iterations: usize,
        /// Lower bound reached.
        lower: f64,
        /// Upper bound (infinite if none proven).
        upper: f64,
    },
    /// An option has an invalid value.
    #[error("H-infinity norm: option `{name}` = {value} is invalid ({why})")]
    BadOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Reason.
        why: &'static str,
    },
}

/// Options of [`hinf_norm`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNormOptions {
    /// Relative tolerance: the result satisfies `lower ≤ ‖G‖∞ ≤ upper` with
    /// `upper = (1 + 2·rel_tol)·lower`.
    pub rel_tol: f64,
    /// Relative threshold `|Re λ| ≤ imag_tol·|λ|` to call a Hamiltonian
    /// eigenvalue imaginary (generous is safe, see the module note).
    pub imag_tol: f64,
    /// Iteration cap.
    pub max_iter: usize,
}

impl Default for HinfNormOptions {
    fn default() -> Self {
        HinfNormOptions {
            rel_tol: 1e-6,
            imag_tol: 1e-6,
            max_iter: 60,
        }
    }
}

/// Result of [`hinf_norm`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNorm {
    /// The H∞ norm estimate, the midpoint `(lower + upper)/2`.
    pub value: f64,
    /// Frequency (rad/s) where σ̄ attains `lower`.
    pub peak_frequency: f64,
    /// A value of σ̄(G(jω)) actually attained: `lower ≤ ‖G‖∞`.
    pub lower: f64,
    /// Proven upper bound: `‖G‖∞ ≤ upper`.
    pub upper: f64,
    /// Number of Hamiltonian eigenvalue computations.
    pub iterations: usize,
}

/// The Hamiltonian `H(γ)` of the module note, whose imaginary eigenvalues jω
/// are the frequencies where γ is a singular value of G(jω). `None` when
/// `DᵀD − γ²I` is singular (γ a singular value of D).
///
/// The (2,1) block `−CᵀC + CᵀDR⁻¹DᵀC` equals `γ² Cᵀ(DDᵀ − γ²I)⁻¹C` by the
/// push-through identity; this form needs only one inverse.
// clippy's toplevel_ref_arg inside `stack!`: see `lti`'s crate doc
#[allow(clippy::toplevel_ref_arg)]
pub fn hamiltonian(sys: &StateSpace, gamma: f64) -> Option<DMatrix<f64>> {
    let m = sys.ninputs();
    let (a, b, c, d) = (&sys.a, &sys.b, &sys.c, &sys.d);
    let r = d.transpose() * d - DMatrix::identity(m, m) * (gamma * gamma);
    let rinv = r.clone().try_inverse()?;
    let ae = a - b * &rinv * d.transpose() * c;
    let h12 = -(b * &rinv * b.transpose());
    let h21 = -(c.transpose() * c) + c.transpose() * d * &rinv * d.transpose() * c;
    Some(stack![ae, h12; h21, -ae.transpose()])
}

/// Checks strict stability of `A` (all eigenvalues with Re λ < 0).
pub fn check_stable(a: &DMatrix<f64>) -> Result<(), HinfNormError> {
    let ev = dense::eigenvalues(a).ok_or(HinfNormError::EigenFailure {
        what: "state matrix A",
    })?;
    for z in ev {
        if z.re >= 0.0 || !z.re.is_finite() {
            return Err(HinfNormError::Unstable { re: z.re, im: z.im });
        }
    }
    Ok(())
}

/// ‖G‖∞ of a stable system with default options, named as in MATLAB
/// (`hinfnorm`); an alias of [`hinf_norm`].
pub fn hinfnorm(sys: &StateSpace) -> Result<HinfNorm, HinfNormError> {
    hinf_norm(sys, &HinfNormOptions::default())
}

/// ‖G‖∞ of a strictly stable system by the Bruinsma–Steinbuch iteration.
/// Errors for an unstable `A` (the norm would be infinite).
pub fn hinf_norm(sys: &StateSpace, opts: &HinfNormOptions) -> Result<HinfNorm, HinfNormError> {
    check_options(opts)?;
    let n = sys.nstates();
    let sd = dense::sigma_max(&sys.d);
    if n == 0 || sys.ninputs() == 0 || sys.noutputs() == 0 {
        return Ok(HinfNorm {
            value: sd,
            peak_frequency: f64::INFINITY,
            lower: sd,
            upper: sd,
            iterations: 0,
        });
    }
    // Balance the realization (exact similarity, transfer function unchanged).
    let (bal, _) = sys.balance();
    let poles = dense::eigenvalues(&bal.a).ok_or(HinfNormError::EigenFailure {
        what: "state matrix A",
    })?;
    for z in &poles {
        if z.re >= 0.0 || !z.re.is_finite() {
            return Err(HinfNormError::Unstable { re: z.re, im: z.im });
        }
    }
    let fr = FreqEvaluator::new(&bal);
    let (mut lower, mut peak) = initial_lower_bound(&fr, &poles, sd);
    if lower == 0.0 {
        // G ≡ 0 on the sampled points and D = 0: check a generic point too.
        let s = fr.sigma_max(1.0);
        if s == 0.0 {
            return Ok(HinfNorm {
                value: 0.0,
                peak_frequency: 0.0,
                lower: 0.0,
                upper: 0.0,
                iterations: 0,
            });
        }
        lower = s;
        peak = 1.0;
    }
    let mut iterations = 0;
    while iterations < opts.max_iter {
        let gamma = (1.0 + 2.0 * opts.rel_tol) * lower;
        iterations += 1;
        let ws = imaginary_axis_frequencies(&bal, gamma, opts.imag_tol)?;
        if ws.is_empty() {
            return Ok(done(lower, gamma, peak, iterations));
        }
        let (best, best_w) = best_between(&fr, &ws, (lower, peak));
        if best <= gamma {
            // No interval midpoint exceeds γ: ‖G‖∞ ≤ γ (module note).
            if best > lower {
                lower = best;
                peak = best_w;
            }
            return Ok(done(lower, gamma.max(lower), peak, iterations));
        }
        lower = best;
        peak = best_w;
    }
    Err(HinfNormError::NoConvergence {
        iterations,
        lower,
        upper: f64::INFINITY,
    })
}

/// Both tolerances must lie in (0, 1).
fn check_options(opts: &HinfNormOptions) -> Result<(), HinfNormError> {
    if !(opts.rel_tol > 0.0 && opts.rel_tol < 1.0) {
        return Err(HinfNormError::BadOption {
            name: "rel_tol",
            value: opts.rel_tol,
            why: "must be in (0, 1)",
        });
    }
    if !(opts.imag_tol > 0.0 && opts.imag_tol < 1.0) {
        return Err(HinfNormError::BadOption {
            name: "imag_tol",
            value: opts.imag_tol,
            why: "must be in (0, 1)",
        });
    }
    Ok(())
}

/// The initial lower bound and its frequency: `σ̄(D)` (ω = ∞), ω = 0 and, per
/// Bruinsma–Steinbuch, the pole frequencies: the [`MAX_POLE_PROBES`] least
/// damped poles (ζ = −Re λ/|λ| ascending) at |Im λ|, the resonance peaks, and
/// the smallest |λ|.
fn initial_lower_bound(fr: &FreqEvaluator, poles: &[Complex64], sd: f64) -> (f64, f64) {
    let mut lower = sd;
    let mut peak = f64::INFINITY;
    let g0 = fr.sigma_max(0.0);
    if g0 > lower {
        lower = g0;
        peak = 0.0;
    }
    let mut probes: Vec<(f64, f64)> = poles
        .iter()
        .filter(|z| z.im > 0.0)
        .map(|z| (-z.re / z.norm(), z.im))
        .collect();
    probes.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap_or(std::cmp::Ordering::Equal));
    probes.truncate(MAX_POLE_PROBES);
    let smallest = poles.iter().map(|z| z.norm()).fold(f64::INFINITY, f64::min);
    for w in probes.iter().map(|p| p.1).chain([smallest]) {
        if w > 0.0 && w.is_finite() {
            let s = fr.sigma_max(w);
            if s > lower {
                lower = s;
                peak = w;
            }
        }
    }
    (lower, peak)
}

/// The frequencies ω ≥ 0 (ascending, distinct) where `σ̄(G(jω)) = γ`: the
/// imaginary-axis eigenvalues `jω` of the Hamiltonian of `bal` at `gamma`
/// (|Re| within `imag_tol` of |λ|).
fn imaginary_axis_frequencies(
    bal: &StateSpace,
    gamma: f64,
    imag_tol: f64,
) -> Result<Vec<f64>, HinfNormError> {
    let h = hamiltonian(bal, gamma).ok_or(HinfNormError::EigenFailure {
        what: "Hamiltonian (R singular)",
    })?;
    let ev = dense::eigenvalues(&h).ok_or(HinfNormError::EigenFailure {
        what: "Hamiltonian",
    })?;
    let mut ws: Vec<f64> = ev
        .iter()
        .filter(|z| z.im >= 0.0 && z.re.abs() <= imag_tol * z.norm().max(f64::MIN_POSITIVE))
        .map(|z| z.im)
        .collect();
    ws.sort_by(|x, y| x.partial_cmp(y).unwrap_or(std::cmp::Ordering::Equal));
    ws.dedup();
    Ok(ws)
}

/// The largest `σ̄(G(jω))` and its ω over the crossing frequencies `ws` and
/// the geometric and arithmetic midpoints of each interval between them,
/// starting from `(best, at)`.
fn best_between(fr: &FreqEvaluator, ws: &[f64], (mut best, mut best_w): (f64, f64)) -> (f64, f64) {
    let mut cands: Vec<f64> = ws.to_vec();
    for k in 0..ws.len().saturating_sub(1) {
        let (w1, w2) = (ws[k], ws[k + 1]);
        cands.push(if w1 > 0.0 {
            (w1 * w2).sqrt()
        } else {
            0.5 * (w1 + w2)
        });
        cands.push(0.5 * (w1 + w2));
    }
    for w in cands {
        let s = fr.sigma_max(w);
        if s > best {
            best = s;
            best_w = w;
        }
    }
    (best, best_w)
}

fn done(lower: f64, upper: f64, peak: f64, iterations: usize) -> HinfNorm {
    HinfNorm {
        value: 0.5 * (lower + upper),
        peak_frequency: peak,
        lower,
        upper,
        iterations,
    }
}
