//! The synthetic accelerogram: chi-square tests of the Kanai–Tajimi and
//! Clough–Penzien spectra, the closed forms against the filter they describe, and
//! the record's PGA, envelope and seed.

use crate::common::welch;
use nalgebra::{DMatrix, DVector};
use smartbeam::ground::{
    envelope, filter, kanai_tajimi, stationary, synthesize, target_psd, GroundMotionConfig,
};
use std::f64::consts::TAU;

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
        let band = crate::common::bins_in(&bins, df, e[0], e[1]);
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
