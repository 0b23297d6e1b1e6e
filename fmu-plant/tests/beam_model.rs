//! The beam model against independent truths: Euler–Bernoulli closed forms,
//! global equilibrium, hand-integrated Eq. 3, Rayleigh modal damping.
//!
//! Tolerances: static problems on Hermite cubic elements are nodally exact
//! (the EB Green's function is a piecewise cubic), so the only error is the
//! round-off of solving K q = f, ≲ n·eps·cond(K); with cond(K) ≲ 1e7 for the
//! meshes used (≤ 10 elements), a relative 1e-9 is a safe bound. Frequencies
//! carry the discretization error O(h⁴) of Hermite cubics.

use fmu_plant::config::{BeamConfig, DampingModel, Patch, Zeta};
use fmu_plant::Beam;
use nalgebra::{DMatrix, DVector};

const BETA_L: [f64; 4] = [1.87510407, 4.69409113, 7.85475744, 10.99554073];

fn bare(ne: usize) -> BeamConfig {
    BeamConfig {
        elements: ne,
        patches: vec![],
        ..BeamConfig::default()
    }
}

fn full(ne: usize) -> BeamConfig {
    BeamConfig {
        elements: ne,
        ..BeamConfig::default()
    }
}

/// Host (+ both layers if `patched`) EI and ρA, from the formulas by hand.
fn section(c: &BeamConfig, patched: bool) -> (f64, f64) {
    let (b, h) = (c.width, c.thickness);
    let mut ei = c.host.youngs_modulus * b * h * h * h / 12.0;
    let mut ra = c.host.density * b * h;
    if patched {
        let p = &c.piezo;
        for (bp, hp) in [
            (p.sensor_width, p.sensor_thickness),
            (p.actuator_width, p.actuator_thickness),
        ] {
            ei += p.youngs_modulus * bp * ((h / 2.0 + hp).powi(3) - (h / 2.0).powi(3)) / 3.0;
            ra += p.density * bp * hp;
        }
    }
    (ei, ra)
}

