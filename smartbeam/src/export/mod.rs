//! Packaging of the plant and controller as `.fmu` archives, FMI 2.0 or FMI 3.0
//! ([`FmiVersion`]): Co-Simulation for both, and Model Exchange as well for the plant.
//!
//! An FMU is a zip archive (FMI 2.0 §2.3, FMI 3.0 §2.5), the same for both versions but
//! for the platform directories:
//! ```text
//! modelDescription.xml
//! binaries/linux64/<modelIdentifier>.so       FMI 3.0: binaries/x86_64-linux/
//! binaries/win64/<modelIdentifier>.dll        FMI 3.0: binaries/x86_64-windows/
//! resources/…
//! documentation/index.html
//! ```
//! The shared libraries are the FMU's prebuilt cdylibs, one per [`Platform`] and FMI
//! version (`fmu-*/cdylib`, `fmu-*/cdylib3`), found next to the running program
//! ([`library`]); exporting only zips, it never compiles. An export names the platforms
//! it packs; a platform whose library is missing is an error naming the paths tried,
//! never an archive without it. modelDescription.xml is not written here: it is asked
//! from the version's library itself ([`model_description_from_library`], through the
//! non-FMI symbol `smartbeam_fmu_model_description` of an FMI 2.0 library,
//! `smartbeam_fmu_model_description_fmi3` of an FMI 3.0 one) for the same resources the
//! FMU will carry, so XML, GUID or instantiation token, and binary come from one
//! value-reference table. The exporter only stamps `generationDateAndTime` (neither
//! fingerprint depends on it) and adds `documentation/index.html` ([`docs`]).
//! [`package_fmu`] writes the archive atomically ([`crate::output`]): a failure never
//! leaves a half-written `.fmu`.

pub mod controller;
pub mod docs;
pub mod library;
pub mod ssp;

use std::io::Write;
use std::path::{Path, PathBuf};

