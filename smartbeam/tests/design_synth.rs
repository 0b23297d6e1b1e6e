//! The default beam problem end to end: synthesis, verification, the
//! controller's sign convention, and the disturbance attenuation it buys.

use smartbeam::config::Config;
use smartbeam::design;
use std::f64::consts::PI;

/// One synthesis shared by the assertions (synthesis is the expensive part).
#[test]
fn default_design_meets_spec_and_verifies() {
    let cfg = Config::default();
    let d = design::synthesize(
        &cfg.control,
        &fmu_plant::Beam::from_config(&cfg.beam).unwrap(),
    )
    .expect("default synthesis");
    let v = &d.verification;
    // Spec: γ < 1 with the default weights.
    assert!(v.gamma < 1.0, "gamma {} >= 1", v.gamma);
    // Order of the central controller = order of P (Eq. 47: 36).
    assert_eq!(d.controller.nstates(), 36);
    // Verified: stable, ‖F_l(P,K)‖∞ ≤ γ (slack 1e-5 = the norm algorithm's
    // relative accuracy with margin), and not far below γ: the bisection
    // brackets γ_opt within gamma_tol = 0.1 %, and γ_opt ≤ ‖F_l‖∞, so
    // ‖F_l‖∞ ≥ γ/(1 + tol) up to the central controller's slack; we allow 5 %.
    assert!(v.max_real_pole < 0.0);
    assert!(v.closed_loop_norm <= v.gamma * (1.0 + 1e-5));
    assert!(
        v.closed_loop_norm >= 0.5 * v.gamma,
        "norm {} far below gamma {}",
        v.closed_loop_norm,
        v.gamma
    );
    assert!(v.sweep_max <= v.gamma * (1.0 + 1e-5));
    assert!(
        v.riccati_residual_x < 1e-8 && v.riccati_residual_y < 1e-8,
        "{v:?}"
    );

    // Independent re-check of the norm with a dense sweep of our own LFT on
    // the packed plant: the sweep is a lower bound of ‖·‖∞, so it must be ≤ γ.
    let cl = d
        .plant
        .packed()
        .lft(&d.controller, d.plant.nu(), d.plant.ny())
        .unwrap();
    let om: Vec<f64> = lti::freqresp::log_grid(0.01, 1e5, 3000)
        .iter()
        .map(|f| 2.0 * PI * f)
        .collect();
    let peak = lti::freqresp::sigma_max(&cl, &om)
        .into_iter()
        .fold(0.0, f64::max);
    assert!(
        peak <= v.gamma * (1.0 + 1e-6),
        "sweep peak {peak} > gamma {}",
        v.gamma
    );

    // Sign convention: the file stores K for u = +K y. Flipping the sign
    // (u = −K y, the other common convention) must break the design.
    let kf = d.controller_file(500.0, "sha256:test", 1e-3).unwrap();
    let back =
        fmu_controller::ControllerFile::from_json_str(&kf.to_json_string(), "k.json").unwrap();
    let k = back.state_space();
    assert_eq!(k, d.controller);
    let mut neg = k.clone();
    neg.c = -neg.c;
    neg.d = -neg.d;
    let cl_neg = d
        .plant
        .packed()
        .lft(&neg, d.plant.nu(), d.plant.ny())
        .unwrap();
    let poles = cl_neg.poles();
    let unstable = poles.iter().any(|l| l.re >= 0.0);
    let peak_neg = lti::freqresp::sigma_max(&cl_neg, &om)
        .into_iter()
        .fold(0.0, f64::max);
    assert!(
        unstable || peak_neg > v.gamma * 1.5,
        "u = -K y also meets the spec: {peak_neg}"
    );

    // The controller reduces the unweighted d→e peak (paper Fig. 16).
    let grid = cfg.control.freq_grid_hz();
    let f16 = d.disturbance_sigma(&grid).unwrap().unwrap();
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    let (open, closed) = (max(&f16.d_to_e_open), max(&f16.d_to_e_closed));
    assert!(
        closed < 0.5 * open,
        "d->e peak open {open:e} closed {closed:e}"
    );
    // Fig. 14 stays below γ on the grid.
    let f14 = d.weighted_loop_sigma(&grid);
    assert!(f14.sigma.iter().all(|&s| s <= v.gamma * (1.0 + 1e-5)));
}
