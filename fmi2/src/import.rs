//! A minimal FMI 2.0 Co-Simulation importer: unzip a `.fmu`, read its
//! `modelDescription.xml` with the `modeldescription` crate's reader (GUID,
//! model identifier, variables with value reference, causality and type), load
//! `binaries/linux64/<modelIdentifier>.so` through fmi-sys's dynamic binding
//! (`fmi2::sys::Fmi2Binding`: every function typed by the standard's header, none
//! re-declared here) and call it with the callbacks of [`crate::host`].
//!
//! The logger of those callbacks is C-variadic, as FMI 2.0 declares it (`message` is a
//! printf format followed by its arguments): it formats the message before this module
//! sees it ([`LogSink`]), so an FMU that passes arguments is shown correctly and one
//! that escapes `%` as `%%` (ours do) gets its `%` back.
//!
//! Each loaded FMU owns the directory it was unpacked into (an [`UnpackDir`], removed
//! on drop by its owner) and its library handle (opened `RTLD_LOCAL`, so the plant's
//! and the controller's identically named `fmi2*` symbols never clash).
//!
//! [`model_description_from_library`] is the other import: it loads a built FMU
//! library (not an archive) of either FMI version and asks its packaging hook
//! (`smartbeam_fmu_model_description` of an FMI 2.0 library,
//! `smartbeam_fmu_model_description_fmi3` of an FMI 3.0 one) for the
//! modelDescription.xml of a resources directory, the XML an exporter packs beside that
//! library.
//!
//! **Both versions.** What does not depend on the standard's version is here once and
//! the FMI 3.0 importer (`fmi3::import`) uses it: [`Unpacked`] (the archive unzipped, its
//! modelDescription.xml and `fmiVersion`, the path of the platform's binary),
//! [`load_library`], [`LogSink`] (which names statuses by version), [`ImportError`], and
//! the two traits a master drives an FMU of either version through, [`Imported`] and
//! [`Instance`], both seen as FMI 2.0 scalars (an FMI 3.0 array `w` of n elements is
//! `w[1]..w[n]`, see `modeldescription::fmi3::ScalarView`).

use std::ffi::{c_char, c_int, CStr, CString};
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::host::{HostCallbacks, LogRecord, MessageSink};
use crate::identity::FmiVersion;
use crate::sys;
pub use modeldescription::{BaseType, Causality};
use modeldescription::{ModelDescription, ReadError};

/// The directory an archive is unpacked into: it must exist, be empty and outlive the
/// [`Fmu`] (which keeps it and drops it after closing the library); removing it on drop
/// is its owner's business.
pub trait UnpackDir: Send + Sync {
    /// The directory.
    fn path(&self) -> &Path;
}

/// `fmi2Status` as the binding returns it: 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal,
/// 5 Pending.
pub type Status = sys::fmi2Status;

