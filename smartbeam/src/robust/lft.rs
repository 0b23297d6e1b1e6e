//! Pulling the uncertainty out of the weighted generalized plant: `P_Δ`.
//!
//! The beam is `M q̈ + D q̇ + K q = F u + f_d d` with state `x_F = [q; q̇]`
//! (the model's `A = [0 I; −M⁻¹K −M⁻¹D]`). The parameters enter affinely:
//! `M = M₀ + δ_ρ ΔM`, `K = K₀ + δ_E ΔK`, `F = F₀ + δ_d ΔF` (host mass ∝ ρ, host
//! stiffness ∝ E, actuator forces ∝ d31), where `ΔX = X(p₀(1+r)) − X(p₀)` is
//! computed *exactly* by the beam model itself, and Rayleigh damping
//! `D = (1 + r_c δ_c)(α M + β K)`. Each change is factored `ΔX = L R`
//! (SVD, rank = its numerical rank) and pulled out as a repeated real scalar:
//!
//! ```text
//! M₀ q̈ = M₀ q̈_nom − L_ρ w_ρ1 − L_E w_E1 − α L_ρ w_ρ2 − β L_E w_E2 − r_c w_c + L_d w_d
//! z_ρ1 = R_ρ q̈,  z_ρ2 = R_ρ q̇          (δ_ρ, repeated 2·rank ΔM)
//! z_E1 = R_E q,  z_E2 = R_E q̇          (δ_E, repeated 2·rank ΔK)
//! z_c  = D₀ q̇ + α L_ρ w_ρ2 + β L_E w_E2  (δ_c, repeated n_dof: = (αM + βK) q̇)
//! z_d  = R_d u                          (δ_d, repeated rank ΔF)
//! ```
//!
//! with `w = δ z` per block, `q̈_nom` the nominal acceleration of P (its
//! `q̇`-rows) — so `z_ρ1` carries a feedthrough from `w_Δ` (the implicit mass
//! loop) and the whole is an exact LFT: closing it with `δ` reproduces the
//! plant the beam model builds for the perturbed parameters (tested).
//! The second copies (`w_ρ2`, `w_E2`) exist only for α ≠ 0 / β ≠ 0.
//!
//! Unmodelled dynamics (optional): input multiplicative `u_true = u + w_u`,
//! `z_u = W(s) u` (force `F₀ w_u`); output multiplicative `y_true = y + w_o`,
//! `z_o = W(s) C x_F`; one full complex block. The performance block is the
//! full block `w ← z` of P.
//!
//! With `[uncertainty] model = "full"` (or a design model that keeps every
//! mode) the nominal plant is the full FE model in these physical
//! coordinates: the LFT is exact for the full perturbed plant. With
//! `"design_modes"` the same construction runs in the modal coordinates η
//! of the design model's first N modes (`M₀ = I`, ΔX projected `Φ_Nᵀ ΔX Φ_N`),
//! and [`Truncation`] adds the cover of the other modes
//! ([`super::truncation`]) as one more block after the parameter blocks.

use lti::mu::Block;
use lti::musyn::UncertainLft;
use lti::statespace::StateSpace;
use nalgebra::DMatrix;

use super::truncation::{FullModel, TruncationCover};
use super::{LftModel, Multiplicative, Parameter, RobustError, UncertaintyConfig};
use crate::design::weights::diagonal_state_space;
use crate::design::{BeamRealization, ControlConfig, GeneralizedPlant};
use fmu_plant::config::DampingModel;
use fmu_plant::{Beam, BeamConfig};

/// One uncertainty block of `P_Δ` and what it stands for.
#[derive(Debug, Clone, PartialEq)]
pub struct UncertainParameter {
    /// Human-readable name (`youngs_modulus`, …, `unmodelled`).
    pub name: String,
    /// The parameter, `None` for the unmodelled-dynamics block.
    pub parameter: Option<Parameter>,
    /// The block (repeated real scalar or full complex).
    pub block: Block,
    /// Relative range r (1 for the unmodelled block, whose size is in its weight).
    pub relative: f64,
}

/// The generalized plant with the uncertainty pulled out: the generic LFT the
/// μ analysis and D-K iteration work on, with what each block stands for.
#[derive(Debug, Clone, PartialEq)]
pub struct UncertainPlant {
    /// `P_Δ`: inputs `[w_Δ; w; u]`, outputs `[z_Δ; z; y]`, its blocks and partition.
    pub lft: UncertainLft,
    /// What each uncertainty block stands for, in the order of `w_Δ` / `z_Δ`.
    pub blocks: Vec<UncertainParameter>,
    /// The nominal generalized plant it was built from.
    pub nominal: GeneralizedPlant,
    /// With a design model that leaves modes out: the cover of those modes
    /// the μ analysis adds (`None` when `lft` is built on every mode).
    pub truncation: Option<Truncation>,
}

