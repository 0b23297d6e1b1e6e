//! One FMU under test: its unpacked archive, its model description and its shared
//! library, loaded through fmi-sys's dynamic binding (all 34 functions checked present).

use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use fmi2::host::{LogRecord, MessageSink};
use fmi2::sys;
use modeldescription::{BaseType, Causality, ModelDescription};

/// An unpacked FMU, ready to instantiate.
pub struct Target {
    /// `CoSimulation/@modelIdentifier`.
    pub name: String,
    /// The library, every function typed by the FMI 2.0 header.
    pub lib: sys::Fmi2Binding,
    /// `file://…/resources/`.
    pub uri: CString,
    /// The GUID of the description.
    pub guid: CString,
    /// Declared value references per base type (Real, Integer, Boolean, String).
    pub vrs: [Vec<u32>; 4],
    /// Real inputs.
    pub inputs: Vec<u32>,
    /// Real parameters (with their declared min and max).
    pub params: Vec<(u32, Option<f64>, Option<f64>)>,
}

/// Unzips `fmu` into `dir` (created) and returns the unpacked directory.
pub fn unpack(fmu: &Path, dir: &Path) -> Result<PathBuf, String> {
    let file = std::fs::File::open(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu.display()))?;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    zip.extract(dir)
        .map_err(|e| format!("{}: {e}", fmu.display()))?;
    Ok(dir.to_path_buf())
}

/// Index of a base type in [`Target::vrs`].
pub fn type_index(t: BaseType) -> usize {
    match t {
        BaseType::Real => 0,
        BaseType::Integer => 1,
        BaseType::Boolean => 2,
        BaseType::String => 3,
    }
}

impl Target {
    /// Loads the FMU unpacked in `dir`.
    pub fn load(dir: &Path) -> Result<Target, String> {
        let xml = std::fs::read(dir.join("modelDescription.xml"))
            .map_err(|e| format!("{}: modelDescription.xml: {e}", dir.display()))?;
        let md = ModelDescription::from_xml_bytes(&xml)
            .map_err(|e| format!("{}: modelDescription.xml: {e}", dir.display()))?;
        let name = md
            .co_simulation
            .as_ref()
            .ok_or("not a Co-Simulation FMU")?
            .model_identifier
            .clone();
        let so = dir
            .join("binaries")
            .join(fmi2::identity::PLATFORM)
            .join(format!("{name}.so"));
        // SAFETY: loading an FMU runs its initializers; the FMU under test is trusted
        // not to do anything but be tested.
        let lib =
            unsafe { sys::Fmi2Binding::new(&so) }.map_err(|e| format!("{}: {e}", so.display()))?;
        check_all_34(&lib).map_err(|f| format!("{}: missing {f}", so.display()))?;
        let mut vrs: [Vec<u32>; 4] = Default::default();
        let mut inputs = Vec::new();
        let mut params = Vec::new();
        for v in &md.model_variables {
            let t = v.var_type.base_type();
            vrs[type_index(t)].push(v.value_reference);
            if t == BaseType::Real {
                match v.effective_causality() {
                    Causality::Input => inputs.push(v.value_reference),
                    Causality::Parameter => {
                        let r = v.as_real().expect("a Real");
                        params.push((v.value_reference, r.min, r.max));
                    }
                    _ => {}
                }
            }
        }
        let uri = CString::new(fmi2::uri::uri_from_dir(&dir.join("resources")))
            .map_err(|e| e.to_string())?;
        let guid = CString::new(md.guid.clone()).map_err(|e| e.to_string())?;
        Ok(Target {
            name,
            lib,
            uri,
            guid,
            vrs,
            inputs,
            params,
        })
    }
}

