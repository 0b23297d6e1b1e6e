//! The plant FMU's modal ZOH against independent truths: the dense exponential of the
//! same (A, B) (`lti::discretize::ZohStepper`) over many steps, and on a 200-element
//! mesh the static deflection under a held wind pressure after the transient has died
//! out, against the analytic cantilever p b L⁴/(8 EI) and the beam's K⁻¹f.
//!
//! Tolerances: both steppers are exact maps of one system and differ by rounding. Per
//! step the dense exponential loses ~ε per squaring (log₂ of the balanced ‖A h‖ ≈
//! ω_max h of them) and the modal one ~ε; both carry the lowest ω² with the absolute
//! rounding ε ω_max² of the stiffness, a relative ε κ, κ = (ω_max/ω₁)², which drifts the
//! first mode's phase by ε κ ω₁ t and its static gain by ε κ.

use fmi2::Model;
use fmu_plant::config::{BeamConfig, DampingModel, Zeta};
use fmu_plant::fmu::PlantFmu;
use fmu_plant::Beam;
use lti::discretize::ZohStepper;
use nalgebra::DVector;

const EPS: f64 = f64::EPSILON;

/// A named change of the default damping.
type Damping = (&'static str, fn(&mut BeamConfig));

fn with(elements: usize, damping: impl Fn(&mut BeamConfig)) -> BeamConfig {
    let mut c = BeamConfig {
        elements,
        ..BeamConfig::default()
    };
    // Patches on the quarter boundaries, as the default has them for 4 elements.
    damping(&mut c);
    c
}

/// 400 steps of 1 ms with u[1] = 100 V, p_wind = 20 Pa, a_base switching sign every 50
/// steps, for 4, 8 and 20 elements and Rayleigh (default, and heavy β so the high modes
/// are over-damped) and modal damping with per-mode ζ from 0 to 10 (ζ > 1 included):
/// the FMU's state against the dense ZohStepper's on the same A, B, to
/// 8 ε (max(1, ω_max h) · steps + κ max(1, ω₁ T)) of each block's largest value.
#[test]
fn modal_stepping_matches_the_dense_zoh() {
    let dampings: [Damping; 3] = [
        ("rayleigh", |_| {}),
        ("heavy rayleigh", |c| c.damping.beta = 1e-3),
        ("modal", |c| {
            c.damping.model = DampingModel::Modal;
            c.damping.zeta = Zeta::PerMode(vec![0.01, 2.0, 0.0, 10.0, 0.05, 1.0]);
        }),
    ];
    for ne in [4usize, 8, 20] {
        for (name, damping) in dampings {
            let cfg = with(ne, damping);
            let mut fmu = PlantFmu::from_config(cfg.clone()).unwrap();
            fmu.exit_initialization().unwrap();
            assert!(fmu.steps_modally(), "{name}, ne {ne}");
            let beam = Beam::from_config(&cfg).unwrap();
            let ss = beam.plant_system();
            let mut dense = ZohStepper::new(ss.a.clone(), ss.b.clone(), 2).unwrap();
            let layout = fmu.layout().clone();
            let vr0 = layout.input_vr0();
            let (vr_u1, vr_p, vr_a) = (
                vr0,
                vr0 + layout.na as u32,
                vr0 + layout.n_inputs() as u32 - 1,
            );
            let mut u = DVector::zeros(layout.n_inputs());
            let mut x = DVector::zeros(layout.n_states());
            let h = 1e-3;
            let steps = 400;
            let n2 = 2 * ne;
            let (mut big, mut err) = ([0.0f64; 2], [0.0f64; 2]);
            for s in 0..steps {
                let a = if (s / 50) % 2 == 0 { 2.0 } else { -2.0 };
                fmu.set_real(&[vr_u1, vr_p, vr_a], &[100.0, 20.0, a])
                    .unwrap();
                u[0] = 100.0;
                u[layout.na] = 20.0;
                u[layout.n_inputs() - 1] = a;
                fmu.do_step(s as f64 * h, h).unwrap();
                dense.step(&mut x, &u, h).unwrap();
                let xm = fmu.state();
                for i in 0..2 * n2 {
                    let b = i / n2;
                    big[b] = big[b].max(x[i].abs());
                    err[b] = err[b].max((x[i] - xm[i]).abs());
                }
            }
            let w = &beam.modes().omega;
            let (w1, wmax) = (w[0], w[w.len() - 1]);
            let kappa = (wmax / w1).powi(2);
            let time = steps as f64 * h;
            let tol =
                8.0 * EPS * ((wmax * h).max(1.0) * steps as f64 + kappa * (w1 * time).max(1.0));
            for b in 0..2 {
                assert!(
                    err[b] <= tol * big[b],
                    "{name}, ne {ne}, block {b}: {:e} of {:e} (tol {tol:e})",
                    err[b],
                    big[b]
                );
            }
        }
    }
}

/// 200 elements, a held wind pressure of 50 Pa, 60 steps of 1 s: the first mode decays
/// as e^{−ζ₁ω₁t} with ζ₁ω₁ = α/2 + βω₁²/2 ≈ 1.4 1/s, so after 60 s the transient is
/// e^{−86} of the deflection. The tip deflection then is the static one: the analytic
/// p b L⁴/(8 EI) (every element patched, so EI is uniform, and Hermite elements are
/// nodally exact for it) and the beam's own K⁻¹f, to 8 ε κ.
#[test]
fn two_hundred_elements_settle_to_the_static_deflection() {
    let cfg = with(200, |_| {});
    let mut fmu = PlantFmu::from_config(cfg.clone()).unwrap();
    fmu.exit_initialization().unwrap();
    assert!(fmu.steps_modally());
    let layout = fmu.layout().clone();
    let p = 50.0;
    fmu.set_real(&[layout.input_vr0() + layout.na as u32], &[p])
        .unwrap();
    for s in 0..60 {
        fmu.do_step(s as f64, 1.0).unwrap();
    }
    let beam = Beam::from_config(&cfg).unwrap();
    let ei = beam.element_bending_stiffness()[0];
    assert!(beam.element_bending_stiffness().iter().all(|&e| e == ei));
    let analytic = p * cfg.width * cfg.length.powi(4) / (8.0 * ei);
    let n2 = beam.n_dof();
    let tip = fmu.state()[n2 - 2];
    let static_q = beam.static_deflection(&(beam.wind_load() * p));
    let w = &beam.modes().omega;
    let kappa = (w[w.len() - 1] / w[0]).powi(2);
    let tol = 8.0 * EPS * kappa;
    for (what, truth) in [("analytic", analytic), ("K^-1 f", static_q[n2 - 2])] {
        assert!(
            (tip / truth - 1.0).abs() <= tol,
            "tip {tip:e} vs {what} {truth:e}: {:e} (tol {tol:e})",
            tip / truth - 1.0
        );
    }
    // The velocity has died out with the transient.
    let v = fmu.state().rows(n2, n2).amax();
    assert!(v <= tol * tip, "rest: |q̇| = {v:e}");
}
