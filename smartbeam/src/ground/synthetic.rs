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
/// Kanai–Tajimi, 4 with the high-pass).
fn filter(cfg: &GroundMotionConfig) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::welch::welch;

    /// The sampled process's one-sided PSD: the continuous target folded at
    /// the sample rate, Σ_m G(|f + m fs|), |m| ≤ M, plus the tail |m| > M
    /// from the filters' f⁻² asymptote G ≈ 4ζ_g² f_g² / f² (high-pass → 1):
    /// Σ_{m>M} [1/(m fs + f)² + 1/(m fs − f)²] ≈ 2 / (fs² (M + ½)).
    fn aliased(cfg: &GroundMotionConfig, f: f64, fs: f64) -> f64 {
        let m_max = 400;
        let mut s = target_psd(cfg, f);
        for m in 1..=m_max {
            let m = m as f64;
            s += target_psd(cfg, m * fs + f) + target_psd(cfg, m * fs - f);
        }
        let asym = 4.0 * cfg.site_damping.powi(2) * cfg.site_frequency.powi(2);
        s + asym * 2.0 / (fs * fs * (m_max as f64 + 0.5))
    }

    /// Welch PSD of one long stationary record against the aliased
    /// Clough–Penzien / Kanai–Tajimi target, as a chi-square test.
    ///
    /// The samples are exactly Gaussian (exact discretization of a linear
    /// filter driven by white noise), so each Welch bin is S_k χ²_ν / ν with
    /// ν = 2K / (1 + 2ρ²), ρ = Σ w[n] w[n + N/2] / Σ w² = 1/6 for Hann at 50 %
    /// overlap (Welch 1967); every third bin is used, which makes Hann bins
    /// uncorrelated, so Σ ν P_k / S_k over M bins is χ² with Mν degrees of
    /// freedom: relative standard deviation sqrt(2 / (Mν)), tolerance 4 of
    /// them. Window leakage biases a bin by S''/(2S) times the Hann kernel's
    /// second moment Δf²/3; that bound, evaluated on the target by central
    /// differences, is added. The same statistic must reject a 2 % wrong
    /// level, and in the top band the target *without* aliasing, so the test
    /// can fail.
    fn chi_square_check(cfg: &GroundMotionConfig) {
        let dt = cfg.sample_time;
        let fs = 1.0 / dt;
        let seg = 4096;
        let n = 900 * seg;
        let x = stationary(cfg, n, 2024).unwrap();
        let (psd, nseg) = welch(&x, fs, seg);
        let rho = 1.0 / 6.0;
        let nu = 2.0 * nseg as f64 / (1.0 + 2.0 * rho * rho);
        let df = fs / seg as f64;
        let bins: Vec<usize> = (10..)
            .step_by(3)
            .take_while(|&k| (k as f64) * df < 0.45 * fs)
            .collect();
        let leakage = |k: usize| {
            let (f, h) = (k as f64 * df, 0.25 * df);
            let s = |f: f64| aliased(cfg, f, fs);
            let d2 = (s(f + h) - 2.0 * s(f) + s(f - h)) / (h * h);
            (d2 / (2.0 * s(f))).abs() * df * df / 3.0
        };
        let stat = |ks: &[usize], target: &dyn Fn(usize) -> f64| {
            let q: f64 = ks.iter().map(|&k| nu * psd[k] / target(k)).sum();
            let dofs = ks.len() as f64 * nu;
            let bias = ks.iter().map(|&k| leakage(k)).fold(0.0, f64::max);
            ((q - dofs) / dofs, 4.0 * (2.0 / dofs).sqrt() + bias)
        };
        let right = |k: usize| aliased(cfg, k as f64 * df, fs);
        let (dev, tol) = stat(&bins, &right);
        assert!(dev.abs() < tol, "{} bins: dev {dev}, tol {tol}", bins.len());
        let wrong = |k: usize| 1.02 * right(k);
        let (dev_wrong, _) = stat(&bins, &wrong);
        assert!(
            dev_wrong.abs() > tol,
            "a 2 % wrong level passes: {dev_wrong}"
        );
        let nyq = 0.5 * fs;
        let edges = [
            10.0 * df,
            0.5 * cfg.site_frequency,
            2.0 * cfg.site_frequency,
            0.25 * nyq,
            0.6 * nyq,
            0.9 * nyq,
        ];
        for e in edges.windows(2) {
            let band = crate::welch::bins_in(&bins, df, e[0], e[1]);
            assert!(band.len() >= 10, "band {e:?}: {} bins", band.len());
            let (dev, tol) = stat(&band, &right);
            assert!(dev.abs() < tol, "band {e:?} Hz: dev {dev}, tol {tol}");
        }
        let top: Vec<usize> = bins
            .iter()
            .copied()
            .filter(|&k| k as f64 * df >= 0.6 * nyq)
            .collect();
        let unaliased = |k: usize| target_psd(cfg, k as f64 * df);
        let (_, tol) = stat(&top, &right);
        let (dev_unaliased, _) = stat(&top, &unaliased);
        assert!(
            dev_unaliased.abs() > tol,
            "the unaliased target passes near Nyquist: {dev_unaliased}"
        );
    }

    #[test]
    fn kanai_tajimi_spectrum_chi_square() {
        chi_square_check(&GroundMotionConfig {
            highpass_frequency: 0.0,
            sample_time: 0.01,
            ..GroundMotionConfig::default()
        });
    }

    #[test]
    fn clough_penzien_spectrum_chi_square() {
        chi_square_check(&GroundMotionConfig {
            sample_time: 0.01,
            ..GroundMotionConfig::default()
        });
    }

    /// The closed forms against the filter they describe: |C (iωI − A)⁻¹ B|²
    /// of the state-space filter, by complex solve, equals the product of the
    /// two power gains (and KT is 1 at f = 0, with the (2ζ f_g / f)² tail).
    #[test]
    fn closed_forms_match_the_filter() {
        use num_complex::Complex64 as C;
        for cfg in [
            GroundMotionConfig::default(),
            GroundMotionConfig {
                highpass_frequency: 0.0,
                ..Default::default()
            },
        ] {
            let (a, b, c) = filter(&cfg);
            let nx = a.nrows();
            for &f in &[0.01, 0.3, 1.0, 2.5, 7.0, 40.0] {
                let m = DMatrix::from_fn(nx, nx, |i, j| {
                    let d = if i == j {
                        C::new(0.0, TAU * f)
                    } else {
                        C::new(0.0, 0.0)
                    };
                    d - C::new(a[(i, j)], 0.0)
                });
                let rhs = DVector::from_fn(nx, |i, _| C::new(b[i], 0.0));
                let x = m.lu().solve(&rhs).unwrap();
                let h: C = (0..nx).map(|i| x[i] * c[i]).sum();
                let want = target_psd(&cfg, f);
                assert!((h.norm_sqr() - want).abs() < 1e-10 * want, "f = {f}");
            }
        }
        assert!((kanai_tajimi(0.0, 2.5, 0.6) - 1.0).abs() < 1e-15);
        let far = kanai_tajimi(1e4, 2.5, 0.6) * (1e4f64 / 2.5).powi(2);
        assert!((far - 4.0 * 0.36).abs() < 1e-3, "{far}");
    }

    #[test]
    fn record_has_the_pga_the_envelope_and_the_seed() {
        let cfg = GroundMotionConfig::default();
        let g = synthesize(&cfg).unwrap();
        assert_eq!(g.len(), 4001);
        assert_eq!(g.dt, 0.005);
        assert!((g.pga() - 0.1 * 9.80665).abs() < 1e-12, "{}", g.pga());
        assert_eq!(g.accel[0], 0.0); // e(0) = 0
                                     // The envelope's plateau carries most of the energy: the RMS over
                                     // [t1, t2] exceeds the RMS over the last 4 s (e <= e^-4) tenfold.
        let rms = |a: f64, b: f64| {
            let (i, j) = ((a / g.dt) as usize, (b / g.dt) as usize);
            (g.accel[i..j].iter().map(|v| v * v).sum::<f64>() / (j - i) as f64).sqrt()
        };
        assert!(rms(2.0, 8.0) > 10.0 * rms(16.0, 20.0));
        assert_eq!(synthesize(&cfg).unwrap(), g);
        let other = synthesize(&GroundMotionConfig {
            seed: 8,
            ..cfg.clone()
        })
        .unwrap();
        assert_ne!(other, g);
        assert!((envelope(&cfg, 1.0) - 0.25).abs() < 1e-15);
        assert_eq!(envelope(&cfg, 5.0), 1.0);
        assert!((envelope(&cfg, 10.0) - (-1.0f64).exp()).abs() < 1e-15);
        let bad = GroundMotionConfig { pga_g: 0.0, ..cfg };
        assert!(synthesize(&bad).unwrap_err().to_string().contains("pga_g"));
    }
}
