//! Packaging of the controller FMU: `SmartBeamController.fmu` with the
//! controller file as `resources/controller.json`.
//!
//! The file is validated ([`fmu_controller::ControllerFile::load`]) and re-written
//! in canonical form, the release cdylib of `fmu-controller` is built with the
//! `fmu-export` feature (or taken from `$SMARTBEAM_CONTROLLER_SO`), and the
//! modelDescription.xml is asked from that library for exactly those resources,
//! so the XML, the binary and the resources always agree.

use std::path::{Path, PathBuf};

use fmu_controller::ControllerFile;

use super::{build_fmu_library, model_description_from_library, package_fmu, ExportError};
use crate::cosim::importer::TempDir;

/// The model identifier of the controller FMU.
pub const MODEL_IDENTIFIER: &str = "SmartBeamController";

/// Validates `controller` and writes `<out_dir>/SmartBeamController.fmu`
/// (atomically); returns its path.
pub fn export_controller(controller: &Path, out_dir: &Path) -> Result<PathBuf, ExportError> {
    let file = ControllerFile::load(controller).map_err(|e| ExportError::Model(e.to_string()))?;
    export_controller_file(&file, out_dir)
}

/// As [`export_controller`], from an in-memory controller.
pub fn export_controller_file(
    file: &ControllerFile,
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    file.validate()
        .map_err(|e| ExportError::Model(e.to_string()))?;
    let scratch = TempDir::new("export-controller").map_err(|source| ExportError::Io {
        action: "creating a temporary directory",
        path: std::env::temp_dir().display().to_string(),
        source,
    })?;
    let res_dir = scratch.path().join("resources");
    let json = file.to_json_string();
    std::fs::create_dir_all(&res_dir)
        .and_then(|()| std::fs::write(res_dir.join(fmu_controller::file::RESOURCE_FILE), &json))
        .map_err(|source| ExportError::Io {
            action: "writing",
            path: res_dir.display().to_string(),
            source,
        })?;
    let so = build_fmu_library(
        "fmu-controller",
        "SMARTBEAM_CONTROLLER_SO",
        &scratch.path().join(format!("{MODEL_IDENTIFIER}.so")),
    )?;
    let xml = model_description_from_library(&so, &res_dir)?;
    package_fmu(
        MODEL_IDENTIFIER,
        &so,
        &xml,
        &[(
            fmu_controller::file::RESOURCE_FILE.to_string(),
            json.into_bytes(),
        )],
        out_dir,
    )
}
