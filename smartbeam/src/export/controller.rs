//! Packaging of the controller FMU: `SmartBeamController.fmu` with the controller file
//! as `resources/controller.json`.
//!
//! The file is validated and re-written in canonical form; the prebuilt controller
//! library is asked for its modelDescription.xml for exactly those resources, so the
//! XML, the binary and the resources always agree. The documentation page carries the
//! controller's provenance.

use std::path::{Path, PathBuf};

use fmi2::identity::Platform;
use fmu_controller::ControllerFile;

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

/// Validates `file` and writes it to `path` as JSON, atomically through
/// [`crate::output::write_atomic`] (what every command that saves a controller uses).
pub fn save_controller_file(file: &ControllerFile, path: &Path) -> Result<(), ExportError> {
    file.validate()
        .map_err(|source| ExportError::InvalidController {
            path: path.display().to_string(),
            source: Box::new(source),
        })?;
    crate::output::write_atomic(path, file.to_json_string().as_bytes())?;
    Ok(())
}

/// As [`export_controller`], from an in-memory controller.
pub fn export_controller_file(
    file: &ControllerFile,
    platforms: &[Platform],
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    file.validate()
        .map_err(|e| ExportError::Controller(Box::new(e)))?;
    let p = &file.provenance;
    let provenance = format!(
        "method:            {}\ngamma:             {}\norder:             {}\n\
         created:           {}\nplant config hash: {}\nu_max:             {} V\n\
         inputs:            {}\noutputs:           {}\nnotes:             {}",
        p.method,
        p.gamma.map(|g| g.to_string()).unwrap_or_else(|| "–".into()),
        p.order,
        p.created,
        p.plant_config_hash,
        file.u_max,
        file.inputs.join(", "),
        file.outputs.join(", "),
        p.notes,
    );
    let id = fmu_controller::fmu::IDENTITY;
    export_fmu(
        &id,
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
