//! Packaging of the plant and controller as FMI 2.0 Co-Simulation `.fmu` archives.
//!
//! An FMU is a zip archive (FMI 2.0 §2.3):
//! ```text
//! modelDescription.xml
//! binaries/linux64/<modelIdentifier>.so
//! resources/…
//! ```
//! The shared library is the FMU crate's release cdylib built with its `fmu-export`
//! feature ([`build_fmu_library`]; `SMARTBEAM_PLANT_SO` / `SMARTBEAM_CONTROLLER_SO` may
//! point at a prebuilt one). modelDescription.xml is not written here: it is asked from
//! the library itself ([`model_description_from_library`], through the non-FMI symbol
//! `smartbeam_fmu_model_description`), with the same resources the FMU will carry, so
//! XML, GUID and binary are generated from one value-reference table. [`package_fmu`]
//! writes the archive to a temporary file in the output directory and renames it into
//! place, so a failure never leaves a half-written `.fmu`.

/// The controller FMU's packaging (engineer C).
pub mod controller;

use std::ffi::{c_char, c_int, CStr, CString};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// What can go wrong while building or packaging an FMU.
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
    /// `cargo build` failed or produced no cdylib.
    #[error("building the {crate_name} FMU library failed: {message}")]
    Build {
        /// The crate.
        crate_name: String,
        /// What happened.
        message: String,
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
    /// Writing the zip archive failed.
    #[error("writing `{path}`: {message}")]
    Zip {
        /// The archive.
        path: String,
        /// The zip error.
        message: String,
    },
}

/// Maps an I/O error to [`ExportError::Io`] naming the action and the path.
pub(crate) fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> ExportError {
    let path = path.display().to_string();
    move |source| ExportError::Io {
        action,
        path,
        source,
    }
}

/// The platform directory of FMI 2.0 binaries on this host.
pub const PLATFORM_DIR: &str = "linux64";

/// Writes `<out_dir>/<model_identifier>.fmu` from a shared library, the XML text and
/// resource files `(relative path under resources/, bytes)`; atomic (temp file + rename).
/// Returns the path of the archive.
pub fn package_fmu(
    model_identifier: &str,
    so_path: &Path,
    xml: &str,
    resources: &[(String, Vec<u8>)],
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    std::fs::create_dir_all(out_dir).map_err(io("creating directory", out_dir))?;
    let so = std::fs::read(so_path).map_err(io("reading shared library", so_path))?;
    let target = out_dir.join(format!("{model_identifier}.fmu"));
    let tmp = out_dir.join(format!(
        ".{model_identifier}.fmu.tmp-{}-{}",
        std::process::id(),
        unique_suffix()
    ));
    let result = write_zip(&tmp, model_identifier, &so, xml, resources)
        .and_then(|()| std::fs::rename(&tmp, &target).map_err(io("renaming into", &target)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map(|()| target)
}

fn unique_suffix() -> u128 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0)
}

