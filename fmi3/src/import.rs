//! The FMI 3.0 Co-Simulation importer: an unpacked `.fmu` ([`fmi2::import::Unpacked`],
//! shared with the FMI 2.0 importer), its `modelDescription.xml` read by
//! [`ModelDescription3`], `binaries/x86_64-linux/<modelIdentifier>.so` loaded through
//! fmi-sys's FMI 3.0 binding ([`sys::Fmi3Binding`]: every function typed by the
//! standard's header), instances created with fmi3InstantiateCoSimulation and the
//! logger of [`crate::host`], whose messages go to the same
//! [`fmi2::import::LogSink`] the FMI 2.0 importer uses.
//!
//! The master sees the FMU as FMI 2.0 scalars ([`fmi2::import::Imported`],
//! [`fmi2::import::Instance`]): [`ModelDescription3::scalar_view`] names the elements
//! of an array `w` of n `w[1]..w[n]` and numbers every scalar. A get or set of scalars
//! becomes one fmi3GetFloat64 / fmi3SetFloat64 (fmi3GetInt32) call on the arrays they
//! belong to, `nValues` their total size, the scalars picked from (or placed into) the
//! row-major values. A set that covers only part of an array reads the array first, so
//! the elements not given keep their values (FMI 3.0 sets whole arrays).
//!
//! FMI 3.0 has no fmi3SetupExperiment: [`Instance::setup_experiment`] keeps the start
//! time for fmi3EnterInitializationMode.

use std::collections::HashMap;
use std::ffi::CString;
use std::path::{Path, PathBuf};

use fmi2::host::{LogRecord, MessageSink};
use fmi2::import::{
    assert_same_length, check_status, load_library, require_functions, ImportError, Imported,
    Instance, LogSink, UnpackDir, Unpacked,
};
use fmi2::FmiVersion;
use modeldescription::fmi3::{ModelDescription3, Type3};
use modeldescription::ModelDescription;

use crate::host::{callback, environment, Receiver};
use crate::sys;

/// The fmi3 functions the importer calls, each with the error of looking it up in `lib`
/// (checked when the FMU is opened, so the binding's calls never meet a missing symbol).
fn required_functions(lib: &sys::Fmi3Binding) -> [(&'static str, Option<&libloading::Error>); 9] {
    [
        (
            "fmi3InstantiateCoSimulation",
            lib.fmi3InstantiateCoSimulation.as_ref().err(),
        ),
        ("fmi3FreeInstance", lib.fmi3FreeInstance.as_ref().err()),
        (
            "fmi3EnterInitializationMode",
            lib.fmi3EnterInitializationMode.as_ref().err(),
        ),
        (
            "fmi3ExitInitializationMode",
            lib.fmi3ExitInitializationMode.as_ref().err(),
        ),
        ("fmi3Terminate", lib.fmi3Terminate.as_ref().err()),
        ("fmi3GetFloat64", lib.fmi3GetFloat64.as_ref().err()),
        ("fmi3SetFloat64", lib.fmi3SetFloat64.as_ref().err()),
        ("fmi3GetInt32", lib.fmi3GetInt32.as_ref().err()),
        ("fmi3DoStep", lib.fmi3DoStep.as_ref().err()),
    ]
}

/// fmi-sys's FMI 3.0 binding of the library `so`.
///
/// # Safety
/// As for [`load_library`].
unsafe fn bind3(so: &Path) -> Result<sys::Fmi3Binding, libloading::Error> {
    // SAFETY: the caller's contract.
    unsafe { sys::Fmi3Binding::new(so) }
}

/// An extracted FMI 3.0 `.fmu`: its model description, its FMI 2.0 scalar view and
/// its loaded shared library.
pub struct Fmu {
    /// The archive it came from.
    pub path: PathBuf,
    /// The FMI 3.0 model description.
    pub md3: ModelDescription3,
    /// Its FMI 2.0 scalar view ([`ModelDescription3::scalar_view`]): what the master
    /// names variables by.
    pub md: ModelDescription,
    /// For scalar value reference k of [`Fmu::md`]: the 3.0 value reference and the
    /// 0-based element.
    pub elements: Vec<(u32, usize)>,
    /// Each 3.0 variable's type and number of elements.
    shape: HashMap<u32, (Type3, usize)>,
    resource_path: CString,
    // Field order = drop order: the library is closed before the directory goes.
    lib: sys::Fmi3Binding,
    _dir: Box<dyn UnpackDir>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .field("model_identifier", &Imported::model_identifier(self))
            .finish_non_exhaustive()
    }
}