/// The FMI versions an FMU is packed as (re-exported for the exporter's callers).
pub use fmi2::identity::FmiVersion;
/// The platforms an FMU carries binaries for (re-exported for the exporter's callers).
pub use fmi2::identity::Platform;
use fmi2::FmuIdentity;
use modeldescription::fmi3::ModelDescription3;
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
        "the prebuilt {version} {platform} {model_identifier} library was not found (tried \
         {tried}); build it with `bash scripts/build.sh` (the Windows libraries need the cross \
         toolchain the build names) or install smartbeam with `scripts/install.sh PREFIX`, \
         which put the libraries next to the smartbeam binary; to export for Linux only, \
         pass `--platform linux64`"
    )]
    LibraryNotFound {
        /// The FMU.
        model_identifier: String,
        /// The FMI version of the library.
        version: FmiVersion,
        /// The platform whose library is missing.
        platform: Platform,
        /// The paths tried, in order.
        tried: String,
    },
    /// A file given as a platform's library is not a library of that platform.
    #[error("`{path}` is not a {platform} shared library (its first bytes are not {magic})")]
    WrongBinaryFormat {
        /// The file.
        path: String,
        /// The platform it was meant for.
        platform: Platform,
        /// The file format expected.
        magic: &'static str,
    },
    /// An export was asked for no platform at all.
    #[error("no platform to export for: name at least one with --platform")]
    NoPlatform,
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
    /// A controller just designed does not make a valid controller file.
    #[error("the designed controller: {0}")]
    Designed(#[source] Box<fmu_controller::ControllerFileError>),
    /// A designed controller does not fit the `[control]` configuration (its measured
    /// stations).
    #[error(transparent)]
    Design(#[from] crate::design::DesignError),
    /// The beam a controller file embeds does not parse or is invalid.
    #[error("controller `{file}`: provenance.{key}: {source}", key = controller::BEAM_KEY)]
    EmbeddedBeam {
        /// The controller file.
        file: String,
        /// Why the embedded beam is refused.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The beam to export is not the one the controller was designed for.
    #[error(transparent)]
    BeamMismatch(Box<BeamMismatch>),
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

/// A beam that is not the one a controller was designed for ([`ExportError::BeamMismatch`]).
#[derive(Debug, thiserror::Error)]
#[error(
    "controller `{controller}` was designed for the beam {designed}, but {config} has \
     the beam {found}: {fix}, or pass --allow-mismatch to export this beam anyway"
)]
pub struct BeamMismatch {
    /// The controller file.
    pub controller: String,
    /// Its `plant_config_hash`.
    pub designed: String,
    /// The config the other beam comes from.
    pub config: String,
    /// That beam's hash.
    pub found: String,
    /// What to do instead.
    pub fix: String,
}

/// One file of an FMU's `resources/` folder: (path relative to `resources/`, content).
pub type Resource = (String, Vec<u8>);

/// The first bytes of a shared library of `platform` (ELF, PE/COFF) and their name.
fn library_magic(platform: Platform) -> (&'static [u8], &'static str) {
    match platform {
        Platform::Linux64 => (b"\x7fELF", "ELF"),
        Platform::Win64 => (b"MZ", "a PE/COFF (MZ) header"),
    }
}

/// Writes `<out_dir>/<modelIdentifier>.fmu` from the libraries in `binaries` (one per
/// platform, each checked to be that platform's format, packed in the platform's
/// directory of FMI `version`), the XML text, the resource files and the documentation
/// page; atomic, `out_dir` is created if missing. Returns the path of the archive.
pub fn package_fmu(
    identity: &FmuIdentity,
    version: FmiVersion,
    binaries: &[(Platform, PathBuf)],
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
    if binaries.is_empty() {
        return Err(ExportError::NoPlatform);
    }
    let mut libraries = Vec::with_capacity(binaries.len());
    for (platform, path) in binaries {
        let bytes = std::fs::read(path).map_err(|source| ExportError::Io {
            action: "reading shared library",
            path: path.display().to_string(),
            source,
        })?;
        let (magic, name) = library_magic(*platform);
        if !bytes.starts_with(magic) {
            return Err(ExportError::WrongBinaryFormat {
                path: path.display().to_string(),
                platform: *platform,
                magic: name,
            });
        }
        libraries.push((*platform, bytes));
    }
    write_zip_archive(out_dir, &identity.archive_file(), |zip, opts| {
        zip.start_file("modelDescription.xml", opts)?;
        zip.write_all(xml.as_bytes())?;
        zip.add_directory("binaries/", opts)?;
        for (platform, bytes) in &libraries {
            zip.add_directory(
                format!("binaries/{}/", version.platform_dir(*platform)),
                opts,
            )?;
            zip.start_file(
                identity.binary_path_in_archive_for(version, *platform),
                opts.unix_permissions(0o755),
            )?;
            zip.write_all(bytes)?;
        }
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

/// Loads the FMI `version` FMU library and asks it for its modelDescription.xml given the
/// resources in `resources_dir` (the same files that will be packed): [`fmi2::import`]'s
/// describe hook.
pub fn model_description_from_library(
    so: &Path,
    version: FmiVersion,
    resources_dir: &Path,
) -> Result<String, ExportError> {
    fmi2::import::model_description_from_library(so, version, resources_dir).map_err(|e| match e {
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

/// The stamp for a `SOURCE_DATE_EPOCH` value (now if absent or not an integer), the
/// value [`generation_date_and_time`] reads from the environment. Public so that the
/// tests pass the value without setting their process's environment.
pub fn date_and_time(source_date_epoch: Option<&str>) -> String {
    let t = source_date_epoch
        .and_then(|s| s.trim().parse::<i64>().ok())
        .and_then(|s| chrono::DateTime::from_timestamp(s, 0))
        .unwrap_or_else(chrono::Utc::now);
    t.format("%Y-%m-%dT%H:%M:%SZ").to_string()
}

/// The modelDescription.xml a `version` library gave, read back in that version's schema
/// and checked (its `fmiVersion`, its rules, its GUID or instantiation token against its
/// content), with `generationDateAndTime` stamped: the XML to pack and the summary the
/// documentation page shows. An error is the reason, for [`ExportError::Library`].
/// Public so that the tests check it on descriptions of their own, without FMU libraries.
pub fn stamped_description(
    version: FmiVersion,
    xml: &str,
    date: String,
) -> Result<(String, docs::Summary), String> {
    let unreadable = |e: &dyn std::fmt::Display| {
        format!("its {version} modelDescription.xml does not read back: {e}")
    };
    let (fmi_version, packed, summary) = match version {
        FmiVersion::Fmi2 => {
            let mut md = ModelDescription::from_xml_str(xml).map_err(|e| unreadable(&e))?;
            md.generation_date_and_time = Some(date);
            md.check_guid().map_err(|e| e.to_string())?;
            (md.fmi_version.clone(), md.to_xml_string(), (&md).into())
        }
        FmiVersion::Fmi3 => {
            let mut md = ModelDescription3::from_xml_str(xml).map_err(|e| unreadable(&e))?;
            md.validate().map_err(|e| unreadable(&e))?;
            md.generation_date_and_time = Some(date);
            let expected = md.compute_instantiation_token();
            if md.instantiation_token != expected {
                return Err(format!(
                    "its instantiationToken {} is not the one its content gives, {expected}",
                    md.instantiation_token
                ));
            }
            (md.fmi_version.clone(), md.to_xml_string(), (&md).into())
        }
    };
    if fmi_version != version.as_str() {
        return Err(format!(
            "its modelDescription.xml declares fmiVersion=\"{fmi_version}\", not \"{}\"",
            version.as_str()
        ));
    }
    Ok((packed, summary))
}

/// Exports one FMU as FMI `version`: its libraries of that version for `platforms`
/// (located next to the program), the XML the host platform's library gives for
/// `resources`, the generation date, and the documentation page built from that XML,
/// the model's equations and `doc_blocks`.
fn export_fmu(
    identity: &FmuIdentity,
    version: FmiVersion,
    platforms: &[Platform],
    resources: &[Resource],
    equations_html: &str,
    doc_blocks: Vec<(&str, String)>,
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    if platforms.is_empty() {
        return Err(ExportError::NoPlatform);
    }
    let binaries = platforms
        .iter()
        .map(|&p| Ok((p, library::locate_version(identity, version, p)?)))
        .collect::<Result<Vec<_>, ExportError>>()?;
    let so = library::locate_version(identity, version, Platform::HOST)?;
    let scratch = ScratchDir::new(&format!("export-{}", identity.model_identifier))?;
    let res_dir = scratch.path().join("resources");
    output::create_dir(&res_dir)?;
    for (name, bytes) in resources {
        output::write_atomic(&res_dir.join(name), bytes)?;
    }
    let xml = model_description_from_library(&so, version, &res_dir)?;
    let (xml, summary) =
        stamped_description(version, &xml, generation_date_and_time()).map_err(|message| {
            ExportError::Library {
                path: so.display().to_string(),
                message,
            }
        })?;
    let page = docs::index_html(
        &summary,
        &docs::DocExtras {
            equations_html,
            blocks: doc_blocks,
            platforms,
        },
    );
    package_fmu(
        identity, version, &binaries, &xml, resources, &page, out_dir,
    )
}

/// Writes `<out_dir>/SmartBeamPlant.fmu` as FMI 2.0: [`export_plant_version`] for
/// [`FmiVersion::Fmi2`].
pub fn export_plant(
    config: &fmu_plant::config::BeamConfig,
    platforms: &[Platform],
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    export_plant_version(config, FmiVersion::Fmi2, platforms, out_dir)
}

/// Writes `<out_dir>/SmartBeamPlant.fmu` as an FMI `version` FMU (Co-Simulation and
/// Model Exchange) with `resources/beam.toml` = `config` and the libraries of
/// `platforms`.
pub fn export_plant_version(
    config: &fmu_plant::config::BeamConfig,
    version: FmiVersion,
    platforms: &[Platform],
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    config.validate().map_err(ExportError::Beam)?;
    let body = config.to_toml_string();
    let read_at = match version {
        FmiVersion::Fmi2 => "fmi2Instantiate",
        FmiVersion::Fmi3 => "fmi3InstantiateCoSimulation/ModelExchange",
    };
    let toml = format!(
        "# Beam configuration of this SmartBeamPlant FMU (read at {read_at}).\n\
         # The mesh and patch layout fix the variable list; the values are the\n\
         # parameters' start values.\n{body}"
    );
    let id = fmu_plant::fmu::IDENTITY;
    export_fmu(
        &id,
        version,
        platforms,
        &[(id.resource_file.to_string(), toml.into_bytes())],
        fmu_plant::fmu::EQUATIONS_HTML,
        vec![("Beam configuration (resources/beam.toml)", body)],
        out_dir,
    )
}