/// An uncertain plant on the design model's modes, and what makes its μ
/// claims claims about the full plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Truncation {
    /// `lft` with the cover's full complex block after the parameter blocks
    /// (its channels unscaled: [`TruncationCover::scaling`] gives their
    /// frequency-dependent size).
    pub lft: UncertainLft,
    /// The cover's bound.
    pub cover: TruncationCover,
    /// The nominal generalized plant on every mode (packed), where nominal
    /// performance and the lower bounds are evaluated.
    pub full_plant: StateSpace,
    /// The beam config, for the full perturbed plants of the lower bound.
    pub beam: BeamConfig,
    /// The control config (channels and weights of those plants).
    pub control: ControlConfig,
}

impl UncertainPlant {
    /// The public `uncertain_plant.json` form (see the README), with the μ
    /// grid it is analysed on.
    pub fn to_file(&self, grid_hz: &[f64]) -> UncertainPlantFile {
        use lti::matrix_io::to_rows;
        let s = &self.lft.system;
        UncertainPlantFile {
            format: "smartbeam-uncertain-plant".into(),
            version: 1,
            a: to_rows(&s.a),
            b: to_rows(&s.b),
            c: to_rows(&s.c),
            d: to_rows(&s.d),
            partition: Partition {
                w_delta: self.lft.uncertainty_inputs(),
                w: self.lft.nw,
                u: self.lft.nu,
                z_delta: self.lft.uncertainty_outputs(),
                z: self.lft.nz,
                y: self.lft.ny,
            },
            blocks: self
                .blocks
                .iter()
                .map(|b| FileBlock {
                    name: b.name.clone(),
                    block: b.block,
                    relative: b.parameter.map(|_| b.relative),
                })
                .collect(),
            performance_block: Block::Full {
                z_dim: self.lft.nz,
                w_dim: self.lft.nw,
            },
            frequencies_hz: grid_hz.to_vec(),
            design_modes: self.truncation.as_ref().map(|t| t.cover.kept),
        }
    }
}

/// Sizes of the input and output partitions of `uncertain_plant.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Partition {
    /// Uncertainty inputs `w_Δ = Δ z_Δ` (first inputs).
    pub w_delta: usize,
    /// Performance inputs w.
    pub w: usize,
    /// Controls u (last inputs).
    pub u: usize,
    /// Uncertainty outputs z_Δ (first outputs).
    pub z_delta: usize,
    /// Performance outputs z.
    pub z: usize,
    /// Measurements y (last outputs).
    pub y: usize,
}

/// One uncertainty block of `uncertain_plant.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FileBlock {
    /// What it stands for (`density`, `youngs_modulus`, `damping`, `d31`, `unmodelled`).
    pub name: String,
    /// The block (`kind`: `repeated_real` with `size`, or `full` with `z_dim`, `w_dim`).
    #[serde(flatten)]
    pub block: Block,
    /// Relative range r of the parameter (`p = p₀(1 + δ r)`, |δ| ≤ 1); absent
    /// for the unmodelled-dynamics block, whose size is in its weight.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub relative: Option<f64>,
}

/// `uncertain_plant.json`: the nominal LFT `P_Δ` and its block structure.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UncertainPlantFile {
    /// `"smartbeam-uncertain-plant"`.
    pub format: String,
    /// 1.
    pub version: u32,
    /// State matrix.
    #[serde(rename = "A")]
    pub a: lti::matrix_io::Rows,
    /// Inputs `[w_Δ; w; u]`.
    #[serde(rename = "B")]
    pub b: lti::matrix_io::Rows,
    /// Outputs `[z_Δ; z; y]`.
    #[serde(rename = "C")]
    pub c: lti::matrix_io::Rows,
    /// Feedthrough.
    #[serde(rename = "D")]
    pub d: lti::matrix_io::Rows,
    /// Partition sizes.
    pub partition: Partition,
    /// The uncertainty blocks, in the order of `w_Δ` / `z_Δ`.
    pub blocks: Vec<FileBlock>,
    /// The performance block of robust performance (`w ← z`).
    pub performance_block: Block,
    /// The μ grid \[Hz\].
    pub frequencies_hz: Vec<f64>,
    /// Present when `P_Δ` is built on the design model's first N modes
    /// (`[uncertainty] model = "design_modes"` on a mesh with more): the μ
    /// analysis adds the cover of the other modes, which is frequency
    /// dependent and not part of this file.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub design_modes: Option<usize>,
}

/// A copy of the beam config with one parameter scaled by `factor`.
pub fn perturbed_config(base: &BeamConfig, p: Parameter, factor: f64) -> BeamConfig {
    let mut c = base.clone();
    match p {
        Parameter::YoungsModulus => c.host.youngs_modulus *= factor,
        Parameter::Density => c.host.density *= factor,
        Parameter::Damping => {
            c.damping.alpha *= factor;
            c.damping.beta *= factor;
        }
        Parameter::D31 => c.piezo.d31 *= factor,
    }
    c
}

fn build_beam(cfg: &BeamConfig, context: &str) -> Result<Beam, RobustError> {
    Beam::from_config(cfg).map_err(|source| RobustError::Model {
        context: context.to_string(),
        source,
    })
}