/// Error importing or driving an FMU.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// File-system trouble (open, extract, read).
    #[error("{path}: {what}: {err}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The error.
        #[source]
        err: std::io::Error,
    },
    /// The archive is not a readable zip file.
    #[error("{path}: not a valid .fmu (zip) archive: {err}")]
    Zip {
        /// The archive.
        path: PathBuf,
        /// The zip error.
        #[source]
        err: zip::result::ZipError,
    },
    /// `modelDescription.xml` could not be parsed.
    #[error("{path}: modelDescription.xml: {source}")]
    ModelDescription {
        /// The archive.
        path: PathBuf,
        /// The reader's error (names element and attribute).
        #[source]
        source: ReadError,
    },
    /// The FMU has no Co-Simulation interface.
    #[error("{path}: the FMU does not support Co-Simulation")]
    NotCoSimulation {
        /// The archive.
        path: PathBuf,
    },
    /// The shared library could not be loaded or lacks a function.
    #[error("{path}: {message}")]
    Library {
        /// The library file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The modelDescription.xml declares an FMI version other than 2.0 and 3.0.
    #[error("{path}: modelDescription.xml declares fmiVersion=\"{found}\": only 2.0 and 3.0 are imported")]
    Version {
        /// The archive.
        path: PathBuf,
        /// The `fmiVersion` found.
        found: String,
    },
    /// An FMI 3.0 description has variables without FMI 2.0 scalar names.
    #[error("{path}: {source}")]
    Scalars {
        /// The archive.
        path: PathBuf,
        /// Which variable and why.
        #[source]
        source: modeldescription::fmi3::Md3Error,
    },
    /// A variable the master needs does not exist.
    #[error("{fmu}: no variable named `{name}`")]
    NoVariable {
        /// The FMU (model identifier).
        fmu: String,
        /// The name looked for.
        name: String,
    },
    /// An fmi2 call returned Discard, Error or Fatal (or instantiate returned NULL).
    #[error("{fmu}: {function} returned {status}{log}")]
    Call {
        /// The FMU (instance name).
        fmu: String,
        /// The fmi2 function.
        function: &'static str,
        /// The status name.
        status: &'static str,
        /// The FMU's last log messages, if any (`: ...`).
        log: String,
    },
}

/// The name of status `s` of FMI `version` (`fmi2OK`, `fmi3Error`, …): both versions
/// number OK, Warning, Discard, Error and Fatal 0 to 4 (FMI 2.0 adds Pending, 5).
pub fn status_name(version: FmiVersion, s: Status) -> &'static str {
    match (version, s) {
        (FmiVersion::Fmi2, sys::fmi2Status_fmi2OK) => "fmi2OK",
        (FmiVersion::Fmi2, sys::fmi2Status_fmi2Warning) => "fmi2Warning",
        (FmiVersion::Fmi2, sys::fmi2Status_fmi2Discard) => "fmi2Discard",
        (FmiVersion::Fmi2, sys::fmi2Status_fmi2Error) => "fmi2Error",
        (FmiVersion::Fmi2, sys::fmi2Status_fmi2Fatal) => "fmi2Fatal",
        (FmiVersion::Fmi2, sys::fmi2Status_fmi2Pending) => "fmi2Pending",
        (FmiVersion::Fmi3, sys::fmi2Status_fmi2OK) => "fmi3OK",
        (FmiVersion::Fmi3, sys::fmi2Status_fmi2Warning) => "fmi3Warning",
        (FmiVersion::Fmi3, sys::fmi2Status_fmi2Discard) => "fmi3Discard",
        (FmiVersion::Fmi3, sys::fmi2Status_fmi2Error) => "fmi3Error",
        (FmiVersion::Fmi3, sys::fmi2Status_fmi2Fatal) => "fmi3Fatal",
        _ => "an unknown status",
    }
}

/// Messages the FMU logged, collected for error reports (the last few are kept)
/// and echoed to stderr when `echo` is set or the status is Warning or Discard. An
/// Error or Fatal message is not echoed: the call fails, and its [`ImportError::Call`]
/// carries the log, so the message reaches the user once.
#[derive(Debug)]
pub struct LogSink {
    echo: bool,
    version: FmiVersion,
    messages: Mutex<Vec<String>>,
}

impl Default for LogSink {
    fn default() -> Self {
        LogSink::new(false)
    }
}

impl LogSink {
    /// `: <the last message>` to append to an error, or nothing when none arrived.
    pub fn last_message_note(&self) -> String {
        match self.messages().last() {
            Some(m) => format!(": {m}"),
            None => String::new(),
        }
    }

    const KEEP: usize = 20;

    /// A sink that echoes every message to stderr if `echo` (warnings are always
    /// echoed; errors reach the user in the failing call's error).
    pub fn new(echo: bool) -> LogSink {
        LogSink {
            echo,
            version: FmiVersion::Fmi2,
            messages: Mutex::new(Vec::new()),
        }
    }

