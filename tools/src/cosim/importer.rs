//! A minimal FMI 2.0 Co-Simulation importer: unzip a `.fmu`, read its
//! `modelDescription.xml` with the `modeldescription` crate's reader (GUID,
//! model identifier, variables with value reference, causality and type), load
//! `binaries/linux64/<modelIdentifier>.so` with `libloading`, resolve the fmi2
//! functions the master needs and call them with a proper callback struct.
//!
//! The C types are declared here from the FMI 2.0 header (`fmi2TypesPlatform.h`,
//! `fmi2FunctionTypes.h`): `fmi2Component` = `void*`, `fmi2Status`/`fmi2Integer`/
//! `fmi2Boolean` = `int`, `fmi2ValueReference` = `unsigned int`, `fmi2Real` = `double`.
//!
//! The logger is variadic in C (`message` is a printf format followed by its
//! arguments). FMUs that follow the FMI advice (ours do) pass a finished message
//! with `%` escaped as `%%`; we declare the callback with its five fixed
//! parameters only — on the x86-64 System V ABI a non-variadic callee reads the
//! fixed arguments exactly as a variadic one would — and print the message with
//! `%%` turned back into `%`.
//!
//! Each loaded FMU owns its temporary directory (removed on drop) and its
//! library handle (opened `RTLD_LOCAL`, so the plant's and the controller's
//! identically named `fmi2*` symbols never clash).

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub use modeldescription::{BaseType, Causality};
use modeldescription::{ModelDescription, ReadError};

use crate::output::ScratchDir;

/// `fmi2Component`.
pub type Component = *mut c_void;
/// `fmi2Status`: 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal, 5 Pending.
pub type Status = c_int;
/// `fmi2ValueReference`.
pub type ValueReference = c_uint;

const FMI2_OK: Status = 0;
const FMI2_WARNING: Status = 1;
const FMI2_COSIMULATION: c_int = 1;
const FMI2_TRUE: c_int = 1;
const FMI2_FALSE: c_int = 0;

type LoggerFn =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char);
type AllocFn = unsafe extern "C" fn(usize, usize) -> *mut c_void;
type FreeFn = unsafe extern "C" fn(*mut c_void);
type StepFinishedFn = unsafe extern "C" fn(*mut c_void, Status);

/// `fmi2CallbackFunctions`, field for field.
#[repr(C)]
struct CallbackFunctions {
    logger: Option<LoggerFn>,
    allocate_memory: Option<AllocFn>,
    free_memory: Option<FreeFn>,
    step_finished: Option<StepFinishedFn>,
    component_environment: *mut c_void,
}

type InstantiateFn = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const CallbackFunctions,
    c_int,
    c_int,
) -> Component;
type FreeInstanceFn = unsafe extern "C" fn(Component);
type SetupExperimentFn = unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> Status;
type ComponentFn = unsafe extern "C" fn(Component) -> Status;
type GetRealFn = unsafe extern "C" fn(Component, *const ValueReference, usize, *mut f64) -> Status;
type SetRealFn =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const f64) -> Status;
type GetIntegerFn =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *mut c_int) -> Status;
type DoStepFn = unsafe extern "C" fn(Component, f64, f64, c_int) -> Status;

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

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

fn status_name(s: Status) -> &'static str {
    match s {
        0 => "fmi2OK",
        1 => "fmi2Warning",
        2 => "fmi2Discard",
        3 => "fmi2Error",
        4 => "fmi2Fatal",
        5 => "fmi2Pending",
        _ => "an unknown status",
    }
}

/// Messages the FMU logged, collected for error reports (the last few are kept)
/// and echoed to stderr when `echo` is set or the status is Warning or worse.
#[derive(Debug, Default)]
pub struct LogSink {
    echo: bool,
    messages: Mutex<Vec<String>>,
}

impl LogSink {
    const KEEP: usize = 20;

