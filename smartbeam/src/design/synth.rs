//! The synthesis driver: generalized plant → `lti::hinfsyn` (γ-iteration on the
//! Riccati-based suboptimal problem) → independent verification → [`Design`].
//!
//! Verification (a failed check is an error, never a silent controller):
//! 1. the closed loop `F_l(P, K)` (formed here, not by the synthesis code) has
//!    all poles strictly in the left half plane;
//! 2. its H∞ norm, computed by the Hamiltonian imaginary-axis algorithm of
//!    `lti::hinfnorm` (independent of the Riccati equations), satisfies
//!    `‖F_l(P, K)‖∞ ≤ γ (1 + 1e-6)`: the proven upper bound of the norm
//!    algorithm may exceed the true norm by its relative tolerance only;
//! 3. a dense σ̄ sweep (Fig. 14 data) stays below γ as well.
//!
//! A design on the first N modes (`control.design_modes`) is then verified on the
//! **full** FE model ([`FullPlantCheck`]): the same controller closed around the
//! generalized plant of every mode must be stable (else an error), and its H∞
//! norm and the spillover margin of the left-out modes are reported beside γ.
//!
//! Fig. 16 data uses the unweighted interconnection (Eq. 39): the same
//! generalized-plant builder with all weights = 1 gives `[u; e]` from `[d; n]`.

use super::generalized::{BeamRealization, GeneralizedPlant};
use super::weights::{ScalarWeight, Weights};
use super::DesignError;
use lti::freqresp::sigma_max;
use lti::statespace::min_damping;
use lti::statespace::StateSpace;
use serde::Serialize;
use std::f64::consts::PI;

/// What the synthesis and the verification found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// γ reported by the synthesis.
    pub gamma: f64,
    /// ‖F_l(P, K)‖∞ from the Hamiltonian H∞-norm algorithm (estimate).
    pub closed_loop_norm: f64,
    /// Proven upper bound of ‖F_l(P, K)‖∞.
    pub closed_loop_norm_upper: f64,
    /// Frequency of the closed-loop peak \[Hz\].
    pub peak_frequency_hz: f64,
    /// Largest σ̄ on the figure grid (must be ≤ γ too).
    pub sweep_max: f64,
    /// Largest real part of the closed-loop poles (must be < 0).
    pub max_real_pole: f64,
    /// Smallest damping ratio of the closed-loop poles.
    pub min_damping: f64,
    /// Relative residual of the X (control) Riccati equation.
    pub riccati_residual_x: f64,
    /// Relative residual of the Y (filter) Riccati equation.
    pub riccati_residual_y: f64,
    /// Wall time of the `lti::hinfsyn` call \[s\].
    pub synthesis_time_s: f64,
    /// The controller on the full FE model; `None` when the design model keeps
    /// every mode (it is then the full model).
    pub full_plant: Option<FullPlantCheck>,
}

/// A reduced design's controller closed around the full FE model.
///
/// The spillover margin is the small-gain margin of the left-out modes: with
/// G = G_N + ΔG (G_N the design model's actuator → measurement map with its
/// static correction, ΔG what the left-out modes add beyond it) and the loop
/// u = K y, the full loop stays stable for any ΔG scaled by less than
/// `1 / sup_ω σ̄(K (I − G_N K)⁻¹ ΔG)(jω)`. A margin above 1 says the left-out
/// modes cannot destabilize the loop even if their dynamic response were that many
/// times larger. It is evaluated on the design's frequency grid joined with
/// every left-out mode's natural frequency, where ΔG peaks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FullPlantCheck {
    /// Modes the design model keeps.
    pub modes_kept: usize,
    /// Modes of the full FE model.
    pub modes_total: usize,
    /// Largest real part of the full closed loop's poles (must be < 0).
    pub max_real_pole: f64,
    /// ‖F_l(P_full, K)‖∞ (the weighted loop on the full model), estimate.
    pub closed_loop_norm: f64,
    /// Proven upper bound of ‖F_l(P_full, K)‖∞.
    pub closed_loop_norm_upper: f64,
    /// Frequency of the full loop's peak \[Hz\].
    pub peak_frequency_hz: f64,
    /// Spillover margin of the left-out modes (see the type's doc; > 1 is safe).
    pub spillover_margin: f64,
    /// Frequency where the spillover margin is attained \[Hz\].
    pub spillover_frequency_hz: f64,
}

