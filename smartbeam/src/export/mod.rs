//! Packaging of the plant and controller as FMI 2.0 Co-Simulation `.fmu` archives.
//!
//! An FMU is a zip archive (FMI 2.0 §2.3):
//! ```text
//! modelDescription.xml
//! binaries/linux64/<modelIdentifier>.so
//! resources/…
//! documentation/index.html
//! ```
//! The shared library is the FMU's prebuilt cdylib, found next to the running program
//! ([`library`]); exporting only zips, it never compiles. modelDescription.xml is not
//! written here: it is asked from that library itself ([`model_description_from_library`],
//! through the non-FMI symbol `smartbeam_fmu_model_description`) for the same resources
//! the FMU will carry, so XML, GUID and binary come from one value-reference table. The
//! exporter only stamps `generationDateAndTime` (the GUID does not depend on it) and
//! adds `documentation/index.html` ([`docs`]). [`package_fmu`] writes the archive
//! atomically ([`crate::output`]): a failure never leaves a half-written `.fmu`.

pub mod controller;
pub mod docs;
pub mod library;
pub mod ssp;

use std::io::Write;
use std::path::{Path, PathBuf};

use fmi2::FmuIdentity;
use modeldescription::ModelDescription;

use crate::output::{self, OutputError, ScratchDir};