impl Fmu {
    /// Unzips `path` into `dir`, reads its FMI 3.0 model description and loads its
    /// x86_64-linux binary.
    pub fn open_in(path: impl AsRef<Path>, dir: Box<dyn UnpackDir>) -> Result<Fmu, ImportError> {
        Fmu::from_unpacked(Unpacked::new(path, dir)?)
    }

    /// Reads the FMI 3.0 model description of an unpacked archive and loads its binary.
    pub fn from_unpacked(u: Unpacked) -> Result<Fmu, ImportError> {
        let md3 = ModelDescription3::from_xml_bytes(&u.xml).map_err(|source| {
            ImportError::ModelDescription {
                path: u.path.clone(),
                source,
            }
        })?;
        let model_identifier = md3
            .co_simulation
            .as_ref()
            .map(|cs| cs.interface.model_identifier.clone())
            .ok_or_else(|| ImportError::NotCoSimulation {
                path: u.path.clone(),
            })?;
        let view = md3.scalar_view().map_err(|source| ImportError::Scalars {
            path: u.path.clone(),
            source,
        })?;
        let shape = md3
            .model_variables
            .iter()
            .filter_map(|v| Some((v.value_reference, (v.ty, v.fixed_len()? as usize))))
            .collect();
        let so = u.library(FmiVersion::Fmi3, &model_identifier);
        // SAFETY: an FMU binary is trusted code by the nature of FMI.
        let lib = unsafe { load_library(&so, bind3) }?;
        require_functions(&so, required_functions(&lib))?;
        // FMI 3.0 §2.3.1: an absolute path to `resources/` with a trailing separator.
        let mut res = u.resources().into_os_string();
        res.push(std::path::MAIN_SEPARATOR_STR);
        let resource_path =
            CString::new(res.to_string_lossy().into_owned()).map_err(|_| ImportError::Library {
                path: so.clone(),
                message: "temporary path contains NUL".into(),
            })?;
        Ok(Fmu {
            path: u.path,
            md3,
            md: view.md,
            elements: view.elements,
            shape,
            resource_path,
            lib,
            _dir: u.dir,
        })
    }

    /// Instantiates a Co-Simulation instance named `instance_name` (no event mode, no
    /// early return, no intermediate variables).
    pub fn instantiate(&self, instance_name: &str, log: LogSink) -> Result<Slave<'_>, ImportError> {
        let log = log.for_version(FmiVersion::Fmi3);
        let echo = log.echo();
        let log = Box::new(InstanceLog {
            instance: instance_name.to_string(),
            sink: log,
        });
        let call_err = |status: &'static str, log: &LogSink| ImportError::Call {
            fmu: instance_name.to_string(),
            function: "fmi3InstantiateCoSimulation",
            status,
            log: log.last_message_note(),
        };
        let name = CString::new(instance_name)
            .map_err(|_| call_err("(instance name contains NUL)", &log.sink))?;
        let token = CString::new(self.md3.instantiation_token.as_str())
            .map_err(|_| call_err("(instantiation token contains NUL)", &log.sink))?;
        // SAFETY: valid NUL-terminated strings; the environment is the boxed log, kept
        // in the Slave as long as the instance.
        let inst = unsafe {
            self.lib.fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                self.resource_path.as_ptr(),
                false,
                echo,
                false,
                false,
                std::ptr::null(),
                0,
                environment(&*log),
                callback::<InstanceLog>(),
                None,
            )
        };
        if inst.is_null() {
            return Err(call_err("NULL", &log.sink));
        }
        Ok(Slave {
            fmu: self,
            name: instance_name.to_string(),
            inst,
            log,
            start_time: 0.0,
            vr3: Vec::new(),
            pos: Vec::new(),
            real: Vec::new(),
            int: Vec::new(),
        })
    }
}

