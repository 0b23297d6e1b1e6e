//! The design-mode uncertain plant: `P_Δ` on the first N modes with the
//! full complex block that covers the others (`robust::truncation`).
//!
//! 1. Exact: closing the covered `P_Δ` with δ and the left-out modes' true
//!    operator `T(δ, jω)` reproduces, at each frequency, the full perturbed
//!    beam built by the beam model itself (every mode, physical parameters
//!    scaled).
//! 2. Certified: `T(δ, jω)` lies inside the cover for every sampled δ
//!    (vertices and random points) and frequency, and the cover is not
//!    vacuous.
//! 3. A μ grid the cover does not reach is refused, naming the frequencies.
//! 4. The LFT's size follows the design, not the mesh.
//!
//! (That the covered μ bounds bracket the full-model LFT's is
//! `robust_reduced_design`'s: both analyses of one reduced design.)

use lti::mu::{freq_response, CMatrix, SweepControl};
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use smartbeam::config::Config;
use smartbeam::design::{DesignModes, GeneralizedPlant};
use smartbeam::robust::analysis::{analysis_mu_options, analyze, grid_hz};
use smartbeam::robust::lft::{build, parameter_delta, perturbed_beam_config, UncertainPlant};
use smartbeam::robust::truncation::ParameterDeltas;
use smartbeam::robust::Parameter;

/// The default config on `elements` elements with a `modes`-mode design model.
fn config(elements: usize, modes: usize) -> Config {
    let mut cfg = Config::default();
    cfg.beam.elements = elements;
    cfg.control.design_modes = DesignModes::First(modes);
    cfg
}

/// Per-block δ as per-parameter values.
fn by_parameter(up: &UncertainPlant, deltas: &[f64]) -> ParameterDeltas {
    let mut p = ParameterDeltas::default();
    for (b, &v) in up.blocks.iter().zip(deltas) {
        match b.parameter {
            Some(Parameter::YoungsModulus) => p.youngs_modulus = v,
            Some(Parameter::Density) => p.density = v,
            Some(Parameter::Damping) => p.damping = v,
            Some(Parameter::D31) => p.d31 = v,
            None => {}
        }
    }
    p
}

/// `F_u(M, Δ)` of a frequency response: `M22 + M21 Δ (I − M11 Δ)⁻¹ M12`.
fn close(m: &CMatrix, delta: &CMatrix) -> CMatrix {
    let (nw, nz) = (delta.nrows(), delta.ncols());
    let m11 = m.view((0, 0), (nz, nw)).into_owned();
    let m12 = m.view((0, nw), (nz, m.ncols() - nw)).into_owned();
    let m21 = m.view((nz, 0), (m.nrows() - nz, nw)).into_owned();
    let m22 = m
        .view((nz, nw), (m.nrows() - nz, m.ncols() - nw))
        .into_owned();
    let i = CMatrix::identity(nw, nw);
    let inner = (i - delta * &m11).lu().solve(&(delta * &m12)).unwrap();
    m22 + m21 * inner
}

fn rel(a: &CMatrix, b: &CMatrix) -> f64 {
    (a - b).norm() / b.norm()
}

