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
//! evaluated with one inverse FFT (O(N log N)).

use super::{WindConfig, WindError, WindSeries};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use rustfft::{num_complex::Complex64, FftPlanner};

/// One-sided Kaimal spectral density S(f) [(m/s)^2/Hz] at frequency `f` [Hz].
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
    let mut planner = FftPlanner::new();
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

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(duration: f64, dt: f64, seed: u64) -> WindConfig {
        WindConfig {
            duration,
            sample_time: dt,
            seed,
            ..WindConfig::default()
        }
    }

    fn mean_var(x: &[f64]) -> (f64, f64) {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        (m, x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n)
    }

    /// The spectrum integrates to sigma^2 (checked by quadrature, independent
    /// of the closed-form CDF) and the CDF is its integral.
    #[test]
    fn kaimal_is_normalized() {
        let (u, s, l) = (6.0, 0.9, 150.0);
        // Substitute f = g^4 to tame the slow f^(-5/3) tail; Simpson on g in [0, 40].
        let m = 200_000;
        let h = 40.0 / m as f64;
        let mut acc = 0.0;
        for i in 0..=m {
            let g = i as f64 * h;
            let w = if i == 0 || i == m {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            acc += w * kaimal_psd(g.powi(4), u, s, l) * 4.0 * g.powi(3);
        }
        acc *= h / 3.0;
        let tail = kaimal_cdf(f64::INFINITY, u, s, l) - kaimal_cdf(40f64.powi(4), u, s, l);
        // Simpson error O(h^4) is far below 1e-6 here; the tail beyond 40^4 Hz is added exactly.
        assert!(
            (acc + tail - s * s).abs() < 1e-6 * s * s,
            "{acc} + {tail} vs {}",
            s * s
        );
        assert!((kaimal_cdf(f64::INFINITY, u, s, l) - s * s).abs() < 1e-15);
    }

    /// Mean is exactly U (no DC content); variance is exactly the band energy
    /// the construction puts in (Parseval, round-off only); and for a long
    /// record that band energy is nearly all of sigma^2, the rest being the
    /// analytically known energy below 1/(2T) and above Nyquist.
    #[test]
    fn mean_and_variance_match_target() {
        let c = cfg(3600.0, 0.05, 7);
        let s = synthesize(&c).unwrap();
        let (m, v) = mean_var(&s.speed);
        assert!(
            (m - 6.0).abs() < 1e-12 * 6.0 * (s.len() as f64).sqrt(),
            "mean {m}"
        );
        let cap = captured_variance(&c);
        assert!((v - cap).abs() < 1e-10 * cap, "var {v} vs {cap}");
        let sigma2 = c.sigma() * c.sigma();
        let below = kaimal_cdf(0.5 / 3600.0, 6.0, c.sigma(), 150.0);
        let above = sigma2 - kaimal_cdf(10.0, 6.0, c.sigma(), 150.0);
        assert!((sigma2 - cap - below - above).abs() < 1e-3 * sigma2);
        // 3600 s captures all but ~3 % (below) of the variance.
        assert!(cap > 0.95 * sigma2, "captured {cap} of {sigma2}");
    }

    /// Welch estimate of the spectrum (Hann, 50 % overlap) against the Kaimal
    /// target in log-spaced bands. With random phases the per-bin periodogram
    /// of a segment scatters like chi^2 with 2 dof; a band average over nu
    /// independent (segment x bin) estimates has relative standard deviation
    /// about 1/sqrt(nu/2)... we allow 4 standard deviations plus 5 % for
    /// window leakage on the steep spectrum.
    #[test]
    fn spectrum_matches_kaimal() {
        let c = cfg(7200.0, 0.1, 11);
        let s = synthesize(&c).unwrap();
        let seg = 4096;
        let x: Vec<f64> = s.speed.iter().map(|v| v - 6.0).collect();
        let hann: Vec<f64> = (0..seg)
            .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / seg as f64).cos())
            .collect();
        let wpow: f64 = hann.iter().map(|w| w * w).sum();
        let mut planner = FftPlanner::new();
        let fft = planner.plan_fft_forward(seg);
        let mut psd = vec![0.0; seg / 2 + 1];
        let mut nseg = 0;
        let mut start = 0;
        while start + seg <= x.len() {
            let mut buf: Vec<Complex64> = (0..seg)
                .map(|i| Complex64::new(x[start + i] * hann[i], 0.0))
                .collect();
            fft.process(&mut buf);
            for (k, p) in psd.iter_mut().enumerate() {
                *p += buf[k].norm_sqr();
            }
            nseg += 1;
            start += seg / 2;
        }
        let fs = 1.0 / c.sample_time;
        let df = fs / seg as f64;
        for p in psd.iter_mut() {
            *p *= 2.0 / (fs * wpow * nseg as f64);
        }
        // Bands from 0.02 Hz to 4 Hz (well inside the record and Nyquist).
        let edges = [0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0];
        for w in edges.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            let bins: Vec<usize> = (1..seg / 2)
                .filter(|&k| {
                    let f = k as f64 * df;
                    f >= lo && f < hi
                })
                .collect();
            let est: f64 = bins.iter().map(|&k| psd[k]).sum::<f64>() / bins.len() as f64;
            let target: f64 = bins
                .iter()
                .map(|&k| kaimal_psd(k as f64 * df, 6.0, c.sigma(), 150.0))
                .sum::<f64>()
                / bins.len() as f64;
            // Overlapping Hann segments: ~nseg*1.9/2 effective independent averages per bin.
            let nu = bins.len() as f64 * nseg as f64 * 0.9;
            let tol = 4.0 / nu.sqrt() + 0.05;
            let rel = (est - target).abs() / target;
            assert!(
                rel < tol,
                "band {lo}-{hi} Hz: est {est} target {target} rel {rel} tol {tol}"
            );
        }
    }

    #[test]
    fn seeded_and_reproducible() {
        let a = synthesize(&cfg(10.0, 0.01, 1)).unwrap();
        let b = synthesize(&cfg(10.0, 0.01, 1)).unwrap();
        let c = synthesize(&cfg(10.0, 0.01, 2)).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(a.len(), 1000);
    }

    #[test]
    fn zero_turbulence_is_constant() {
        let c = WindConfig {
            turbulence_intensity: 0.0,
            duration: 1.0,
            sample_time: 0.1,
            ..WindConfig::default()
        };
        let s = synthesize(&c).unwrap();
        assert!(s.speed.iter().all(|&v| v == 6.0));
    }
}