impl Imported for Fmu {
    fn path(&self) -> &Path {
        &self.path
    }
    fn version(&self) -> FmiVersion {
        FmiVersion::Fmi3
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

/// The environment of one instance: its messages go to `sink` under its name (FMI
/// 3.0's logger, unlike 2.0's, does not pass the instance name).
struct InstanceLog {
    instance: String,
    sink: LogSink,
}

impl Receiver for InstanceLog {
    fn receive(&self, status: sys::fmi3Status, category: String, message: String) {
        self.sink.message(LogRecord {
            instance: self.instance.clone(),
            status,
            category,
            message,
        });
    }
}

/// A live FMI 3.0 Co-Simulation instance; freed (fmi3FreeInstance) on drop.
pub struct Slave<'a> {
    /// The FMU it is an instance of.
    pub fmu: &'a Fmu,
    name: String,
    inst: sys::fmi3Instance,
    log: Box<InstanceLog>,
    start_time: f64,
    /// The 3.0 value references of one exchange, …
    vr3: Vec<u32>,
    /// … where each scalar asked for sits in their values, …
    pos: Vec<usize>,
    /// … and those values.
    real: Vec<f64>,
    int: Vec<i32>,
}

impl Slave<'_> {
    fn check(&self, function: &'static str, status: sys::fmi3Status) -> Result<(), ImportError> {
        check_status(
            FmiVersion::Fmi3,
            &self.name,
            function,
            status,
            &self.log.sink,
        )
    }

    fn lib(&self) -> &sys::Fmi3Binding {
        &self.fmu.lib
    }

    /// Fills `vr3` and `pos` for the scalars `vrs` of type `ty`: the 3.0 variables in
    /// the order the scalars name them (a run of scalars of one variable is one entry)
    /// and each scalar's index into their row-major values. Returns the number of
    /// values and whether every entry's array is given whole and in order.
    fn plan(
        &mut self,
        function: &'static str,
        ty: Type3,
        vrs: &[u32],
    ) -> Result<(usize, bool), ImportError> {
        self.vr3.clear();
        self.pos.clear();
        let mut n = 0;
        let mut whole = true;
        // The current entry: its 3.0 value reference, first value, size and next element.
        let mut run: Option<(u32, usize, usize, usize)> = None;
        for &vr in vrs {
            let found = self.fmu.elements.get(vr as usize).and_then(|&(v3, e)| {
                let &(t, len) = self.fmu.shape.get(&v3)?;
                Some((v3, e, t, len))
            });
            let Some((v3, e, _, len)) = found.filter(|f| f.2 == ty) else {
                return Err(ImportError::Call {
                    fmu: self.name.clone(),
                    function,
                    status: "not called",
                    log: format!(
                        ": value reference {vr} is no {} scalar of this FMU",
                        ty.as_str()
                    ),
                });
            };
            match run.as_mut() {
                Some((r, start, _, next)) if *r == v3 && *next == e => {
                    self.pos.push(*start + e);
                    *next += 1;
                }
                _ => {
                    if let Some((_, _, size, next)) = run {
                        whole &= next == size;
                    }
                    whole &= e == 0;
                    self.vr3.push(v3);
                    self.pos.push(n + e);
                    run = Some((v3, n, len, e + 1));
                    n += len;
                }
            }
        }
        if let Some((_, _, size, next)) = run {
            whole &= next == size;
        }
        Ok((n, whole))
    }

