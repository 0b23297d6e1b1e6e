//! What the tests share: Welch's power-spectral-density estimate, the independent
//! check both synthetic-signal generators (Kaimal wind, Clough–Penzien ground
//! motion) are tested against, and its own test.

use rustfft::{num_complex::Complex64, FftPlannerScalar};
use std::f64::consts::TAU;

/// The periodic Hann window of `seg` samples.
pub fn hann(seg: usize) -> Vec<f64> {
    (0..seg)
        .map(|i| 0.5 - 0.5 * (TAU * i as f64 / seg as f64).cos())
        .collect()
}

/// One-sided Welch PSD (periodic Hann, 50 % overlap, `seg` samples per
/// segment) of `x` sampled at `fs`; returns (PSD per bin, segment count).
pub fn welch(x: &[f64], fs: f64, seg: usize) -> (Vec<f64>, usize) {
    let hann = hann(seg);
    let wpow: f64 = hann.iter().map(|w| w * w).sum();
    let fft = FftPlannerScalar::new().plan_fft_forward(seg);
    let mut psd = vec![0.0; seg / 2 + 1];
    let (mut nseg, mut start) = (0, 0);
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
    for p in psd.iter_mut() {
        *p *= 2.0 / (fs * wpow * nseg as f64);
    }
    (psd, nseg)
}

/// The entries of `bins` whose frequency k·`df` lies in [`lo`, `hi`): one
/// band of a band-by-band spectrum check.
pub fn bins_in(bins: &[usize], df: f64, lo: f64, hi: f64) -> Vec<usize> {
    bins.iter()
        .copied()
        .filter(|&k| (lo..hi).contains(&(k as f64 * df)))
        .collect()
}

/// A sine of amplitude A on a bin centre puts its power A²/2 into the
/// Hann main lobe: the PSD summed over the lobe times Δf is A²/2 up to
/// rounding (the Hann window's equivalent noise bandwidth is accounted for
/// by the normalisation by Σ w²).
#[test]
fn a_sine_s_power_is_recovered() {
    let (fs, seg, k0, a) = (64.0, 64, 8, 3.0);
    let x: Vec<f64> = (0..seg * 8)
        .map(|n| a * (TAU * k0 as f64 * n as f64 / seg as f64).sin())
        .collect();
    let (psd, nseg) = welch(&x, fs, seg);
    assert_eq!(nseg, 15);
    let df = fs / seg as f64;
    let power: f64 = psd[k0 - 1..=k0 + 1].iter().sum::<f64>() * df;
    assert!((power - a * a / 2.0).abs() < 1e-9, "{power}");
}