fn exact_hz(c: &BeamConfig, patched: bool, mode: usize) -> f64 {
    let (ei, ra) = section(c, patched);
    BETA_L[mode].powi(2) * (ei / ra).sqrt() / (2.0 * std::f64::consts::PI * c.length.powi(2))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn uniform_beam_frequencies_and_convergence_order() {
    for patched in [false, true] {
        let mk = |ne| if patched { full(ne) } else { bare(ne) };
        let c = mk(20);
        let beam = Beam::from_config(&c).unwrap();
        let f = &beam.modes().frequencies_hz;
        for (m, fm) in f.iter().enumerate().take(4) {
            let e = rel(*fm, exact_hz(&c, patched, m));
            // Brief: ≤ 1e-4 for modes 1–3 at 20 elements; mode 4's O(h⁴)
            // error is (β₄/β₃)⁴ ≈ 4× mode 3's, still far below 1e-4.
            assert!(e <= 1e-4, "patched={patched} mode {} rel err {e:e}", m + 1);
            // Consistent mass + conforming elements: Rayleigh–Ritz upper bound.
            assert!(*fm >= exact_hz(&c, patched, m) * (1.0 - 1e-12));
        }
        // Convergence order: fit log(err) against log(ne) for ne = 4, 8, 16.
        // Hermite cubics: eigenvalue error ∝ h^(2(p+1−m)) = h⁴ (p = 3, m = 2).
        for mode in 0..3 {
            let pts: Vec<(f64, f64)> = [4usize, 8, 16]
                .iter()
                .map(|&ne| {
                    let b = Beam::from_config(&mk(ne)).unwrap();
                    let e = rel(
                        b.modes().frequencies_hz[mode],
                        exact_hz(&mk(ne), patched, mode),
                    );
                    ((ne as f64).ln(), e.ln())
                })
                .collect();
            let n = pts.len() as f64;
            let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
            let (mx, my) = (sx / n, sy / n);
            let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
                / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
            println!(
                "patched={patched} mode {}: rel. errors {:?}, fitted order {:.3}",
                mode + 1,
                pts.iter().map(|p| p.1.exp()).collect::<Vec<_>>(),
                -slope
            );
            // The asymptotic regime is reached from 4 elements on for modes 1–3;
            // ±0.3 allows for the pre-asymptotic bend of mode 3 at ne = 4.
            assert!(
                (slope + 4.0).abs() < 0.3,
                "patched={patched} mode {} slope {slope}",
                mode + 1
            );
        }
    }
}

#[test]
fn default_beam_frequencies_match_design() {
    let beam = Beam::from_config(&BeamConfig::default()).unwrap();
    let f4 = beam.modes().frequencies_hz[..4].to_vec();
    let fine = Beam::from_config(&full(20)).unwrap();
    let f20 = fine.modes().frequencies_hz[..4].to_vec();
    println!("default beam frequencies [Hz]: ne = 4: {f4:?}; ne = 20: {f20:?}");
    // DESIGN.md quotes ≈ 12.1, 75.8, 212, 416 Hz: the converged values of the
    // fully patched beam. A fine mesh matches them to their 3-digit rounding
    // (0.5 %); the default 4-element mesh is stiffer by its O(h⁴)
    // discretization error, which grows like (β_n h)⁴ and is ≈ 1.5 % for mode 4.
    for ((a, b), want) in f4.iter().zip(&f20).zip([12.1, 75.8, 212.0, 416.0]) {
        assert!(rel(*b, want) < 5e-3, "ne = 20: {b} vs {want}");
        assert!(*a >= *b && rel(*a, want) < 2e-2, "ne = 4: {a} vs {want}");
    }
}

#[test]
fn modes_are_mass_normalized() {
    let beam = Beam::from_config(&full(8)).unwrap();
    let phi = &beam.modes().shapes;
    let pmp = phi.transpose() * beam.mass() * phi;
    let pkp = phi.transpose() * beam.stiffness() * phi;
    let n = phi.ncols();
    for i in 0..n {
        for j in 0..n {
            let id = if i == j { 1.0 } else { 0.0 };
            assert!(
                (pmp[(i, j)] - id).abs() < 1e-9,
                "PhiT M Phi ({i},{j}) = {}",
                pmp[(i, j)]
            );
            let w2 = beam.modes().omega[i].powi(2);
            let want = if i == j { w2 } else { 0.0 };
            // Relative to the largest ω²: round-off of the eigen solver.
            let scale = beam.modes().omega[n - 1].powi(2);
            assert!((pkp[(i, j)] - want).abs() < 1e-9 * scale);
        }
    }
}

/// Free-DOF load vector: force `p` on the tip deflection.
fn tip_force(beam: &Beam, p: f64) -> DVector<f64> {
    let mut f = DVector::zeros(beam.n_dof());
    f[beam.n_dof() - 2] = p;
    f
}

#[test]
fn static_tip_load_is_nodally_exact() {
    let p = 10.0;
    for (c, patched) in [(bare(5), false), (full(8), true)] {
        let beam = Beam::from_config(&c).unwrap();
        let (ei, _) = section(&c, patched);
        let q = beam.static_deflection(&tip_force(&beam, p));
        let l = c.length;
        let n = beam.n_nodes();
        assert!(rel(q[2 * n - 2], p * l.powi(3) / (3.0 * ei)) < 1e-9);
        assert!(rel(q[2 * n - 1], p * l.powi(2) / (2.0 * ei)) < 1e-9);
        for (i, x) in beam.node_positions().iter().enumerate() {
            let w = p * x * x * (3.0 * l - x) / (6.0 * ei);
            let psi = p * x * (2.0 * l - x) / (2.0 * ei);
            assert!(
                rel(q[2 * i], w) < 1e-9 && rel(q[2 * i + 1], psi) < 1e-9,
                "node {i}"
            );
        }
    }
}

#[test]
fn all_actuators_bend_uniformly() {
    let c = full(8);
    let beam = Beam::from_config(&c).unwrap();
    let (ei, _) = section(&c, true);
    let v = 100.0;
    let p = &c.piezo;
    let ma = p.youngs_modulus * p.d31 * p.actuator_width * (c.thickness + p.actuator_thickness)
        / 2.0
        * v;
    let f = beam.actuator_forces() * DVector::from_element(beam.n_actuators(), v);
    let q = beam.static_deflection(&f);
    // Pure bending M_A everywhere: w = M_A x²/(2EI), ψ = M_A x/EI.
    for (i, x) in beam.node_positions().iter().enumerate() {
        assert!(rel(q[2 * i], ma * x * x / (2.0 * ei)) < 1e-9, "w node {i}");
        assert!(rel(q[2 * i + 1], ma * x / ei) < 1e-9, "psi node {i}");
    }
}

#[test]
fn single_patch_curves_only_under_itself() {
    let c = BeamConfig {
        elements: 8,
        patches: vec![Patch {
            start: 0.25,
            end: 0.5,
        }],
        ..BeamConfig::default()
    };
    let beam = Beam::from_config(&c).unwrap();
    let (ei_p, _) = section(&c, true);
    let v = 50.0;
    let ma = beam.actuator_moment_per_volt() * v;
    let q = beam.static_deflection(&(beam.actuator_forces().column(0) * v));
    let le = c.length / 8.0;
    let mut psi = vec![0.0];
    psi.extend((0..8).map(|i| q[2 * i + 1]));
    for e in 0..8 {
        let dpsi = psi[e + 1] - psi[e];
        let patched = (2..4).contains(&e);
        let want = if patched { ma * le / ei_p } else { 0.0 };
        // Absolute bound relative to the patch's rotation jump (round-off).
        assert!(
            (dpsi - want).abs() < 1e-9 * ma * le / ei_p,
            "element {e}: {dpsi} vs {want}"
        );
    }
}

#[test]
fn uniform_wind_pressure_is_nodally_exact() {
    let c = bare(6);
    let beam = Beam::from_config(&c).unwrap();
    let (ei, _) = section(&c, false);
    let pressure = 200.0;
    let ql = pressure * c.width;
    let q = beam.static_deflection(&(beam.wind_load() * pressure));
    let l = c.length;
    for (i, x) in beam.node_positions().iter().enumerate() {
        let w = ql * x * x * (6.0 * l * l - 4.0 * l * x + x * x) / (24.0 * ei);
        let psi = ql * x * (3.0 * l * l - 3.0 * l * x + x * x) / (6.0 * ei);
        assert!(rel(q[2 * i], w) < 1e-9, "w node {i}");
        assert!(rel(q[2 * i + 1], psi) < 1e-9, "psi node {i}");
    }
    assert!(rel(q[2 * 6 - 2], ql * l.powi(4) / (8.0 * ei)) < 1e-9);
    // The whole line load is distributed: Σ w-components (incl. clamped node) = p b L.
    let total: f64 = beam.wind_load_full().iter().step_by(2).sum();
    assert!(rel(total, c.width * l) < 1e-14);
}

#[test]
fn total_mass_equals_integral() {
    let one = BeamConfig {
        elements: 8,
        patches: vec![Patch {
            start: 0.5,
            end: 0.75,
        }],
        ..BeamConfig::default()
    };
    for (c, patched_len) in [(bare(4), 0.0), (full(4), 1.0), (one, 0.25)] {
        let beam = Beam::from_config(&c).unwrap();
        let (_, ra0) = section(&c, false);
        let (_, ra1) = section(&c, true);
        let want = ra0 * (c.length - patched_len) + ra1 * patched_len;
        // Sum of O(n²) positive terms: relative round-off ~ n·eps.
        assert!(
            rel(beam.total_mass(), want) < 1e-13,
            "{} vs {want}",
            beam.total_mass()
        );
    }
}

/// Steady-state gain of the plant for one input column: y = (D − C A⁻¹ B) e_k.
fn dc_gain(beam: &Beam, input: usize) -> DVector<f64> {
    let sys = beam.plant_system();
    let x = sys
        .a
        .clone()
        .lu()
        .solve(&sys.b.column(input).into_owned())
        .unwrap();
    sys.d.column(input) - &sys.c * x
}

#[test]
fn plant_layout_and_static_reactions() {
    let c = full(4);
    let beam = Beam::from_config(&c).unwrap();
    let sys = beam.plant_system();
    let (n, na) = (beam.n_nodes(), beam.n_actuators());
    assert_eq!(sys.ninputs(), na + 1 + 2 * n + 1);
    assert_eq!(sys.noutputs(), 2 * n + na + 2);
    assert_eq!(beam.plant_input_names().len(), sys.ninputs());
    assert_eq!(beam.plant_output_names().len(), sys.noutputs());
    let ss = beam.state_space();
    assert_eq!(sys.a, ss.a);
    // A is conditioned like ω_max²/1 ~ 1e9 at ne = 4: relative 1e-6 leaves
    // three orders of margin over eps·cond(A) for the solves below.
    let tol = 1e-6;
    // Tip load P on d: shear P, moment P L, deflections as the static solve.
    let p = 1.0;
    let y = dc_gain(&beam, na + 1 + 2 * n - 2);
    assert!(rel(y[2 * n + na], p) < tol, "shear {}", y[2 * n + na]);
    assert!(
        rel(y[2 * n + na + 1], p * c.length) < tol,
        "moment {}",
        y[2 * n + na + 1]
    );
    let q = beam.static_deflection(&tip_force(&beam, p));
    assert!(rel(y[n - 1], q[2 * n - 2]) < tol);
    assert!(rel(y[2 * n - 1], q[2 * n - 1]) < tol);
    // Base acceleration: shear −m a, moment −a ∫ρA x dx, on the default beam and
    // on a very stiff one (the static answer is stiffness-independent).
    for stiff in [1.0, 1e4] {
        let mut cs = c.clone();
        cs.host.youngs_modulus *= stiff;
        cs.piezo.youngs_modulus *= stiff;
        let b = Beam::from_config(&cs).unwrap();
        let (_, ra) = section(&cs, true);
        let y = dc_gain(&b, na + 1 + 2 * n);
        assert!(
            rel(y[2 * n + na], -b.total_mass()) < tol,
            "stiff {stiff}: shear {}",
            y[2 * n + na]
        );
        assert!(rel(y[2 * n + na], -ra * cs.length) < tol);
        assert!(rel(y[2 * n + na + 1], -ra * cs.length.powi(2) / 2.0) < tol);
    }
    // Wind pressure: shear p b L, moment p b L²/2.
    let y = dc_gain(&beam, na);
    assert!(rel(y[2 * n + na], c.width * c.length) < tol);
    assert!(rel(y[2 * n + na + 1], c.width * c.length.powi(2) / 2.0) < tol);
    // An actuator is a self-equilibrated moment pair (even the root patch,
    // whose −M_A acts on the clamped node): no static support load at all.
    let y = dc_gain(&beam, 0);
    assert!(y[2 * n + na].abs() < 1e-6 * beam.actuator_moment_per_volt() / c.length);
    assert!((y[2 * n + na + 1]).abs() < 1e-6 * beam.actuator_moment_per_volt());
}

/// Dynamic check of the reaction feedthrough by global balance: with
/// β-only damping (D r = 0 for rigid motions r), the support load is
/// −R = −(rᵀ M_full ü_total − rᵀ F_total) for r = rigid translation (shear) and
/// rigid rotation about x = 0 (moment), for any state and input.
#[test]
fn reaction_satisfies_global_balance() {
    let mut c = full(4);
    c.damping.alpha = 0.0;
    let beam = Beam::from_config(&c).unwrap();
    let sys = beam.plant_system();
    let (n, na) = (beam.n_nodes(), beam.n_actuators());
    let nx = sys.nstates();
    let nin = sys.ninputs();
    // Deterministic pseudo-random state and input of physical magnitude.
    let x = DVector::from_fn(nx, |i, _| ((i as f64 * 1.7).sin()) * 1e-3);
    let u = DVector::from_fn(nin, |i, _| ((i as f64 * 2.3).cos()) * 10.0);
    let y = &sys.c * &x + &sys.d * &u;
    let xdot = &sys.a * &x + &sys.b * &u;
    let a = u[nin - 1];
    let nd = 2 * (n + 1);
    let mut acc = DVector::zeros(nd);
    acc[0] = a;
    for i in 0..2 * n {
        acc[2 + i] = xdot[2 * n + i] + if i % 2 == 0 { a } else { 0.0 };
    }
    // Applied loads on all DOFs.
    let mut f = beam.actuator_forces_full() * u.rows(0, na) + beam.wind_load_full() * u[na];
    for i in 0..2 * n {
        f[2 + i] += u[na + 1 + i];
    }
    let xs: Vec<f64> = std::iter::once(0.0).chain(beam.node_positions()).collect();
    let r_t = DVector::from_fn(nd, |i, _| if i % 2 == 0 { 1.0 } else { 0.0 });
    let r_r = DVector::from_fn(nd, |i, _| if i % 2 == 0 { xs[i / 2] } else { 1.0 });
    let m = beam.mass_full();
    let shear = -(r_t.dot(&(m * &acc)) - r_t.dot(&f));
    let moment = -(r_r.dot(&(m * &acc)) - r_r.dot(&f));
    let scale = f.amax() + (m * &acc).amax();
    assert!(
        (y[2 * n + na] - shear).abs() < 1e-8 * scale,
        "{} vs {shear}",
        y[2 * n + na]
    );
    assert!(
        (y[2 * n + na + 1] - moment).abs() < 1e-8 * scale,
        "{} vs {moment}",
        y[2 * n + na + 1]
    );
}

#[test]
fn sensor_charge_under_linear_curvature() {
    let c = full(8);
    let beam = Beam::from_config(&c).unwrap();
    let (ei, _) = section(&c, true);
    let p = 5.0;
    let q = beam.static_deflection(&tip_force(&beam, p));
    let charge = beam.sensor_charge() * &q;
    let volt = beam.sensor_voltage() * &q;
    let pz = &c.piezo;
    let zs = (c.thickness + pz.sensor_thickness) / 2.0;
    let l = c.length;
    for (k, patch) in c.patches.iter().enumerate() {
        // κ(x) = P(L − x)/EI; ∫_a^b κ dx = P[(L−a)² − (L−b)²]/(2EI).
        let (a, b) = (patch.start, patch.end);
        let int_kappa = p * ((l - a).powi(2) - (l - b).powi(2)) / (2.0 * ei);
        let want = pz.youngs_modulus * pz.d31 * pz.sensor_width * zs * int_kappa;
        assert!(
            rel(charge[k], want) < 1e-9,
            "patch {k}: {} vs {want}",
            charge[k]
        );
        let cp = pz.permittivity * pz.sensor_width * (b - a) / pz.sensor_thickness;
        assert!(rel(volt[k], want / cp) < 1e-9);
    }
}

/// Eigenvalues of A vs the roots of s² + 2ζω s + ω² per mode.
fn check_damping_roots(beam: &Beam, zeta: impl Fn(usize, f64) -> f64) {
    let ss = beam.state_space();
    let mut got: Vec<_> = ss.a.complex_eigenvalues().iter().copied().collect();
    let modes = beam.modes();
    for (i, &w) in modes.omega.iter().enumerate() {
        let z = zeta(i, w);
        let disc = num_complex_sqrt(z * z - 1.0);
        for sgn in [1.0, -1.0] {
            let want = (-z * w + sgn * w * disc.0, sgn * w * disc.1);
            let (idx, err) = got
                .iter()
                .enumerate()
                .map(|(k, e)| {
                    (
                        k,
                        ((e.re - want.0).powi(2) + (e.im - want.1).powi(2)).sqrt(),
                    )
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            // Eigenvalue round-off ~ eps‖A‖κ(V); ‖A‖ ~ ω_max² ≈ 1e9 at ne = 4
            // ⇒ absolute ~1e-6 after κ(V) ~ 1e2–1e3; scaled to |λ| = ω it is
            // ≤ 1e-6 relative for every mode.
            assert!(err < 1e-6 * w, "mode {}: {err} (|λ| = {w})", i + 1);
            if disc.1 != 0.0 && sgn > 0.0 {
                let e = got[idx];
                let zeta_back = -e.re / (e.re * e.re + e.im * e.im).sqrt();
                assert!(
                    (zeta_back - z).abs() < 1e-6,
                    "mode {}: zeta {zeta_back} vs {z}",
                    i + 1
                );
            }
            got.remove(idx);
        }
    }
}

/// √x for real x as (re, im).
fn num_complex_sqrt(x: f64) -> (f64, f64) {
    if x >= 0.0 {
        (x.sqrt(), 0.0)
    } else {
        (0.0, (-x).sqrt())
    }
}

#[test]
fn rayleigh_damping_ratios_from_eigenvalues() {
    let c = BeamConfig::default();
    let beam = Beam::from_config(&c).unwrap();
    let (al, be) = (c.damping.alpha, c.damping.beta);
    check_damping_roots(&beam, |_, w| al / (2.0 * w) + be * w / 2.0);
}

#[test]
fn modal_damping_ratios_from_eigenvalues() {
    let mut c = BeamConfig::default();
    c.damping.model = DampingModel::Modal;
    c.damping.zeta = Zeta::PerMode(vec![0.01, 0.02, 0.05]);
    let beam = Beam::from_config(&c).unwrap();
    check_damping_roots(&beam, |i, _| [0.01, 0.02, 0.05][i.min(2)]);
    // Uniform ζ.
    c.damping.zeta = Zeta::Uniform(0.03);
    let beam = Beam::from_config(&c).unwrap();
    check_damping_roots(&beam, |_, _| 0.03);
}

#[test]
fn state_space_matches_paper_structure() {
    let beam = Beam::from_config(&BeamConfig::default()).unwrap();
    let ss = beam.state_space();
    let n2 = beam.n_dof();
    let mass = beam.mass();
    // M · (lower block of G) = I and M · (lower B) = f*: G = [0; M⁻¹], B = [0; M⁻¹f*].
    let g_low = ss.g.rows(n2, n2).into_owned();
    let eye = &mass * g_low;
    assert!((eye - DMatrix::<f64>::identity(n2, n2)).amax() < 1e-9);
    assert!(ss.g.rows(0, n2).amax() == 0.0 && ss.b.rows(0, n2).amax() == 0.0);
    let fb = &mass * ss.b.rows(n2, n2);
    assert!((fb - beam.actuator_forces()).amax() < 1e-9 * beam.actuator_moment_per_volt());
    // C picks x₁, x₃, … (the deflections), J = C by default.
    for i in 0..beam.n_nodes() {
        assert_eq!(ss.c[(i, 2 * i)], 1.0);
        assert_eq!(ss.c.row(i).sum(), 1.0);
    }
    assert_eq!(ss.c, ss.j);
}
