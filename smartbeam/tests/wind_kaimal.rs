//! The synthetic wind record: the Kaimal spectrum's normalization, the one-point
//! statistics over an ensemble of seeds, a chi-square test of one record's spectrum,
//! reproducibility by seed and the constant record without turbulence.

use smartbeam::wind::{captured_variance, kaimal_cdf, kaimal_psd, synthesize, WindConfig};

fn cfg(duration: f64, dt: f64, seed: u64) -> WindConfig {
    WindConfig {
        duration,
        sample_time: dt,
        seed,
        ..WindConfig::default()
    }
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

/// Ensemble check of the one-point statistics. Across seeds, V(t0) - U at a
/// fixed instant is a sum of cosines with independent uniform phases, so its
/// ensemble mean is 0 and its ensemble variance is sum A_k^2 / 2, the
/// captured Kaimal variance (the target sigma^2 less the analytically known
/// energy below half the lowest record frequency and above Nyquist). The
/// tolerances are 4 standard deviations of the estimators for M seeds:
/// sqrt(var / M) for the mean, and sqrt(2 / M) var for the mean square (the
/// Gaussian value; random-phase sums have kurtosis <= 3, so it is an upper
/// bound). The time average of one record is not tested: it is U by
/// construction (no DC bin).
#[test]
fn ensemble_mean_and_variance_match_target() {
    let m = 20_000;
    let (duration, dt) = (100.0, 0.1);
    let c0 = cfg(duration, dt, 0);
    let cap = captured_variance(&c0);
    let sigma2 = c0.sigma() * c0.sigma();
    // Out-of-band loss for T = 100 s: F(1/(2T)) below, sigma^2 - F(f_N) above.
    let below = kaimal_cdf(0.5 / duration, 6.0, c0.sigma(), 150.0);
    assert!(cap < sigma2 - below && cap > 0.5 * sigma2, "cap {cap}");
    let n0 = 377; // any fixed sample
    let x: Vec<f64> = (0..m)
        .map(|seed| {
            synthesize(&cfg(duration, dt, 1000 + seed as u64))
                .unwrap()
                .speed[n0]
                - 6.0
        })
        .collect();
    let mean = x.iter().sum::<f64>() / m as f64;
    let ms = x.iter().map(|v| v * v).sum::<f64>() / m as f64;
    let tol_mean = 4.0 * (cap / m as f64).sqrt();
    let tol_var = 4.0 * (2.0 / m as f64).sqrt() * cap;
    assert!(
        mean.abs() < tol_mean,
        "ensemble mean {mean}, tol {tol_mean}"
    );
    assert!(
        (ms - cap).abs() < tol_var,
        "ensemble variance {ms} vs captured Kaimal variance {cap} (tol {tol_var})"
    );
    // The same estimator tells the full sigma^2 apart (the captured share is ~2/3).
    assert!((ms - sigma2).abs() > tol_var, "{ms} vs {sigma2}");
}

/// Welch PSD (periodic Hann, 50 % overlap, K segments) of one long record
/// against the Kaimal target, as a chi-square test. For a Gaussian process
/// each Welch bin estimate is S(f) chi^2_nu / nu with
/// nu = 2K / (1 + 2 rho^2), rho = sum w[n] w[n + N/2] / sum w^2 (1/6 for
/// Hann); every third bin is used, which makes the Hann-windowed bins
/// uncorrelated. So sum nu P_k / S_k over M bins is chi^2 with M nu degrees
/// of freedom: mean M nu, standard deviation sqrt(2 M nu). Random phases on
/// fixed amplitudes scatter less than Gaussian noise, so 4 sigma is a safe
/// bound. Window leakage biases a bin by about S''/(2S) times the Hann
/// kernel's second moment (1/3 bin^2), i.e. < 0.74/k^2 for the Kaimal
/// spectrum at bin k (S''/S <= (5/3)(8/3)/f^2); only bins k >= 10 are used
/// and that bound is added to the tolerance. The same statistic must reject
/// a 10 % wrong target, so the test can fail.
#[test]
fn spectrum_matches_kaimal_chi_square() {
    let c = cfg(36_000.0, 0.1, 11);
    let s = synthesize(&c).unwrap();
    let seg = 4096;
    let x: Vec<f64> = s.speed.iter().map(|v| v - 6.0).collect();
    let hann = crate::common::hann(seg);
    let wpow: f64 = hann.iter().map(|w| w * w).sum();
    let rho: f64 = (0..seg / 2)
        .map(|i| hann[i] * hann[i + seg / 2])
        .sum::<f64>()
        / wpow;
    assert!((rho - 1.0 / 6.0).abs() < 1e-3, "rho {rho}");
    let fs = 1.0 / c.sample_time;
    let df = fs / seg as f64;
    let (psd, nseg) = crate::common::welch(&x, fs, seg);
    let nu = 2.0 * nseg as f64 / (1.0 + 2.0 * rho * rho);
    let target = |k: usize| kaimal_psd(k as f64 * df, 6.0, c.sigma(), 150.0);
    // Bins k >= 10 up to 4 Hz (Nyquist 5 Hz), every third one.
    let bins: Vec<usize> = (10..)
        .step_by(3)
        .take_while(|&k| k as f64 * df < 4.0)
        .collect();
    let bias = |k: usize| 0.74 / (k * k) as f64;
    // Relative deviation of sum nu P/S from its chi-square mean, and its tolerance.
    let stat = |ks: &[usize], scale: f64| {
        let q: f64 = ks.iter().map(|&k| nu * psd[k] / (scale * target(k))).sum();
        let dofs = ks.len() as f64 * nu;
        let tol = 4.0 * (2.0 / dofs).sqrt() + bias(ks[0]);
        ((q - dofs) / dofs, tol)
    };
    let (dev, tol) = stat(&bins, 1.0);
    assert!(
        dev.abs() < tol,
        "all {} bins: deviation {dev}, tol {tol}",
        bins.len()
    );
    let (dev_wrong, _) = stat(&bins, 1.1);
    assert!(
        dev_wrong.abs() > tol,
        "a 10 % wrong target passes: {dev_wrong}"
    );
    // Band by band (log-spaced), so a shape error cannot hide in the total.
    let edges = [10.0 * df, 0.1, 0.4, 1.6, 4.0];
    for e in edges.windows(2) {
        let band = crate::common::bins_in(&bins, df, e[0], e[1]);
        assert!(band.len() >= 10, "band {e:?}: {} bins", band.len());
        let (dev, tol) = stat(&band, 1.0);
        assert!(
            dev.abs() < tol,
            "band {:.3}-{:.3} Hz: deviation {dev}, tol {tol}",
            e[0],
            e[1]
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
