//! Control design for the beam (paper §III-V, DESIGN.md §2): the H∞ weights,
//! the weighted generalized plant P (Eq. 36-47), the synthesis driver around
//! `lti::hinfsyn`, and the verification that every synthesized controller
//! must pass before it is returned.
//!
//! Conventions: the controller is `u = K(s) y` and the closed loop is the lower
//! LFT `F_l(P, K) = P_zw + P_zu K (I − P_yu K)⁻¹ P_yw` (Eq. 24/31, positive
//! feedback, the same as python-control/SLICOT). The design goal is
//! `‖F_l(P, K)‖∞ < γ`; the weights are chosen so that γ < 1 means the spec is met.

pub mod generalized;
pub mod stations;
pub mod synth;
pub mod weights;

pub use generalized::{BeamRealization, GeneralizedPlant, PlantFile, Residual};
pub use stations::{DesignModes, Disturbance, Stations};
pub use synth::{
    synthesize, synthesize_plant, Design, DisturbanceSigma, Verification, WeightedLoopSigma,
};
pub use weights::{WeightEntry, WeightSpec, Weights, WeightsBode, WeightsConfig};

use serde::{Deserialize, Serialize};

/// The `[control]` section of the config: weights, channel choices, tolerances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlConfig {
    /// How many modes of the FE model the design model keeps (the rest enter as
    /// their static flexibility); the controller is verified on the full model.
    pub design_modes: DesignModes,
    /// Disturbance channels of P: force and moment at stations, `"nodal"`, `"wind"`
    /// or generalized DOFs.
    pub disturbance: Disturbance,
    /// Measured deflections (rows of C): stations along the beam.
    #[serde(deserialize_with = "stations::de_measured")]
    pub measured: Stations,
    /// Regulated deflections (rows of J): stations along the beam.
    #[serde(deserialize_with = "stations::de_regulated")]
    pub regulated: Stations,
    /// Relative tolerance of the γ-iteration (0.001 = 0.1 %).
    pub gamma_tol: f64,
    /// Actuator voltage limit written into controller.json \[V\].
    pub u_max: f64,
    /// Lowest frequency of the Fig. 14/15/16 grids \[Hz\].
    pub freq_min_hz: f64,
    /// Highest frequency of the Fig. 14/15/16 grids \[Hz\].
    pub freq_max_hz: f64,
    /// Points of the Fig. 14/15/16 grids (log spaced).
    pub freq_points: usize,
    /// The four diagonal weights.
    pub weights: WeightsConfig,
}

impl Default for ControlConfig {
    fn default() -> Self {
        ControlConfig {
            design_modes: DesignModes::First(DEFAULT_DESIGN_MODES),
            disturbance: Disturbance::default(),
            measured: Stations::quarter_points(),
            regulated: Stations::quarter_points(),
            gamma_tol: 1e-3,
            u_max: 500.0,
            freq_min_hz: 0.1,
            freq_max_hz: 1e4,
            freq_points: 400,
            weights: WeightsConfig::default(),
        }
    }
}

/// The default `control.design_modes`: the first 8 modes. On the default beam they
/// reach about 1.9 kHz, past every weight's crossover (the highest, W_u's, is at
/// 300 Hz) and the figure grid's top (10 kHz is where only the residual matters),
/// and 8 is every mode of the paper's 4-element mesh, whose design is therefore
/// the paper's (16 beam states, 36 with the weights).
pub const DEFAULT_DESIGN_MODES: usize = 8;

/// The commented default `[control]` section, as printed by `smartbeam config`.
/// Must parse back to `ControlConfig::default()` (tested in `config.rs`).
pub const DEFAULT_TOML: &str = r#"
# H-infinity design (paper Sec. V). Generalized plant inputs w = [d_w; n_w], u;
# outputs z = [u_w; e_w], y. Design goal ||F_l(P, K)||_inf < gamma < 1.
[control]
# Modes of the FE model the design model keeps: the first N, each 2 states, plus
# the static flexibility of the others (residual correction). The controller's
# order is 2N + the weights' states on every mesh; it is verified on the full
# model (stability, H-infinity norm, spillover margin). "all" keeps every mode.
# 8 reaches ~1.9 kHz on this beam and is every mode of the 4-element mesh.
design_modes = 8
# Stations along the beam, the same on every mesh: positions from the clamp [m]
# as floats ([0.25, 0.5]), { fractions = [..] } of the length, { nodes = [..] }
# (1-based node numbers, mesh-dependent) or "all" nodes. A station must be a
# node of the mesh (the plant FMU's outputs and forces are nodal).
# Disturbance: a force and a moment at each station (the plant FMU's d[2i-1],
# d[2i] at node i), "nodal" (all 2n nodal forces), "wind" (the wind pressure
# alone, consistent load vector) or { dofs = [..] } (1-based like d[j]).
# The default is the paper's: the four quarter points.
disturbance = { fractions = [0.25, 0.5, 0.75, 1.0] }
# Measured and regulated deflections.
measured = { fractions = [0.25, 0.5, 0.75, 1.0] }
regulated = { fractions = [0.25, 0.5, 0.75, 1.0] }
# Relative tolerance of the gamma iteration.
gamma_tol = 0.001
# Actuator voltage limit [V] recorded in controller.json (piezo limit).
u_max = 500.0
# Frequency grid of the Fig. 14/15/16 data [Hz].
freq_min_hz = 0.1
freq_max_hz = 10000.0
freq_points = 400