    /// The same sink naming statuses as FMI `version` does (`fmi3Error`); the importer
    /// of each version sets it.
    pub fn for_version(mut self, version: FmiVersion) -> LogSink {
        self.version = version;
        self
    }

    /// Whether every message is echoed to stderr.
    pub fn echo(&self) -> bool {
        self.echo
    }

    fn push(&self, line: String) {
        if let Ok(mut m) = self.messages.lock() {
            if m.len() == Self::KEEP {
                m.remove(0);
            }
            m.push(line);
        }
    }

    /// The last messages logged (at most 20).
    pub fn messages(&self) -> Vec<String> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }
}

impl MessageSink for LogSink {
    fn message(&self, r: LogRecord) {
        let line = format!(
            "[{}] {} {}: {}",
            r.instance,
            status_name(self.version, r.status),
            r.category,
            r.message
        );
        let warning =
            r.status == sys::fmi2Status_fmi2Warning || r.status == sys::fmi2Status_fmi2Discard;
        if self.echo || warning {
            eprintln!("{line}");
        }
        self.push(line);
    }
}

/// The fmi2 functions the master calls, each with the error of looking it up in `lib`
/// (checked when the FMU is opened, so the binding's calls never meet a missing symbol).
fn required_functions(lib: &sys::Fmi2Binding) -> [(&'static str, Option<&libloading::Error>); 10] {
    [
        ("fmi2Instantiate", lib.fmi2Instantiate.as_ref().err()),
        ("fmi2FreeInstance", lib.fmi2FreeInstance.as_ref().err()),
        (
            "fmi2SetupExperiment",
            lib.fmi2SetupExperiment.as_ref().err(),
        ),
        (
            "fmi2EnterInitializationMode",
            lib.fmi2EnterInitializationMode.as_ref().err(),
        ),
        (
            "fmi2ExitInitializationMode",
            lib.fmi2ExitInitializationMode.as_ref().err(),
        ),
        ("fmi2Terminate", lib.fmi2Terminate.as_ref().err()),
        ("fmi2GetReal", lib.fmi2GetReal.as_ref().err()),
        ("fmi2SetReal", lib.fmi2SetReal.as_ref().err()),
        ("fmi2GetInteger", lib.fmi2GetInteger.as_ref().err()),
        ("fmi2DoStep", lib.fmi2DoStep.as_ref().err()),
    ]
}

/// Fails naming the first function of `found` (its name and the error of looking it up)
/// that the library `so` lacks: a library missing a function the importer calls is
/// refused when it is opened.
pub fn require_functions<'e>(
    so: &Path,
    found: impl IntoIterator<Item = (&'static str, Option<&'e libloading::Error>)>,
) -> Result<(), ImportError> {
    match found.into_iter().find_map(|(name, e)| Some((name, e?))) {
        None => Ok(()),
        Some((name, e)) => Err(ImportError::Library {
            path: so.to_path_buf(),
            message: format!("missing function {name}: {e}"),
        }),
    }
}

/// The result of a call that returned `status`: Ok for OK and Warning (the same numbers
/// in FMI 2.0 and 3.0), else the [`ImportError::Call`] of `function` on instance
/// `instance`, the status named as FMI `version` does, with the last message in `log`.
pub fn check_status(
    version: FmiVersion,
    instance: &str,
    function: &'static str,
    status: Status,
    log: &LogSink,
) -> Result<(), ImportError> {
    if status == sys::fmi2Status_fmi2OK || status == sys::fmi2Status_fmi2Warning {
        Ok(())
    } else {
        Err(ImportError::Call {
            fmu: instance.to_string(),
            function,
            status: status_name(version, status),
            log: log.last_message_note(),
        })
    }
}

