//! Robustness of the beam controller: the uncertainty model (`[uncertainty]`),
//! its LFT (M, Δ), μ-analysis of robust stability (RS) and robust performance
//! (RP), D-K iteration and controller order reduction.
//!
//! * [`lft`] pulls the named parameter uncertainties (host E, host ρ, Rayleigh
//!   damping, actuator d31, each relative ±r) and optional unmodelled dynamics
//!   (a weighted full complex block, input or output multiplicative) out of the
//!   weighted generalized plant P into `P_Δ` with inputs `[w_Δ; w; u]` and
//!   outputs `[z_Δ; z; y]`, and records the block structure.
//! * [`analysis`] closes `P_Δ` with a controller, `N = F_l(P_Δ, K)`, and
//!   computes μ over frequency for RS (the uncertainty blocks of `N_ΔΔ`) and RP
//!   (uncertainty + the full performance block `w ← z`). Margins are `1/μ_peak`:
//!   RS holds for all perturbations up to `1/μ_RS` times the modelled size.
//! * [`workflow`] runs the stages: the analysis of the starting controller, the
//!   D-K iteration ([`lti::musyn`], on the generic [`lti::musyn::UncertainLft`]
//!   inside [`UncertainPlant`]) and the order reduction.
//!
//! **Which plant the claims are about.** The H∞ design model keeps the first
//! `[control] design_modes` modes ([`crate::design::ControlConfig::beam_realization`]);
//! the claims are about every mode of the FE model, for any controller (a
//! reduced design's, a D-K controller's, a file's). [`lft::build`] builds
//! `P_Δ` per `[uncertainty] model` ([`LftModel`]):
//!
//! * `design_modes` (default): the design model's modes, perturbed exactly,
//!   and one full complex block, [`truncation`], that covers the other modes
//!   and their coupling with a bound that holds on the whole parameter box.
//!   The μ upper bounds with it bound the full plant's; the lower bounds are
//!   the full plant's own (the destabilizing vertex bisected on the full
//!   perturbed beam, and the full nominal loop's `σ̄(N_zw)`). Its size
//!   follows the design, not the mesh. The D-K iteration runs on `P_Δ`
//!   without the cover; the delivered controller is analysed with it.
//! * `full`, and `design_modes` on a design model that keeps every mode:
//!   the full FE model in its physical coordinates
//!   ([`crate::design::ControlConfig::beam_realization_physical`]), exact;
//!   its repeated real blocks grow with the number of FE degrees of freedom
//!   (2·n_dof for ρ and E, n_dof for damping), which is what its cost follows.
//!
//! The sampled check closes each perturbed beam's full modal model
//! ([`crate::design::ControlConfig::beam_realization_full`]) either way.

pub mod analysis;
pub mod lft;
pub mod summary;
pub mod truncation;
pub mod workflow;

use serde::{Deserialize, Serialize};

pub use analysis::{analyze, sample_check, RobustReport, SampleCheck};
pub use lft::{Truncation, UncertainParameter, UncertainPlant};
pub use lti::musyn::{dk_iteration, DStep, DkIteration, DkOptions, DkResult, DkRun, DkSeconds};
pub use summary::RobustSummary;
pub use workflow::{robust_controller, run, RobustObserver, RobustRequest, RobustRun, Silent};

/// A beam parameter whose relative uncertainty is pulled out into Δ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    /// Host Young's modulus E (K = K₀ + δ ΔK).
    YoungsModulus,
    /// Host density ρ (M = M₀ + δ ΔM).
    Density,
    /// Rayleigh damping: both α and β scaled by (1 + δ r).
    Damping,
    /// Actuator coefficient d31 (actuator forces F = F₀(1 + δ r)).
    D31,
}

/// One relative parameter uncertainty: the parameter is `p₀(1 + δ·relative)`, |δ| ≤ 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterUncertainty {
    /// Which parameter.
    pub parameter: Parameter,
    /// Relative range r (0.25 = ±25 %).
    pub relative: f64,
}

/// Which beam model the uncertain plant `P_Δ` is built from (`[uncertainty] model`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LftModel {
    /// The design model's `[control] design_modes` modes, exactly perturbed,
    /// and one full complex block that covers the other modes with a
    /// certified bound ([`truncation`]): its size follows the design, not the
    /// mesh. On a design model that keeps every mode this is `Full`.
    #[default]
    DesignModes,
    /// Every mode of the FE model in its physical coordinates: exact, with
    /// repeated blocks that grow with the mesh (2·n_dof for ρ and E).
    Full,
}