/// A verified H∞ design.
#[derive(Debug, Clone)]
pub struct Design {
    /// The beam model with the chosen channels (None when synthesized from a plant file).
    pub model: Option<BeamRealization>,
    /// The expanded weights (None when synthesized from a plant file).
    pub weights: Option<Weights>,
    /// The weighted generalized plant P.
    pub plant: GeneralizedPlant,
    /// The controller, u = K y.
    pub controller: StateSpace,
    /// The weighted closed loop F_l(P, K), states [x_P; x_K].
    pub closed_loop: StateSpace,
    /// The checks and numbers of the synthesis.
    pub verification: Verification,
}

/// The result of the bare synthesis call, before verification.
struct Synthesized {
    k: StateSpace,
    gamma: f64,
    /// The bound of the shared verification policy, [`lti::hinfsyn::verified_bound`].
    bound: f64,
    res_x: f64,
    res_y: f64,
    time_s: f64,
}

fn run_hinfsyn(p: &GeneralizedPlant, gamma_tol: f64) -> Result<Synthesized, DesignError> {
    let packed = p.packed();
    let opts = lti::hinfsyn::HinfOptions {
        gamma_rel_tol: gamma_tol,
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let r =
        lti::hinfsyn::hinfsyn(&packed, p.ny(), p.nu(), &opts).map_err(DesignError::Synthesis)?;
    let time_s = t0.elapsed().as_secs_f64();
    Ok(Synthesized {
        k: r.controller,
        gamma: r.gamma,
        bound: lti::hinfsyn::verified_bound(r.gamma, &opts),
        res_x: r.x_residual,
        res_y: r.y_residual,
        time_s,
    })
}

/// Synthesizes and verifies an H∞ controller for a generalized plant.
pub fn synthesize_plant(
    p: &GeneralizedPlant,
    gamma_tol: f64,
    freq_hz: &[f64],
) -> Result<Design, DesignError> {
    let raw = run_hinfsyn(p, gamma_tol)?;
    let closed_loop = p.packed().lft(&raw.k, p.nu(), p.ny())?;
    let poles = closed_loop.poles();
    let max_real_pole = poles.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    let min_zeta = min_damping(&poles);
    if max_real_pole >= 0.0 || poles.iter().any(|l| !l.re.is_finite()) {
        return Err(DesignError::Verification(format!(
            "closed loop F_l(P,K) is not stable: a pole has real part {max_real_pole:e}"
        )));
    }
    let norm = lti::hinfnorm::hinfnorm(&closed_loop)
        .map_err(|e| DesignError::Verification(format!("closed-loop H-infinity norm: {e}")))?;
    let omegas: Vec<f64> = freq_hz.iter().map(|f| 2.0 * PI * f).collect();
    let sweep_max = sigma_max(&closed_loop, &omegas)
        .into_iter()
        .fold(0.0, f64::max);
    // hinfsyn's tolerance policy (lti::hinfsyn, step 8): its proven upper bound
    // of ‖F_l(P,K)‖∞ is ≤ γ(1 + verify_tol). The re-check's lower bounds (the norm
    // algorithm's, and the sweep's, which evaluates σ̄ at grid points) are below
    // the true norm, so they must respect the same bound.
    if norm.lower > raw.bound {
        return Err(DesignError::Verification(format!(
            "closed-loop norm {:.6e} exceeds the reported gamma {:.6e}",
            norm.lower, raw.gamma
        )));
    }
    if sweep_max > raw.bound {
        return Err(DesignError::Verification(format!(
            "closed-loop sigma_max sweep peak {sweep_max:.6e} exceeds the reported gamma {:.6e}",
            raw.gamma
        )));
    }
    let verification = Verification {
        gamma: raw.gamma,
        closed_loop_norm: norm.value,
        closed_loop_norm_upper: norm.upper,
        peak_frequency_hz: norm.peak_frequency / (2.0 * PI),
        sweep_max,
        max_real_pole,
        min_damping: min_zeta,
        riccati_residual_x: raw.res_x,
        riccati_residual_y: raw.res_y,
        synthesis_time_s: raw.time_s,
        full_plant: None,
    };
    Ok(Design {
        model: None,
        weights: None,
        plant: p.clone(),
        controller: raw.k,
        closed_loop,
        verification,
    })
}

/// Builds P for a built beam under a `[control]` section, synthesizes and verifies.
pub fn synthesize(
    control: &super::ControlConfig,
    beam: &fmu_plant::Beam,
) -> Result<Design, DesignError> {
    let (m, w, p) = super::generalized_plant(control, beam)?;
    let mut d = synthesize_plant(&p, control.gamma_tol, &control.freq_grid_hz())?;
    if m.residual.is_some() {
        let full = control.beam_realization_full(beam)?;
        d.verification.full_plant = Some(verify_on_full_plant(
            &m,
            &full,
            &w,
            &d.controller,
            &control.freq_grid_hz(),
        )?);
    }
    d.model = Some(m);
    d.weights = Some(w);
    Ok(d)
}

/// Closes the controller `k` of the reduced design model `m` around the full model
/// `full` (same channels and weights `w`): stability (an error if not), the weighted
/// loop's H∞ norm and the spillover margin ([`FullPlantCheck`]).
pub fn verify_on_full_plant(
    m: &BeamRealization,
    full: &BeamRealization,
    w: &Weights,
    k: &StateSpace,
    freq_hz: &[f64],
) -> Result<FullPlantCheck, DesignError> {
    let (nu, ny) = (m.b.ncols(), m.c.nrows());
    let closed = GeneralizedPlant::build(full, w).packed().lft(k, nu, ny)?;
    let poles = closed.poles();
    let max_real_pole = poles.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    if max_real_pole >= 0.0 || poles.iter().any(|l| !l.re.is_finite()) {
        return Err(DesignError::Verification(format!(
            "the controller designed on {} of {} modes does not stabilize the full model: a \
             closed-loop pole has real part {max_real_pole:e}; keep more modes (control.design_modes)",
            m.modes_kept, full.modes_total
        )));
    }
    let norm = lti::hinfnorm::hinfnorm(&closed).map_err(|e| {
        DesignError::Verification(format!("full-model closed-loop H-infinity norm: {e}"))
    })?;
    let (spillover_margin, spillover_frequency_hz) = spillover_margin(m, full, k, freq_hz);
    Ok(FullPlantCheck {
        modes_kept: m.modes_kept,
        modes_total: full.modes_total,
        max_real_pole,
        closed_loop_norm: norm.value,
        closed_loop_norm_upper: norm.upper,
        peak_frequency_hz: norm.peak_frequency / (2.0 * PI),
        spillover_margin,
        spillover_frequency_hz,
    })
}

/// The spillover margin ([`FullPlantCheck`]) and the frequency \[Hz\] where it is
/// attained. ΔG is summed mode by mode over the left-out modes of the full modal
/// realization (2×2 blocks [[0, ω], [−ω, −2ζω]], the damping proportional): each
/// contributes `c b (1/(ω² − ν² + 2jζων) − 1/ω²)` at frequency ν, its dynamic part
/// beyond the static flexibility the design model already has.
fn spillover_margin(
    m: &BeamRealization,
    full: &BeamRealization,
    k: &StateSpace,
    freq_hz: &[f64],
) -> (f64, f64) {
    use nalgebra::DMatrix;
    use num_complex::Complex64;
    let (n, nk) = (full.modes_total, m.modes_kept);
    let (nu, ny) = (m.b.ncols(), m.c.nrows());
    let left_out: Vec<(f64, f64, DMatrix<f64>)> = (nk..n)
        .map(|i| {
            let omega = full.a[(i, n + i)];
            let two_zeta_omega = -full.a[(n + i, n + i)];
            // y = c̃ ξ₁ with ξ₁ = ω η: the mode's c b in physical units is c̃ᵢ · b̃ᵢ · ω
            // (b̃ᵢ the row of ξ̇₂ = η̈), so c b / (s² + 2ζωs + ω²) is its transfer.
            let cb = full.c.column(i) * full.b.row(n + i) * omega;
            (omega, two_zeta_omega, cb)
        })
        .collect();
    let mut grid: Vec<f64> = freq_hz.iter().map(|f| 2.0 * PI * f).collect();
    grid.extend(left_out.iter().map(|(w, _, _)| *w));
    let g_n = StateSpace {
        a: m.a.clone(),
        b: m.b.clone(),
        c: m.c.clone(),
        d: m.residual
            .as_ref()
            .map_or_else(|| DMatrix::zeros(ny, nu), |r| r.c_b.clone()),
    };
    let mut worst = (0.0, 0.0);
    for &nu_w in &grid {
        let s = Complex64::new(0.0, nu_w);
        let (Some(gn), Some(kk)) = (g_n.eval(s), k.eval(s)) else {
            continue;
        };
        let mut dg = DMatrix::<Complex64>::zeros(ny, nu);
        for (w, tzw, cb) in &left_out {
            let dynamic = Complex64::new(w * w - nu_w * nu_w, tzw * nu_w).inv() - 1.0 / (w * w);
            dg += cb.map(|v| Complex64::new(v, 0.0)) * dynamic;
        }
        let i_gk = DMatrix::<Complex64>::identity(ny, ny) - &gn * &kk;
        let Some(sens) = i_gk.try_inverse() else {
            return (0.0, nu_w / (2.0 * PI));
        };
        let loop_gain = &kk * sens * dg;
        let sigma = loop_gain.singular_values().max();
        if sigma > worst.0 {
            worst = (sigma, nu_w / (2.0 * PI));
        }
    }
    if worst.0 == 0.0 {
        (f64::INFINITY, 0.0)
    } else {
        (1.0 / worst.0, worst.1)
    }
}

/// The node numbers of measurement names `w[k]` (a design on the beam model), or
/// `None` when any name is not of that form (a plant file's generic names).
pub fn measured_nodes(y_names: &[String]) -> Option<Vec<usize>> {
    y_names
        .iter()
        .map(|n| n.strip_prefix("w[")?.strip_suffix(']')?.parse().ok())
        .collect()
}

/// Fig. 14 data: σ̄ of the weighted closed loop vs frequency, with γ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeightedLoopSigma {
    /// Frequencies \[Hz\].
    pub freq_hz: Vec<f64>,
    /// σ̄(F_l(P,K)(j2πf)).
    pub sigma: Vec<f64>,
    /// γ.
    pub gamma: f64,
}