/// `X = L R` with `rank` columns/rows (SVD; singular values below 1e-12·σ₁ dropped).
fn low_rank(x: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let svd = x.clone().svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let smax = svd.singular_values.iter().cloned().fold(0.0, f64::max);
    let keep: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] > 1e-12 * smax && smax > 0.0)
        .collect();
    let l = DMatrix::from_fn(x.nrows(), keep.len(), |i, j| {
        u[(i, keep[j])] * svd.singular_values[keep[j]].sqrt()
    });
    let r = DMatrix::from_fn(keep.len(), x.ncols(), |i, j| {
        vt[(keep[i], j)] * svd.singular_values[keep[i]].sqrt()
    });
    (l, r)
}

/// Builds `P_Δ` for the config's beam, control design and uncertainty:
/// on the full FE model when `[uncertainty] model = "full"` or when the
/// design model keeps every mode, else on the design model's modes with the
/// certified cover of the others ([`super::truncation`]).
pub fn build(
    beam: &BeamConfig,
    control: &ControlConfig,
    uncertainty: &UncertaintyConfig,
) -> Result<UncertainPlant, RobustError> {
    let b = build_beam(beam, "nominal")?;
    let kept = control.design_modes.kept(b.n_dof());
    if uncertainty.model == LftModel::Full || kept == b.n_dof() {
        let m = control.beam_realization_physical(&b)?;
        let w = control.weights_for(&m)?;
        return build_from(beam, uncertainty, &GeneralizedPlant::build(&m, &w));
    }
    build_design_modes(beam, control, uncertainty, &b, kept)
}

/// The design model's first `kept` modes in the modal coordinates
/// `x = [η; η̇]` (mass 1, stiffness Ω², damping `d0 = Φᵀ D₀ Φ`), with the
/// same channels as the physical realization `phys` and the design's static
/// residual of the other modes.
fn modal_realization(
    phys: &BeamRealization,
    beam: &Beam,
    phi: &DMatrix<f64>,
    d0: &DMatrix<f64>,
    residual: Option<crate::design::Residual>,
) -> BeamRealization {
    let (n, nd) = (phi.ncols(), beam.n_dof());
    let omega = &beam.modes().omega;
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        a[(n + i, i)] = -omega[i] * omega[i];
    }
    a.view_mut((n, n), (n, n)).copy_from(&(-d0));
    let phi_t_m = phi.transpose() * beam.mass();
    let inputs = |b: &DMatrix<f64>| {
        let mut out = DMatrix::zeros(2 * n, b.ncols());
        out.view_mut((n, 0), (n, b.ncols()))
            .copy_from(&(&phi_t_m * b.rows(nd, nd)));
        out
    };
    let outputs = |c: &DMatrix<f64>| {
        let mut out = DMatrix::zeros(c.nrows(), 2 * n);
        out.view_mut((0, 0), (c.nrows(), n))
            .copy_from(&(c.columns(0, nd) * phi));
        out.view_mut((0, n), (c.nrows(), n))
            .copy_from(&(c.columns(nd, nd) * phi));
        out
    };
    BeamRealization {
        a,
        b: inputs(&phys.b),
        g: inputs(&phys.g),
        c: outputs(&phys.c),
        j: outputs(&phys.j),
        residual,
        modes_kept: n,
        ..phys.clone()
    }
}