/// Where unmodelled dynamics enter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Multiplicative {
    /// u_true = (I + W Δ) u.
    Input,
    /// y_true = (I + W Δ) C x.
    Output,
}

/// Unmodelled dynamics as a full complex block with a first-order weight
/// `W(s) = (hf·s/ω_c + dc)/(s/ω_c + 1)` per channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UnmodelledConfig {
    /// Enable the block.
    pub enabled: bool,
    /// Input or output multiplicative.
    pub kind: Multiplicative,
    /// Relative size at low frequency.
    pub dc_gain: f64,
    /// Relative size at high frequency.
    pub hf_gain: f64,
    /// Corner frequency \[Hz\].
    pub crossover_hz: f64,
}

impl Default for UnmodelledConfig {
    fn default() -> Self {
        UnmodelledConfig {
            enabled: false,
            kind: Multiplicative::Input,
            dc_gain: 0.05,
            hf_gain: 1.0,
            crossover_hz: 500.0,
        }
    }
}

/// D-K iteration settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DkConfig {
    /// Safety cap on the number of D-K iterations (the iteration normally
    /// stops on `min_improvement`).
    pub max_iterations: usize,
    /// Order of each D-scaling fit (0 = constant scaling).
    pub fit_order: usize,
    /// Stop when the μ peak improves by less than this fraction.
    pub min_improvement: f64,
    /// Stop when the best μ peak of the last `patience` iterations is not
    /// `min_improvement` below the best before them (≥ 1; 1 stops at the
    /// first step that does not improve).
    pub patience: usize,
    /// The D-step's μ: `complex` (real parameters treated as complex, D
    /// only), `mixed` (D and G on the real parameters' channels: the
    /// D,G-K iteration) or `mixed_full_g` (D per channel, a full matrix G
    /// per real block).
    pub d_step: DStep,
    /// Largest number of bumps (poles) in each G fit: per real channel for
    /// `d_step = "mixed"`, beside the constant in each real block's matrix G
    /// for `"mixed_full_g"` (0: a constant G, no states).
    pub g_fit_order: usize,
}

impl Default for DkConfig {
    fn default() -> Self {
        DkConfig {
            max_iterations: 10,
            fit_order: 1,
            min_improvement: 0.01,
            patience: 1,
            d_step: DStep::Complex,
            g_fit_order: 1,
        }
    }
}

/// The `[uncertainty]` section of the config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintyConfig {
    /// Which beam model `P_Δ` is built from.
    pub model: LftModel,
    /// Relative parameter uncertainties.
    pub parameters: Vec<ParameterUncertainty>,
    /// Unmodelled dynamics block.
    pub unmodelled: UnmodelledConfig,
    /// μ grid: lowest frequency \[Hz\].
    pub freq_min_hz: f64,
    /// μ grid: highest frequency \[Hz\].
    pub freq_max_hz: f64,
    /// μ grid: number of log-spaced points (the nominal natural frequencies
    /// are always added to the grid).
    pub freq_points: usize,
    /// μ grid: log-spaced points per mode over the band the mode can move to
    /// under the E/ρ uncertainty ([`UncertaintyConfig::frequency_spread`]).
    pub mode_points: usize,
    /// Number of perturbed plants in the sampled stability check.
    pub samples: usize,
    /// Seed of the sampled check.
    pub seed: u64,
    /// D-K iteration.
    pub dk: DkConfig,
}

impl Default for UncertaintyConfig {
    fn default() -> Self {
        let p = |parameter| ParameterUncertainty {
            parameter,
            relative: 0.25,
        };
        UncertaintyConfig {
            model: LftModel::DesignModes,
            parameters: vec![
                p(Parameter::YoungsModulus),
                p(Parameter::Density),
                p(Parameter::Damping),
                p(Parameter::D31),
            ],
            unmodelled: UnmodelledConfig::default(),
            freq_min_hz: 1.0,
            freq_max_hz: 1000.0,
            freq_points: 60,
            mode_points: 12,
            samples: 200,
            seed: 1,
            dk: DkConfig::default(),
        }
    }
}