/// Fails with the name of the first of the 34 FMI 2.0 common and Co-Simulation
/// functions the library does not export.
fn check_all_34(l: &sys::Fmi2Binding) -> Result<(), &'static str> {
    let present = [
        ("fmi2GetTypesPlatform", l.fmi2GetTypesPlatform.is_ok()),
        ("fmi2GetVersion", l.fmi2GetVersion.is_ok()),
        ("fmi2SetDebugLogging", l.fmi2SetDebugLogging.is_ok()),
        ("fmi2Instantiate", l.fmi2Instantiate.is_ok()),
        ("fmi2FreeInstance", l.fmi2FreeInstance.is_ok()),
        ("fmi2SetupExperiment", l.fmi2SetupExperiment.is_ok()),
        (
            "fmi2EnterInitializationMode",
            l.fmi2EnterInitializationMode.is_ok(),
        ),
        (
            "fmi2ExitInitializationMode",
            l.fmi2ExitInitializationMode.is_ok(),
        ),
        ("fmi2Terminate", l.fmi2Terminate.is_ok()),
        ("fmi2Reset", l.fmi2Reset.is_ok()),
        ("fmi2GetReal", l.fmi2GetReal.is_ok()),
        ("fmi2GetInteger", l.fmi2GetInteger.is_ok()),
        ("fmi2GetBoolean", l.fmi2GetBoolean.is_ok()),
        ("fmi2GetString", l.fmi2GetString.is_ok()),
        ("fmi2SetReal", l.fmi2SetReal.is_ok()),
        ("fmi2SetInteger", l.fmi2SetInteger.is_ok()),
        ("fmi2SetBoolean", l.fmi2SetBoolean.is_ok()),
        ("fmi2SetString", l.fmi2SetString.is_ok()),
        ("fmi2GetFMUstate", l.fmi2GetFMUstate.is_ok()),
        ("fmi2SetFMUstate", l.fmi2SetFMUstate.is_ok()),
        ("fmi2FreeFMUstate", l.fmi2FreeFMUstate.is_ok()),
        (
            "fmi2SerializedFMUstateSize",
            l.fmi2SerializedFMUstateSize.is_ok(),
        ),
        ("fmi2SerializeFMUstate", l.fmi2SerializeFMUstate.is_ok()),
        ("fmi2DeSerializeFMUstate", l.fmi2DeSerializeFMUstate.is_ok()),
        (
            "fmi2GetDirectionalDerivative",
            l.fmi2GetDirectionalDerivative.is_ok(),
        ),
        (
            "fmi2SetRealInputDerivatives",
            l.fmi2SetRealInputDerivatives.is_ok(),
        ),
        (
            "fmi2GetRealOutputDerivatives",
            l.fmi2GetRealOutputDerivatives.is_ok(),
        ),
        ("fmi2DoStep", l.fmi2DoStep.is_ok()),
        ("fmi2CancelStep", l.fmi2CancelStep.is_ok()),
        ("fmi2GetStatus", l.fmi2GetStatus.is_ok()),
        ("fmi2GetRealStatus", l.fmi2GetRealStatus.is_ok()),
        ("fmi2GetIntegerStatus", l.fmi2GetIntegerStatus.is_ok()),
        ("fmi2GetBooleanStatus", l.fmi2GetBooleanStatus.is_ok()),
        ("fmi2GetStringStatus", l.fmi2GetStringStatus.is_ok()),
    ];
    match present.iter().find(|(_, ok)| !ok) {
        Some((name, _)) => Err(name),
        None => Ok(()),
    }
}

/// Counts what one instance logged with status fmi2Error or worse, and keeps the last
/// message.
#[derive(Debug, Default)]
pub struct Counter {
    errors: AtomicU64,
    last: Mutex<String>,
}

impl Counter {
    /// Messages logged with status ≥ fmi2Error so far.
    pub fn errors(&self) -> u64 {
        self.errors.load(Ordering::Relaxed)
    }

    /// The last message.
    pub fn last(&self) -> String {
        self.last.lock().map(|m| m.clone()).unwrap_or_default()
    }
}

impl MessageSink for Counter {
    fn message(&self, r: LogRecord) {
        if r.status >= sys::fmi2Status_fmi2Error {
            self.errors.fetch_add(1, Ordering::Relaxed);
        }
        if let Ok(mut m) = self.last.lock() {
            *m = r.message;
        }
    }
}

impl fmi3::host::Receiver for Counter {
    fn receive(&self, status: fmi3::sys::fmi3Status, _category: String, message: String) {
        if status >= fmi3::sys::fmi3Status_fmi3Error {
            self.errors.fetch_add(1, Ordering::Relaxed);
        }
        if let Ok(mut m) = self.last.lock() {
            *m = message;
        }
    }
}

/// One FMI 3.0 variable of the FMU under test: value reference and number of elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Var3 {
    /// Its value reference.
    pub vr: u32,
    /// Its number of elements (1 for a scalar).
    pub len: usize,
}

