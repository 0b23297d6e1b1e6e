//! Fitting D-scalings: a stable, minimum-phase, biproper rational `d(s)` whose
//! magnitude matches samples `|d(jω_k)| ≈ m_k`.
//!
//! The fit is parameterised so that every candidate is admissible:
//!
//! ```text
//! d(s) = k · Π_{i=1..n} (s + zᵢ)/(s + pᵢ),   k, zᵢ, pᵢ > 0
//! ```
//!
//! (real zeros and poles in the left half plane: stable and minimum phase by
//! construction, so `1/d` is stable too). With `θ = (ln k, ln zᵢ, ln pᵢ)`,
//!
//! ```text
//! ln|d(jω)| = ln k + ½ Σ ln(ω² + zᵢ²) − ½ Σ ln(ω² + pᵢ²)
//! ```
//!
//! and `θ` minimises the weighted log-magnitude error
//! `Σ_k w_k (ln|d(jω_k)| − ln m_k)²` by Levenberg–Marquardt (analytic
//! Jacobian) from a few starts; the corner frequencies are kept within a
//! decade of the grid. Order 0 is the weighted log mean. Smooth D-scalings
//! (the μ-relevant trend) are what real corners describe; a sharp resonant
//! feature is approximated, and the reported error says by how much.

use crate::statespace::StateSpace;
use nalgebra::{DMatrix, DVector};

/// A fitted scaling.
#[derive(Debug, Clone, PartialEq)]
pub struct DFit {
    /// `d(s)` (SISO, order = fitted order).
    pub system: StateSpace,
    /// Order actually used.
    pub order: usize,
    /// Largest weighted log error `wₖ·|ln(|d(jω_k)|/m_k)|` over the samples.
    pub max_log_error: f64,
    /// The parameters `θ = (ln k, ln z₁..ₙ, ln p₁..ₙ)` of `system`
    /// ([`log_magnitude`], [`from_parameters`]).
    pub theta: Vec<f64>,
}

/// `k Π (s + zᵢ)/(s + pᵢ)` as a cascade of first-order sections
/// `(s + z)/(s + p) = 1 + (z − p)/(s + p)`.
fn realize(k: f64, zeros: &[f64], poles: &[f64]) -> StateSpace {
    let mut sys = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 1),
        DMatrix::zeros(1, 0),
        DMatrix::from_element(1, 1, k),
    )
    .unwrap();
    for (&z, &p) in zeros.iter().zip(poles) {
        let sec = StateSpace::new(
            DMatrix::from_element(1, 1, -p),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, z - p),
            DMatrix::from_element(1, 1, 1.0),
        )
        .unwrap();
        sys = sys.series(&sec).expect("SISO sections");
    }
    sys
}

/// `d(s)` of the parameters `θ = (ln k, ln z₁..ₙ, ln p₁..ₙ)`.
pub fn from_parameters(theta: &[f64]) -> StateSpace {
    let n = (theta.len() - 1) / 2;
    let zs: Vec<f64> = theta[1..=n].iter().map(|v| v.exp()).collect();
    let ps: Vec<f64> = theta[n + 1..].iter().map(|v| v.exp()).collect();
    realize(theta[0].exp(), &zs, &ps)
}

/// `ln|d(jω)|` for parameters `θ = (ln k, ln z₁..ₙ, ln p₁..ₙ)`.
pub fn log_magnitude(theta: &[f64], w: f64) -> f64 {
    let n = (theta.len() - 1) / 2;
    let w2 = w * w;
    let mut v = theta[0];
    for i in 0..n {
        let (z, p) = (theta[1 + i].exp(), theta[1 + n + i].exp());
        v += 0.5 * ((w2 + z * z).ln() - (w2 + p * p).ln());
    }
    v
}

/// The gradient of [`log_magnitude`] with respect to `θ`:
/// `∂/∂ln k = 1`, `∂/∂ln z = z²/(ω² + z²)`, `∂/∂ln p = −p²/(ω² + p²)`.
pub fn log_magnitude_gradient(theta: &[f64], w: f64) -> Vec<f64> {
    let n = (theta.len() - 1) / 2;
    let w2 = w * w;
    let mut row = vec![0.0; 2 * n + 1];
    row[0] = 1.0;
    for i in 0..n {
        let (z2, p2) = ((2.0 * theta[1 + i]).exp(), (2.0 * theta[1 + n + i]).exp());
        row[1 + i] = z2 / (w2 + z2);
        row[1 + n + i] = -p2 / (w2 + p2);
    }
    row
}

/// The admissible range of the log corner frequencies for a fit over
/// `omega`: a decade beyond each end of the grid.
pub fn corner_bounds(omega: &[f64]) -> (f64, f64) {
    let (wmin, wmax) = omega
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &w| (a.min(w), b.max(w)));
    ((wmin / 10.0).ln(), (wmax * 10.0).ln())
}

/// Weighted least-squares cost of θ.
fn cost(theta: &[f64], omega: &[f64], logm: &[f64], weights: &[f64]) -> f64 {
    omega
        .iter()
        .zip(logm)
        .zip(weights)
        .map(|((&w, &l), &g)| g * (log_magnitude(theta, w) - l).powi(2))
        .sum()
}