/// The commented default `[uncertainty]` section, as printed by `smartbeam config`.
pub const DEFAULT_TOML: &str = r#"# Uncertainty model for mu-analysis and D-K iteration (smartbeam robust).
# The +-25 % ranges are reconstructions (the paper gives no numbers): a
# typical spread of composite stiffness/density data, of identified modal
# damping, and of the piezo coefficient d31 between datasheet and bonded patch.
[uncertainty]
# The beam model the uncertain plant is built from: "design_modes" (the design
# model's modes, exactly perturbed, plus one full complex block that covers
# the other modes and their coupling with a certified bound: its size follows
# [control] design_modes, not the mesh) or "full" (every FE mode, exact; its
# repeated blocks grow with the mesh). The same when design_modes keeps every
# mode, as on the default beam.
model = "design_modes"
# mu grid: lowest / highest frequency [Hz], log-spaced points (+ the nominal modes)
freq_min_hz = 1.0
freq_max_hz = 1000.0
freq_points = 60
# log-spaced points per mode over the band it can move to under the E/rho
# uncertainty (real-parameter mu peaks sharply there)
mode_points = 12
# perturbed plants (built by the beam model itself) in the sampled check
samples = 200
seed = 1

# Each entry: parameter = p0 (1 + delta * relative), |delta| <= 1, a repeated
# real scalar block. parameter: youngs_modulus | density | damping | d31.
parameters = [
  { parameter = "youngs_modulus", relative = 0.25 },
  { parameter = "density", relative = 0.25 },
  { parameter = "damping", relative = 0.25 },
  { parameter = "d31", relative = 0.25 },
]

# Unmodelled dynamics: a full complex block with weight
# W(s) = (hf_gain s/wc + dc_gain)/(s/wc + 1) per channel, wc = 2 pi crossover_hz.
[uncertainty.unmodelled]
enabled = false
kind = "input"          # input | output multiplicative
dc_gain = 0.05
hf_gain = 1.0
crossover_hz = 500.0

# D-K iteration (smartbeam robust --dk)
[uncertainty.dk]
max_iterations = 10     # safety cap; the iteration stops on min_improvement
fit_order = 1           # order of each stable minimum-phase D(s) fit
min_improvement = 0.01  # stop when the mu peak improves by less than 1 % ...
patience = 1            # ... over the last `patience` iterations (1: the first step that does not improve stops it)
d_step = "complex"      # complex (D scalings) | mixed (D,G per channel on the real parameters) | mixed_full_g (D per channel, full G per real block)
g_fit_order = 1         # poles of each G(s) fit: per channel (mixed), beside a constant matrix G per real block (mixed_full_g; 0 = constant only)
"#;

