//! The weighted generalized plant against the block formulas of paper Eq. 36,
//! its dimensions (Eq. 47), the JSON file, channel choices and config errors.

use nalgebra::DMatrix;
use num_complex::Complex64;
use smartbeam::config::Config;
use smartbeam::design::{self, Disturbance, GeneralizedPlant, Stations};

/// The generalized plant of a whole config (the beam built from `[beam]`).
fn plant(
    cfg: &Config,
) -> Result<(design::BeamRealization, design::Weights, GeneralizedPlant), design::DesignError> {
    let beam = fmu_plant::Beam::from_config(&cfg.beam)?;
    design::generalized_plant(&cfg.control, &beam)
}

fn c(m: &DMatrix<f64>) -> DMatrix<Complex64> {
    m.map(|v| Complex64::new(v, 0.0))
}

fn diag(ws: &[design::weights::ScalarWeight], s: Complex64) -> DMatrix<Complex64> {
    DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        ws.len(),
        ws.iter().map(|w| w.eval(s)),
    ))
}

fn rel(a: &DMatrix<Complex64>, b: &DMatrix<Complex64>) -> f64 {
    let scale = b.iter().map(|v| v.norm()).fold(0.0, f64::max).max(1e-300);
    (a - b).iter().map(|v| v.norm()).fold(0.0, f64::max) / scale
}

/// P(s) from the state-space assembly equals Eq. 36 evaluated block by block
/// with H = (sI − A)⁻¹ and the weights' own zpk formulas.
///
/// Tolerance: both sides solve with (sI − A) (the assembly's block-triangular
/// system contains it), so they differ by round-off ~ n·eps·cond(sI − A).
/// The beam's A has entries from 1 to ~1e8 (‖M⁻¹K‖), cond(sI − A) ≲ 1e8 at
/// these points: 36·2.2e-16·1e8 ≈ 1e-6 is the bound; we ask for 1e-6.
#[test]
fn generalized_plant_matches_eq36_blocks() {
    let cfg = Config::default();
    let (m, w, p) = plant(&cfg).unwrap();
    // Eq. 47: 16 + 4 + 4 + 4 + 8 = 36 for the default (first-order weights)
    assert_eq!(p.nstates(), 36);
    assert_eq!(
        (
            p.blocks.plant,
            p.blocks.wu,
            p.blocks.we,
            p.blocks.wn,
            p.blocks.wd
        ),
        (16, 4, 4, 4, 8)
    );
    assert_eq!((p.nw(), p.nu(), p.nz(), p.ny()), (8 + 4, 4, 4 + 4, 4));
    let (nu, ne, ny, nd) = (4, 4, 4, 8);
    let packed = p.packed();
    for s in [
        Complex64::new(0.0, 2.0 * std::f64::consts::PI * 3.0),
        Complex64::new(0.0, 2.0 * std::f64::consts::PI * 75.0),
        Complex64::new(-20.0, 900.0),
        Complex64::new(5.0, 0.0),
    ] {
        let n = m.a.nrows();
        let mut si_a = c(&m.a).map(|v| -v);
        for i in 0..n {
            si_a[(i, i)] += s;
        }
        let h = si_a.try_inverse().unwrap();
        let (wu, we, wn, wd) = (diag(&w.u, s), diag(&w.e, s), diag(&w.n, s), diag(&w.d, s));
        let jhg = c(&m.j) * &h * c(&m.g);
        let jhb = c(&m.j) * &h * c(&m.b);
        let chg = c(&m.c) * &h * c(&m.g);
        let chb = c(&m.c) * &h * c(&m.b);
        let got = packed.eval(s).unwrap();
        let blk =
            |r0: usize, nr: usize, c0: usize, nc: usize| got.view((r0, c0), (nr, nc)).into_owned();
        // rows: u_w (nu), e_w (ne), y (ny); cols: d_w (nd), n_w (ny), u (nu)
        let z = |r, cc| DMatrix::<Complex64>::zeros(r, cc);
        // Structural zeros: the evaluation reduces A to Hessenberg form by an
        // orthogonal similarity, which mixes the states of the blocks, so a
        // zero block comes back as round-off, n·eps·‖G(s)‖-sized (36 states:
        // ~1e-14 relative), not as an exact 0.
        let scale = got.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let is_zero = |b: DMatrix<Complex64>| b.iter().all(|v| v.norm() <= 1e-13 * scale);
        assert!(is_zero(blk(0, nu, 0, nd)), "u_w <- d_w must be 0");
        assert!(is_zero(blk(0, nu, nd, ny)), "u_w <- n_w must be 0");
        assert!(rel(&blk(0, nu, nd + ny, nu), &wu) < 1e-12, "W_u");
        assert!(
            rel(&blk(nu, ne, 0, nd), &(&we * &jhg * &wd)) < 1e-6,
            "W_e J H G W_d at {s}"
        );
        assert_eq!(blk(nu, ne, nd, ny), z(ne, ny), "e_w <- n_w must be 0");
        assert!(
            rel(&blk(nu, ne, nd + ny, nu), &(&we * &jhb)) < 1e-6,
            "W_e J H B at {s}"
        );
        assert!(
            rel(&blk(nu + ne, ny, 0, nd), &(&chg * &wd)) < 1e-6,
            "C H G W_d at {s}"
        );
        assert!(rel(&blk(nu + ne, ny, nd, ny), &wn) < 1e-12, "W_n");
        assert!(
            rel(&blk(nu + ne, ny, nd + ny, nu), &chb) < 1e-6,
            "C H B at {s}"
        );
    }
    // The paper's structure: D11 = 0, D22 = 0, D12 = [D_u; 0], D21 = [0 D_n].
    assert!(p.d11.iter().all(|&v| v == 0.0) && p.d22.iter().all(|&v| v == 0.0));
    assert!(p.d12.rows(nu, ne).iter().all(|&v| v == 0.0));
    assert!(p.d21.columns(0, nd).iter().all(|&v| v == 0.0));
}