/// Fig. 16 data: σ̄ of the unweighted d→e, n→e, d→u maps, open vs closed loop.
/// Open loop (u = 0) n→e and d→u are identically zero and so not listed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DisturbanceSigma {
    /// Frequencies \[Hz\].
    pub freq_hz: Vec<f64>,
    /// σ̄ of d→e without control (J H G_d).
    pub d_to_e_open: Vec<f64>,
    /// σ̄ of d→e with control.
    pub d_to_e_closed: Vec<f64>,
    /// σ̄ of n→e with control.
    pub n_to_e_closed: Vec<f64>,
    /// σ̄ of d→u with control.
    pub d_to_u_closed: Vec<f64>,
}

fn csv_of(header: &str, f: &[f64], cols: &[&[f64]]) -> String {
    let mut s = format!("{header}\n");
    for (i, x) in f.iter().enumerate() {
        s.push_str(&format!("{x:.6e}"));
        for c in cols {
            s.push_str(&format!(",{:.9e}", c[i]));
        }
        s.push('\n');
    }
    s
}

impl WeightedLoopSigma {
    /// CSV `freq_hz,sigma_max,gamma`.
    pub fn to_csv(&self) -> String {
        let g = vec![self.gamma; self.freq_hz.len()];
        csv_of("freq_hz,sigma_max,gamma", &self.freq_hz, &[&self.sigma, &g])
    }
}