/// What can go wrong while packaging an FMU.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A file or directory operation failed.
    #[error("{action} `{path}`: {source}")]
    Io {
        /// What was being done.
        action: &'static str,
        /// The path concerned.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Writing an output failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The prebuilt FMU library is not where the running program expects it.
    #[error(
        "the prebuilt {model_identifier} library was not found (tried {tried}); build the \
         workspace (`cargo build --release --workspace`) or install smartbeam with \
         `scripts/install.sh PREFIX`, which put it next to the smartbeam binary"
    )]
    LibraryNotFound {
        /// The FMU.
        model_identifier: String,
        /// The paths tried, in order.
        tried: String,
    },
    /// The shared library could not be loaded or lacks the smartbeam symbols.
    #[error("shared library `{path}`: {message}")]
    Library {
        /// The library.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The model refused its resources (e.g. an invalid beam config).
    #[error("the FMU model rejected its resources: {0}")]
    Model(String),
    /// The beam config to be packed is not valid.
    #[error("the FMU model rejected its resources: {0}")]
    Beam(#[source] fmu_plant::config::ConfigError),
    /// The controller file to be packed is not valid.
    #[error("the FMU model rejected its resources: {0}")]
    Controller(#[source] Box<fmu_controller::ControllerFileError>),
    /// A controller file to be saved is not valid.
    #[error("controller for `{path}`: {source}")]
    InvalidController {
        /// Where it was to be written.
        path: String,
        /// What is wrong with it.
        source: Box<fmu_controller::ControllerFileError>,
    },
    /// The controller cannot be wired to the plant.
    #[error(transparent)]
    Coupling(#[from] crate::coupling::CouplingError),
    /// Writing the zip archive failed.
    #[error("writing `{path}`: {message}")]
    Zip {
        /// The archive.
        path: String,
        /// The zip error.
        message: String,
    },
}

/// One file of an FMU's `resources/` folder: (path relative to `resources/`, content).
pub type Resource = (String, Vec<u8>);

/// Writes `<out_dir>/<modelIdentifier>.fmu` from the library at `so_path`, the XML text,
/// the resource files and the documentation page; atomic, `out_dir` is created if
/// missing. Returns the path of the archive.
pub fn package_fmu(
    identity: &FmuIdentity,
    so_path: &Path,
    xml: &str,
    resources: &[Resource],
    documentation_html: &str,
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    for (name, _) in resources {
        if name.is_empty() || name.starts_with('/') || name.split('/').any(|c| c == "..") {
            return Err(ExportError::Zip {
                path: out_dir.join(identity.archive_file()).display().to_string(),
                message: format!(
                    "resource name `{name}` must be a relative path inside resources/"
                ),
            });
        }
    }
    let so = std::fs::read(so_path).map_err(|source| ExportError::Io {
        action: "reading shared library",
        path: so_path.display().to_string(),
        source,
    })?;
    write_zip_archive(out_dir, &identity.archive_file(), |zip, opts| {
        zip.start_file("modelDescription.xml", opts)?;
        zip.write_all(xml.as_bytes())?;
        zip.add_directory("binaries/", opts)?;
        zip.add_directory(format!("binaries/{}/", fmi2::identity::PLATFORM), opts)?;
        zip.start_file(
            identity.binary_path_in_archive(),
            opts.unix_permissions(0o755),
        )?;
        zip.write_all(&so)?;
        zip.add_directory("resources/", opts)?;
        for (name, bytes) in resources {
            zip.start_file(format!("resources/{name}"), opts)?;
            zip.write_all(bytes)?;
        }
        zip.add_directory("documentation/", opts)?;
        zip.start_file("documentation/index.html", opts)?;
        zip.write_all(documentation_html.as_bytes())?;
        Ok(())
    })
}

/// The archive writer [`write_zip_archive`] hands its `fill`.
pub(crate) type ArchiveWriter<'a> = zip::ZipWriter<&'a mut std::io::BufWriter<std::fs::File>>;

/// Writes the zip archive `<out_dir>/<file>` atomically ([`crate::output`]): `fill` adds
/// the entries to a fresh archive, given the entry options (deflate, mode 0644). A zip
/// failure is an [`ExportError::Zip`] naming the archive, an I/O failure the writer's
/// [`OutputError`]; `out_dir` is removed again if it was created and stays empty.
pub(crate) fn write_zip_archive(
    out_dir: &Path,
    file: &str,
    fill: impl FnOnce(
        &mut ArchiveWriter<'_>,
        zip::write::SimpleFileOptions,
    ) -> zip::result::ZipResult<()>,
) -> Result<PathBuf, ExportError> {
    let _out_dir = output::OutputDir::create(out_dir)?;
    let target = out_dir.join(file);
    let mut zip_error = None;
    let written = output::write_atomic_with(&target, |w| {
        let mut zip = zip::ZipWriter::new(w);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .unix_permissions(0o644);
        fill(&mut zip, opts)
            .and_then(|()| zip.finish().map(drop))
            .map_err(|e| match e {
                zip::result::ZipError::Io(io) => io,
                e => {
                    let io = std::io::Error::other(e.to_string());
                    zip_error = Some(e);
                    io
                }
            })
    });
    match (written, zip_error) {
        (Ok(()), _) => Ok(target),
        (Err(_), Some(e)) => Err(ExportError::Zip {
            path: target.display().to_string(),
            message: e.to_string(),
        }),
        (Err(e), None) => Err(e.into()),
    }
}

/// Loads the FMU library and asks it for its modelDescription.xml given the resources in
/// `resources_dir` (the same files that will be packed): [`fmi2::import`]'s describe hook.
pub fn model_description_from_library(
    so: &Path,
    resources_dir: &Path,
) -> Result<String, ExportError> {
    fmi2::import::model_description_from_library(so, resources_dir).map_err(|e| match e {
        fmi2::import::DescribeError::Library { path, message } => ExportError::Library {
            path: path.display().to_string(),
            message,
        },
        fmi2::import::DescribeError::Model(text) => ExportError::Model(text),
    })
}

/// The `generationDateAndTime` stamped on exported FMUs: `$SOURCE_DATE_EPOCH` (the
/// reproducible-builds convention, seconds since 1970) if set, else now; UTC, seconds.
pub fn generation_date_and_time() -> String {
    date_and_time(std::env::var("SOURCE_DATE_EPOCH").ok().as_deref())
}

/// The stamp for a `SOURCE_DATE_EPOCH` value (now if absent or not an integer).
fn date_and_time(source_date_epoch: Option<&str>) -> String {
    let t = source_date_epoch
        .and_then(|s| s.trim().parse::<i64>().ok())
        .and_then(|s| chrono::DateTime::from_timestamp(s, 0))
        .unwrap_or_else(chrono::Utc::now);
    t.format("%Y-%m-%dT%H:%M:%SZ").to_string()
}

/// Exports one FMU: its library (located next to the program), the XML the library
/// gives for `resources`, the generation date, and the documentation page built from
/// that XML, the model's equations and `doc_blocks`.
fn export_fmu(
    identity: &FmuIdentity,
    resources: &[Resource],
    equations_html: &str,
    doc_blocks: Vec<(&str, String)>,
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    let so = library::locate(identity)?;
    let scratch = ScratchDir::new(&format!("export-{}", identity.model_identifier))?;
    let res_dir = scratch.path().join("resources");
    output::create_dir(&res_dir)?;
    for (name, bytes) in resources {
        output::write_atomic(&res_dir.join(name), bytes)?;
    }
    let xml = model_description_from_library(&so, &res_dir)?;
    let mut md = ModelDescription::from_xml_str(&xml).map_err(|e| ExportError::Library {
        path: so.display().to_string(),
        message: format!("its modelDescription.xml does not read back: {e}"),
    })?;
    md.generation_date_and_time = Some(generation_date_and_time());
    md.check_guid().map_err(|e| ExportError::Library {
        path: so.display().to_string(),
        message: e.to_string(),
    })?;
    let page = docs::index_html(
        &md,
        &docs::DocExtras {
            equations_html,
            blocks: doc_blocks,
        },
    );
    package_fmu(
        identity,
        &so,
        &md.to_xml_string(),
        resources,
        &page,
        out_dir,
    )
}

/// Writes `<out_dir>/SmartBeamPlant.fmu` with `resources/beam.toml` = `config`.
pub fn export_plant(
    config: &fmu_plant::config::BeamConfig,
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    config.validate().map_err(ExportError::Beam)?;
    let body = config.to_toml_string();
    let toml = format!(
        "# Beam configuration of this SmartBeamPlant FMU (read at fmi2Instantiate).\n\
         # The mesh and patch layout fix the variable list; the values are the\n\
         # parameters' start values.\n{body}"
    );
    let id = fmu_plant::fmu::IDENTITY;
    export_fmu(
        &id,
        &[(id.resource_file.to_string(), toml.into_bytes())],
        fmu_plant::fmu::EQUATIONS_HTML,
        vec![("Beam configuration (resources/beam.toml)", body)],
        out_dir,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    const ID: FmuIdentity = FmuIdentity {
        model_name: "M",
        model_identifier: "M",
        cdylib_crate: "m_cdylib",
        resource_file: "m.txt",
    };

    #[test]
    fn package_layout_and_atomicity() {
        let dir = crate::output::ScratchDir::new("test").unwrap();
        let so = dir.path().join("x.so");
        std::fs::write(&so, b"\x7fELF fake").unwrap();
        let out = dir.path().join("out");
        let p = package_fmu(
            &ID,
            &so,
            "<xml/>",
            &[("a/b.txt".into(), b"hi".to_vec())],
            "<html/>",
            &out,
        )
        .unwrap();
        assert_eq!(p, out.join("M.fmu"));
        let mut z = zip::ZipArchive::new(std::fs::File::open(&p).unwrap()).unwrap();
        let mut read = |name: &str| {
            let mut b = Vec::new();
            z.by_name(name).unwrap().read_to_end(&mut b).unwrap();
            b
        };
        assert_eq!(read("modelDescription.xml"), b"<xml/>");
        assert_eq!(read("binaries/linux64/M.so"), b"\x7fELF fake");
        assert_eq!(read("resources/a/b.txt"), b"hi");
        assert_eq!(read("documentation/index.html"), b"<html/>");
        // failure (bad resource name) leaves the old archive and no temp file behind
        let before = std::fs::read(&p).unwrap();
        let e = package_fmu(&ID, &so, "<y/>", &[("../evil".into(), vec![])], "", &out);
        assert!(e.unwrap_err().to_string().contains("../evil"));
        let names = crate::output::entry_names(&out).unwrap();
        assert_eq!(names, ["M.fmu"]);
        assert_eq!(std::fs::read(&p).unwrap(), before);
        // missing library: clear error naming it, and no output directory made
        let out2 = dir.path().join("out2");
        let e = package_fmu(&ID, &dir.path().join("nope.so"), "", &[], "", &out2).unwrap_err();
        assert!(e.to_string().contains("nope.so"));
        assert!(!out2.exists());
    }

    #[test]
    fn generation_date_honours_source_date_epoch() {
        assert_eq!(date_and_time(Some("1700000000")), "2023-11-14T22:13:20Z");
        let now = date_and_time(None);
        assert_eq!(date_and_time(Some("not a number")).len(), 20);
        assert_eq!(now.len(), 20);
        assert!(now.ends_with('Z'));
    }
}