/// Errors of the robustness tools.
#[derive(Debug, thiserror::Error)]
pub enum RobustError {
    /// An `[uncertainty]` value is invalid.
    #[error("[uncertainty] {key}: {message}")]
    Config {
        /// The key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// The beam model could not be built (also for a perturbed parameter set).
    #[error("beam model ({context}): {source}")]
    Model {
        /// Which beam.
        context: String,
        /// The model error.
        source: fmu_plant::ModelError,
    },
    /// The control design layer failed.
    #[error("design: {0}")]
    Design(#[from] crate::design::DesignError),
    /// μ computation failed.
    #[error("mu: {0}")]
    Mu(#[source] lti::mu::MuError),
    /// Interconnection failed.
    #[error("interconnection: {0}")]
    StateSpace(#[from] lti::statespace::StateSpaceError),
    /// The D-K iteration or the closed loop failed (its synthesis, a G-scaling
    /// realization, a controller that does not fit the plant).
    #[error(transparent)]
    Dk(lti::musyn::MusynError),
    /// Reduction failed.
    #[error("reduction: {0}")]
    Reduction(#[from] lti::reduction::ReductionError),
    /// Stopped by the caller's cancellation flag (Ctrl-C).
    #[error("interrupted")]
    Cancelled,
    /// The nominal closed loop is unstable, μ-analysis is meaningless.
    #[error("the nominal closed loop is unstable (max Re pole {max_re:e})")]
    NominallyUnstable {
        /// Largest real part.
        max_re: f64,
    },
}

impl From<lti::musyn::MusynError> for RobustError {
    fn from(e: lti::musyn::MusynError) -> Self {
        use lti::musyn::MusynError;
        match e {
            MusynError::Cancelled => RobustError::Cancelled,
            MusynError::Mu(e) => RobustError::Mu(e),
            MusynError::StateSpace(e) => RobustError::StateSpace(e),
            e => RobustError::Dk(e),
        }
    }
}

impl From<lti::mu::MuError> for RobustError {
    fn from(e: lti::mu::MuError) -> Self {
        match e {
            lti::mu::MuError::Cancelled => RobustError::Cancelled,
            e => RobustError::Mu(e),
        }
    }
}

impl UncertaintyConfig {
    /// Checks ranges and duplicates.
    pub fn validate(&self) -> Result<(), RobustError> {
        let bad = |key: &str, message: String| {
            Err(RobustError::Config {
                key: key.into(),
                message,
            })
        };
        let mut seen = std::collections::HashSet::new();
        for (i, p) in self.parameters.iter().enumerate() {
            if !(p.relative.is_finite() && p.relative > 0.0 && p.relative < 1.0) {
                return bad(
                    &format!("parameters[{i}].relative"),
                    format!("{} must be in (0, 1)", p.relative),
                );
            }
            if !seen.insert(p.parameter) {
                return bad(
                    &format!("parameters[{i}].parameter"),
                    format!("{:?} listed twice", p.parameter),
                );
            }
        }
        let u = &self.unmodelled;
        if u.enabled {
            for (k, v) in [
                ("dc_gain", u.dc_gain),
                ("hf_gain", u.hf_gain),
                ("crossover_hz", u.crossover_hz),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return bad(&format!("unmodelled.{k}"), format!("{v} must be positive"));
                }
            }
        }
        if !(self.freq_min_hz > 0.0
            && self.freq_max_hz > self.freq_min_hz
            && self.freq_max_hz.is_finite())
        {
            return bad(
                "freq_min_hz/freq_max_hz",
                format!("need 0 < {} < {}", self.freq_min_hz, self.freq_max_hz),
            );
        }
        if self.freq_points < 2 {
            return bad("freq_points", format!("{} < 2", self.freq_points));
        }
        if self.dk.g_fit_order > 3 {
            return bad(
                "dk.g_fit_order",
                format!("{} > 3 is not supported", self.dk.g_fit_order),
            );
        }
        if self.dk.patience == 0 {
            return bad("dk.patience", "0 must be at least 1".to_string());
        }
        if self.dk.fit_order > 4 {
            return bad(
                "dk.fit_order",
                format!("{} > 4 is not supported", self.dk.fit_order),
            );
        }
        if self.parameters.is_empty() && !u.enabled {
            return bad(
                "parameters",
                "no uncertainty: list a parameter or enable [uncertainty.unmodelled]".into(),
            );
        }
        Ok(())
    }

    /// The factor range a natural frequency `∝ sqrt(E/ρ)` can move by under
    /// the E and ρ uncertainty, widened by 15 % each way for the shifts the
    /// actuator coefficient and the closed loop add:
    /// `[sqrt((1−r_E)/(1+r_ρ))/1.15, sqrt((1+r_E)/(1−r_ρ))·1.15]`.
    pub fn frequency_spread(&self) -> (f64, f64) {
        let re = self.relative(Parameter::YoungsModulus).unwrap_or(0.0);
        let rr = self.relative(Parameter::Density).unwrap_or(0.0);
        (
            ((1.0 - re) / (1.0 + rr)).sqrt() / 1.15,
            ((1.0 + re) / (1.0 - rr)).sqrt() * 1.15,
        )
    }

    /// The μ grid \[Hz\] for a beam with natural frequencies `modes_hz`.
    pub fn mu_grid_hz(&self, modes_hz: &[f64]) -> Vec<f64> {
        analysis::grid_hz(
            self.freq_min_hz,
            self.freq_max_hz,
            self.freq_points,
            modes_hz,
            self.frequency_spread(),
            self.mode_points,
        )
    }

    /// The relative range of a parameter, if it is uncertain.
    pub fn relative(&self, p: Parameter) -> Option<f64> {
        self.parameters
            .iter()
            .find(|x| x.parameter == p)
            .map(|x| x.relative)
    }
}