/// Panics unless `vrs` and `values` (of `n_values` elements) have the same length: the
/// contract of the value exchanges of [`Instance`], `function` the method's name.
#[track_caller]
pub fn assert_same_length(function: &str, vrs: &[u32], n_values: usize) {
    assert_eq!(
        vrs.len(),
        n_values,
        "{function}: vrs and values differ in length"
    );
}

/// An archive unzipped into its [`UnpackDir`]: the start of either version's importer.
pub struct Unpacked {
    /// The archive.
    pub path: PathBuf,
    /// The bytes of its `modelDescription.xml`.
    pub xml: Vec<u8>,
    /// The directory it was unzipped into.
    pub dir: Box<dyn UnpackDir>,
}

impl std::fmt::Debug for Unpacked {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Unpacked")
            .field("path", &self.path)
            .field("dir", &self.dir.path())
            .finish_non_exhaustive()
    }
}

impl Unpacked {
    /// Unzips `path` into `dir` and reads its `modelDescription.xml`.
    pub fn new(path: impl AsRef<Path>, dir: Box<dyn UnpackDir>) -> Result<Unpacked, ImportError> {
        let path = path.as_ref().to_path_buf();
        let file = fs::File::open(&path).map_err(|err| ImportError::Io {
            path: path.clone(),
            what: "open",
            err,
        })?;
        let mut zip = zip::ZipArchive::new(file).map_err(|err| ImportError::Zip {
            path: path.clone(),
            err,
        })?;
        zip.extract(dir.path()).map_err(|err| ImportError::Zip {
            path: path.clone(),
            err,
        })?;
        let xml =
            fs::read(dir.path().join("modelDescription.xml")).map_err(|err| ImportError::Io {
                path: path.clone(),
                what: "read modelDescription.xml",
                err,
            })?;
        Ok(Unpacked { path, xml, dir })
    }

    /// The FMI version whose schema the modelDescription.xml declares (`fmiVersion`
    /// `2.0` or `3.0`); another version is refused, naming it.
    pub fn fmi_version(&self) -> Result<FmiVersion, ImportError> {
        let v = modeldescription::fmi_version(&self.xml).map_err(|source| {
            ImportError::ModelDescription {
                path: self.path.clone(),
                source,
            }
        })?;
        FmiVersion::ALL
            .into_iter()
            .find(|f| f.as_str() == v)
            .ok_or_else(|| ImportError::Version {
                path: self.path.clone(),
                found: v,
            })
    }

    /// `binaries/<platform>/<model_identifier>.so` of this build's platform in FMI
    /// `version`'s directory names.
    pub fn library(&self, version: FmiVersion, model_identifier: &str) -> PathBuf {
        let platform = crate::identity::Platform::HOST;
        self.dir
            .path()
            .join("binaries")
            .join(version.platform_dir(platform))
            .join(format!(
                "{model_identifier}.{}",
                platform.library_extension()
            ))
    }

    /// The unpacked `resources/` directory.
    pub fn resources(&self) -> PathBuf {
        self.dir.path().join("resources")
    }
}

/// Loads the FMU library `so` with `bind` (the version's fmi-sys binding, which types
/// every symbol by the standard's header).
///
/// # Safety
/// Loading a library runs its initializers: `so` must be an FMU binary, trusted code
/// by the nature of FMI.
pub unsafe fn load_library<B>(
    so: &Path,
    bind: unsafe fn(&Path) -> Result<B, libloading::Error>,
) -> Result<B, ImportError> {
    // SAFETY: the caller's contract.
    unsafe { bind(so) }.map_err(|e| ImportError::Library {
        path: so.to_path_buf(),
        message: format!("cannot load: {e}"),
    })
}

/// fmi-sys's FMI 2.0 binding of the library `so`.
///
/// # Safety
/// As for [`load_library`].
unsafe fn bind2(so: &Path) -> Result<sys::Fmi2Binding, libloading::Error> {
    // SAFETY: the caller's contract.
    unsafe { sys::Fmi2Binding::new(so) }
}

