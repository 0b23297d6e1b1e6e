//! Synthetic accelerogram: Clough–Penzien filtered white noise times an
//! intensity envelope, scaled to the peak ground acceleration.
//!
//! # Filters
//! Bedrock white noise w(t) of one-sided PSD G₀ passes a Kanai–Tajimi soil
//! filter (ω_g = 2π f_g, ζ_g) and a Clough–Penzien high-pass (ω_f = 2π f_f, ζ_f):
//!
//! ```text
//! ẍ₁ + 2ζ_g ω_g ẋ₁ + ω_g² x₁ = −w,     a_KT = −(2ζ_g ω_g ẋ₁ + ω_g² x₁)
//! ẍ₂ + 2ζ_f ω_f ẋ₂ + ω_f² x₂ = a_KT,   a    = ẍ₂ = a_KT − 2ζ_f ω_f ẋ₂ − ω_f² x₂
//! ```
//!
//! so the stationary acceleration has the one-sided PSD
//!
//! ```text
//! G(f) = G₀ |H_KT|² |H_CP|²,
//! |H_KT|² = (ω_g⁴ + 4ζ_g²ω_g²ω²) / ((ω_g² − ω²)² + 4ζ_g²ω_g²ω²)
//! |H_CP|² = ω⁴ / ((ω_f² − ω²)² + 4ζ_f²ω_f²ω²),   ω = 2π f
//! ```
//!
//! (f_f = 0 drops the high-pass: pure Kanai–Tajimi.)
//!
//! # Exact sampling
//! With the filter as ż = A z + B w, E[w(t) w(s)] = q δ(t − s), q = G₀ / 2
//! (the two-sided level), the samples z_k = z(k Δt) obey exactly
//!
//! ```text
//! z_{k+1} = Φ z_k + η_k,   Φ = e^{AΔt},   η_k ~ N(0, Q_d),   Q_d = ∫₀^Δt e^{Aτ} q B Bᵀ e^{Aᵀτ} dτ
//! ```
//!
//! with Φ and Q_d from one matrix exponential (Van Loan:
//! exp([[−A, qBBᵀ], [0, Aᵀ]] Δt) = [[·, Φ⁻¹Q_d], [0, Φᵀ]]). The record starts
//! from a draw of the stationary covariance P (A P + P Aᵀ + q B Bᵀ = 0), so
//! every sample has the stationary distribution, and the sampled sequence has
//! the aliased spectrum Σ_m G(|f + m/Δt|) — no discretization error.
//!
//! # Envelope and scaling
//! e(t) = (t/t₁)² for t < t₁, 1 for t₁ ≤ t ≤ t₂, exp(−c (t − t₂)) after; the
//! record a_g(t_k) = s e(t_k) a(t_k) with s chosen so max |a_g| = PGA.

use super::{GroundMotion, GroundMotionConfig, GroundMotionError};
use lti::expm::expm;
use lti::lyapunov::lyap;
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use rand_distr::StandardNormal;
use std::f64::consts::TAU;

/// |H_KT(i 2π f)|², the Kanai–Tajimi soil filter's power gain at `f` \[Hz\] for
/// site frequency `f_g` \[Hz\] and damping `zeta_g`.
pub fn kanai_tajimi(f: f64, f_g: f64, zeta_g: f64) -> f64 {
    let (w, wg) = (TAU * f, TAU * f_g);
    let c = 4.0 * zeta_g * zeta_g * wg * wg * w * w;
    (wg.powi(4) + c) / ((wg * wg - w * w).powi(2) + c)
}

/// |H_CP(i 2π f)|², the Clough–Penzien high-pass power gain at `f` \[Hz\]
/// (corner `f_f` \[Hz\], damping `zeta_f`); 1 everywhere when `f_f` = 0.
pub fn clough_penzien_highpass(f: f64, f_f: f64, zeta_f: f64) -> f64 {
    if f_f == 0.0 {
        return 1.0;
    }
    let (w, wf) = (TAU * f, TAU * f_f);
    w.powi(4) / ((wf * wf - w * w).powi(2) + 4.0 * zeta_f * zeta_f * wf * wf * w * w)
}

/// The one-sided PSD [(m/s²)²/Hz] at `f` \[Hz\] of the stationary process
/// [`stationary`] generates (bedrock level G₀ = 1 (m/s²)²/Hz): the
/// continuous-time target, before sampling.
pub fn target_psd(cfg: &GroundMotionConfig, f: f64) -> f64 {
    kanai_tajimi(f, cfg.site_frequency, cfg.site_damping)
        * clough_penzien_highpass(f, cfg.highpass_frequency, cfg.highpass_damping)
}

/// The envelope e(t) ∈ [0, 1] of the config (see module docs).
pub fn envelope(cfg: &GroundMotionConfig, t: f64) -> f64 {
    if t < cfg.rise_time {
        (t.max(0.0) / cfg.rise_time).powi(2)
    } else if t <= cfg.strong_motion_end {
        1.0
    } else {
        (-cfg.decay_rate * (t - cfg.strong_motion_end)).exp()
    }
}