    /// fmi3GetFloat64 of the entries of the last [`Self::plan`] into `self.real`.
    fn get_planned_real(&mut self, n: usize) -> Result<(), ImportError> {
        self.real.resize(n, 0.0);
        let fmu = self.fmu;
        // SAFETY: vr3 holds vr3.len() references, real n values.
        let s = unsafe {
            fmu.lib.fmi3GetFloat64(
                self.inst,
                self.vr3.as_ptr(),
                self.vr3.len(),
                self.real.as_mut_ptr(),
                n,
            )
        };
        self.check("fmi3GetFloat64", s)
    }

    /// The instance's collected log messages.
    pub fn log(&self) -> Vec<String> {
        self.log.sink.messages()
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
        self.start_time = start_time;
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Result<(), ImportError> {
        // SAFETY: inst is a live instance of this library.
        let s = unsafe {
            self.lib().fmi3EnterInitializationMode(
                self.inst,
                false,
                0.0,
                self.start_time,
                false,
                0.0,
            )
        };
        self.check("fmi3EnterInitializationMode", s)
    }

    fn exit_initialization_mode(&mut self) -> Result<(), ImportError> {
        // SAFETY: as above.
        let s = unsafe { self.lib().fmi3ExitInitializationMode(self.inst) };
        self.check("fmi3ExitInitializationMode", s)
    }

    fn terminate(&mut self) -> Result<(), ImportError> {
        // SAFETY: as above.
        let s = unsafe { self.lib().fmi3Terminate(self.inst) };
        self.check("fmi3Terminate", s)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ImportError> {
        assert_same_length("get_real", vrs, values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let (n, _) = self.plan("fmi3GetFloat64", Type3::Float64, vrs)?;
        self.get_planned_real(n)?;
        for (v, &p) in values.iter_mut().zip(&self.pos) {
            *v = self.real[p];
        }
        Ok(())
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ImportError> {
        assert_same_length("set_real", vrs, values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let (n, whole) = self.plan("fmi3SetFloat64", Type3::Float64, vrs)?;
        if whole {
            self.real.resize(n, 0.0);
        } else {
            self.get_planned_real(n)?;
        }
        for (&v, &p) in values.iter().zip(&self.pos) {
            self.real[p] = v;
        }
        // SAFETY: vr3 holds vr3.len() references, real n values.
        let s = unsafe {
            self.lib().fmi3SetFloat64(
                self.inst,
                self.vr3.as_ptr(),
                self.vr3.len(),
                self.real.as_ptr(),
                n,
            )
        };
        self.check("fmi3SetFloat64", s)
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), ImportError> {
        assert_same_length("get_integer", vrs, values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let (n, _) = self.plan("fmi3GetInt32", Type3::Int32, vrs)?;
        self.int.resize(n, 0);
        let fmu = self.fmu;
        // SAFETY: vr3 holds vr3.len() references, int n values.
        let s = unsafe {
            fmu.lib.fmi3GetInt32(
                self.inst,
                self.vr3.as_ptr(),
                self.vr3.len(),
                self.int.as_mut_ptr(),
                n,
            )
        };
        self.check("fmi3GetInt32", s)?;
        for (v, &p) in values.iter_mut().zip(&self.pos) {
            *v = self.int[p];
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ImportError> {
        let (mut event, mut terminate, mut early) = (false, false, false);
        let mut last = t;
        // SAFETY: live instance; the four out-pointers are our locals.
        let s = unsafe {
            self.lib().fmi3DoStep(
                self.inst,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        self.check("fmi3DoStep", s)?;
        if terminate {
            return Err(ImportError::Call {
                fmu: self.name.clone(),
                function: "fmi3DoStep",
                status: "terminateSimulation = true",
                log: self.log.sink.last_message_note(),
            });
        }
        Ok(())
    }
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        // SAFETY: inst is live and freed exactly once; the library outlives it (the
        // Slave borrows the Fmu).
        unsafe { self.lib().fmi3FreeInstance(self.inst) }
    }
}