/// An unpacked FMI 3.0 FMU, ready to instantiate.
pub struct Target3 {
    /// `CoSimulation/@modelIdentifier`.
    pub name: String,
    /// The library, every function typed by the FMI 3.0 header.
    pub lib: fmi3::sys::Fmi3Binding,
    /// The absolute path of `resources/` with a trailing separator.
    pub resources: CString,
    /// The instantiation token.
    pub token: CString,
    /// Every Float64 variable (the independent `time` among them).
    pub floats: Vec<Var3>,
    /// Every Int32 variable.
    pub ints: Vec<Var3>,
    /// Float64 inputs.
    pub inputs: Vec<Var3>,
    /// Float64 parameters.
    pub params: Vec<Var3>,
    /// Whether the FMU offers Model Exchange.
    pub model_exchange: bool,
    /// The continuous states (ME), their derivatives, and their number of elements.
    pub states: Vec<Var3>,
    /// The state derivatives (ME).
    pub derivatives: Vec<Var3>,
    /// The outputs.
    pub outputs: Vec<Var3>,
    /// The number of continuous-state elements.
    pub nx: usize,
}

/// An unpacked FMU of either version.
pub enum Loaded {
    /// FMI 2.0.
    V2(Box<Target>),
    /// FMI 3.0.
    V3(Box<Target3>),
}

impl Loaded {
    /// Loads the FMU unpacked in `dir` by the `fmiVersion` of its modelDescription.xml.
    pub fn load(dir: &Path) -> Result<Loaded, String> {
        let xml = std::fs::read(dir.join("modelDescription.xml"))
            .map_err(|e| format!("{}: modelDescription.xml: {e}", dir.display()))?;
        let v = modeldescription::fmi_version(&xml)
            .map_err(|e| format!("{}: modelDescription.xml: {e}", dir.display()))?;
        match v.as_str() {
            "2.0" => Target::load(dir).map(|t| Loaded::V2(Box::new(t))),
            "3.0" => Target3::load(dir, &xml).map(|t| Loaded::V3(Box::new(t))),
            _ => Err(format!("{}: fmiVersion {v}", dir.display())),
        }
    }
}

impl Target3 {
    /// Loads the FMI 3.0 FMU unpacked in `dir` (its modelDescription.xml is `xml`).
    pub fn load(dir: &Path, xml: &[u8]) -> Result<Target3, String> {
        use modeldescription::fmi3::{ModelDescription3, Type3};
        let md = ModelDescription3::from_xml_bytes(xml)
            .map_err(|e| format!("{}: modelDescription.xml: {e}", dir.display()))?;
        let name = md
            .co_simulation
            .as_ref()
            .ok_or("not a Co-Simulation FMU")?
            .interface
            .model_identifier
            .clone();
        let so = dir
            .join("binaries")
            .join(fmi2::identity::Platform::HOST.fmi3_dir())
            .join(format!("{name}.so"));
        // SAFETY: as for the FMI 2.0 target.
        let lib = unsafe { fmi3::sys::Fmi3Binding::new(&so) }
            .map_err(|e| format!("{}: {e}", so.display()))?;
        let mut t = Target3 {
            name,
            lib,
            resources: CString::new(format!("{}/", dir.join("resources").display()))
                .map_err(|e| e.to_string())?,
            token: CString::new(md.instantiation_token.clone()).map_err(|e| e.to_string())?,
            floats: Vec::new(),
            ints: Vec::new(),
            inputs: Vec::new(),
            params: Vec::new(),
            model_exchange: md.model_exchange.is_some(),
            states: Vec::new(),
            derivatives: Vec::new(),
            outputs: Vec::new(),
            nx: 0,
        };
        for v in &md.model_variables {
            let var = Var3 {
                vr: v.value_reference,
                len: v.fixed_len().unwrap_or(1) as usize,
            };
            match v.ty {
                Type3::Float64 => t.floats.push(var),
                Type3::Int32 => t.ints.push(var),
                _ => {}
            }
            if v.ty != Type3::Float64 {
                continue;
            }
            match v.effective_causality() {
                Causality::Input => t.inputs.push(var),
                Causality::Parameter => t.params.push(var),
                Causality::Output => t.outputs.push(var),
                _ => {}
            }
            if let Some(s) = v.derivative {
                t.derivatives.push(var);
                t.nx += var.len;
                if let Some(sv) = md.variable_by_vr(s) {
                    t.states.push(Var3 {
                        vr: s,
                        len: sv.fixed_len().unwrap_or(1) as usize,
                    });
                }
            }
        }
        Ok(t)
    }
}
