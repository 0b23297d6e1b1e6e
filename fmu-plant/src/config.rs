//! The beam configuration: the `[beam]` section of a smartbeam TOML file.
//!
//! Every field has a default (serde `default`), unknown keys are errors
//! (`deny_unknown_fields`), and [`BeamConfig::validate`] checks the values
//! (every physical value within its plausibility range, the mesh within its size
//! limit, patches inside the beam, not overlapping and on element boundaries, a
//! sensible damping model) and names the offending key and value in its
//! [`ConfigError`].
//!
//! **Plausibility ranges** ([`limits`]) are choices, wide enough for any real beam
//! and narrow enough that the model stays in double range: a permittivity of 5e-324
//! F/m or a modulus of 1e300 Pa is a typo, not a material, and would otherwise give
//! non-finite sensor voltages. The plant FMU declares the same ranges as the `min` and
//! `max` of its parameters, so an FMI host sees exactly what is enforced.
//!
//! **Size limit.** The plant works with dense matrices: the state-space model has
//! 4·`elements` states and (4·`elements`)² entries in A. The plant FMU steps it mode by
//! mode (`lti::modal_zoh`): its memory is a few tens of dense (2·`elements`)² matrices
//! (M, K, D, the modes, the state-space blocks; estimated as 64 of them, 82 MB at
//! [`BeamConfig::MAX_ELEMENTS`] = 200, where the measured peak is about 42 MB), and a
//! new step size costs O(`elements`).
//! (Hermite cubic elements converge fast: 20 elements already give the first four
//! modes to 1e-4.) Only a damping the modes do not diagonalize would take the dense
//! exponential of an N×N matrix, N = 6·`elements` + patches + 2, about 16 N×N
//! temporaries (250 MB at 200 elements); Rayleigh and modal damping never do.
//! [`BeamConfig::check_memory`] compares [`BeamConfig::estimated_memory_bytes`] with
//! the memory the machine has available, and [`BeamConfig::check_dense_zoh_memory`]
//! does the same for the dense exponential, so a build that cannot fit is refused with
//! a message instead of aborting its process.
//!
//! The defaults are a **reconstruction** of the paper's Table I, which is
//! missing from our copy (DESIGN.md §1): a 1 m × 0.1 m × 10 mm T300/976 host
//! with PZT G1195N sensor/actuator pairs on each quarter, 4 elements, Rayleigh
//! damping α = β = 5·10⁻⁴. They live in `default_beam.toml` (printed by
//! `smartbeam config`) and in the `Default` impls below; a test keeps the two
//! identical.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// The commented default `[beam]` section, as printed by `smartbeam config`.
pub const DEFAULT_TOML: &str = include_str!("default_beam.toml");

/// An invalid beam configuration: names the key (dotted TOML path) and value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The TOML text could not be parsed (syntax, unknown key, wrong type).
    #[error("beam config `{source_name}`: {message}")]
    Parse {
        /// The file (or other source) the text came from.
        source_name: String,
        /// The parser's message (names the key and line).
        message: String,
    },
    /// A value is out of its allowed range.
    #[error("beam config: `{key}` = {value} is invalid: {reason}")]
    Invalid {
        /// Dotted key, e.g. `beam.host.youngs_modulus` or `beam.patches[2].end`.
        key: String,
        /// The offending value, as written.
        value: String,
        /// What is required.
        reason: String,
    },
    /// The model would need more memory than the machine has available.
    #[error(
        "beam config: `beam.elements` = {elements} needs about {needed_mb} MB for {what}, \
         but only {available_mb} MB are available"
    )]
    TooLarge {
        /// The mesh size.
        elements: usize,
        /// What needs the memory (the plant model, or its dense exponential).
        what: &'static str,
        /// The estimate ([`BeamConfig::estimated_memory_bytes`]) in MB.
        needed_mb: u64,
        /// The available memory in MB.
        available_mb: u64,
    },
}

/// A closed interval [`min`, `max`] a physical value must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plausible {
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// The unit, for messages.
    pub unit: &'static str,
}

impl Plausible {
    /// The interval [`min`, `max`] in `unit`.
    pub const fn new(min: f64, max: f64, unit: &'static str) -> Self {
        Plausible { min, max, unit }
    }