    /// A sink that echoes every message to stderr if `echo` (warnings and
    /// errors are always echoed).
    pub fn new(echo: bool) -> LogSink {
        LogSink {
            echo,
            messages: Mutex::new(Vec::new()),
        }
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

unsafe fn c_str_lossy(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn logger(
    env: *mut c_void,
    instance: *const c_char,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    // Never unwind into the FMU.
    let _ = std::panic::catch_unwind(|| {
        let line = format!(
            "[{}] {} {}: {}",
            c_str_lossy(instance),
            status_name(status),
            c_str_lossy(category),
            c_str_lossy(message).replace("%%", "%")
        );
        let sink = env as *const LogSink;
        let echo = sink.as_ref().is_some_and(|s| s.echo) || status >= FMI2_WARNING;
        if echo {
            eprintln!("{line}");
        }
        if let Some(s) = sink.as_ref() {
            s.push(line);
        }
    });
}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    calloc(n, size)
}

unsafe extern "C" fn release(p: *mut c_void) {
    free(p)
}

/// The resolved fmi2 entry points the master uses.
#[derive(Clone, Copy)]
struct Functions {
    instantiate: InstantiateFn,
    free_instance: FreeInstanceFn,
    setup_experiment: SetupExperimentFn,
    enter_initialization_mode: ComponentFn,
    exit_initialization_mode: ComponentFn,
    terminate: ComponentFn,
    get_real: GetRealFn,
    set_real: SetRealFn,
    get_integer: GetIntegerFn,
    do_step: DoStepFn,
}

/// An extracted `.fmu`: its model description and loaded shared library.
pub struct Fmu {
    /// The archive it came from.
    pub path: PathBuf,
    /// The model description, as read by the `modeldescription` crate.
    pub md: ModelDescription,
    /// `CoSimulation/@modelIdentifier`.
    pub model_identifier: String,
    functions: Functions,
    resource_uri: CString,
    // Field order = drop order: the library is closed before the directory goes.
    _lib: libloading::Library,
    _dir: ScratchDir,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .field("model_identifier", &self.model_identifier)
            .finish_non_exhaustive()
    }
}

/// Percent-encodes a path for a `file://` URI (RFC 3986 unreserved and `/` kept).
fn file_uri(path: &Path) -> String {
    let mut s = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

impl Fmu {
    /// Unzips `path`, reads its model description and loads its linux64 binary.
    pub fn open(path: impl AsRef<Path>) -> Result<Fmu, ImportError> {
        let path = path.as_ref().to_path_buf();
        let io = |what, err| ImportError::Io {
            path: path.clone(),
            what,
            err,
        };
        let file = fs::File::open(&path).map_err(|e| io("open", e))?;
        let dir = ScratchDir::new("fmu").map_err(|e| io("create temporary directory", e.source))?;
        let mut zip = zip::ZipArchive::new(file).map_err(|err| ImportError::Zip {
            path: path.clone(),
            err,
        })?;
        zip.extract(dir.path()).map_err(|err| ImportError::Zip {
            path: path.clone(),
            err,
        })?;
        let xml_path = dir.path().join("modelDescription.xml");
        let xml = fs::read(&xml_path).map_err(|e| io("read modelDescription.xml", e))?;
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
        let so = dir
            .path()
            .join("binaries")
            .join("linux64")
            .join(format!("{model_identifier}.so"));
        let lib_err = |message: String| ImportError::Library {
            path: so.clone(),
            message,
        };
        // SAFETY: loading a library runs its initializers; an FMU binary is trusted
        // code by the nature of FMI.
        let lib = unsafe { libloading::Library::new(&so) }
            .map_err(|e| lib_err(format!("cannot load: {e}")))?;
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the symbol's type is the FMI 2.0 header's.
                *unsafe { lib.get(concat!($name, "\0").as_bytes()) }
                    .map_err(|e| lib_err(format!("missing function {}: {e}", $name)))?
            };
        }
        let functions = Functions {
            instantiate: sym!("fmi2Instantiate"),
            free_instance: sym!("fmi2FreeInstance"),
            setup_experiment: sym!("fmi2SetupExperiment"),
            enter_initialization_mode: sym!("fmi2EnterInitializationMode"),
            exit_initialization_mode: sym!("fmi2ExitInitializationMode"),
            terminate: sym!("fmi2Terminate"),
            get_real: sym!("fmi2GetReal"),
            set_real: sym!("fmi2SetReal"),
            get_integer: sym!("fmi2GetInteger"),
            do_step: sym!("fmi2DoStep"),
        };
        let resource_uri = CString::new(file_uri(&dir.path().join("resources")))
            .map_err(|_| lib_err("temporary path contains NUL".into()))?;
        Ok(Fmu {
            path,
            md,
            model_identifier,
            functions,
            resource_uri,
            _lib: lib,
            _dir: dir,
        })
    }

    /// The value reference of variable `name`.
    pub fn value_reference(&self, name: &str) -> Result<u32, ImportError> {
        self.md
            .model_variables
            .iter()
            .find(|v| v.name == name)
            .map(|v| v.value_reference)
            .ok_or_else(|| ImportError::NoVariable {
                fmu: self.model_identifier.clone(),
                name: name.to_string(),
            })
    }