fn write_zip(
    path: &Path,
    model_identifier: &str,
    so: &[u8],
    xml: &str,
    resources: &[(String, Vec<u8>)],
) -> Result<(), ExportError> {
    let zerr = |e: zip::result::ZipError| ExportError::Zip {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let file = std::fs::File::create(path).map_err(io("creating", path))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let so_opts = opts.unix_permissions(0o755);
    zip.start_file("modelDescription.xml", opts).map_err(zerr)?;
    zip.write_all(xml.as_bytes()).map_err(io("writing", path))?;
    zip.add_directory("binaries/", opts).map_err(zerr)?;
    zip.add_directory(format!("binaries/{PLATFORM_DIR}/"), opts)
        .map_err(zerr)?;
    zip.start_file(
        format!("binaries/{PLATFORM_DIR}/{model_identifier}.so"),
        so_opts,
    )
    .map_err(zerr)?;
    zip.write_all(so).map_err(io("writing", path))?;
    zip.add_directory("resources/", opts).map_err(zerr)?;
    for (name, bytes) in resources {
        if name.starts_with('/') || name.split('/').any(|c| c == "..") {
            return Err(ExportError::Zip {
                path: path.display().to_string(),
                message: format!(
                    "resource name `{name}` must be a relative path inside resources/"
                ),
            });
        }
        zip.start_file(format!("resources/{name}"), opts)
            .map_err(zerr)?;
        zip.write_all(bytes).map_err(io("writing", path))?;
    }
    let f = zip.finish().map_err(zerr)?;
    f.sync_all().map_err(io("syncing", path))?;
    Ok(())
}

/// The workspace root: `$SMARTBEAM_ROOT` (set by scripts/env.sh) or the directory this
/// crate was compiled in.
pub fn workspace_root() -> PathBuf {
    if let Some(r) = std::env::var_os("SMARTBEAM_ROOT") {
        return PathBuf::from(r);
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Builds `cargo build --release -p <crate_name> --features fmu-export`, finds the
/// cdylib in cargo's JSON messages and copies it at once to `dest` (a later feature-less
/// build of `tools` would overwrite target/release/lib<…>.so). If the environment
/// variable `env_override` names a file, that prebuilt library is copied instead.
pub fn build_fmu_library(
    crate_name: &str,
    env_override: &str,
    dest: &Path,
) -> Result<PathBuf, ExportError> {
    if let Some(p) = std::env::var_os(env_override) {
        let p = PathBuf::from(p);
        std::fs::copy(&p, dest).map_err(io("copying prebuilt library", &p))?;
        return Ok(dest.to_path_buf());
    }
    let berr = |message: String| ExportError::Build {
        crate_name: crate_name.into(),
        message,
    };
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = Command::new(&cargo)
        .current_dir(workspace_root())
        .args([
            "build",
            "--release",
            "-p",
            crate_name,
            "--features",
            "fmu-export",
        ])
        .args(["--message-format=json-render-diagnostics"])
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| berr(format!("cannot run {}: {e}", cargo.to_string_lossy())))?;
    if !out.status.success() {
        return Err(berr(format!("cargo exited with {}", out.status)));
    }
    let lib_name = crate_name.replace('-', "_");
    let mut found = None;
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
            continue;
        };
        if v["reason"] != "compiler-artifact" || v["target"]["name"] != lib_name.as_str() {
            continue;
        }
        if let Some(files) = v["filenames"].as_array() {
            for f in files.iter().filter_map(|f| f.as_str()) {
                if f.ends_with(".so") {
                    found = Some(PathBuf::from(f));
                }
            }
        }
    }
    let so = found.ok_or_else(|| berr("cargo reported no .so artifact".into()))?;
    std::fs::copy(&so, dest).map_err(io("copying", &so))?;
    Ok(dest.to_path_buf())
}

type DescribeFn = unsafe extern "C" fn(*const c_char, *mut *mut c_char) -> c_int;
type FreeFn = unsafe extern "C" fn(*mut c_char);

/// Loads the FMU library and asks it for its modelDescription.xml given the resources in
/// `resources_dir` (the same files that will be packed).
pub fn model_description_from_library(
    so: &Path,
    resources_dir: &Path,
) -> Result<String, ExportError> {
    let lerr = |message: String| ExportError::Library {
        path: so.display().to_string(),
        message,
    };
    // SAFETY: loading our own FMU library; its initializers are Rust std only.
    let lib = unsafe { libloading::Library::new(so) }.map_err(|e| lerr(e.to_string()))?;
    // SAFETY: the symbol types are those `fmi2::export_fmu2!` defines.
    let (describe, free) = unsafe {
        let d: libloading::Symbol<DescribeFn> =
            lib.get(b"smartbeam_fmu_model_description\0").map_err(|e| {
                lerr(format!(
                    "not a smartbeam FMU library (built without `fmu-export`?): {e}"
                ))
            })?;
        let f: libloading::Symbol<FreeFn> = lib
            .get(b"smartbeam_fmu_free_string\0")
            .map_err(|e| lerr(e.to_string()))?;
        lib.get::<unsafe extern "C" fn()>(b"fmi2DoStep\0")
            .map_err(|e| lerr(format!("no FMI symbols: {e}")))?;
        (*d, *f)
    };
    let uri = CString::new(fmi2_uri(resources_dir)).map_err(|e| lerr(e.to_string()))?;
    let mut out: *mut c_char = std::ptr::null_mut();
    // SAFETY: valid C string in, out-pointer to our local.
    let code = unsafe { describe(uri.as_ptr(), &mut out) };
    if out.is_null() {
        return Err(lerr("smartbeam_fmu_model_description returned NULL".into()));
    }
    // SAFETY: a NUL-terminated string owned by the library until freed below.
    let text = unsafe { CStr::from_ptr(out) }
        .to_string_lossy()
        .into_owned();
    unsafe { free(out) };
    drop(lib);
    if code != 0 {
        return Err(ExportError::Model(text));
    }
    Ok(text)
}