/// Closes the covered `P_Δ` of `cfg` with δ and the true block at a few
/// frequencies and compares with the full perturbed beam; returns the largest
/// relative difference.
fn closure_against_the_full_beam(cfg: &Config, all_deltas: &[[f64; 4]]) -> f64 {
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let tr = up.truncation.as_ref().expect("modes left out");
    let (np, na) = (tr.cover.outputs(), tr.cover.inputs());
    let nwd = up.lft.uncertainty_inputs();
    let np_params = up.blocks.iter().filter(|b| b.parameter.is_some()).count();
    let mut worst: f64 = 0.0;
    for d4 in all_deltas {
        let deltas = &d4[..np_params];
        let bc = perturbed_beam_config(&cfg.beam, &up, deltas);
        let beam = fmu_plant::Beam::from_config(&bc).unwrap();
        let m = cfg.control.beam_realization_full(&beam).unwrap();
        let full = GeneralizedPlant::build(&m, &cfg.control.weights_for(&m).unwrap()).packed();
        // the unmodelled block, if any, closed with 0
        let params = parameter_delta(&up, deltas).map(|v| Complex64::new(v, 0.0));
        for f in [0.5, 12.0, 75.0, 300.0, 1000.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            let mut delta = CMatrix::zeros(nwd + np, nwd + na);
            delta.view_mut((0, 0), (nwd, nwd)).copy_from(&params);
            delta
                .view_mut((nwd, nwd), (np, na))
                .copy_from(&tr.cover.exact(&by_parameter(&up, deltas), w));
            let response = freq_response(&tr.lft.system, w).unwrap();
            let reference = freq_response(&full, w).unwrap();
            let e = rel(&close(&response, &delta), &reference);
            // and the cover matters: without it the difference is the truncation's
            let mut no_cover = delta.clone();
            no_cover
                .view_mut((nwd, nwd), (np, na))
                .fill(Complex64::new(0.0, 0.0));
            let without = rel(&close(&response, &no_cover), &reference);
            assert!(
                without > 1e3 * e,
                "δ {deltas:?} at {f} Hz: {without:e} without T, {e:e} with"
            );
            worst = worst.max(e);
        }
    }
    worst
}

const DELTAS: [[f64; 4]; 4] = [
    [0.7, -0.4, 0.9, -1.0],
    [-1.0, 1.0, -1.0, 1.0],
    [0.0, 0.0, 0.0, 0.0],
    [1.0, -1.0, 1.0, 1.0],
];

#[test]
fn covered_lft_closed_with_the_true_block_is_the_full_perturbed_beam() {
    let cfg = config(8, 3);
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let tr = up.truncation.as_ref().expect("3 of 16 modes kept");
    assert_eq!((tr.cover.kept, tr.cover.total), (3, 16));
    // measured = regulated: one deflection correction per station
    assert_eq!(tr.cover.outputs(), 3 + 4);
    // Both sides are exact; the difference is round-off of modal coordinates
    // of a 16-mode model (condition ~ (ω_max/ω_1)² ~ 1e5 on the solves of T
    // and of the mass loop): 1e-8 leaves margin.
    let e = closure_against_the_full_beam(&cfg, &DELTAS);
    assert!(e < 1e-8, "relative difference {e:e}");
}

#[test]
fn the_closure_is_exact_for_other_channels_damping_and_blocks() {
    use smartbeam::design::{Disturbance, Stations};
    // the wind load alone, measured and regulated stations apart, with the
    // input-multiplicative unmodelled block (closed with 0)
    let mut wind = config(8, 3);
    wind.control.disturbance = Disturbance::Wind;
    wind.control.measured = Stations::Fractions(vec![0.5, 1.0]);
    wind.control.regulated = Stations::Fractions(vec![0.75]);
    wind.uncertainty.unmodelled.enabled = true;
    let up = build(&wind.beam, &wind.control, &wind.uncertainty).unwrap();
    // three distinct stations; a = [η_r; u; the wind pressure]
    let tr = up.truncation.as_ref().unwrap();
    assert_eq!((tr.cover.outputs(), tr.cover.inputs()), (3 + 3, 3 + 4 + 1));
    let e = closure_against_the_full_beam(&wind, &DELTAS);
    assert!(e < 1e-8, "wind, separate stations: {e:e}");
    // modal damping, only d31 uncertain (E, ρ and damping need Rayleigh)
    let mut modal = config(8, 3);
    modal.beam.damping.model = fmu_plant::config::DampingModel::Modal;
    modal
        .uncertainty
        .parameters
        .retain(|p| p.parameter == Parameter::D31);
    let e = closure_against_the_full_beam(&modal, &[[1.0; 4], [-0.3; 4]]);
    assert!(e < 1e-8, "modal damping, d31: {e:e}");
}