    /// Whether `v` lies in the interval (NaN does not).
    pub fn contains(&self, v: f64) -> bool {
        v >= self.min && v <= self.max
    }

    fn check(&self, key: &str, v: f64) -> Result<(), ConfigError> {
        if self.contains(v) {
            Ok(())
        } else {
            // `{:?}` prints 5e-324 and 1e300 as such (Display would write every digit).
            Err(invalid(
                key,
                format!("{v:?}"),
                format!(
                    "must lie in [{:e}, {:e}] {} (plausibility range)",
                    self.min, self.max, self.unit
                ),
            ))
        }
    }
}

/// The plausibility ranges of the beam's physical values (see the module doc). The
/// ends are choices, documented here and in the printed config.
pub mod limits {
    use super::Plausible;

    /// Beam length: a 1 mm MEMS cantilever to a 100 m mast.
    pub const LENGTH: Plausible = Plausible::new(1e-3, 100.0, "m");
    /// Widths and thicknesses of the host and the piezo layers: 1 µm films to 10 m.
    pub const SECTION: Plausible = Plausible::new(1e-6, 10.0, "m");
    /// Young's moduli: soft foams (~0.1 MPa) to 10⁴ times diamond (~1 TPa), so a
    /// near-rigid limit (every modulus × 10⁴) stays inside.
    pub const MODULUS: Plausible = Plausible::new(1e5, 1e16, "Pa");
    /// Densities: aerogels (~1 kg/m³) to four times osmium (~22600 kg/m³).
    pub const DENSITY: Plausible = Plausible::new(1.0, 1e5, "kg/m3");
    /// Piezoelectric d31: either sign, up to ~1000× the strongest relaxor crystals'
    /// |d31| ≈ 1e-9 m/V; 0 is a passive layer.
    pub const D31: Plausible = Plausible::new(-1e-6, 1e-6, "m/V");
    /// Permittivity ξ33: at least the vacuum's ε₀ = 8.854e-12 F/m (relative
    /// permittivity ≥ 1), up to ~60× the highest relaxor values (~1.5e-7 F/m).
    pub const PERMITTIVITY: Plausible = Plausible::new(8.8e-12, 1e-5, "F/m");
    /// Rayleigh α: 0 to 1e4 1/s (ζ = α/(2ω) is then ≫ 1 for every mode below 1 kHz).
    pub const RAYLEIGH_ALPHA: Plausible = Plausible::new(0.0, 1e4, "1/s");
    /// Rayleigh β: 0 to 1 s (ζ = βω/2 ≫ 1 for every mode above 1 Hz).
    pub const RAYLEIGH_BETA: Plausible = Plausible::new(0.0, 1.0, "s");
    /// Modal damping ratio ζ: 0 to 10 (ten times critical).
    pub const ZETA: Plausible = Plausible::new(0.0, 10.0, "");
}

/// The memory the machine has available for a new allocation, in bytes (Linux
/// `MemAvailable` of `/proc/meminfo`; None where that is not readable).
pub fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kb.checked_mul(1024)
}

fn invalid(key: impl Into<String>, value: impl ToString, reason: impl Into<String>) -> ConfigError {
    ConfigError::Invalid {
        key: key.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// Beam geometry, materials, patch layout, mesh and damping (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BeamConfig {
    /// Length L of the cantilever \[m\]; clamped at x = 0.
    pub length: f64,
    /// Width b of the host beam \[m\].
    pub width: f64,
    /// Thickness h of the host beam \[m\].
    pub thickness: f64,
    /// Number of finite elements `ne` (uniform mesh), ≥ 1.
    pub elements: usize,
    /// Host material.
    pub host: HostMaterial,
    /// Piezoelectric layer material and geometry.
    pub piezo: PiezoConfig,
    /// Sensor/actuator patch pairs, in metres along the beam.
    pub patches: Vec<Patch>,
    /// Structural damping model.
    pub damping: DampingConfig,
}

/// Host-beam material (default T300/976 graphite-epoxy; reconstruction).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HostMaterial {
    /// Young's modulus E \[Pa\].
    pub youngs_modulus: f64,
    /// Density ρ [kg/m³].
    pub density: f64,
}

