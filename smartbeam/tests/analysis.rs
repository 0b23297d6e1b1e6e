//! A controller on its beam, open against closed loop: the bare beam's modes against
//! the clamped-free Euler–Bernoulli frequencies, a controller of the wrong size, and
//! the amplification bands' edges and peaks.

use fmu_plant::config::BeamConfig;
use lti::statespace::StateSpace;
use nalgebra::DMatrix;
use smartbeam::analysis::{analyze, bands, EDGE_RTOL, MIN_EXCESS};
use smartbeam::design::{ControlConfig, Stations};
use std::f64::consts::PI;

/// βₙL of a clamped-free Euler–Bernoulli beam: the roots of 1 + cos x cosh x = 0,
/// by bisection in the bracket of width 2 around (n − ½)π that holds root n (the
/// first root, 1.875, in (1, 2.5)).
fn clamped_free_roots(count: usize) -> Vec<f64> {
    let g = |x: f64| 1.0 + x.cos() * x.cosh();
    (0..count)
        .map(|k| {
            let c = (k as f64 + 0.5) * PI;
            let (mut a, mut b) = if k == 0 {
                (1.0, 2.5)
            } else {
                (c - 1.0, c + 1.0)
            };
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if g(a) * g(m) <= 0.0 {
                    b = m;
                } else {
                    a = m;
                }
            }
            0.5 * (a + b)
        })
        .collect()
}

#[test]
fn open_loop_modes_are_the_clamped_free_beam_frequencies() {
    // A bare beam (no patches, so no actuators and a controller without outputs:
    // closed loop = open loop) with 1 % modal damping, so that every mode oscillates.
    // EI = E b h³/12, ρA = ρ b h, fₙ = (βₙL)² √(EI/ρA) / (2π L²).
    let elements = 10;
    let cfg = BeamConfig {
        elements,
        patches: vec![],
        damping: fmu_plant::config::DampingConfig {
            model: fmu_plant::config::DampingModel::Modal,
            zeta: fmu_plant::config::Zeta::Uniform(0.01),
            ..Default::default()
        },
        ..BeamConfig::default()
    };
    let beam = fmu_plant::Beam::from_config(&cfg).unwrap();
    let ei = cfg.host.youngs_modulus * cfg.width * cfg.thickness.powi(3) / 12.0;
    let rho_a = cfg.host.density * cfg.width * cfg.thickness;
    let n = beam.n_nodes();
    let k = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, n),
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, n),
    )
    .unwrap();
    let every_node = ControlConfig {
        measured: Stations::AllNodes,
        ..ControlConfig::default()
    };
    let a = analyze(&beam, &every_node, &k).unwrap();
    for (i, root) in clamped_free_roots(6).iter().enumerate() {
        let exact = root * root * (ei / rho_a).sqrt() / (2.0 * PI * cfg.length * cfg.length);
        let m = &a.modes[i];
        assert_eq!(m.mode, i + 1);
        // Hermite cubic elements with a consistent mass matrix are a Rayleigh–Ritz
        // method: the FE frequency is above the exact one, by (βₙℓₑ)⁴/1440 relative
        // to leading order (ℓₑ = L/ne), which the higher-order terms reduce; so
        // 0 < error ≤ (βₙℓₑ)⁴/1440 up to the eigenvalue round-off (1e-12).
        let rel = (m.open.frequency_hz - exact) / exact;
        let leading = (root / elements as f64).powi(4) / 1440.0;
        assert!(
            rel > 0.0 && rel <= leading + 1e-12,
            "mode {}: {} vs {exact} Hz, error {rel:e}, leading-order bound {leading:e}",
            i + 1,
            m.open.frequency_hz
        );
        assert!(
            (m.open.damping_ratio - 0.01).abs() < 1e-12,
            "mode {}",
            i + 1
        );
        // No control: the closed loop is the open loop.
        let cl = m.closed.unwrap();
        assert!((cl.frequency_hz - m.open.frequency_hz).abs() < 1e-12 * exact);
        assert!((cl.damping_ratio - 0.01).abs() < 1e-12);
        assert!((m.tip_ratio_at_mode - 1.0).abs() < 1e-12);
    }
    assert!(a.amplification.is_empty(), "{:?}", a.amplification);
}

#[test]
fn a_controller_of_the_wrong_size_is_named() {
    let beam = fmu_plant::Beam::from_config(&BeamConfig::default()).unwrap();
    let k = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 3),
        DMatrix::zeros(4, 0),
        DMatrix::zeros(4, 3),
    )
    .unwrap();
    let e = analyze(&beam, &ControlConfig::default(), &k)
        .unwrap_err()
        .to_string();
    assert!(e.contains("3 inputs") && e.contains("4 measured"), "{e}");
}

#[test]
fn band_edges_are_where_the_ratio_crosses_one() {
    // r(f) = 1 + 0.5 sin(ln f) is above 1 on (1, e^π) and on (e^2π, e^3π): on a
    // grid from 0.5 to 2000 Hz the first band is closed, the second open above.
    let r = |f: f64| 1.0 + 0.5 * f.ln().sin();
    let f = lti::freqresp::log_grid(0.5, 2000.0, 80);
    let v: Vec<f64> = f.iter().map(|&x| r(x)).collect();
    let b = bands(&f, &v, &r);
    assert_eq!(b.len(), 2, "{b:?}");
    let e = |x: f64| x.exp();
    // bisection to EDGE_RTOL in frequency
    assert!(
        (b[0].low_hz / 1.0 - 1.0).abs() <= 2.0 * EDGE_RTOL,
        "{:?}",
        b[0]
    );
    assert!(
        (b[0].high_hz / e(PI) - 1.0).abs() <= 2.0 * EDGE_RTOL,
        "{:?}",
        b[0]
    );
    assert!(
        (b[1].low_hz / e(2.0 * PI) - 1.0).abs() <= 2.0 * EDGE_RTOL,
        "{:?}",
        b[1]
    );
    assert_eq!(b[1].high_hz, f[f.len() - 1]);
    assert!(!b[0].open_below && !b[0].open_above && !b[1].open_below && b[1].open_above);
    // the peak: r = 1.5 at f = e^(π/2); golden section to EDGE_RTOL in ln f, where r
    // is flat to second order, so r is exact to round-off and f to √EDGE_RTOL
    assert!((b[0].peak_ratio - 1.5).abs() < 1e-12, "{:?}", b[0]);
    assert!(
        (b[0].peak_hz / e(PI / 2.0) - 1.0).abs() < 1e-4,
        "{:?}",
        b[0]
    );
    // a bump that stays within MIN_EXCESS of 1 is no band
    let flat = |f: f64| 1.0 + 0.5 * MIN_EXCESS * f.ln().sin();
    let v: Vec<f64> = f.iter().map(|&x| flat(x)).collect();
    assert!(bands(&f, &v, &flat).is_empty());
}