/// Levenberg–Marquardt from `theta`, corners clamped to `[lo, hi]` (log).
fn levenberg_marquardt(
    mut theta: Vec<f64>,
    n: usize,
    omega: &[f64],
    logm: &[f64],
    weights: &[f64],
    (lo, hi): (f64, f64),
) -> Vec<f64> {
    let np = 2 * n + 1;
    let mut c = cost(&theta, omega, logm, weights);
    let mut lambda = 1e-2;
    for _ in 0..200 {
        let mut jtj = DMatrix::<f64>::zeros(np, np);
        let mut jtr = DVector::<f64>::zeros(np);
        for ((&w, &l), &g) in omega.iter().zip(logm).zip(weights) {
            let row = log_magnitude_gradient(&theta, w);
            let r = log_magnitude(&theta, w) - l;
            for a in 0..np {
                jtr[a] += g * row[a] * r;
                for b in 0..np {
                    jtj[(a, b)] += g * row[a] * row[b];
                }
            }
        }
        let mut improved = false;
        for _ in 0..20 {
            let mut m = jtj.clone();
            for a in 0..np {
                m[(a, a)] += lambda * (jtj[(a, a)] + 1e-12);
            }
            let Some(step) = m.lu().solve(&(-&jtr)) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial = theta.clone();
            for a in 0..np {
                trial[a] += step[a];
                if a > 0 {
                    trial[a] = trial[a].clamp(lo, hi);
                }
            }
            let ct = cost(&trial, omega, logm, weights);
            if ct < c {
                let rel = (c - ct) / c.max(1e-300);
                theta = trial;
                c = ct;
                lambda = (lambda * 0.3).max(1e-12);
                improved = rel > 1e-12;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    theta
}

fn magnitude(sys: &StateSpace, w: f64) -> f64 {
    crate::mu::freq_response(sys, w)
        .map(|m| m[(0, 0)].norm())
        .unwrap_or(f64::NAN)
}

/// Fits `d(s)` of order ≤ `order` to magnitudes `mag` at `omega` (rad/s).
pub fn fit_magnitude(omega: &[f64], mag: &[f64], order: usize) -> DFit {
    fit_magnitude_weighted(omega, mag, &vec![1.0; omega.len()], order)
}

/// Fits `d(s)` of order ≤ `order` to magnitudes `mag` at `omega` (rad/s),
/// with a relative importance `weights[k] > 0` per sample (in D-K: μ(ω)/μ_peak,
/// so the fit is tight where the bound is active). `max_log_error` is the
/// largest weighted log error `wₖ·|ln(|d(jωₖ)|/mₖ)|`.
pub fn fit_magnitude_weighted(omega: &[f64], mag: &[f64], weights: &[f64], order: usize) -> DFit {
    let logm: Vec<f64> = mag.iter().map(|m| m.ln()).collect();
    let err = |sys: &StateSpace| {
        omega
            .iter()
            .zip(mag)
            .zip(weights)
            .map(|((&w, &m), &g)| g * (magnitude(sys, w) / m).ln().abs())
            .fold(0.0, f64::max)
    };
    let wsum: f64 = weights.iter().sum();
    let lk0 = logm.iter().zip(weights).map(|(l, g)| g * l).sum::<f64>() / wsum;
    let sys0 = realize(lk0.exp(), &[], &[]);
    let e0 = err(&sys0);
    let mut best = DFit {
        system: sys0,
        order: 0,
        max_log_error: e0,
        theta: vec![lk0],
    };
    let (wmin, wmax) = omega
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &w| (a.min(w), b.max(w)));
    let (lo, hi) = corner_bounds(omega);
    let mut best_cost = f64::INFINITY;
    for n in 1..=order {
        // Starts: corners log-spread over the grid, flat (z = p) and tilted
        // either way by a factor 3.
        let centres: Vec<f64> = (0..n)
            .map(|i| {
                let t = (i as f64 + 0.5) / n as f64;
                wmin.ln() + t * (wmax.ln() - wmin.ln())
            })
            .collect();
        for tilt in [0.0, 3f64.ln(), -(3f64.ln())] {
            let mut theta = vec![lk0];
            theta.extend(centres.iter().map(|c| c + tilt));
            theta.extend(centres.iter().map(|c| c - tilt));
            let theta = levenberg_marquardt(theta, n, omega, &logm, weights, (lo, hi));
            let c = cost(&theta, omega, &logm, weights);
            let sys = from_parameters(&theta);
            let e = err(&sys);
            if e.is_finite() && c < best_cost && e <= best.max_log_error {
                best_cost = c;
                best = DFit {
                    system: sys,
                    order: n,
                    max_log_error: e,
                    theta,
                };
            }
        }
    }
    best
}

/// The inverse `1/d(s)` of a biproper SISO system with `d(∞) ≠ 0`.
pub fn inverse(d: &StateSpace) -> StateSpace {
    let dd = d.d[(0, 0)];
    let a = &d.a - &d.b * &d.c / dd;
    StateSpace::new(
        a,
        &d.b / dd,
        -&d.c / dd,
        DMatrix::from_element(1, 1, 1.0 / dd),
    )
    .unwrap()
}