/// An imported FMU of either FMI version, seen as FMI 2.0 scalars: what the native
/// master drives.
pub trait Imported: Send + Sync + std::fmt::Debug {
    /// The archive it came from.
    fn path(&self) -> &Path;
    /// Its FMI version.
    fn version(&self) -> FmiVersion;
    /// Its model description as FMI 2.0 scalars (an FMI 3.0 FMU's scalar view).
    fn md(&self) -> &ModelDescription;
    /// Instantiates a Co-Simulation instance named `instance_name`.
    fn instantiate(
        &self,
        instance_name: &str,
        log: LogSink,
    ) -> Result<Box<dyn Instance + '_>, ImportError>;

    /// `CoSimulation/@modelIdentifier`.
    fn model_identifier(&self) -> &str {
        self.md()
            .co_simulation
            .as_ref()
            .map_or("", |cs| cs.model_identifier.as_str())
    }

    /// The value reference of variable `name`.
    fn value_reference(&self, name: &str) -> Result<u32, ImportError> {
        self.md()
            .value_reference(name)
            .ok_or_else(|| ImportError::NoVariable {
                fmu: self.model_identifier().to_string(),
                name: name.to_string(),
            })
    }

    /// Names and value references of the output variables of base type `ty`, in
    /// model-description order.
    fn outputs(&self, ty: BaseType) -> Vec<(String, u32)> {
        self.md()
            .model_variables
            .iter()
            .filter(|v| {
                v.effective_causality() == Causality::Output && v.var_type.base_type() == ty
            })
            .map(|v| (v.name.clone(), v.value_reference))
            .collect()
    }
}

/// A live Co-Simulation instance of an [`Imported`] FMU, freed on drop. Value
/// references are the scalar ones of [`Imported::md`]; Warning counts as success,
/// Discard, Error and Fatal are an [`ImportError::Call`] with the last log message.
pub trait Instance {
    /// The FMU it is an instance of.
    fn fmu(&self) -> &dyn Imported;
    /// The instance's collected log messages.
    fn log(&self) -> Vec<String>;
    /// Sets the start time (FMI 2.0 fmi2SetupExperiment; FMI 3.0 passes it to
    /// fmi3EnterInitializationMode). No tolerance, no stop time.
    fn setup_experiment(&mut self, start_time: f64) -> Result<(), ImportError>;
    /// Enters initialization mode.
    fn enter_initialization_mode(&mut self) -> Result<(), ImportError>;
    /// Exits initialization mode.
    fn exit_initialization_mode(&mut self) -> Result<(), ImportError>;
    /// Terminates.
    fn terminate(&mut self) -> Result<(), ImportError>;
    /// `values[i]` ← Real variable `vrs[i]` (equal lengths).
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ImportError>;
    /// Real variable `vrs[i]` ← `values[i]` (equal lengths).
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError>;
    /// `values[i]` ← Integer variable `vrs[i]` (equal lengths).
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), ImportError>;
    /// One communication step from `t` over `h`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ImportError>;
}

/// An extracted FMI 2.0 `.fmu`: its model description and loaded shared library.
pub struct Fmu {
    /// The archive it came from.
    pub path: PathBuf,
    /// The model description, as read by the `modeldescription` crate.
    pub md: ModelDescription,
    /// `CoSimulation/@modelIdentifier`.
    pub model_identifier: String,
    resource_uri: CString,
    // Field order = drop order: the library is closed before the directory goes.
    lib: sys::Fmi2Binding,
    _dir: Box<dyn UnpackDir>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .field("model_identifier", &self.model_identifier)
            .finish_non_exhaustive()
    }
}

impl Fmu {
    /// Unzips `path` into `dir`, reads its model description and loads its linux64
    /// binary.
    pub fn open_in(path: impl AsRef<Path>, dir: Box<dyn UnpackDir>) -> Result<Fmu, ImportError> {
        Fmu::from_unpacked(Unpacked::new(path, dir)?)
    }

