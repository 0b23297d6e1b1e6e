//! Packaging of the controller FMU: `SmartBeamController.fmu` with the controller file
//! as `resources/controller.json`.
//!
//! The file is validated and re-written in canonical form; the prebuilt controller
//! library is asked for its modelDescription.xml for exactly those resources, so the
//! XML, the binary and the resources always agree. The documentation page carries the
//! controller's provenance.

use std::path::{Path, PathBuf};

use fmi2::identity::{FmiVersion, Platform};
use fmu_controller::ControllerFile;
use fmu_plant::config::BeamConfig;

use super::{export_fmu, ExportError};

/// The model identifier of the controller FMU.
pub const MODEL_IDENTIFIER: &str = fmu_controller::fmu::IDENTITY.model_identifier;

/// Validates the controller file at `controller` and writes
/// `<out_dir>/SmartBeamController.fmu` with the libraries of `platforms` (atomically);
/// returns its path.
pub fn export_controller(
    controller: &Path,
    platforms: &[Platform],
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    let file =
        ControllerFile::load(controller).map_err(|e| ExportError::Controller(Box::new(e)))?;
    export_controller_file(&file, platforms, out_dir)
}

/// Writes `file` (valid by construction) to `path` as JSON, atomically through
/// [`crate::output::write_atomic`] (what every command that saves a controller uses).
pub fn save_controller_file(file: &ControllerFile, path: &Path) -> Result<(), ExportError> {
    crate::output::write_atomic(path, file.to_json_string().as_bytes())?;
    Ok(())
}

/// As [`export_controller`], from an in-memory controller: [`export_controller_file_version`]
/// for [`FmiVersion::Fmi2`].
pub fn export_controller_file(
    file: &ControllerFile,
    platforms: &[Platform],
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    export_controller_file_version(file, FmiVersion::Fmi2, platforms, out_dir)
}

/// Validates `file` and writes `<out_dir>/SmartBeamController.fmu` as an FMI `version`
/// Co-Simulation FMU with the libraries of `platforms` (atomically); returns its path.
pub fn export_controller_file_version(
    file: &ControllerFile,
    version: FmiVersion,
    platforms: &[Platform],
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    let p = file.provenance();
    let provenance = format!(
        "method:            {}\ngamma:             {}\norder:             {}\n\
         created:           {}\nplant config hash: {}\nu_max:             {} V\n\
         inputs:            {}\noutputs:           {}\nnotes:             {}",
        p.method,
        p.gamma.map(|g| g.to_string()).unwrap_or_else(|| "–".into()),
        p.order,
        p.created,
        p.plant_config_hash,
        file.u_max(),
        file.inputs().join(", "),
        file.outputs().join(", "),
        p.notes,
    );
    let id = fmu_controller::fmu::IDENTITY;
    export_fmu(
        &id,
        version,
        platforms,
        &[(
            id.resource_file.to_string(),
            file.to_json_string().into_bytes(),
        )],
        fmu_controller::fmu::EQUATIONS_HTML,
        vec![(
            "Controller provenance (resources/controller.json)",
            provenance,
        )],
        out_dir,
    )
}

/// The provenance key under which a controller embeds the beam config it was designed
/// for (the `[beam]` section as JSON), so its plant can be exported from it alone.
pub const BEAM_KEY: &str = "beam";

/// `sha256:<hex>` of a beam config ([`fmu_plant::config::BeamConfig::config_hash`]): the
/// form `plant_config_hash` records.
pub fn beam_hash(beam: &BeamConfig) -> String {
    format!("sha256:{}", beam.config_hash())
}

/// Ties `file` to the beam it was designed for: records the beam's hash as
/// `plant_config_hash` and embeds the beam itself under [`BEAM_KEY`].
pub fn bind_to_beam(file: &mut ControllerFile, beam: &BeamConfig) {
    file.set_plant(
        beam_hash(beam),
        BEAM_KEY,
        serde_json::to_value(beam).expect("a beam config serializes"),
    );
}

/// Records in `file` which plant nodes its inputs measure: the `control.measured`
/// stations on `beam`'s mesh (what a controller designed under `control` reads).
pub fn bind_measured(
    file: &mut ControllerFile,
    control: &crate::design::ControlConfig,
    beam: &BeamConfig,
) -> Result<(), ExportError> {
    let nodes = control
        .measured
        .nodes("measured", beam.length, beam.elements)?;
    if nodes.len() != file.ninputs() {
        return Err(crate::design::DesignError::Config {
            key: "measured".into(),
            message: format!(
                "{} stations, but the controller has {} inputs",
                nodes.len(),
                file.ninputs()
            ),
        }
        .into());
    }
    file.set_measured_nodes(nodes)
        .map_err(|e| ExportError::Designed(Box::new(e)))
}

/// The file of a controller `k` designed now for `beam` under `control`, with
/// `provenance`: bound to the beam ([`bind_to_beam`]) and to the nodes its inputs
/// measure ([`bind_measured`]). Every command that designs a controller writes this.
pub fn designed_controller_file(
    k: &lti::statespace::StateSpace,
    u_max: f64,
    provenance: fmu_controller::Provenance,
    control: &crate::design::ControlConfig,
    beam: &BeamConfig,
) -> Result<ControllerFile, ExportError> {
    let mut file = ControllerFile::new(k, u_max, provenance)
        .map_err(|e| ExportError::Designed(Box::new(e)))?;
    bind_to_beam(&mut file, beam);
    bind_measured(&mut file, control, beam)?;
    Ok(file)
}