/// `P_Δ` on the first `kept` modes of `beam` and the cover of the others.
fn build_design_modes(
    beam_cfg: &BeamConfig,
    control: &ControlConfig,
    unc: &UncertaintyConfig,
    beam: &Beam,
    kept: usize,
) -> Result<UncertainPlant, RobustError> {
    unc.validate()?;
    check_damping_model(beam_cfg, unc)?;
    let nd = beam.n_dof();
    let phys = control.beam_realization_physical(beam)?;
    let phi = beam.modes().shapes.columns(0, kept).into_owned();
    let basis = Basis::Modal(&phi);
    let d0 = basis.square(&beam.damping());
    let m = modal_realization(
        &phys,
        beam,
        &phi,
        &d0,
        control.beam_realization(beam)?.residual,
    );
    let w = control.weights_for(&m)?;
    let p = GeneralizedPlant::build(&m, &w);
    let changes = changes(beam_cfg, unc, beam)?;
    let ch = channels(beam_cfg, unc, beam, &changes, &basis, p.nu(), p.ny())?;
    let eye = DMatrix::identity(kept, kept);
    let system = assemble(&p, &ch, &eye, &d0, &unc.unmodelled, None)?;

    let mut outputs = DMatrix::zeros(phys.j.nrows() + phys.c.nrows(), nd);
    outputs
        .rows_mut(0, phys.j.nrows())
        .copy_from(&phys.j.columns(0, nd));
    outputs
        .rows_mut(phys.j.nrows(), phys.c.nrows())
        .copy_from(&phys.c.columns(0, nd));
    let cover = TruncationCover::new(
        &FullModel {
            shapes: &beam.modes().shapes,
            omega: &beam.modes().omega,
            mass: &beam.mass(),
            stiffness: &beam.stiffness(),
            damping: &beam.damping(),
            delta_mass: changes.mass.as_ref(),
            delta_stiffness: changes.stiffness.as_ref(),
            delta_forces: changes.forces.as_ref(),
            forces: &beam.actuator_forces(),
            loads: &(beam.mass() * phys.g.rows(nd, nd)),
            outputs: &outputs,
            rayleigh: (beam_cfg.damping.alpha, beam_cfg.damping.beta),
            damping_range: unc.relative(Parameter::Damping).unwrap_or(0.0),
        },
        kept,
    );
    let ports = Ports {
        we: diagonal_state_space(&w.e),
        wd: diagonal_state_space(&w.d),
        blocks: p.blocks,
        kept,
        inputs: cover.inputs(),
        outputs: cover.outputs(),
        deflections: cover.deflection_map().clone(),
    };
    let covered = assemble(&p, &ch, &eye, &d0, &unc.unmodelled, Some(&ports))?;
    let full = control.beam_realization_full(beam)?;
    let full_plant = GeneralizedPlant::build(&full, &control.weights_for(&full)?).packed();
    let blocks: Vec<UncertainParameter> = ch.groups.into_iter().map(|g| g.info).collect();
    let lft = uncertain_lft(system, &blocks, &p);
    let mut covered_blocks = lft.blocks.clone();
    covered_blocks.push(Block::Full {
        z_dim: cover.inputs(),
        w_dim: cover.outputs(),
    });
    Ok(UncertainPlant {
        truncation: Some(Truncation {
            lft: UncertainLft {
                system: covered,
                blocks: covered_blocks,
                ..lft.clone()
            },
            cover,
            full_plant,
            beam: beam_cfg.clone(),
            control: control.clone(),
        }),
        lft,
        blocks,
        nominal: p,
    })
}

/// The truncation cover's channels in `P_Δ`: its inputs `p = [p_f; p_o]`
/// follow the parameter channels of `w_Δ` (a modal force on the kept modes;
/// `deflections · p_o` corrects the regulated deflections ahead of `W_e` and
/// the measured ones), its outputs `a = [η_r; u; d]` those of `z_Δ` (the kept
/// modes' coordinates, the actuators' voltages as applied, the disturbance
/// loads after `W_d`).
struct Ports {
    we: StateSpace,
    wd: StateSpace,
    blocks: crate::design::generalized::StateBlocks,
    kept: usize,
    inputs: usize,
    outputs: usize,
    deflections: DMatrix<f64>,
}

/// What the z rows of one uncertainty sub-channel read (the module doc's table).
enum ZRow {
    /// `R q`.
    Q(DMatrix<f64>),
    /// `R q̇`.
    Qd(DMatrix<f64>),
    /// `R q̈` (through the nominal acceleration rows of P and the mass loop).
    Qdd(DMatrix<f64>),
    /// `R u`.
    U(DMatrix<f64>),
    /// `D₀ q̇ + α L_ρ w_ρ2 + β L_E w_E2`.
    Damp,
    /// `z_u = W(s) u` (input multiplicative unmodelled dynamics).
    WeightU,
    /// `z_o = W(s) C x_F` (output multiplicative unmodelled dynamics).
    WeightY,
}

/// One uncertainty block's channels: per sub-channel, its injection into
/// `M₀ q̈` (n_dof × k) and the z rows it reads.
struct ChannelGroup {
    info: UncertainParameter,
    subs: Vec<(DMatrix<f64>, ZRow)>,
}

/// The uncertainty channels of a config on the nominal beam, in the order of Δ.
struct Channels {
    groups: Vec<ChannelGroup>,
    /// `(group, sub-channel, α L_ρ)` of `w_ρ2`, which the damping rows read.
    rho2: Option<(usize, usize, DMatrix<f64>)>,
    /// `(group, sub-channel, β L_E)` of `w_E2`, which the damping rows read.
    e2: Option<(usize, usize, DMatrix<f64>)>,
    /// States of the unmodelled-dynamics weight (0 without it).
    weight_states: usize,
}

impl Channels {
    /// The offset of every sub-channel in `w_Δ` (and, the blocks being square, in
    /// `z_Δ`), and the size of `w_Δ`.
    fn offsets(&self) -> (Vec<Vec<usize>>, usize) {
        let mut offsets = Vec::new();
        let mut n = 0;
        for g in &self.groups {
            let mut v = Vec::new();
            for s in &g.subs {
                v.push(n);
                n += s.0.ncols();
            }
            offsets.push(v);
        }
        (offsets, n)
    }
}