    /// Reads the FMI 2.0 model description of an unpacked archive and loads its
    /// linux64 binary.
    pub fn from_unpacked(u: Unpacked) -> Result<Fmu, ImportError> {
        let Unpacked { path, xml, dir } = u;
        let md = ModelDescription::from_xml_bytes(&xml).map_err(|source| {
            ImportError::ModelDescription {
                path: path.clone(),
                source,
            }
        })?;
        let model_identifier = md
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.clone())
            .ok_or_else(|| ImportError::NotCoSimulation { path: path.clone() })?;
        let u = Unpacked { path, xml, dir };
        let so = u.library(FmiVersion::Fmi2, &model_identifier);
        // SAFETY: an FMU binary is trusted code by the nature of FMI.
        let lib = unsafe { load_library(&so, bind2) }?;
        require_functions(&so, required_functions(&lib))?;
        let resource_uri =
            CString::new(crate::uri::uri_from_dir(&u.resources())).map_err(|_| {
                ImportError::Library {
                    path: so.clone(),
                    message: "temporary path contains NUL".into(),
                }
            })?;
        Ok(Fmu {
            path: u.path,
            md,
            model_identifier,
            resource_uri,
            lib,
            _dir: u.dir,
        })
    }

    /// The value reference of variable `name`.
    pub fn value_reference(&self, name: &str) -> Result<u32, ImportError> {
        Imported::value_reference(self, name)
    }

    /// Names and value references of the output variables of base type `ty`, in
    /// model-description order.
    pub fn outputs(&self, ty: BaseType) -> Vec<(String, u32)> {
        Imported::outputs(self, ty)
    }

    /// Instantiates a Co-Simulation slave named `instance_name`.
    pub fn instantiate(&self, instance_name: &str, log: LogSink) -> Result<Slave<'_>, ImportError> {
        let echo = log.echo;
        let callbacks = HostCallbacks::new(log);
        let call_err = |function, status: &'static str, log: &LogSink| ImportError::Call {
            fmu: instance_name.to_string(),
            function,
            status,
            log: log.last_message_note(),
        };
        let name = CString::new(instance_name).map_err(|_| {
            call_err(
                "fmi2Instantiate",
                "(instance name contains NUL)",
                callbacks.sink(),
            )
        })?;
        let guid = CString::new(self.md.guid.as_str())
            .map_err(|_| call_err("fmi2Instantiate", "(GUID contains NUL)", callbacks.sink()))?;
        // SAFETY: all pointers are valid NUL-terminated strings / a live callback
        // struct; the callbacks stay alive (in the Slave) as long as the instance.
        let comp = unsafe {
            self.lib.fmi2Instantiate(
                name.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                self.resource_uri.as_ptr(),
                callbacks.functions(),
                sys::fmi2False as sys::fmi2Boolean,
                (if echo { sys::fmi2True } else { sys::fmi2False }) as sys::fmi2Boolean,
            )
        };
        if comp.is_null() {
            return Err(call_err("fmi2Instantiate", "NULL", callbacks.sink()));
        }
        Ok(Slave {
            fmu: self,
            name: instance_name.to_string(),
            comp,
            callbacks,
        })
    }
}

/// A live FMU instance; freed (fmi2FreeInstance) on drop.
pub struct Slave<'a> {
    /// The FMU it is an instance of.
    pub fmu: &'a Fmu,
    name: String,
    comp: sys::fmi2Component,
    callbacks: HostCallbacks<LogSink>,
}