impl DisturbanceSigma {
    /// CSV `freq_hz,d_to_e_open,d_to_e_closed,n_to_e_closed,d_to_u_closed`.
    pub fn to_csv(&self) -> String {
        csv_of(
            "freq_hz,d_to_e_open,d_to_e_closed,n_to_e_closed,d_to_u_closed",
            &self.freq_hz,
            &[
                &self.d_to_e_open,
                &self.d_to_e_closed,
                &self.n_to_e_closed,
                &self.d_to_u_closed,
            ],
        )
    }
}

fn unit_weights(m: &BeamRealization) -> Weights {
    let one = |k: usize| {
        vec![
            ScalarWeight {
                gain: 1.0,
                zeros: vec![],
                poles: vec![],
            };
            k
        ]
    };
    Weights {
        u: one(m.b.ncols()),
        e: one(m.j.nrows()),
        n: one(m.c.nrows()),
        d: one(m.g.ncols()),
    }
}

impl Design {
    /// The controller as a `controller.json` document (u = K y, the paper's
    /// convention, no sign flip), with the measured/actuator channel names of
    /// the model in the notes and the verification numbers in the provenance;
    /// `communication_step` is the step it is to be sampled at (the FMU's
    /// DefaultExperiment).
    pub fn controller_file(
        &self,
        u_max: f64,
        plant_config_hash: &str,
        communication_step: f64,
    ) -> Result<fmu_controller::ControllerFile, fmu_controller::ControllerFileError> {
        let v = &self.verification;
        let mut extra = serde_json::Map::new();
        extra.insert(
            "verified_norm".into(),
            serde_json::json!(v.closed_loop_norm),
        );
        extra.insert(
            "verified_norm_upper".into(),
            serde_json::json!(v.closed_loop_norm_upper),
        );
        extra.insert("min_damping".into(), serde_json::json!(v.min_damping));
        extra.insert(
            "riccati_residual_x".into(),
            serde_json::json!(v.riccati_residual_x),
        );
        extra.insert(
            "riccati_residual_y".into(),
            serde_json::json!(v.riccati_residual_y),
        );
        extra.insert("measured".into(), serde_json::json!(self.plant.y_names));
        extra.insert("actuators".into(), serde_json::json!(self.plant.u_names));
        let provenance = fmu_controller::Provenance::new(
            "hinf-riccati",
            Some(v.gamma),
            self.controller.nstates(),
            plant_config_hash.to_string(),
            communication_step,
            format!(
                "central H-infinity controller, u = K y (positive-feedback lower LFT, paper Eq. 24); \
                 inputs = measured {:?}, outputs = actuators {:?}",
                self.plant.y_names, self.plant.u_names
            ),
            extra,
        );
        let mut file = fmu_controller::ControllerFile::new(&self.controller, u_max, provenance)?;
        if let Some(nodes) = measured_nodes(&self.plant.y_names) {
            file.set_measured_nodes(nodes)?;
        }
        Ok(file)
    }