/// E, ρ and damping uncertainty need Rayleigh damping: modal damping depends
/// non-affinely on E and ρ.
fn check_damping_model(beam_cfg: &BeamConfig, unc: &UncertaintyConfig) -> Result<(), RobustError> {
    let needs_rayleigh = [
        Parameter::Damping,
        Parameter::Density,
        Parameter::YoungsModulus,
    ]
    .iter()
    .any(|&q| unc.relative(q).is_some());
    if needs_rayleigh && beam_cfg.damping.model != DampingModel::Rayleigh {
        return Err(RobustError::Config {
            key: "parameters".into(),
            message: "E, rho and damping uncertainty need [beam.damping] model = \"rayleigh\" (modal damping \
                      depends non-affinely on E and rho)"
                .into(),
        });
    }
    Ok(())
}

/// A repeated real block named `name` of the parameter `q` over the sub-channels `subs`.
fn repeated_real(
    name: &str,
    q: Parameter,
    r: f64,
    subs: Vec<(DMatrix<f64>, ZRow)>,
) -> ChannelGroup {
    let size = subs.iter().map(|s| s.0.ncols()).sum();
    ChannelGroup {
        info: UncertainParameter {
            name: name.into(),
            parameter: Some(q),
            block: Block::RepeatedReal { size },
            relative: r,
        },
        subs,
    }
}

/// The parameter changes `ΔX = X(p₀(1+r)) − X(p₀)` of the uncertain
/// parameters, each computed by the beam model itself.
struct Changes {
    mass: Option<DMatrix<f64>>,
    stiffness: Option<DMatrix<f64>>,
    forces: Option<DMatrix<f64>>,
}

fn changes(
    beam_cfg: &BeamConfig,
    unc: &UncertaintyConfig,
    beam: &Beam,
) -> Result<Changes, RobustError> {
    let diff = |q: Parameter,
                pick: &dyn Fn(&Beam) -> DMatrix<f64>|
     -> Result<Option<DMatrix<f64>>, RobustError> {
        let Some(r) = unc.relative(q) else {
            return Ok(None);
        };
        let b = build_beam(
            &perturbed_config(beam_cfg, q, 1.0 + r),
            &format!("{q:?} x {}", 1.0 + r),
        )?;
        Ok(Some(pick(&b) - pick(beam)))
    };
    Ok(Changes {
        mass: diff(Parameter::Density, &|b| b.mass())?,
        stiffness: diff(Parameter::YoungsModulus, &|b| b.stiffness())?,
        forces: diff(Parameter::D31, &|b| b.actuator_forces())?,
    })
}

/// The coordinates the LFT perturbs: the beam's DOFs q, or the modal
/// coordinates η of the first N modes (q = Φ_N η, Φ_Nᵀ M₀ Φ_N = I).
enum Basis<'a> {
    Physical { n_dof: usize },
    Modal(&'a DMatrix<f64>),
}

impl Basis<'_> {
    fn dim(&self) -> usize {
        match self {
            Basis::Physical { n_dof } => *n_dof,
            Basis::Modal(phi) => phi.ncols(),
        }
    }
    /// A stiffness-like matrix in these coordinates (`Φᵀ X Φ`).
    fn square(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        match self {
            Basis::Physical { .. } => x.clone(),
            Basis::Modal(phi) => phi.transpose() * x * *phi,
        }
    }
    /// Forces in these coordinates (`Φᵀ F`).
    fn forces(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        match self {
            Basis::Physical { .. } => x.clone(),
            Basis::Modal(phi) => phi.transpose() * x,
        }
    }
}

/// The channels of `unc` on `beam` (the nominal beam of `beam_cfg`) in the
/// coordinates `basis`; `nu`, `ny` are the plant's actuator and measurement counts.
fn channels(
    beam_cfg: &BeamConfig,
    unc: &UncertaintyConfig,
    beam: &Beam,
    changes: &Changes,
    basis: &Basis<'_>,
    nu: usize,
    ny: usize,
) -> Result<Channels, RobustError> {
    let nd = basis.dim();
    let (alpha, beta) = (beam_cfg.damping.alpha, beam_cfg.damping.beta);
    let mut ch = Channels {
        groups: Vec::new(),
        rho2: None,
        e2: None,
        weight_states: 0,
    };
    if let (Some(r), Some(dm)) = (unc.relative(Parameter::Density), &changes.mass) {
        let (l, rr) = low_rank(&basis.square(dm));
        let mut subs = vec![(-&l, ZRow::Qdd(rr.clone()))];
        if alpha != 0.0 {
            ch.rho2 = Some((ch.groups.len(), 1, l.clone() * alpha));
            subs.push((-&l * alpha, ZRow::Qd(rr.clone())));
        }
        ch.groups
            .push(repeated_real("density", Parameter::Density, r, subs));
    }
    if let (Some(r), Some(dk)) = (unc.relative(Parameter::YoungsModulus), &changes.stiffness) {
        let (l, rr) = low_rank(&basis.square(dk));
        let mut subs = vec![(-&l, ZRow::Q(rr.clone()))];
        if beta != 0.0 {
            ch.e2 = Some((ch.groups.len(), 1, l.clone() * beta));
            subs.push((-&l * beta, ZRow::Qd(rr.clone())));
        }
        ch.groups.push(repeated_real(
            "youngs_modulus",
            Parameter::YoungsModulus,
            r,
            subs,
        ));
    }
    if let Some(r) = unc.relative(Parameter::Damping) {
        let inj = DMatrix::<f64>::identity(nd, nd) * (-r);
        ch.groups.push(repeated_real(
            "damping",
            Parameter::Damping,
            r,
            vec![(inj, ZRow::Damp)],
        ));
    }
    if let (Some(r), Some(df)) = (unc.relative(Parameter::D31), &changes.forces) {
        let (l, rr) = low_rank(&basis.forces(df));
        ch.groups.push(repeated_real(
            "d31",
            Parameter::D31,
            r,
            vec![(l, ZRow::U(rr))],
        ));
    }
    let um = &unc.unmodelled;
    if um.enabled {
        let (inj, row, dim) = match um.kind {
            Multiplicative::Input => (basis.forces(&beam.actuator_forces()), ZRow::WeightU, nu),
            Multiplicative::Output => (DMatrix::zeros(nd, ny), ZRow::WeightY, ny),
        };
        ch.weight_states = dim;
        ch.groups.push(ChannelGroup {
            info: UncertainParameter {
                name: "unmodelled".into(),
                parameter: None,
                block: Block::Full {
                    z_dim: dim,
                    w_dim: dim,
                },
                relative: 1.0,
            },
            subs: vec![(inj, row)],
        });
    }
    Ok(ch)
}