    /// Names and value references of the output variables of base type `ty`, in
    /// model-description order.
    pub fn outputs(&self, ty: BaseType) -> Vec<(String, u32)> {
        self.md
            .model_variables
            .iter()
            .filter(|v| {
                v.effective_causality() == Causality::Output && v.var_type.base_type() == ty
            })
            .map(|v| (v.name.clone(), v.value_reference))
            .collect()
    }

    /// The names `prefix[1]`, `prefix[2]`, … among the variables, sorted by index.
    pub fn indexed(&self, prefix: &str) -> Vec<String> {
        let mut found: Vec<(usize, String)> = self
            .md
            .model_variables
            .iter()
            .filter_map(|v| {
                let rest = v
                    .name
                    .strip_prefix(prefix)?
                    .strip_prefix('[')?
                    .strip_suffix(']')?;
                Some((rest.parse().ok()?, v.name.clone()))
            })
            .collect();
        found.sort();
        found.into_iter().map(|(_, n)| n).collect()
    }

    /// Instantiates a Co-Simulation slave named `instance_name`.
    pub fn instantiate(&self, instance_name: &str, log: LogSink) -> Result<Slave<'_>, ImportError> {
        let log = Box::new(log);
        let call_err = |function, status: &'static str, log: &LogSink| ImportError::Call {
            fmu: instance_name.to_string(),
            function,
            status,
            log: format_log(log),
        };
        let name = CString::new(instance_name)
            .map_err(|_| call_err("fmi2Instantiate", "(instance name contains NUL)", &log))?;
        let guid = CString::new(self.md.guid.as_str())
            .map_err(|_| call_err("fmi2Instantiate", "(GUID contains NUL)", &log))?;
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(logger),
            allocate_memory: Some(allocate),
            free_memory: Some(release),
            step_finished: None,
            component_environment: &*log as *const LogSink as *mut c_void,
        });
        // SAFETY: all pointers are valid NUL-terminated strings / a live callback
        // struct; both stay alive (boxed in the Slave) as long as the instance.
        let comp = unsafe {
            (self.functions.instantiate)(
                name.as_ptr(),
                FMI2_COSIMULATION,
                guid.as_ptr(),
                self.resource_uri.as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                if log.echo { FMI2_TRUE } else { FMI2_FALSE },
            )
        };
        if comp.is_null() {
            return Err(call_err("fmi2Instantiate", "NULL", &log));
        }
        Ok(Slave {
            fmu: self,
            name: instance_name.to_string(),
            comp,
            f: self.functions,
            _callbacks: callbacks,
            log,
        })
    }
}

fn format_log(log: &LogSink) -> String {
    match log.messages().last() {
        Some(m) => format!(": {m}"),
        None => String::new(),
    }
}

/// A live FMU instance; freed (fmi2FreeInstance) on drop.
pub struct Slave<'a> {
    /// The FMU it is an instance of.
    pub fmu: &'a Fmu,
    name: String,
    comp: Component,
    f: Functions,
    _callbacks: Box<CallbackFunctions>,
    log: Box<LogSink>,
}