/// Piezo layers (default PZT G1195N; reconstruction): the sensor on top, the
/// actuator on the bottom face of every patch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PiezoConfig {
    /// Young's modulus E_p \[Pa\].
    pub youngs_modulus: f64,
    /// Density ρ_p [kg/m³].
    pub density: f64,
    /// Piezoelectric strain constant d31 [m/V].
    pub d31: f64,
    /// Permittivity ξ33 [F/m].
    pub permittivity: f64,
    /// Sensor layer width b_S \[m\].
    pub sensor_width: f64,
    /// Sensor layer thickness h_S \[m\].
    pub sensor_thickness: f64,
    /// Actuator layer width b_A \[m\].
    pub actuator_width: f64,
    /// Actuator layer thickness h_A \[m\].
    pub actuator_thickness: f64,
}

/// One sensor/actuator patch pair covering `[start, end]` \[m\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Patch {
    /// Start of the patch \[m\], on an element boundary.
    pub start: f64,
    /// End of the patch \[m\], on an element boundary, > `start`.
    pub end: f64,
}

/// Which damping matrix to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DampingModel {
    /// Rayleigh: D = αM + βK.
    Rayleigh,
    /// Modal: D = M Φ diag(2ζᵢωᵢ) Φᵀ M with mass-normalized Φ.
    Modal,
}

/// Modal damping ratios: one for every mode, or a list per mode whose last
/// entry applies to the remaining modes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Zeta {
    /// The same ratio for every mode.
    Uniform(f64),
    /// ζ₁, ζ₂, …; the last one repeats for higher modes.
    PerMode(Vec<f64>),
}

impl Zeta {
    /// The damping ratio of mode `i` (0-based).
    pub fn of_mode(&self, i: usize) -> f64 {
        match self {
            Zeta::Uniform(z) => *z,
            Zeta::PerMode(v) => v.get(i).or(v.last()).copied().unwrap_or(0.0),
        }
    }
}

/// Structural damping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DampingConfig {
    /// `"rayleigh"` or `"modal"`.
    pub model: DampingModel,
    /// Rayleigh mass coefficient α [1/s] (used by `rayleigh` only).
    pub alpha: f64,
    /// Rayleigh stiffness coefficient β \[s\] (used by `rayleigh` only).
    pub beta: f64,
    /// Modal damping ratio(s) ζ [-] (used by `modal` only).
    pub zeta: Zeta,
}

impl Default for HostMaterial {
    fn default() -> Self {
        HostMaterial {
            youngs_modulus: 150e9,
            density: 1600.0,
        }
    }
}

impl Default for PiezoConfig {
    fn default() -> Self {
        PiezoConfig {
            youngs_modulus: 63e9,
            density: 7600.0,
            d31: 254e-12,
            permittivity: 15.3e-9,
            sensor_width: 0.1,
            sensor_thickness: 0.002,
            actuator_width: 0.1,
            actuator_thickness: 0.002,
        }
    }
}

impl Default for DampingConfig {
    fn default() -> Self {
        DampingConfig {
            model: DampingModel::Rayleigh,
            alpha: 5e-4,
            beta: 5e-4,
            zeta: Zeta::Uniform(0.01),
        }
    }
}

impl Default for BeamConfig {
    fn default() -> Self {
        BeamConfig {
            length: 1.0,
            width: 0.1,
            thickness: 0.01,
            elements: 4,
            host: HostMaterial::default(),
            piezo: PiezoConfig::default(),
            patches: (0..4)
                .map(|k| Patch {
                    start: 0.25 * k as f64,
                    end: 0.25 * (k + 1) as f64,
                })
                .collect(),
            damping: DampingConfig::default(),
        }
    }
}

/// Relative tolerance for "a patch end lies on an element boundary": patch
/// ends written in decimal (0.25, 0.1) are not exact binary fractions of L,
/// so we accept a mismatch of a few ulps of the node index (1e-9 ≫ n·eps).
const ALIGN_TOL: f64 = 1e-9;

impl BeamConfig {
    /// The largest accepted `elements` (see the module doc).
    pub const MAX_ELEMENTS: usize = 200;