/// Builds `P_Δ` from an already assembled nominal generalized plant `p` of
/// the beam `beam_cfg`, which must be in the physical coordinates
/// ([`ControlConfig::beam_realization_physical`]).
pub fn build_from(
    beam_cfg: &BeamConfig,
    unc: &UncertaintyConfig,
    p: &GeneralizedPlant,
) -> Result<UncertainPlant, RobustError> {
    unc.validate()?;
    let beam = build_beam(beam_cfg, "nominal")?;
    check_damping_model(beam_cfg, unc)?;
    let m0_inv = beam.mass().lu().try_inverse().ok_or(RobustError::Config {
        key: "beam".into(),
        message: "singular mass matrix".into(),
    })?;
    let changes = changes(beam_cfg, unc, &beam)?;
    let basis = Basis::Physical {
        n_dof: beam.n_dof(),
    };
    let ch = channels(beam_cfg, unc, &beam, &changes, &basis, p.nu(), p.ny())?;
    let system = assemble(p, &ch, &m0_inv, &beam.damping(), &unc.unmodelled, None)?;
    let blocks: Vec<UncertainParameter> = ch.groups.into_iter().map(|g| g.info).collect();
    Ok(UncertainPlant {
        lft: uncertain_lft(system, &blocks, p),
        blocks,
        nominal: p.clone(),
        truncation: None,
    })
}

/// The generic LFT of `P_Δ`'s `system` with the blocks and partition of `p`.
fn uncertain_lft(
    system: StateSpace,
    blocks: &[UncertainParameter],
    p: &GeneralizedPlant,
) -> UncertainLft {
    UncertainLft {
        system,
        blocks: blocks.iter().map(|b| b.block).collect(),
        nominal: p.packed(),
        nw: p.nw(),
        nz: p.nz(),
        nu: p.nu(),
        ny: p.ny(),
    }
}