#[test]
fn plant_file_round_trips_and_names_bad_matrix() {
    let (_, _, p) = plant(&Config::default()).unwrap();
    let text = serde_json::to_string(&p.to_file()).unwrap();
    let back = GeneralizedPlant::from_json(&text, "pg.json").unwrap();
    assert_eq!(back, p);
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["B2"][0] = serde_json::json!([1.0]);
    let e = GeneralizedPlant::from_json(&v.to_string(), "pg.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("pg.json") && e.contains("B2"), "{e}");
}

#[test]
fn channel_choices_change_the_order() {
    let mut cfg = Config::default();
    cfg.control.disturbance = Disturbance::Wind;
    let (m, _, p) = plant(&cfg).unwrap();
    assert_eq!(m.g.ncols(), 1);
    assert_eq!(p.blocks.wd, 1);
    assert_eq!(p.nstates(), 16 + 4 + 4 + 4 + 1);
    assert_eq!(p.w_names[0], "d_w:p_wind");
    cfg.control.disturbance = Disturbance::Dofs(vec![7, 8]);
    cfg.control.measured = Stations::Nodes(vec![4]);
    cfg.control.regulated = Stations::Nodes(vec![2, 4]);
    let (m, _, p) = plant(&cfg).unwrap();
    assert_eq!((m.g.ncols(), m.c.nrows(), m.j.nrows()), (2, 1, 2));
    assert_eq!(p.nstates(), 16 + 4 + 2 + 1 + 2);
    assert_eq!(p.y_names, vec!["w[4]".to_string()]);
    // The synthesis model is the scaled modal realization of the beam: an
    // exact similarity, so its transfer functions d → y and u → y must equal
    // the physical model's (x = [q; q̇], y = w4 = q_7, d = DOFs 7, 8) to
    // round-off times the conditioning of the mass-normalized modes.
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let phys = beam.state_space();
    let c_tip = phys.c.rows(3, 1).into_owned();
    let g_sel = phys.g.select_columns([6usize, 7].iter());
    let tf = |a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, s: Complex64| {
        lti::statespace::StateSpace {
            a: a.clone(),
            b: b.clone(),
            c: c.clone(),
            d: DMatrix::zeros(c.nrows(), b.ncols()),
        }
        .eval(s)
        .unwrap()
    };
    for f in [0.5, 12.0, 75.0, 300.0] {
        let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
        for (bm, bp) in [(&m.g, &g_sel), (&m.b, &phys.b)] {
            let want = tf(&phys.a, bp, &c_tip, s);
            let got = tf(&m.a, bm, &m.c, s);
            let err = (&got - &want).norm() / want.norm();
            assert!(err < 1e-10, "f = {f} Hz: modal vs physical {err:e}");
        }
    }
}

/// The error of a config text: refused at load (which validates every section and
/// names the file) or, for what needs the beam's channel counts, when the plant
/// is built.
fn config_or_plant_error(text: &str) -> String {
    match Config::from_toml_str(text, "c.toml") {
        Err(e) => {
            let m = e.to_string();
            assert!(m.contains("c.toml"), "{m}");
            m
        }
        Ok(cfg) => plant(&cfg).unwrap_err().to_string(),
    }
}

#[test]
fn config_errors_name_the_key() {
    let m = config_or_plant_error("[control]\ndisturbance = \"gusts\"\n");
    assert!(
        m.contains("control.disturbance") && m.contains("gusts"),
        "{m}"
    );
    let m = config_or_plant_error("[control]\nmeasured = { nodes = [5] }\n");
    assert!(
        m.contains("control.measured") && m.contains("node 5"),
        "{m}"
    );
    let m = config_or_plant_error("[control]\ndisturbance = { dofs = [0] }\n");
    assert!(
        m.contains("control.disturbance") && m.contains("DOF 0"),
        "{m}"
    );
    let m = config_or_plant_error("[control.weights]\nu = [0.1, 0.2]\n");
    assert!(
        m.contains("control.weights.u") && m.contains("2 entries"),
        "{m}"
    );
    let m = config_or_plant_error("[control.weights]\ne = { gain = 1.0, poles = [0.5] }\n");
    assert!(
        m.contains("control.weights.e") && m.contains("pole 0.5"),
        "{m}"
    );
    let m = config_or_plant_error("[control]\ngamma_tol = 0.0\n");
    assert!(m.contains("control.gamma_tol"), "{m}");
    let m = Config::from_toml_str("[control]\ngama_tol = 0.1\n", "c.toml")
        .unwrap_err()
        .to_string();
    assert!(m.contains("gama_tol"), "{m}");
}

/// The design model on the first 8 modes of a 16-element beam: 16 beam states, and
/// with the static flexibility of the other 24 modes its generalized plant equals
/// the full model's at 0 Hz, every block (the weights are the same). Tolerance:
/// both sides are static solves through κ(K) ≈ 1e5 (16 elements): 1e-9 relative.
/// At 5 Hz each left-out mode's response differs from its static share by the
/// factor |ω²/(ω² − ν² + 2jζων) − 1| (first order in ν for the well-damped high
/// modes of Rayleigh damping); its largest value over the left-out modes bounds the
/// relative difference, since their share of any block is at most the whole.
#[test]
fn a_reduced_design_model_keeps_the_static_gains() {
    let mut cfg = Config::default();
    cfg.beam.elements = 16;
    let beam = fmu_plant::Beam::from_config(&cfg.beam).unwrap();
    let reduced = cfg.control.beam_realization(&beam).unwrap();
    let full = cfg.control.beam_realization_full(&beam).unwrap();
    assert_eq!((reduced.a.nrows(), full.a.nrows()), (16, 64));
    assert_eq!((reduced.modes_kept, reduced.modes_total), (8, 32));
    assert!(reduced.residual.is_some() && full.residual.is_none());
    let w = cfg.control.weights_for(&reduced).unwrap();
    let (pr, pf) = (
        GeneralizedPlant::build(&reduced, &w).packed(),
        GeneralizedPlant::build(&full, &w).packed(),
    );
    assert_eq!(pr.nstates(), 36);
    let n = full.modes_total;
    let dynamic_share = |nu: f64| {
        (8..n)
            .map(|i| {
                let (w, two_zeta_w) = (full.a[(i, n + i)], -full.a[(n + i, n + i)]);
                (Complex64::new(w * w, 0.0) / Complex64::new(w * w - nu * nu, two_zeta_w * nu)
                    - 1.0)
                    .norm()
            })
            .fold(0.0, f64::max)
    };
    let nu5 = 2.0 * std::f64::consts::PI * 5.0;
    for (f, tol) in [(0.0, 1e-9), (5.0, dynamic_share(nu5) + 1e-9)] {
        let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
        let (gr, gf) = (pr.eval(s).unwrap(), pf.eval(s).unwrap());
        // Block by block, each on its own scale (the weights differ by decades):
        // rows u_w, e_w, y; columns d_w, n_w, u.
        for (r0, nr) in [(0, 4), (4, 4), (8, 4)] {
            for (c0, nc) in [(0, 8), (8, 4), (12, 4)] {
                let (a, b) = (
                    gr.view((r0, c0), (nr, nc)).into_owned(),
                    gf.view((r0, c0), (nr, nc)).into_owned(),
                );
                // A structurally zero block comes out of the LU at rounding level:
                // measured on the whole transfer matrix's scale.
                let norm = |m: &DMatrix<Complex64>| m.iter().map(|v| v.norm()).fold(0.0, f64::max);
                let scale = norm(&b).max(1e-6 * norm(&gf));
                let err = norm(&(&a - &b)) / scale;
                assert!(err <= tol, "{f} Hz, block ({r0}, {c0}): {err:e}");
            }
        }
    }
    // Without the static correction the 0 Hz gain would miss the left-out modes'
    // flexibility: the correction is not negligible at this tolerance.
    let bare = smartbeam::design::BeamRealization {
        residual: None,
        ..reduced.clone()
    };
    let pb = GeneralizedPlant::build(&bare, &w).packed();
    let s0 = Complex64::new(0.0, 0.0);
    let (gb, gf) = (pb.eval(s0).unwrap(), pf.eval(s0).unwrap());
    let y_d = |g: &DMatrix<Complex64>| g.view((8, 0), (4, 8)).into_owned();
    assert!(rel(&y_d(&gb), &y_d(&gf)) > 1e-6);
}