    /// Peak memory, in bytes, of building this beam's model and the plant FMU's modal
    /// stepper: 64 dense (2n)×(2n) doubles, n = `elements` (M, K, D with the clamped
    /// node, the eigenproblem and its modes, A = 4 blocks, B, C, the stepper's Φ, Ψ = ΦᵀM,
    /// G and its temporaries ΦᵀKΦ, ΦᵀMΦ, ΦᵀDΦ, E). Saturates instead of overflowing, so
    /// any `elements` gives an answer.
    pub fn estimated_memory_bytes(&self) -> u64 {
        let dof = (self.elements as u64).saturating_mul(2);
        dof.saturating_mul(dof).saturating_mul(64).saturating_mul(8)
    }

    /// Peak memory, in bytes, of the dense exponential the plant FMU falls back to for a
    /// damping its modes do not diagonalize: 16 dense N×N doubles (N = 4n states + n_a +
    /// 2n + 2 inputs, n = `elements`: the scaling-and-squaring temporaries, its LU
    /// factors and balanced copy), on top of [`Self::estimated_memory_bytes`].
    /// Saturates instead of overflowing.
    pub fn dense_zoh_memory_bytes(&self) -> u64 {
        let big = (self.elements as u64)
            .saturating_mul(6)
            .saturating_add(self.patches.len() as u64)
            .saturating_add(2);
        big.saturating_mul(big)
            .saturating_mul(16)
            .saturating_mul(8)
            .saturating_add(self.estimated_memory_bytes())
    }

    /// Refuses a beam whose [`Self::estimated_memory_bytes`] exceeds the memory
    /// available now (when that is known).
    pub fn check_memory(&self) -> Result<(), ConfigError> {
        self.refuse_above(self.estimated_memory_bytes(), "the plant model")
    }

    /// Refuses a beam whose [`Self::dense_zoh_memory_bytes`] exceeds the memory available
    /// now (when that is known): the check before the dense exponential.
    pub fn check_dense_zoh_memory(&self) -> Result<(), ConfigError> {
        self.refuse_above(
            self.dense_zoh_memory_bytes(),
            "the dense exponential of a damping that is not proportional",
        )
    }

    fn refuse_above(&self, need: u64, what: &'static str) -> Result<(), ConfigError> {
        match available_memory_bytes() {
            Some(avail) if need > avail => Err(ConfigError::TooLarge {
                elements: self.elements,
                what,
                needed_mb: need.div_ceil(1 << 20),
                available_mb: avail >> 20,
            }),
            _ => Ok(()),
        }
    }