/// The augmented system of `P_Δ`: states `[X; x_wt]`, inputs `[w_Δ; w; u]`,
/// outputs `[z_Δ; z; y]`, from P, the channels, `M₀⁻¹`, the nominal damping `D₀`
/// and the unmodelled weight's settings; with `ports`, the truncation
/// cover's channels after the parameter channels.
fn assemble(
    p: &GeneralizedPlant,
    ch: &Channels,
    m0_inv: &DMatrix<f64>,
    d0: &DMatrix<f64>,
    um: &super::UnmodelledConfig,
    ports: Option<&Ports>,
) -> Result<StateSpace, RobustError> {
    let nd = m0_inv.nrows();
    let n = p.nstates();
    let (nw, nu, nz, ny) = (p.nw(), p.nu(), p.nz(), p.ny());
    let (woff, nwp) = ch.offsets();
    // the parameter blocks are square; the cover's follows them
    let nwd = nwp + ports.map_or(0, |q| q.outputs);
    let nzd = nwp + ports.map_or(0, |q| q.inputs);
    // total injection into M₀ q̈ from w_Δ (the cover's p_f: a modal force)
    let mut inj_all = DMatrix::zeros(nd, nwd);
    if let Some(q) = ports {
        inj_all
            .view_mut((0, nwp), (q.kept, q.kept))
            .fill_with_identity();
    }
    for (gi, g) in ch.groups.iter().enumerate() {
        for (si, s) in g.subs.iter().enumerate() {
            inj_all
                .view_mut((0, woff[gi][si]), (nd, s.0.ncols()))
                .copy_from(&s.0);
        }
    }
    let acc_w = m0_inv * &inj_all; // q̈ += acc_w w_Δ

    let nwt = ch.weight_states;
    let na = n + nwt;
    let ni = nwd + nw + nu;
    let no = nzd + nz + ny;
    let mut a = DMatrix::zeros(na, na);
    a.view_mut((0, 0), (n, n)).copy_from(&p.a);
    let mut b = DMatrix::zeros(na, ni);
    b.view_mut((0, nwd), (n, nw)).copy_from(&p.b1);
    b.view_mut((0, nwd + nw), (n, nu)).copy_from(&p.b2);
    b.view_mut((nd, 0), (nd, nwd)).copy_from(&acc_w);
    let mut c = DMatrix::zeros(no, na);
    let mut d = DMatrix::zeros(no, ni);
    c.view_mut((nzd, 0), (nz, n)).copy_from(&p.c1);
    c.view_mut((nzd + nz, 0), (ny, n)).copy_from(&p.c2);
    d.view_mut((nzd, nwd), (nz, nw)).copy_from(&p.d11);
    d.view_mut((nzd, nwd + nw), (nz, nu)).copy_from(&p.d12);
    d.view_mut((nzd + nz, nwd), (ny, nw)).copy_from(&p.d21);
    d.view_mut((nzd + nz, nwd + nw), (ny, nu)).copy_from(&p.d22);

    // Acceleration rows of P: q̈_nom = A_acc X + B1_acc w + B2_acc u.
    let a_acc = p.a.rows(nd, nd).into_owned();
    let b1_acc = p.b1.rows(nd, nd).into_owned();
    let b2_acc = p.b2.rows(nd, nd).into_owned();
    // the unmodelled weight W(s) = (hf s/wc + dc)/(s/wc + 1) = hf + (dc − hf) wc/(s + wc)
    let wc = 2.0 * std::f64::consts::PI * um.crossover_hz;
    let (aw, bw, cw, dw) = (-wc, wc, um.dc_gain - um.hf_gain, um.hf_gain);
    for (gi, g) in ch.groups.iter().enumerate() {
        for (si, s) in g.subs.iter().enumerate() {
            let r0 = woff[gi][si]; // z row offset == w offset (square blocks)
            let k = s.0.ncols();
            match &s.1 {
                ZRow::Q(r) => c.view_mut((r0, 0), (k, nd)).copy_from(r),
                ZRow::Qd(r) => c.view_mut((r0, nd), (k, nd)).copy_from(r),
                ZRow::Qdd(r) => {
                    c.view_mut((r0, 0), (k, n)).copy_from(&(r * &a_acc));
                    d.view_mut((r0, 0), (k, nwd)).copy_from(&(r * &acc_w));
                    d.view_mut((r0, nwd), (k, nw)).copy_from(&(r * &b1_acc));
                    d.view_mut((r0, nwd + nw), (k, nu))
                        .copy_from(&(r * &b2_acc));
                }
                ZRow::U(r) => d.view_mut((r0, nwd + nw), (k, nu)).copy_from(r),
                ZRow::Damp => {
                    c.view_mut((r0, nd), (k, nd)).copy_from(d0);
                    for (g2, s2, l) in [&ch.rho2, &ch.e2].into_iter().flatten() {
                        d.view_mut((r0, woff[*g2][*s2]), (k, l.ncols()))
                            .copy_from(l);
                    }
                }
                ZRow::WeightU => {
                    for i in 0..k {
                        a[(n + i, n + i)] = aw;
                        b[(n + i, nwd + nw + i)] = bw;
                        c[(r0 + i, n + i)] = cw;
                        d[(r0 + i, nwd + nw + i)] = dw;
                    }
                }
                ZRow::WeightY => {
                    let cy = p.c2.columns(0, 2 * nd).into_owned();
                    for i in 0..k {
                        a[(n + i, n + i)] = aw;
                        c[(r0 + i, n + i)] = cw;
                    }
                    a.view_mut((n, 0), (k, 2 * nd)).copy_from(&(&cy * bw));
                    c.view_mut((r0, 0), (k, 2 * nd)).copy_from(&(&cy * dw));
                    // y_true = y + w_o
                    for i in 0..k {
                        d[(nzd + nz + i, r0 + i)] = 1.0;
                    }
                }
            }
        }
    }
    if let Some(q) = ports {
        let unmodelled_u = ch
            .groups
            .iter()
            .position(|g| matches!(g.subs[0].1, ZRow::WeightU))
            .map(|gi| woff[gi][0]);
        place_ports(
            q,
            p,
            nwp,
            (nwd, nzd),
            unmodelled_u,
            (&mut b, &mut c, &mut d),
        );
    }
    Ok(StateSpace::new(a, b, c, d)?)
}

