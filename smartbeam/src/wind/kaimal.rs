//! Synthetic turbulence: the Kaimal spectrum and its spectral representation.
//!
//! One-sided Kaimal spectrum of the along-wind speed (DESIGN.md §3):
//!
//! ```text
//! S(f) = 4 sigma^2 (L/U) / (1 + 6 f L/U)^(5/3),   int_0^inf S df = sigma^2
//! F(f) = int_0^f S = sigma^2 [1 - (1 + 6 f L/U)^(-2/3)]
//! ```
//!
//! Spectral representation (Shinozuka): on the N-point grid t_n = n dt with
//! Δf = 1/(N dt),
//!
//! ```text
//! V(t_n) = U + sum_{k=1}^{K} A_k cos(2 pi k n / N + phi_k),   phi_k ~ U[0, 2 pi)
//! A_k = sqrt(2 E_k),   E_k = F((k + 1/2) Δf) - F((k - 1/2) Δf)
//! ```
//!
//! The band-integrated energies make the record's variance exactly
//! sum E_k = F((K + 1/2) Δf) - F(Δf / 2): all the target variance except what
//! lies below the record's lowest frequency and above Nyquist. The sum is
//! evaluated with one inverse FFT (O(N log N)), planned by rustfft's scalar
//! planner: its algorithms are the same on every CPU, so a seed gives the same
//! record bit for bit on any machine (the SIMD planner picks AVX or SSE
//! algorithms at run time, whose round-off differs), and it compiles a fraction
//! of the SIMD planner's code.

use super::{WindConfig, WindError, WindSeries};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use rustfft::{num_complex::Complex64, FftPlannerScalar};

/// One-sided Kaimal spectral density S(f) [(m/s)^2/Hz] at frequency `f` \[Hz\].
pub fn kaimal_psd(f: f64, mean_speed: f64, sigma: f64, length_scale: f64) -> f64 {
    let tl = length_scale / mean_speed;
    4.0 * sigma * sigma * tl / (1.0 + 6.0 * f * tl).powf(5.0 / 3.0)
}

/// Cumulative Kaimal variance F(f) = int_0^f S [(m/s)^2].
pub fn kaimal_cdf(f: f64, mean_speed: f64, sigma: f64, length_scale: f64) -> f64 {
    let tl = length_scale / mean_speed;
    sigma * sigma * (1.0 - (1.0 + 6.0 * f * tl).powf(-2.0 / 3.0))
}

/// Generates the synthetic wind-speed record the config describes
/// (`duration / sample_time` samples, seeded random phases).
pub fn synthesize(cfg: &WindConfig) -> Result<WindSeries, WindError> {
    cfg.validate()?;
    let sigma = cfg.sigma();
    if sigma > 0.0 && cfg.mean_speed <= 0.0 {
        return Err(WindError::InvalidSetting {
            key: "mean_speed",
            value: cfg.mean_speed.to_string(),
            reason: "must be positive when turbulence_intensity > 0 (Kaimal needs L/U)",
        });
    }
    let n = (cfg.duration / cfg.sample_time).round() as usize;
    let mut speed = vec![cfg.mean_speed; n];
    if sigma == 0.0 {
        return Ok(WindSeries {
            dt: cfg.sample_time,
            speed,
        });
    }
    let df = 1.0 / (n as f64 * cfg.sample_time);
    // Bins 1..=K, excluding DC and (for even N) the Nyquist bin, whose cosine
    // cannot carry an arbitrary phase.
    let k_max = (n - 1) / 2;
    let cdf = |f: f64| kaimal_cdf(f, cfg.mean_speed, sigma, cfg.length_scale);
    let mut rng = ChaCha20Rng::seed_from_u64(cfg.seed);
    let mut spec = vec![Complex64::new(0.0, 0.0); n];
    for (k, c) in spec.iter_mut().enumerate().take(k_max + 1).skip(1) {
        let e = cdf((k as f64 + 0.5) * df) - cdf((k as f64 - 0.5) * df);
        let amp = (2.0 * e).sqrt();
        let phi = rng.gen::<f64>() * std::f64::consts::TAU;
        *c = Complex64::from_polar(amp, phi);
    }
    let mut planner = FftPlannerScalar::new();
    planner.plan_fft_inverse(n).process(&mut spec);
    for (v, c) in speed.iter_mut().zip(&spec) {
        *v += c.re;
    }
    Ok(WindSeries {
        dt: cfg.sample_time,
        speed,
    })
}

/// The variance the synthetic record of `cfg` carries by construction:
/// F((K + 1/2) Δf) - F(Δf / 2).
pub fn captured_variance(cfg: &WindConfig) -> f64 {
    let n = (cfg.duration / cfg.sample_time).round() as usize;
    let df = 1.0 / (n as f64 * cfg.sample_time);
    let k_max = (n - 1) / 2;
    let cdf = |f: f64| kaimal_cdf(f, cfg.mean_speed, cfg.sigma(), cfg.length_scale);
    cdf((k_max as f64 + 0.5) * df) - cdf(0.5 * df)
}