/// The filter ż = A z + B w, a = C z of the config (2 states for pure
/// Kanai–Tajimi, 4 with the high-pass): (A, B, C). Public so that the tests check
/// the closed forms ([`target_psd`]) against it.
pub fn filter(cfg: &GroundMotionConfig) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let wg = TAU * cfg.site_frequency;
    let (kg, cg) = (wg * wg, 2.0 * cfg.site_damping * wg);
    if cfg.highpass_frequency == 0.0 {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -kg, -cg]);
        let b = DVector::from_column_slice(&[0.0, -1.0]);
        let c = DVector::from_column_slice(&[-kg, -cg]);
        return (a, b, c);
    }
    let wf = TAU * cfg.highpass_frequency;
    let (kf, cf) = (wf * wf, 2.0 * cfg.highpass_damping * wf);
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(4, 4, &[
        0.0, 1.0, 0.0, 0.0,
        -kg, -cg, 0.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -kg, -cg, -kf, -cf,
    ]);
    let b = DVector::from_column_slice(&[0.0, -1.0, 0.0, 0.0]);
    let c = DVector::from_column_slice(&[-kg, -cg, -kf, -cf]);
    (a, b, c)
}

/// A factor L with L Lᵀ = S for a symmetric positive semidefinite S (round-off
/// negative eigenvalues clipped to zero).
fn psd_factor(s: &DMatrix<f64>) -> DMatrix<f64> {
    let eig = SymmetricEigen::new(0.5 * (s + s.transpose()));
    let root = eig.eigenvalues.map(|l| l.max(0.0).sqrt());
    eig.eigenvectors * DMatrix::from_diagonal(&root)
}

/// `n` samples, Δt = `cfg.sample_time`, of the stationary filtered noise with
/// bedrock level G₀ = 1 (m/s²)²/Hz, seeded by `seed` (no envelope, no scaling;
/// its PSD is [`target_psd`], aliased at 1/Δt).
pub fn stationary(
    cfg: &GroundMotionConfig,
    n: usize,
    seed: u64,
) -> Result<Vec<f64>, GroundMotionError> {
    cfg.validate()?;
    let (a, b, c) = filter(cfg);
    let nx = a.nrows();
    let q = 0.5; // two-sided level of G₀ = 1
    let qbb = &b * b.transpose() * q;
    let mut vl = DMatrix::zeros(2 * nx, 2 * nx);
    vl.view_mut((0, 0), (nx, nx)).copy_from(&(-&a));
    vl.view_mut((0, nx), (nx, nx)).copy_from(&qbb);
    vl.view_mut((nx, nx), (nx, nx)).copy_from(&a.transpose());
    let e = expm(&(vl * cfg.sample_time));
    let phi = e.view((nx, nx), (nx, nx)).transpose();
    let qd = &phi * e.view((0, nx), (nx, nx));
    let p = lyap(&a, &qbb).map_err(|_| GroundMotionError::InvalidSetting {
        key: "site_damping",
        value: cfg.site_damping.to_string(),
        reason: "gives no stationary filter response",
    })?;
    let (ld, lp) = (psd_factor(&qd), psd_factor(&p));
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut xi = DVector::zeros(nx);
    let mut draw = |xi: &mut DVector<f64>| {
        for v in xi.iter_mut() {
            *v = rng.sample(StandardNormal);
        }
    };
    draw(&mut xi);
    let mut z = &lp * &xi;
    let mut next = DVector::zeros(nx);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        out.push(c.dot(&z));
        draw(&mut xi);
        next.gemv(1.0, &phi, &z, 0.0);
        next.gemv(1.0, &ld, &xi, 1.0);
        std::mem::swap(&mut z, &mut next);
    }
    Ok(out)
}

/// The synthetic accelerogram of the config: round(duration / Δt) + 1 samples
/// covering [0, duration], max |a_g| = PGA.
pub fn synthesize(cfg: &GroundMotionConfig) -> Result<GroundMotion, GroundMotionError> {
    cfg.validate()?;
    let dt = cfg.sample_time;
    let n = (cfg.duration / dt).round() as usize + 1;
    let mut a = stationary(cfg, n, cfg.seed)?;
    for (k, v) in a.iter_mut().enumerate() {
        *v *= envelope(cfg, k as f64 * dt);
    }
    let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(peak.is_finite() && peak > 0.0) {
        return Err(GroundMotionError::InvalidSetting {
            key: "duration",
            value: cfg.duration.to_string(),
            reason: "the enveloped record is identically zero",
        });
    }
    let s = cfg.pga() / peak;
    for v in a.iter_mut() {
        *v *= s;
    }
    Ok(GroundMotion { dt, accel: a })
}