/// The beam config `file` embeds ([`bind_to_beam`]), if any; `source` names the file in
/// errors. An embedded beam that does not parse, is invalid or does not match the
/// file's `plant_config_hash` is an error.
pub fn embedded_beam(
    file: &ControllerFile,
    source: &str,
) -> Result<Option<BeamConfig>, ExportError> {
    let Some(value) = file.provenance().extra.get(BEAM_KEY) else {
        return Ok(None);
    };
    let bad = |what: String| {
        ExportError::Model(format!(
            "controller `{source}`: provenance.{BEAM_KEY}: {what}"
        ))
    };
    let refused = |e: Box<dyn std::error::Error + Send + Sync>| ExportError::EmbeddedBeam {
        file: source.to_string(),
        source: e,
    };
    let beam: BeamConfig =
        serde_json::from_value(value.clone()).map_err(|e| refused(Box::new(e)))?;
    beam.validate().map_err(|e| refused(Box::new(e)))?;
    let hash = beam_hash(&beam);
    if hash != file.provenance().plant_config_hash {
        return Err(bad(format!(
            "its hash {hash} is not the file's plant_config_hash {} (edited by hand?)",
            file.provenance().plant_config_hash
        )));
    }
    Ok(Some(beam))
}

/// Where the beam of an export that has a controller comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BeamOrigin {
    /// The beam the controller embeds.
    Controller,
    /// The `--config` beam, the one the controller was designed for.
    Config,
    /// The default beam, the one the controller was designed for.
    Default,
    /// The `--config` or the default beam, for a controller that names no plant (an
    /// empty `plant_config_hash`, as a controller written by another tool may have).
    Unbound,
    /// A beam the controller was not designed for, taken because the caller allowed
    /// the mismatch.
    Mismatch,
}

/// The beam to export beside the controller `k` (read from `k_source`): the one it was
/// designed for. `config` is the beam of a config file the user gave, with the file's
/// name; without one the beam `k` embeds is taken (or the default beam when `k`'s
/// `plant_config_hash` is the default's). A beam whose hash is not `k`'s
/// `plant_config_hash` is refused, naming both hashes and the fix, unless
/// `allow_mismatch`. A controller whose `plant_config_hash` is empty names no plant:
/// the `config` beam (or the default) is taken as [`BeamOrigin::Unbound`].
pub fn beam_for_controller(
    k: &ControllerFile,
    k_source: &str,
    config: Option<(&BeamConfig, &str)>,
    allow_mismatch: bool,
) -> Result<(BeamConfig, BeamOrigin), ExportError> {
    let designed = &k.provenance().plant_config_hash;
    if designed.trim().is_empty() {
        let beam = config.map_or_else(BeamConfig::default, |(b, _)| b.clone());
        return Ok((beam, BeamOrigin::Unbound));
    }
    let embedded = embedded_beam(k, k_source)?;
    if let Some((beam, name)) = config {
        let hash = beam_hash(beam);
        if &hash == designed {
            return Ok((beam.clone(), BeamOrigin::Config));
        }
        if allow_mismatch {
            return Ok((beam.clone(), BeamOrigin::Mismatch));
        }
        let fix = if embedded.is_some() {
            "omit --config to export the plant the controller embeds"
        } else {
            "pass the config the controller was designed for"
        };
        return Err(ExportError::BeamMismatch(Box::new(super::BeamMismatch {
            controller: k_source.to_string(),
            designed: designed.clone(),
            config: name.to_string(),
            found: hash,
            fix: fix.to_string(),
        })));
    }
    if let Some(beam) = embedded {
        return Ok((beam, BeamOrigin::Controller));
    }
    let default = BeamConfig::default();
    let hash = beam_hash(&default);
    if &hash == designed {
        return Ok((default, BeamOrigin::Default));
    }
    if allow_mismatch {
        return Ok((default, BeamOrigin::Mismatch));
    }
    Err(ExportError::BeamMismatch(Box::new(super::BeamMismatch {
        controller: k_source.to_string(),
        designed: designed.clone(),
        config: "the default config".to_string(),
        found: hash,
        fix: "the controller embeds no beam config: pass --config with the config it was \
              designed for"
            .to_string(),
    })))
}

/// Writes `<out_dir>/SmartBeamPlant.fmu` of `beam` and `<out_dir>/SmartBeamController.fmu`
/// of `k` as FMI `version` FMUs, all or nothing: both are packed in a scratch directory
/// inside `out_dir` and moved into place only when both succeeded. Returns their paths
/// (plant, controller).
pub fn export_pair(
    beam: &BeamConfig,
    k: &ControllerFile,
    version: FmiVersion,
    platforms: &[Platform],
    out_dir: &Path,
) -> Result<(PathBuf, PathBuf), ExportError> {
    let dir = crate::output::OutputDir::create(out_dir)?;
    let scratch = crate::output::ScratchDir::new_in(dir.path(), "export")?;
    let plant = super::export_plant_version(beam, version, platforms, scratch.path())?;
    let ctrl = export_controller_file_version(k, version, platforms, scratch.path())?;
    let mut moved = Vec::new();
    for from in [plant, ctrl] {
        let to = dir.join(from.file_name().expect("an exported FMU has a file name"));
        std::fs::rename(&from, &to).map_err(|source| ExportError::Io {
            action: "moving into place",
            path: to.display().to_string(),
            source,
        })?;
        moved.push(to);
    }
    let ctrl = moved.pop().expect("two FMUs");
    Ok((moved.pop().expect("two FMUs"), ctrl))
}