    /// Parses a TOML text holding `[beam]`-level content only (the keys
    /// `length`, `width`, …, `[host]`, `[[patches]]`, … at top level), e.g. the
    /// beam file the plant FMU keeps in its resources; validates it.
    /// `source` names the text in errors.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self, ConfigError> {
        let cfg: BeamConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            source_name: source.to_string(),
            message: e.to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Serializes to TOML in the same top-level layout `from_toml_str` reads.
    pub fn to_toml_string(&self) -> String {
        // Serializing plain structs of numbers/strings/arrays cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Stable content hash: hex SHA-256 of the canonical JSON serialization
    /// (fields in declaration order, shortest round-trip float formatting).
    /// Recorded in controller provenance to tie a controller to its beam.
    pub fn config_hash(&self) -> String {
        let json = serde_json::to_string(self).unwrap_or_default();
        let digest = Sha256::digest(json.as_bytes());
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Element length L/ne \[m\].
    pub fn element_length(&self) -> f64 {
        self.length / self.elements as f64
    }

    /// For each patch, the first and last node index (node 0 = clamped end)
    /// it spans. Assumes (and checks) alignment to the mesh.
    pub fn patch_nodes(&self) -> Result<Vec<(usize, usize)>, ConfigError> {
        let le = self.element_length();
        let node_of = |x: f64, key: String| -> Result<usize, ConfigError> {
            let s = x / le;
            let k = s.round();
            if (s - k).abs() > ALIGN_TOL * (self.elements as f64).max(1.0) {
                return Err(invalid(
                    key,
                    x,
                    format!(
                        "a patch end must lie on an element boundary (a multiple of length/elements = {le} m)"
                    ),
                ));
            }
            Ok(k as usize)
        };
        self.patches
            .iter()
            .enumerate()
            .map(|(i, p)| {
                Ok((
                    node_of(p.start, format!("beam.patches[{i}].start"))?,
                    node_of(p.end, format!("beam.patches[{i}].end"))?,
                ))
            })
            .collect()
    }

    /// Checks every value; the error names the first offending key and value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use limits::*;
        let check_all = |values: &[(Plausible, &str, f64)]| {
            values
                .iter()
                .try_for_each(|(range, key, v)| range.check(key, *v))
        };
        check_all(&[
            (LENGTH, "beam.length", self.length),
            (SECTION, "beam.width", self.width),
            (SECTION, "beam.thickness", self.thickness),
        ])?;
        if self.elements < 1 || self.elements > Self::MAX_ELEMENTS {
            return Err(invalid(
                "beam.elements",
                self.elements,
                format!(
                    "must be in [1, {}] (the size limit of the dense model: 4·elements states)",
                    Self::MAX_ELEMENTS
                ),
            ));
        }
        let (h, p) = (&self.host, &self.piezo);
        check_all(&[
            (MODULUS, "beam.host.youngs_modulus", h.youngs_modulus),
            (DENSITY, "beam.host.density", h.density),
            (MODULUS, "beam.piezo.youngs_modulus", p.youngs_modulus),
            (DENSITY, "beam.piezo.density", p.density),
            (D31, "beam.piezo.d31", p.d31),
            (PERMITTIVITY, "beam.piezo.permittivity", p.permittivity),
            (SECTION, "beam.piezo.sensor_width", p.sensor_width),
            (SECTION, "beam.piezo.sensor_thickness", p.sensor_thickness),
            (SECTION, "beam.piezo.actuator_width", p.actuator_width),
            (
                SECTION,
                "beam.piezo.actuator_thickness",
                p.actuator_thickness,
            ),
        ])?;
        self.check_patches()?;
        self.check_damping()
    }

    /// Patches with `0 ≤ start < end ≤ L`, each covering at least one element,
    /// no two overlapping (their order is free).
    fn check_patches(&self) -> Result<(), ConfigError> {
        for (i, pa) in self.patches.iter().enumerate() {
            let ks = format!("beam.patches[{i}].start");
            let ke = format!("beam.patches[{i}].end");
            if !pa.start.is_finite() || pa.start < 0.0 || pa.start > self.length {
                return Err(invalid(
                    ks,
                    pa.start,
                    format!("must lie in [0, length = {}]", self.length),
                ));
            }
            if !pa.end.is_finite() || pa.end < 0.0 || pa.end > self.length * (1.0 + ALIGN_TOL) {
                return Err(invalid(
                    ke,
                    pa.end,
                    format!("must lie in [0, length = {}]", self.length),
                ));
            }
            if pa.end <= pa.start {
                return Err(invalid(
                    ke,
                    pa.end,
                    format!("must be greater than start = {}", pa.start),
                ));
            }
        }
        let nodes = self.patch_nodes()?;
        for (i, &(si, ei)) in nodes.iter().enumerate() {
            if si == ei {
                return Err(invalid(
                    format!("beam.patches[{i}].end"),
                    self.patches[i].end,
                    "the patch must cover at least one element",
                ));
            }
            for (j, &(sj, ej)) in nodes.iter().enumerate().take(i) {
                if si < ej && sj < ei {
                    return Err(invalid(
                        format!("beam.patches[{i}]"),
                        format!("[{}, {}]", self.patches[i].start, self.patches[i].end),
                        format!(
                            "overlaps beam.patches[{j}] = [{}, {}]",
                            self.patches[j].start, self.patches[j].end
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The damping model's parameters within their plausible ranges.
    fn check_damping(&self) -> Result<(), ConfigError> {
        use limits::*;
        let d = &self.damping;
        match d.model {
            DampingModel::Rayleigh => {
                RAYLEIGH_ALPHA.check("beam.damping.alpha", d.alpha)?;
                RAYLEIGH_BETA.check("beam.damping.beta", d.beta)?;
            }
            DampingModel::Modal => match &d.zeta {
                Zeta::Uniform(z) => ZETA.check("beam.damping.zeta", *z)?,
                Zeta::PerMode(v) if v.is_empty() => {
                    return Err(invalid(
                        "beam.damping.zeta",
                        "[]",
                        "needs at least one ratio",
                    ));
                }
                Zeta::PerMode(v) => {
                    for (i, &z) in v.iter().enumerate() {
                        ZETA.check(&format!("beam.damping.zeta[{i}]"), z)?;
                    }
                }
            },
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The whole default TOML (wrapped in `[beam]`) parses to `Default`.
    #[test]
    fn default_toml_is_default() {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Top {
            beam: BeamConfig,
        }
        let top: Top = toml::from_str(DEFAULT_TOML).unwrap();
        assert_eq!(top.beam, BeamConfig::default());
        top.beam.validate().unwrap();
    }

    #[test]
    fn toml_round_trip_and_hash() {
        let c = BeamConfig::default();
        let back = BeamConfig::from_toml_str(&c.to_toml_string(), "rt").unwrap();
        assert_eq!(back, c);
        assert_eq!(back.config_hash(), c.config_hash());
        assert_eq!(c.config_hash().len(), 64);
        let mut d = c.clone();
        d.elements = 5;
        assert_ne!(d.config_hash(), c.config_hash());
    }

    /// The default lies inside every range, each range's ends are accepted (closed
    /// intervals) and the next double outside is refused naming the key.
    #[test]
    fn plausibility_ranges_are_closed_and_named() {
        let set_e = |v: f64| {
            let mut c = BeamConfig::default();
            c.host.youngs_modulus = v;
            c.validate()
        };
        assert!(set_e(limits::MODULUS.min).is_ok());
        assert!(set_e(limits::MODULUS.max).is_ok());
        for bad in [
            limits::MODULUS.min * (1.0 - f64::EPSILON),
            limits::MODULUS.max * (1.0 + f64::EPSILON),
            f64::NAN,
            -1.0,
        ] {
            let e = set_e(bad).unwrap_err().to_string();
            assert!(
                e.contains("beam.host.youngs_modulus") && e.contains("plausibility"),
                "{e}"
            );
        }
        let mut c = BeamConfig::default();
        c.piezo.permittivity = 5e-324;
        let e = c.validate().unwrap_err().to_string();
        assert!(
            e.contains("beam.piezo.permittivity") && e.contains("5e-324"),
            "{e}"
        );
        let mut c = BeamConfig::default();
        c.piezo.d31 = 0.0;
        assert!(c.validate().is_ok(), "a passive layer");
    }

    /// elements: 1 ..= MAX_ELEMENTS; the modal estimate grows as (2n)², the dense one as
    /// N² (N = 6n + n_a + 2) on top, and both saturate instead of overflowing.
    #[test]
    fn size_limit_and_memory_estimate() {
        let with = |n: usize| BeamConfig {
            elements: n,
            patches: vec![],
            ..BeamConfig::default()
        };
        assert!(with(BeamConfig::MAX_ELEMENTS).validate().is_ok());
        let e = with(BeamConfig::MAX_ELEMENTS + 1)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("beam.elements") && e.contains("201") && e.contains("200"),
            "{e}"
        );
        // n = 4, no patches: 2n = 8, N = 26: 64·64·8 bytes, and 16·676·8 more.
        assert_eq!(with(4).estimated_memory_bytes(), 64 * 64 * 8);
        assert_eq!(with(4).dense_zoh_memory_bytes(), (16 * 676 + 64 * 64) * 8);
        assert_eq!(with(usize::MAX).estimated_memory_bytes(), u64::MAX);
        assert_eq!(with(usize::MAX).dense_zoh_memory_bytes(), u64::MAX);
        assert!(with(BeamConfig::MAX_ELEMENTS).estimated_memory_bytes() < 100 << 20);
        assert!(with(BeamConfig::MAX_ELEMENTS).dense_zoh_memory_bytes() < 300 << 20);
        // A saturated estimate is more than any machine has.
        if available_memory_bytes().is_some() {
            let e = with(usize::MAX).check_memory().unwrap_err();
            assert!(matches!(e, ConfigError::TooLarge { .. }));
            assert!(e.to_string().contains("`beam.elements` = "), "{e}");
            assert!(matches!(
                with(usize::MAX).check_dense_zoh_memory(),
                Err(ConfigError::TooLarge { .. })
            ));
            assert!(with(4).check_memory().is_ok());
        }
    }
}