/// The cover's entries of `P_Δ` beyond the modal force (which enters with
/// the parameter channels' injections): `p_o`'s regulated part through
/// `W_e`, its measured part onto y, and the rows of `a`. `u_w` is the input-multiplicative block's w offset:
/// its `w_u` adds to the voltages the left-out modes see.
fn place_ports(
    q: &Ports,
    p: &GeneralizedPlant,
    nwp: usize,
    (nwd, nzd): (usize, usize),
    u_w: Option<usize>,
    (b, c, d): (&mut DMatrix<f64>, &mut DMatrix<f64>, &mut DMatrix<f64>),
) {
    let (nw, nu, nz) = (p.nw(), p.nu(), p.nz());
    let ne = q.we.ninputs();
    let nd_load = q.wd.noutputs();
    let o_e = q.blocks.plant + q.blocks.wu;
    let o_d = o_e + q.blocks.we + q.blocks.wn;
    let po = nwp + q.kept;
    let r = q.outputs - q.kept;
    let (to_e, to_y) = (
        q.deflections.rows(0, ne).into_owned(),
        q.deflections
            .rows(ne, q.deflections.nrows() - ne)
            .into_owned(),
    );
    if q.we.nstates() > 0 {
        b.view_mut((o_e, po), (q.we.nstates(), r))
            .copy_from(&(&q.we.b * &to_e));
    }
    d.view_mut((nzd + nu, po), (ne, r))
        .copy_from(&(&q.we.d * &to_e));
    d.view_mut((nzd + nz, po), (to_y.nrows(), r))
        .copy_from(&to_y);
    for i in 0..q.kept {
        c[(nwp + i, i)] = 1.0;
    }
    let (au, ad) = (nwp + q.kept, nwp + q.kept + nu);
    for i in 0..nu {
        d[(au + i, nwd + nw + i)] = 1.0;
        if let Some(o) = u_w {
            d[(au + i, o + i)] = 1.0;
        }
    }
    if q.wd.nstates() > 0 {
        c.view_mut((ad, o_d), (nd_load, q.wd.nstates()))
            .copy_from(&q.wd.c);
    }
    d.view_mut((ad, nwd), (nd_load, nd_load)).copy_from(&q.wd.d);
}

/// Closes the uncertainty channels with a constant real/complex-free `Δ`
/// (nwd × nzd): `F_u(P_Δ, Δ)`, inputs `[w; u]`, outputs `[z; y]`.
pub fn close_uncertainty(
    up: &UncertainPlant,
    delta: &DMatrix<f64>,
) -> Result<StateSpace, RobustError> {
    let s = &up.lft.system;
    let (nzd, nwd) = (up.lft.uncertainty_outputs(), up.lft.uncertainty_inputs());
    let (ni, no) = (s.ninputs() - nwd, s.noutputs() - nzd);
    let b1 = s.b.columns(0, nwd).into_owned();
    let b2 = s.b.columns(nwd, ni).into_owned();
    let c1 = s.c.rows(0, nzd).into_owned();
    let c2 = s.c.rows(nzd, no).into_owned();
    let d11 = s.d.view((0, 0), (nzd, nwd)).into_owned();
    let d12 = s.d.view((0, nwd), (nzd, ni)).into_owned();
    let d21 = s.d.view((nzd, 0), (no, nwd)).into_owned();
    let d22 = s.d.view((nzd, nwd), (no, ni)).into_owned();
    // w_Δ = Δ z_Δ = Δ (C1 x + D11 w_Δ + D12 r)  ⇒  w_Δ = (I − Δ D11)⁻¹ Δ (C1 x + D12 r)
    let e = DMatrix::identity(nwd, nwd) - delta * &d11;
    let inv = e
        .try_inverse()
        .ok_or(lti::statespace::StateSpaceError::IllPosed {
            op: "close_uncertainty",
        })?;
    let g = inv * delta;
    Ok(StateSpace::new(
        &s.a + &b1 * &g * &c1,
        &b2 + &b1 * &g * &d12,
        &c2 + &d21 * &g * &c1,
        &d22 + &d21 * &g * &d12,
    )?)
}

/// `Δ` (real, nwd × nzd) for given per-block real values δ (unmodelled block zero).
pub fn parameter_delta(up: &UncertainPlant, deltas: &[f64]) -> DMatrix<f64> {
    let mut d = DMatrix::zeros(up.lft.uncertainty_inputs(), up.lft.uncertainty_outputs());
    let mut o = 0;
    for (b, &v) in up
        .blocks
        .iter()
        .zip(deltas.iter().chain(std::iter::repeat(&0.0)))
    {
        if let Block::RepeatedReal { size } = b.block {
            for i in 0..size {
                d[(o + i, o + i)] = v;
            }
        }
        o += b.block.z_dim();
    }
    d
}

/// The beam config for per-block values δ: each parameter `p₀(1 + δ r)`.
pub fn perturbed_beam_config(cfg: &BeamConfig, up: &UncertainPlant, deltas: &[f64]) -> BeamConfig {
    let mut c = cfg.clone();
    for (b, &v) in up.blocks.iter().zip(deltas) {
        if let Some(p) = b.parameter {
            c = perturbed_config(&c, p, 1.0 + v * b.relative);
        }
    }
    c
}
