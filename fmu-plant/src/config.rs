//! The beam configuration: the `[beam]` section of a smartbeam TOML file.
//!
//! Every field has a default (serde `default`), unknown keys are errors
//! (`deny_unknown_fields`), and [`BeamConfig::validate`] checks the values
//! (positive lengths and moduli, patches inside the beam, not overlapping and
//! on element boundaries, a sensible damping model) and names the offending key
//! and value in its [`ConfigError`].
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
    /// Length L of the cantilever [m]; clamped at x = 0.
    pub length: f64,
    /// Width b of the host beam [m].
    pub width: f64,
    /// Thickness h of the host beam [m].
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
    /// Young's modulus E [Pa].
    pub youngs_modulus: f64,
    /// Density ρ [kg/m³].
    pub density: f64,
}

/// Piezo layers (default PZT G1195N; reconstruction): the sensor on top, the
/// actuator on the bottom face of every patch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PiezoConfig {
    /// Young's modulus E_p [Pa].
    pub youngs_modulus: f64,
    /// Density ρ_p [kg/m³].
    pub density: f64,
    /// Piezoelectric strain constant d31 [m/V].
    pub d31: f64,
    /// Permittivity ξ33 [F/m].
    pub permittivity: f64,
    /// Sensor layer width b_S [m].
    pub sensor_width: f64,
    /// Sensor layer thickness h_S [m].
    pub sensor_thickness: f64,
    /// Actuator layer width b_A [m].
    pub actuator_width: f64,
    /// Actuator layer thickness h_A [m].
    pub actuator_thickness: f64,
}

/// One sensor/actuator patch pair covering `[start, end]` [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Patch {
    /// Start of the patch [m], on an element boundary.
    pub start: f64,
    /// End of the patch [m], on an element boundary, > `start`.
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
    /// Rayleigh stiffness coefficient β [s] (used by `rayleigh` only).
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

    /// Element length L/ne [m].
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
        let positive = |key: &str, v: f64| -> Result<(), ConfigError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(key, v, "must be a finite number > 0"))
            }
        };
        positive("beam.length", self.length)?;
        positive("beam.width", self.width)?;
        positive("beam.thickness", self.thickness)?;
        if self.elements < 1 {
            return Err(invalid("beam.elements", self.elements, "must be >= 1"));
        }
        positive("beam.host.youngs_modulus", self.host.youngs_modulus)?;
        positive("beam.host.density", self.host.density)?;
        let p = &self.piezo;
        positive("beam.piezo.youngs_modulus", p.youngs_modulus)?;
        positive("beam.piezo.density", p.density)?;
        if !p.d31.is_finite() {
            return Err(invalid("beam.piezo.d31", p.d31, "must be finite"));
        }
        positive("beam.piezo.permittivity", p.permittivity)?;
        positive("beam.piezo.sensor_width", p.sensor_width)?;
        positive("beam.piezo.sensor_thickness", p.sensor_thickness)?;
        positive("beam.piezo.actuator_width", p.actuator_width)?;
        positive("beam.piezo.actuator_thickness", p.actuator_thickness)?;
        // Patches: inside [0, L], start < end, sorted by position not required
        // but no two may overlap.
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
        let d = &self.damping;
        match d.model {
            DampingModel::Rayleigh => {
                if !(d.alpha.is_finite() && d.alpha >= 0.0) {
                    return Err(invalid(
                        "beam.damping.alpha",
                        d.alpha,
                        "must be finite and >= 0",
                    ));
                }
                if !(d.beta.is_finite() && d.beta >= 0.0) {
                    return Err(invalid(
                        "beam.damping.beta",
                        d.beta,
                        "must be finite and >= 0",
                    ));
                }
            }
            DampingModel::Modal => {
                let bad = |z: f64| !(z.is_finite() && z >= 0.0);
                match &d.zeta {
                    Zeta::Uniform(z) if bad(*z) => {
                        return Err(invalid("beam.damping.zeta", z, "must be finite and >= 0"));
                    }
                    Zeta::PerMode(v) if v.is_empty() => {
                        return Err(invalid(
                            "beam.damping.zeta",
                            "[]",
                            "needs at least one ratio",
                        ));
                    }
                    Zeta::PerMode(v) => {
                        if let Some((i, z)) = v.iter().enumerate().find(|(_, z)| bad(**z)) {
                            return Err(invalid(
                                format!("beam.damping.zeta[{i}]"),
                                z,
                                "must be finite and >= 0",
                            ));
                        }
                    }
                    _ => {}
                }
            }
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
}