impl Slave<'_> {
    #[inline]
    fn check(&self, function: &'static str, status: Status) -> Result<(), ImportError> {
        if status == FMI2_OK || status == FMI2_WARNING {
            Ok(())
        } else {
            Err(ImportError::Call {
                fmu: self.name.clone(),
                function,
                status: status_name(status),
                log: format_log(&self.log),
            })
        }
    }

    /// The instance's collected log messages.
    pub fn log(&self) -> Vec<String> {
        self.log.messages()
    }

    /// fmi2SetupExperiment (no tolerance, no stop time).
    pub fn setup_experiment(&mut self, start_time: f64) -> Result<(), ImportError> {
        // SAFETY: comp is a live instance of this library.
        let s = unsafe {
            (self.f.setup_experiment)(self.comp, FMI2_FALSE, 0.0, start_time, FMI2_FALSE, 0.0)
        };
        self.check("fmi2SetupExperiment", s)
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) -> Result<(), ImportError> {
        // SAFETY: as above.
        let s = unsafe { (self.f.enter_initialization_mode)(self.comp) };
        self.check("fmi2EnterInitializationMode", s)
    }

    /// fmi2ExitInitializationMode.
    pub fn exit_initialization_mode(&mut self) -> Result<(), ImportError> {
        // SAFETY: as above.
        let s = unsafe { (self.f.exit_initialization_mode)(self.comp) };
        self.check("fmi2ExitInitializationMode", s)
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Result<(), ImportError> {
        // SAFETY: as above.
        let s = unsafe { (self.f.terminate)(self.comp) };
        self.check("fmi2Terminate", s)
    }

    /// fmi2GetReal: `values[i]` ← variable `vrs[i]`.
    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ImportError> {
        assert_eq!(
            vrs.len(),
            values.len(),
            "get_real: vrs and values differ in length"
        );
        // SAFETY: both buffers hold vrs.len() elements.
        let s =
            unsafe { (self.f.get_real)(self.comp, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        self.check("fmi2GetReal", s)
    }

    /// fmi2SetReal: variable `vrs[i]` ← `values[i]`.
    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        assert_eq!(
            vrs.len(),
            values.len(),
            "set_real: vrs and values differ in length"
        );
        // SAFETY: both buffers hold vrs.len() elements.
        let s = unsafe { (self.f.set_real)(self.comp, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetReal", s)
    }

    /// fmi2GetInteger.
    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), ImportError> {
        assert_eq!(
            vrs.len(),
            values.len(),
            "get_integer: vrs and values differ in length"
        );
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: both buffers hold vrs.len() elements.
        let s = unsafe {
            (self.f.get_integer)(self.comp, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        self.check("fmi2GetInteger", s)
    }

    /// fmi2DoStep from `t` over `h` (noSetFMUStatePriorToCurrentPoint = true).
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), ImportError> {
        // SAFETY: as above.
        let s = unsafe { (self.f.do_step)(self.comp, t, h, FMI2_TRUE) };
        self.check("fmi2DoStep", s)
    }
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        // SAFETY: comp is live and freed exactly once; the library outlives it
        // (the Slave borrows the Fmu).
        unsafe { (self.f.free_instance)(self.comp) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uri_is_percent_encoded() {
        assert_eq!(file_uri(Path::new("/tmp/a b/%x")), "file:///tmp/a%20b/%25x");
    }

    #[test]
    fn open_errors_name_the_file() {
        let e = Fmu::open("/nonexistent/x.fmu").unwrap_err().to_string();
        assert!(
            e.contains("/nonexistent/x.fmu") && e.contains("open"),
            "{e}"
        );
        let dir = ScratchDir::new("test").unwrap();
        let bogus = dir.path().join("bogus.fmu");
        fs::write(&bogus, b"not a zip").unwrap();
        let e = Fmu::open(&bogus).unwrap_err().to_string();
        assert!(e.contains("bogus.fmu") && e.contains("zip"), "{e}");
    }

    /// A zip holding only `modelDescription.xml` with the given text.
    fn fmu_with_xml(dir: &Path, name: &str, xml: &str) -> PathBuf {
        use std::io::Write;
        let p = dir.join(name);
        let mut z = zip::ZipWriter::new(fs::File::create(&p).unwrap());
        z.start_file(
            "modelDescription.xml",
            zip::write::SimpleFileOptions::default(),
        )
        .unwrap();
        z.write_all(xml.as_bytes()).unwrap();
        z.finish().unwrap();
        p
    }

    #[test]
    fn model_description_errors_come_from_the_reader() {
        let dir = ScratchDir::new("test").unwrap();
        // Malformed XML: the modeldescription reader's error, with the archive named.
        let p = fmu_with_xml(dir.path(), "bad.fmu", "<fmiModelDescription fmiVersion=");
        let e = Fmu::open(&p).unwrap_err();
        assert!(matches!(e, ImportError::ModelDescription { .. }), "{e}");
        let e = e.to_string();
        assert!(
            e.contains("bad.fmu") && e.contains("modelDescription.xml"),
            "{e}"
        );
        // Wrong root element.
        let p = fmu_with_xml(dir.path(), "root.fmu", "<notAModel/>");
        let e = Fmu::open(&p).unwrap_err().to_string();
        assert!(
            e.contains("root.fmu") && e.contains("fmiModelDescription"),
            "{e}"
        );
        // A well-formed Model Exchange-only description: no Co-Simulation interface.
        let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{0}">
  <ModelExchange modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#;
        let p = fmu_with_xml(dir.path(), "me.fmu", xml);
        let e = Fmu::open(&p).unwrap_err();
        assert!(matches!(e, ImportError::NotCoSimulation { .. }), "{e}");
    }
}