impl Slave<'_> {
    #[inline]
    fn check(&self, function: &'static str, status: Status) -> Result<(), ImportError> {
        let log = self.callbacks.sink();
        check_status(FmiVersion::Fmi2, &self.name, function, status, log)
    }

    #[inline]
    fn lib(&self) -> &sys::Fmi2Binding {
        &self.fmu.lib
    }

    /// The instance's collected log messages.
    pub fn log(&self) -> Vec<String> {
        self.callbacks.sink().messages()
    }

    /// fmi2SetupExperiment (no tolerance, no stop time).
    pub fn setup_experiment(&mut self, start_time: f64) -> Result<(), ImportError> {
        // SAFETY: comp is a live instance of this library.
        let no = sys::fmi2False as sys::fmi2Boolean;
        let s = unsafe {
            self.lib()
                .fmi2SetupExperiment(self.comp, no, 0.0, start_time, no, 0.0)
        };
        self.check("fmi2SetupExperiment", s)
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) -> Result<(), ImportError> {
        // SAFETY: as above.
        let s = unsafe { self.lib().fmi2EnterInitializationMode(self.comp) };
        self.check("fmi2EnterInitializationMode", s)
    }

    /// fmi2ExitInitializationMode.
    pub fn exit_initialization_mode(&mut self) -> Result<(), ImportError> {
        // SAFETY: as above.
        let s = unsafe { self.lib().fmi2ExitInitializationMode(self.comp) };
        self.check("fmi2ExitInitializationMode", s)
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Result<(), ImportError> {
        // SAFETY: as above.
        let s = unsafe { self.lib().fmi2Terminate(self.comp) };
        self.check("fmi2Terminate", s)
    }

    /// fmi2GetReal: `values[i]` ← variable `vrs[i]`.
    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ImportError> {
        assert_same_length("get_real", vrs, values.len());
        // SAFETY: both buffers hold vrs.len() elements.
        let s = unsafe {
            self.lib()
                .fmi2GetReal(self.comp, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        self.check("fmi2GetReal", s)
    }

    /// fmi2SetReal: variable `vrs[i]` ← `values[i]`.
    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        assert_same_length("set_real", vrs, values.len());
        // SAFETY: both buffers hold vrs.len() elements.
        let s = unsafe {
            self.lib()
                .fmi2SetReal(self.comp, vrs.as_ptr(), vrs.len(), values.as_ptr())
        };
        self.check("fmi2SetReal", s)
    }

    /// fmi2GetInteger.
    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), ImportError> {
        assert_same_length("get_integer", vrs, values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: both buffers hold vrs.len() elements.
        let s = unsafe {
            self.lib()
                .fmi2GetInteger(self.comp, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        self.check("fmi2GetInteger", s)
    }

    /// fmi2DoStep from `t` over `h` (noSetFMUStatePriorToCurrentPoint = true).
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), ImportError> {
        // SAFETY: as above.
        let s = unsafe {
            self.lib()
                .fmi2DoStep(self.comp, t, h, sys::fmi2True as sys::fmi2Boolean)
        };
        self.check("fmi2DoStep", s)
    }
}

impl Imported for Fmu {
    fn path(&self) -> &Path {
        &self.path
    }
    fn version(&self) -> FmiVersion {
        FmiVersion::Fmi2
    }
    fn md(&self) -> &ModelDescription {
        &self.md
    }
    fn instantiate(
        &self,
        instance_name: &str,
        log: LogSink,
    ) -> Result<Box<dyn Instance + '_>, ImportError> {
        Ok(Box::new(Fmu::instantiate(self, instance_name, log)?))
    }
}

impl Instance for Slave<'_> {
    fn fmu(&self) -> &dyn Imported {
        self.fmu
    }
    fn log(&self) -> Vec<String> {
        Slave::log(self)
    }
    fn setup_experiment(&mut self, start_time: f64) -> Result<(), ImportError> {
        Slave::setup_experiment(self, start_time)
    }
    fn enter_initialization_mode(&mut self) -> Result<(), ImportError> {
        Slave::enter_initialization_mode(self)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), ImportError> {
        Slave::exit_initialization_mode(self)
    }
    fn terminate(&mut self) -> Result<(), ImportError> {
        Slave::terminate(self)
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ImportError> {
        Slave::get_real(self, vrs, values)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        Slave::set_real(self, vrs, values)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), ImportError> {
        Slave::get_integer(self, vrs, values)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ImportError> {
        Slave::do_step(self, t, h)
    }
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        // SAFETY: comp is live and freed exactly once; the library outlives it
        // (the Slave borrows the Fmu).
        unsafe { self.lib().fmi2FreeInstance(self.comp) }
    }
}

/// Error of [`model_description_from_library`].
#[derive(Debug, thiserror::Error)]
pub enum DescribeError {
    /// The library could not be loaded, lacks the hook, or the call failed.
    #[error("{path}: {message}")]
    Library {
        /// The library file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The library's model rejected the resources (its message).
    #[error("{0}")]
    Model(String),
}

type DescribeFn = unsafe extern "C" fn(*const c_char, *mut *mut c_char) -> c_int;
type FreeFn = unsafe extern "C" fn(*mut c_char);

/// The packaging hook of a `version` library (`export_fmu2!`, `fmi3::export_fmu3!`) and
/// an FMI function every such library exports, NUL-terminated.
fn hook_symbols(version: FmiVersion) -> (&'static str, &'static str) {
    match version {
        FmiVersion::Fmi2 => ("smartbeam_fmu_model_description\0", "fmi2DoStep\0"),
        FmiVersion::Fmi3 => ("smartbeam_fmu_model_description_fmi3\0", "fmi3DoStep\0"),
    }
}

/// Loads the FMI `version` library `so` and asks its packaging hook for its
/// modelDescription.xml given the resources in `resources_dir` (the same files that will
/// be packed). A library of the other version, or one without the hook, is an error
/// naming the missing symbol.
pub fn model_description_from_library(
    so: &Path,
    version: FmiVersion,
    resources_dir: &Path,
) -> Result<String, DescribeError> {
    let lerr = |message: String| DescribeError::Library {
        path: so.to_path_buf(),
        message,
    };
    let (hook, probe) = hook_symbols(version);
    let shown = |s: &str| s.trim_end_matches('\0').to_string();
    // SAFETY: loading our own FMU library; its initializers are Rust std only.
    let lib = unsafe { libloading::Library::new(so) }.map_err(|e| lerr(e.to_string()))?;
    // SAFETY: the symbol types are those `export_fmu2!` and `export_fmu3!` define.
    let (describe, free) = unsafe {
        let d: libloading::Symbol<'_, DescribeFn> = lib.get(hook.as_bytes()).map_err(|e| {
            lerr(format!(
                "not a smartbeam {version} FMU library (no `{}`): {e}",
                shown(hook)
            ))
        })?;
        let f: libloading::Symbol<'_, FreeFn> = lib
            .get(b"smartbeam_fmu_free_string\0")
            .map_err(|e| lerr(e.to_string()))?;
        lib.get::<unsafe extern "C" fn()>(probe.as_bytes())
            .map_err(|e| lerr(format!("no {version} symbols (no `{}`): {e}", shown(probe))))?;
        (*d, *f)
    };
    let uri =
        CString::new(crate::uri::uri_from_dir(resources_dir)).map_err(|e| lerr(e.to_string()))?;
    let mut out: *mut c_char = std::ptr::null_mut();
    // SAFETY: valid C string in, out-pointer to our local.
    let code = unsafe { describe(uri.as_ptr(), &mut out) };
    if out.is_null() {
        return Err(lerr(format!("{} returned NULL", shown(hook))));
    }
    // SAFETY: a NUL-terminated string owned by the library until freed below.
    let text = unsafe { CStr::from_ptr(out) }
        .to_string_lossy()
        .into_owned();
    // SAFETY: `out` came from the library's allocator; it frees it.
    unsafe { free(out) };
    drop(lib);
    if code != 0 {
        return Err(DescribeError::Model(text));
    }
    Ok(text)
}