/// `file:///…/` URI of a directory (percent-encoded).
fn fmi2_uri(dir: &Path) -> String {
    let mut s = String::from("file://");
    for b in dir.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s.push('/');
    s
}

/// A scratch directory removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Result<Self, ExportError> {
        let p = std::env::temp_dir().join(format!(
            "smartbeam-export-{tag}-{}-{}",
            std::process::id(),
            unique_suffix()
        ));
        std::fs::create_dir_all(&p).map_err(io("creating directory", &p))?;
        Ok(Scratch(p))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Builds (or takes from `$SMARTBEAM_PLANT_SO`) the plant library and writes
/// `<out_dir>/SmartBeamPlant.fmu` with `resources/beam.toml` = `config`.
pub fn export_plant(
    config: &fmu_plant::config::BeamConfig,
    out_dir: &Path,
) -> Result<PathBuf, ExportError> {
    config
        .validate()
        .map_err(|e| ExportError::Model(e.to_string()))?;
    let scratch = Scratch::new("plant")?;
    let res_dir = scratch.0.join("resources");
    std::fs::create_dir_all(&res_dir).map_err(io("creating directory", &res_dir))?;
    let toml = format!(
        "# Beam configuration of this SmartBeamPlant FMU (read at fmi2Instantiate).\n\
         # The mesh and patch layout fix the variable list; the values are the\n\
         # parameters' start values.\n{}",
        config.to_toml_string()
    );
    std::fs::write(res_dir.join("beam.toml"), &toml).map_err(io("writing", &res_dir))?;
    let so = build_fmu_library(
        "fmu-plant",
        "SMARTBEAM_PLANT_SO",
        &scratch.0.join("SmartBeamPlant.so"),
    )?;
    let xml = model_description_from_library(&so, &res_dir)?;
    package_fmu(
        "SmartBeamPlant",
        &so,
        &xml,
        &[("beam.toml".to_string(), toml.into_bytes())],
        out_dir,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    #[test]
    fn package_layout_and_atomicity() {
        let dir = tempfile::tempdir().unwrap();
        let so = dir.path().join("x.so");
        std::fs::write(&so, b"\x7fELF fake").unwrap();
        let out = dir.path().join("out");
        let p = package_fmu(
            "M",
            &so,
            "<xml/>",
            &[("a/b.txt".into(), b"hi".to_vec())],
            &out,
        )
        .unwrap();
        assert_eq!(p, out.join("M.fmu"));
        let mut z = zip::ZipArchive::new(std::fs::File::open(&p).unwrap()).unwrap();
        let mut s = String::new();
        z.by_name("modelDescription.xml")
            .unwrap()
            .read_to_string(&mut s)
            .unwrap();
        assert_eq!(s, "<xml/>");
        let mut b = Vec::new();
        z.by_name("binaries/linux64/M.so")
            .unwrap()
            .read_to_end(&mut b)
            .unwrap();
        assert_eq!(b, b"\x7fELF fake");
        assert!(z.by_name("resources/a/b.txt").is_ok());
        // failure (bad resource name) leaves neither the target nor a temp file behind
        let e = package_fmu("N", &so, "<xml/>", &[("../evil".into(), vec![])], &out);
        assert!(e.is_err());
        let names: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("M.fmu")]);
        // missing library: clear error naming it
        let e = package_fmu("M", &dir.path().join("nope.so"), "", &[], &out).unwrap_err();
        assert!(e.to_string().contains("nope.so"));
    }

    #[test]
    fn uri_is_percent_encoded() {
        assert_eq!(fmi2_uri(Path::new("/tmp/a b%")), "file:///tmp/a%20b%25/");
    }
}