# Weights (paper Fig. 15). The paper does not give its weights ("obtained
# through a number of tests"); these are RECONSTRUCTIONS chosen for the
# default beam and the default wind (6 m/s mean, 15 % turbulence ->
# p = 0.5*1.225*1.5*V^2 ~ 33 Pa mean, ~10 Pa rms fluctuation, i.e. ~1 N/m on
# the 0.1 m wide beam, ~0.25 N per node of the 4-element mesh).
# Each weight: a constant, { gain, zeros = [..], poles = [..], unit = "rad/s"|"hz" }
# (k*prod(s-z)/prod(s-p), real roots), or a shaping filter
# { dc_gain, hf_gain, crossover_hz, order = 1, crossover_gain = sqrt(dc*hf) }.
# A single entry applies to every channel; a list gives one per channel.
[control.weights]
# W_u [1/V]: 1/500 at low frequency (|u| = 500 V costs as much as the error
# spec), rising 100x through 300 Hz so the controller does not act beyond
# the first modes (no high-frequency control, robustness to unmodelled modes).
u = { dc_gain = 0.002, hf_gain = 0.2, crossover_hz = 300.0 }
# W_e [1/m]: 1/(50 um) at low frequency where the wind has its energy, rolling
# off 1000x through 20 Hz (just above the first mode at ~12 Hz).
e = { dc_gain = 20000.0, hf_gain = 20.0, crossover_hz = 20.0 }
# W_n [m]: 1 um sensor noise level at low frequency, rising to 100 um at high
# frequency (sensor bandwidth / unmodelled dynamics).
n = { dc_gain = 1e-6, hf_gain = 1e-4, crossover_hz = 100.0 }
# W_d [N, N*m]: 0.25 per nodal channel at low frequency, shaped like the wind
# load spectrum (Kaimal: energy below ~1 Hz), 100x lower at high frequency.
d = { dc_gain = 0.25, hf_gain = 0.0025, crossover_hz = 1.0 }
"#;

