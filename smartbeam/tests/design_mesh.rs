//! The default design on refined meshes: the same controller order on every mesh,
//! γ and the full-model loop converging as the theory of Hermite beam elements says.
//!
//! Theory used by the tolerances:
//! * Hermite cubic elements reproduce the Euler–Bernoulli beam's exact static
//!   deflection at the nodes for any nodal or consistent load (the beam's Green's
//!   function is piecewise cubic between loads). The design model keeps the static
//!   flexibility of the left-out modes, so its static gains are the FE model's, and
//!   those are exact: a quantity set by the static response agrees on every mesh to
//!   rounding. The default design's γ-peak is at 0 Hz, so γ (a bisection on the
//!   same feasibility tests) and the full loop's norm are mesh-independent; the
//!   norm's rounding grows with κ(K) ∝ ne⁴, about eps·1e6 at 64 elements: 1e-8.
//! * The eigenvalues ω² converge like h⁴ (h = L/ne). The differences of a mode
//!   frequency between successive meshes, d(ne) = f(ne) − f(2ne), then shrink by 16
//!   per halving; 4 → 8 → 16 → 32 elements are in the asymptotic range (the ratios
//!   are 16 up to the next term, O(h²) relative: [12, 20] holds them). The 64-element
//!   mesh is not used for rates: its rounding, eps·(ω_max/ω₁)² ≈ 2e-8 relative for
//!   mode 1, is as large as its remaining discretization error.
//! * A closed-loop pole also depends on the controller designed on each mesh, whose
//!   own rounding (Riccati residuals ~1e-9, amplified by the closed loop's
//!   eigenvector conditioning, ~1e3) is about 1e-6 relative: its error against the
//!   finest mesh falls by 16 from 4 to 8 elements, where the discretization error
//!   (1e-4, 1e-5) dominates, and then reaches that floor.

use smartbeam::analysis::analyze;
use smartbeam::config::Config;
use smartbeam::design;

/// What one mesh gives.
#[derive(Debug)]
struct MeshResult {
    elements: usize,
    order: usize,
    gamma: f64,
    full_norm: f64,
    spillover: f64,
    open_1: f64,
    open_2: f64,
    closed_1: f64,
    closed_zeta_1: f64,
}

fn design_on(elements: usize) -> MeshResult {
    let mut cfg = Config::default();
    cfg.beam.elements = elements;
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let d = design::synthesize(&cfg.control, &beam).unwrap();
    let v = &d.verification;
    let (full_norm, spillover) = match &v.full_plant {
        Some(f) => {
            assert_eq!(f.modes_kept, 8);
            assert_eq!(f.modes_total, 2 * elements);
            assert!(f.max_real_pole < 0.0);
            (f.closed_loop_norm, f.spillover_margin)
        }
        // Every mode kept: the design model is the full model.
        None => {
            assert_eq!(2 * elements, 8);
            (v.closed_loop_norm, f64::INFINITY)
        }
    };
    let a = analyze(&beam, &cfg.control, &d.controller).unwrap();
    let closed = a.modes[0].closed.expect("mode 1 oscillates in closed loop");
    MeshResult {
        elements,
        order: d.controller.nstates(),
        gamma: v.gamma,
        full_norm,
        spillover,
        open_1: a.modes[0].open.frequency_hz,
        open_2: a.modes[1].open.frequency_hz,
        closed_1: closed.frequency_hz,
        closed_zeta_1: closed.damping_ratio,
    }
}

#[test]
fn the_default_design_converges_with_the_mesh() {
    let runs: Vec<MeshResult> = [4, 8, 16, 32, 64].into_iter().map(design_on).collect();
    for r in &runs {
        eprintln!("{r:?}");
    }
    let fine = runs.last().unwrap();
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    for r in &runs {
        // 16 beam states (8 modes) + the weights' 20 on every mesh.
        assert_eq!(r.order, 36, "{r:?}");
        // The left-out modes are far above the control band.
        assert!(r.spillover > 100.0, "{r:?}");
        assert!(rel(r.gamma, fine.gamma) <= 1e-3, "{r:?}");
        assert!(rel(r.full_norm, fine.full_norm) <= 1e-8, "{r:?}");
    }
    let rates = |name: &str, f: fn(&MeshResult) -> f64| {
        let d: Vec<f64> = runs[..4].windows(2).map(|w| f(&w[0]) - f(&w[1])).collect();
        for k in 0..d.len() - 1 {
            let ratio = d[k] / d[k + 1];
            assert!(
                (12.0..=20.0).contains(&ratio),
                "{name}: d({})/d({}) = {ratio} (differences {d:?})",
                runs[k].elements,
                runs[k + 1].elements
            );
        }
    };
    rates("open-loop mode 1", |r| r.open_1);
    rates("open-loop mode 2", |r| r.open_2);
    for (name, f) in [
        (
            "closed-loop mode 1 frequency",
            (|r: &MeshResult| r.closed_1) as fn(&MeshResult) -> f64,
        ),
        ("closed-loop mode 1 damping", |r: &MeshResult| {
            r.closed_zeta_1
        }),
    ] {
        let e: Vec<f64> = runs.iter().map(|r| rel(f(r), f(fine))).collect();
        let ratio = e[0] / e[1];
        assert!(
            (12.0..=20.0).contains(&ratio),
            "{name}: e(4)/e(8) = {ratio} ({e:?})"
        );
        assert!(e[2] < e[1] && e[3] < 3e-6, "{name}: {e:?}");
    }
}