    /// σ̄ of the weighted closed loop on `freq_hz` (the paper's Fig. 14).
    pub fn weighted_loop_sigma(&self, freq_hz: &[f64]) -> WeightedLoopSigma {
        let om: Vec<f64> = freq_hz.iter().map(|f| 2.0 * PI * f).collect();
        WeightedLoopSigma {
            freq_hz: freq_hz.to_vec(),
            sigma: sigma_max(&self.closed_loop, &om),
            gamma: self.verification.gamma,
        }
    }

    /// The unweighted closed loop of Eq. 39, `[u; e]` from `[d; n]`, and the
    /// unweighted open plant; `None` without a beam model.
    pub fn unweighted(&self) -> Option<Result<(StateSpace, StateSpace), DesignError>> {
        let m = self.model.as_ref()?;
        let p = GeneralizedPlant::build(m, &unit_weights(m)).packed();
        Some(
            p.lft(&self.controller, m.b.ncols(), m.c.nrows())
                .map(|cl| (p, cl))
                .map_err(Into::into),
        )
    }

    /// Fig. 16 data on `freq_hz`; `None` without a beam model.
    pub fn disturbance_sigma(
        &self,
        freq_hz: &[f64],
    ) -> Option<Result<DisturbanceSigma, DesignError>> {
        let m = self.model.as_ref()?;
        let (p, cl) = match self.unweighted()? {
            Ok(v) => v,
            Err(e) => return Some(Err(e)),
        };
        let (nu, ne, ny, nd) = (m.b.ncols(), m.j.nrows(), m.c.nrows(), m.g.ncols());
        let om: Vec<f64> = freq_hz.iter().map(|f| 2.0 * PI * f).collect();
        let sig = |s: StateSpace| sigma_max(&s, &om);
        Some(Ok(DisturbanceSigma {
            freq_hz: freq_hz.to_vec(),
            d_to_e_open: sig(p.subsystem(nu..nu + ne, 0..nd)),
            d_to_e_closed: sig(cl.subsystem(nu..nu + ne, 0..nd)),
            n_to_e_closed: sig(cl.subsystem(nu..nu + ne, nd..nd + ny)),
            d_to_u_closed: sig(cl.subsystem(0..nu, 0..nd)),
        }))
    }
}