/// Errors of the control design, naming the key, channel or condition.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// A `[control]` value is invalid.
    #[error("config `control.{key}`: {message}")]
    Config {
        /// Key under `control.`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A weight is invalid.
    #[error(transparent)]
    Weight(#[from] weights::WeightError),
    /// The beam model could not be built.
    #[error("{}", beam_model_message(.0))]
    Model(#[from] fmu_plant::ModelError),
    /// The H∞ synthesis failed (names the condition).
    #[error("H-infinity synthesis: {0}")]
    Synthesis(#[source] lti::hinfsyn::HinfError),
    /// The synthesized controller failed verification.
    #[error("H-infinity verification failed: {0}")]
    Verification(String),
    /// Forming a closed loop failed.
    #[error(transparent)]
    Loop(#[from] lti::statespace::StateSpaceError),
}

/// A beam-model error with exactly one `beam model:` prefix (some of the plant's
/// messages carry it already).
fn beam_model_message(e: &fmu_plant::ModelError) -> String {
    let m = e.to_string();
    if m.starts_with("beam model") {
        m
    } else {
        format!("beam model: {m}")
    }
}

/// The scaled modal realization of the beam used for synthesis (in
/// the physical coordinates x = [q; q̇] ‖A‖ grows like ω_max² — 1e11 at 50
/// elements — and the Riccati solutions lose all accuracy), on the first N modes.
///
/// With the mass-normalized mode shapes Φ (ΦᵀMΦ = I, ΦᵀKΦ = Ω²) the state
/// ξ = [Ω η; η̇], q = Φη, is an exact similarity x = T ξ,
/// T = diag(ΦΩ⁻¹, Φ), T⁻¹ = diag(ΩΦᵀM, ΦᵀM). Then
/// `Ã = [[0, Ω], [−Ω, −ΦᵀDΦ]]` (2×2 blocks per mode, entries of size ω, not
/// ω²), `B̃ = T⁻¹B`, `C̃ = C T`. Inputs and outputs are untouched, so a
/// controller designed on it is the controller of the physical beam.
///
/// Keeping the first N modes (Φ_N, Ω_N) truncates this realization; the beam's
/// damping (Rayleigh or modal) is proportional, so ΦᵀDΦ is diagonal and the kept
/// modes are exactly the beam's. The left-out modes r respond quasi-statically
/// below their frequencies: their static flexibility Φ_r Ω_r⁻² Φ_rᵀ enters as a
/// feedthrough from the loads to the deflections ([`Residual`]), which makes the
/// design model's static gain exactly the FE model's.
struct ModalBasis {
    /// Φ_N (ndof × N, columns = the kept modes).
    phi: nalgebra::DMatrix<f64>,
    /// ω per kept mode [rad/s].
    omega: Vec<f64>,
    /// Φ_NᵀM (the inverse of Φ on the kept modes).
    phi_t_m: nalgebra::DMatrix<f64>,
    /// The left-out modes: Φ_r, Φ_rᵀM and ω_r; `None` when every mode is kept.
    rest: Option<(nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>, Vec<f64>)>,
}

impl ModalBasis {
    fn new(beam: &fmu_plant::Beam, modes: DesignModes) -> Self {
        let shapes = &beam.modes().shapes;
        let omega = &beam.modes().omega;
        let ndof = omega.len();
        let nk = modes.kept(ndof);
        let (phi, rest) = if nk == ndof {
            (shapes.clone(), None)
        } else {
            let phi_r = shapes.columns(nk, ndof - nk).into_owned();
            let phi_r_t_m = phi_r.transpose() * beam.mass();
            (
                shapes.columns(0, nk).into_owned(),
                Some((phi_r, phi_r_t_m, omega[nk..].to_vec())),
            )
        };
        let phi_t_m = phi.transpose() * beam.mass();
        ModalBasis {
            phi,
            omega: omega[..nk].to_vec(),
            phi_t_m,
            rest,
        }
    }

    fn n(&self) -> usize {
        self.omega.len()
    }

    /// Ã = [[0, Ω], [−Ω, −ΦᵀDΦ]].
    fn state_matrix(&self, beam: &fmu_plant::Beam) -> nalgebra::DMatrix<f64> {
        let n = self.n();
        let dm = self.phi.transpose() * beam.damping() * &self.phi;
        let mut a = nalgebra::DMatrix::zeros(2 * n, 2 * n);
        for (i, &w) in self.omega.iter().enumerate() {
            a[(i, n + i)] = w;
            a[(n + i, i)] = -w;
        }
        a.view_mut((n, n), (n, n)).copy_from(&(-dm));
        a
    }

    /// T⁻¹B for B = [B_q; B_v] (the beam's inputs act on q̇ only, B_q = 0,
    /// but the map is applied in full).
    fn inputs(&self, b: &nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
        let (n, ndof) = (self.n(), b.nrows() / 2);
        let mut out = nalgebra::DMatrix::zeros(2 * n, b.ncols());
        let mut top = &self.phi_t_m * b.rows(0, ndof);
        for (i, &w) in self.omega.iter().enumerate() {
            top.row_mut(i).scale_mut(w);
        }
        out.view_mut((0, 0), (n, b.ncols())).copy_from(&top);
        out.view_mut((n, 0), (n, b.ncols()))
            .copy_from(&(&self.phi_t_m * b.rows(ndof, ndof)));
        out
    }

    /// C T for C = [C_q, C_v].
    fn outputs(&self, c: &nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
        let (n, ndof) = (self.n(), c.ncols() / 2);
        let mut left = c.columns(0, ndof) * &self.phi;
        for (i, &w) in self.omega.iter().enumerate() {
            left.column_mut(i).scale_mut(1.0 / w);
        }
        let mut out = nalgebra::DMatrix::zeros(c.nrows(), 2 * n);
        out.view_mut((0, 0), (c.nrows(), n)).copy_from(&left);
        out.view_mut((0, n), (c.nrows(), n))
            .copy_from(&(c.columns(ndof, ndof) * &self.phi));
        out
    }

    /// The static response of the left-out modes, C_q Φ_r Ω_r⁻² Φ_rᵀ F with
    /// F = M B_v the loads (Φ_rᵀ M B_v = Φ_rᵀ F); zero rows when every mode is kept.
    /// The outputs must be displacements (C_v = 0), as the design's deflections are.
    fn residual(
        &self,
        c: &nalgebra::DMatrix<f64>,
        b: &nalgebra::DMatrix<f64>,
    ) -> nalgebra::DMatrix<f64> {
        let ndof = b.nrows() / 2;
        match &self.rest {
            None => nalgebra::DMatrix::zeros(c.nrows(), b.ncols()),
            Some((phi_r, phi_r_t_m, omega_r)) => {
                let mut modal_load = phi_r_t_m * b.rows(ndof, ndof);
                for (i, &w) in omega_r.iter().enumerate() {
                    modal_load.row_mut(i).scale_mut(1.0 / (w * w));
                }
                c.columns(0, ndof) * phi_r * modal_load
            }
        }
    }
}

impl ControlConfig {
    /// Checks the scalar settings (the weights are checked when expanded).
    pub fn validate(&self) -> Result<(), DesignError> {
        let bad = |key: &str, message: String| {
            Err(DesignError::Config {
                key: key.to_string(),
                message,
            })
        };
        if !(self.gamma_tol.is_finite() && self.gamma_tol > 0.0 && self.gamma_tol < 0.5) {
            return bad(
                "gamma_tol",
                format!("must be in (0, 0.5), found {}", self.gamma_tol),
            );
        }
        if !(self.u_max.is_finite() && self.u_max > 0.0) {
            return bad("u_max", format!("must be positive, found {}", self.u_max));
        }
        if !(self.freq_min_hz > 0.0
            && self.freq_max_hz > self.freq_min_hz
            && self.freq_max_hz.is_finite())
        {
            return bad(
                "freq_min_hz",
                format!(
                    "need 0 < freq_min_hz < freq_max_hz, found {} and {}",
                    self.freq_min_hz, self.freq_max_hz
                ),
            );
        }
        if self.freq_points < 2 {
            return bad(
                "freq_points",
                format!("need at least 2, found {}", self.freq_points),
            );
        }
        if self.design_modes == DesignModes::First(0) {
            return bad("design_modes", "must be at least 1 (or \"all\")".into());
        }
        Ok(())
    }

    /// The frequency grid of the figure data \[Hz\].
    pub fn freq_grid_hz(&self) -> Vec<f64> {
        lti::freqresp::log_grid(self.freq_min_hz, self.freq_max_hz, self.freq_points)
    }

    /// Selects the disturbance, measured and regulated channels of the beam model,
    /// in the scaled modal realization on the first `design_modes` modes with the
    /// static flexibility of the others (`ModalBasis`: same inputs and outputs),
    /// the realization every synthesis uses.
    pub fn beam_realization(&self, beam: &fmu_plant::Beam) -> Result<BeamRealization, DesignError> {
        self.modal_realization(beam, self.design_modes)
    }

    /// The same channels on every mode of the FE model (no truncation): the
    /// full plant a reduced design is verified on, and what the loop analysis uses.
    pub fn beam_realization_full(
        &self,
        beam: &fmu_plant::Beam,
    ) -> Result<BeamRealization, DesignError> {
        self.modal_realization(beam, DesignModes::All)
    }

    fn modal_realization(
        &self,
        beam: &fmu_plant::Beam,
        modes: DesignModes,
    ) -> Result<BeamRealization, DesignError> {
        let m = self.beam_realization_physical(beam)?;
        let modal = ModalBasis::new(beam, modes);
        let residual = modal.rest.as_ref().map(|_| Residual {
            c_b: modal.residual(&m.c, &m.b),
            c_g: modal.residual(&m.c, &m.g),
            j_b: modal.residual(&m.j, &m.b),
            j_g: modal.residual(&m.j, &m.g),
        });
        Ok(BeamRealization {
            a: modal.state_matrix(beam),
            b: modal.inputs(&m.b),
            g: modal.inputs(&m.g),
            c: modal.outputs(&m.c),
            j: modal.outputs(&m.j),
            residual,
            modes_kept: modal.n(),
            ..m
        })
    }

    /// The same channels in the physical coordinates x = [q; q̇] of the model
    /// (A = [0 I; −M⁻¹K −M⁻¹D]): what the uncertainty LFT
    /// (`robust::lft`) perturbs entry by entry.
    pub fn beam_realization_physical(
        &self,
        beam: &fmu_plant::Beam,
    ) -> Result<BeamRealization, DesignError> {
        self.validate()?;
        let ss = beam.state_space();
        let ndof = ss.g.ncols();
        let (length, elements) = (beam.config().length, beam.config().elements);
        let dofs = |list: &[usize]| {
            let cols: Vec<usize> = list.iter().map(|j| j - 1).collect();
            (
                ss.g.select_columns(cols.iter()),
                list.iter().map(|j| format!("d[{j}]")).collect(),
            )
        };
        let (g, disturbance_names) = match &self.disturbance {
            Disturbance::Wind => (ss.b_wind.clone(), vec!["p_wind".to_string()]),
            Disturbance::Nodal => dofs(&(1..=ndof).collect::<Vec<_>>()),
            Disturbance::Dofs(list) => {
                if let Some(j) = list.iter().find(|&&j| j == 0 || j > ndof) {
                    return Err(DesignError::Config {
                        key: "disturbance".into(),
                        message: format!("DOF {j} out of range 1..={ndof}"),
                    });
                }
                dofs(list)
            }
            Disturbance::At(stations) => {
                let nodes = stations.nodes("disturbance", length, elements)?;
                dofs(
                    &nodes
                        .iter()
                        .flat_map(|i| [2 * i - 1, 2 * i])
                        .collect::<Vec<_>>(),
                )
            }
        };
        let rows = |key: &str, stations: &Stations, m: &nalgebra::DMatrix<f64>| {
            stations.nodes(key, length, elements).map(|nodes| {
                (
                    m.select_rows(nodes.iter().map(|i| i - 1).collect::<Vec<_>>().iter()),
                    nodes.iter().map(|i| format!("w[{i}]")).collect::<Vec<_>>(),
                )
            })
        };
        let (c, measured_names) = rows("measured", &self.measured, &ss.c)?;
        let (j, regulated_names) = rows("regulated", &self.regulated, &ss.j)?;
        let actuator_names = (1..=ss.b.ncols()).map(|i| format!("u[{i}]")).collect();
        Ok(BeamRealization {
            a: ss.a,
            b: ss.b,
            g,
            c,
            j,
            residual: None,
            modes_kept: ndof,
            modes_total: ndof,
            disturbance_names,
            measured_names,
            regulated_names,
            actuator_names,
        })
    }

    /// Expands the weights for a model's channel counts.
    pub fn weights_for(&self, m: &BeamRealization) -> Result<Weights, DesignError> {
        Ok(self
            .weights
            .expand(m.b.ncols(), m.j.nrows(), m.c.nrows(), m.g.ncols())?)
    }
}

/// The beam model and weights of a `[control]` section for a built beam, and the
/// generalized plant built from them, in the scaled modal realization the
/// synthesis uses.
pub fn generalized_plant(
    control: &ControlConfig,
    beam: &fmu_plant::Beam,
) -> Result<(BeamRealization, Weights, GeneralizedPlant), DesignError> {
    build_plant(control, beam, ControlConfig::beam_realization)
}

/// [`generalized_plant`] with the beam in its physical coordinates
/// ([`ControlConfig::beam_realization_physical`]), for the uncertainty LFT.
pub fn generalized_plant_physical(
    control: &ControlConfig,
    beam: &fmu_plant::Beam,
) -> Result<(BeamRealization, Weights, GeneralizedPlant), DesignError> {
    build_plant(control, beam, ControlConfig::beam_realization_physical)
}

type Realization = fn(&ControlConfig, &fmu_plant::Beam) -> Result<BeamRealization, DesignError>;

fn build_plant(
    control: &ControlConfig,
    beam: &fmu_plant::Beam,
    realization: Realization,
) -> Result<(BeamRealization, Weights, GeneralizedPlant), DesignError> {
    let m = realization(control, beam)?;
    let w = control.weights_for(&m)?;
    let p = GeneralizedPlant::build(&m, &w);
    Ok((m, w, p))
}

/// Bode magnitudes of the configured weights on the section's grid (Fig. 15),
/// for the channel counts of a built beam.
pub fn weights_bode(
    control: &ControlConfig,
    beam: &fmu_plant::Beam,
) -> Result<WeightsBode, DesignError> {
    let m = control.beam_realization(beam)?;
    let w = control.weights_for(&m)?;
    Ok(w.bode(&control.freq_grid_hz()))
}