#[test]
fn the_true_block_lies_inside_the_cover_everywhere_on_the_box() {
    let cfg = config(8, 3);
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let tr = up.truncation.as_ref().unwrap();
    let cover = &tr.cover;
    assert!(cover.lowest_reach_hz < cover.first_left_out_hz);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut samples: Vec<[f64; 4]> = (0..16)
        .map(|v| std::array::from_fn(|i| if (v >> i) & 1 == 1 { 1.0 } else { -1.0 }))
        .collect();
    samples.extend((0..16).map(|_| std::array::from_fn(|_| rng.gen_range(-1.0..=1.0))));
    let mut worst: f64 = 0.0;
    for f in lti::freqresp::log_grid(1.0, 0.98 * cover.lowest_reach_hz, 25) {
        let w = 2.0 * std::f64::consts::PI * f;
        let sc = cover.scaling(w).expect("below the reach");
        for d in &samples {
            let t = cover.exact(&by_parameter(&up, d), w);
            let scaled = CMatrix::from_fn(t.nrows(), t.ncols(), |i, j| {
                let s = sc.outputs[i] * sc.inputs[j];
                if s > 0.0 {
                    t[(i, j)] / s
                } else {
                    assert_eq!(t[(i, j)].norm(), 0.0);
                    Complex64::new(0.0, 0.0)
                }
            });
            let r = lti::mu::sigma_max(&scaled);
            // a theorem, not an estimate: round-off only
            assert!(r <= 1.0 + 1e-12, "δ {d:?} at {f} Hz: σ̄(W⁻¹TW⁻¹) = {r}");
            worst = worst.max(r);
        }
    }
    eprintln!("largest σ̄(W⁻¹TW⁻¹) over the samples: {worst:.4}");
    // The bound multiplies norms of three factors and spreads them over
    // 3 × 2 sub-blocks (√6): within a factor 10 of the true operator somewhere.
    assert!(worst > 0.1, "the cover is vacuous: at most {worst}");
    // above the reach there is no cover
    assert!(cover
        .scaling(2.0 * std::f64::consts::PI * 1.01 * cover.lowest_reach_hz)
        .is_none());
}

#[test]
fn a_grid_the_cover_does_not_reach_is_refused_with_the_numbers() {
    let cfg = config(8, 4);
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let k = smartbeam::design::synthesize(&cfg.control, &beam)
        .unwrap()
        .controller;
    let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
    let reach = up.truncation.as_ref().unwrap().cover.lowest_reach_hz;
    assert!(reach < 1000.0);
    let grid = grid_hz(1.0, 1000.0, 4, &[], (1.0, 1.0), 0);
    let err = analyze(
        &up,
        &k,
        &grid,
        &analysis_mu_options(),
        &SweepControl::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("freq_max_hz") && err.contains("design_modes"),
        "{err}"
    );
    assert!(err.contains(&format!("{reach:.1} Hz")), "{err}");
}

#[test]
fn the_covered_lft_has_the_same_size_on_every_mesh() {
    let sizes: Vec<_> = [8, 16, 32]
        .iter()
        .map(|&n| {
            let cfg = config(n, 4);
            let up = build(&cfg.beam, &cfg.control, &cfg.uncertainty).unwrap();
            let tr = up.truncation.as_ref().unwrap();
            (
                up.lft.system.nstates(),
                tr.lft.uncertainty_inputs(),
                tr.lft.uncertainty_outputs(),
                tr.cover.total,
            )
        })
        .collect();
    assert_eq!(sizes[0].3, 16);
    assert_eq!(sizes[2].3, 64);
    for s in &sizes[1..] {
        assert_eq!((s.0, s.1, s.2), (sizes[0].0, sizes[0].1, sizes[0].2));
    }
}
