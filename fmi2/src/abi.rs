//! The generic bodies of the FMI 2.0 functions, one `unsafe fn` per C function,
//! parameterized by the [`Model`]. The [`crate::export_fmu2!`] macro wraps them in
//! `#[no_mangle] extern "C"` symbols.
//!
//! Every body runs inside [`guard`]: the instance pointer is checked (null, and a tag
//! that detects a pointer that is not one of ours), the call is checked against the
//! state machine, the work runs under `catch_unwind` (a panic becomes fmi2Fatal and a
//! log line, never an unwind across the C ABI), and an error moves the instance to the
//! Error state as FMI 2.0 §2.1.3 demands (Fatal to Fatal).
//!
//! **Restart after fmi2Error.** FMI 2.0 §2.1.3 names fmi2SetFMUstate to an earlier
//! state as the way to continue after fmi2Error. A snapshot records the lifecycle state
//! it was taken in, and fmi2SetFMUstate restores it with the model and the time: a
//! snapshot taken while stepping brings an instance in the Error state back to
//! StepComplete, usable again. (A snapshot taken in the Error state restores Error.)
//!
//! Every get/set is checked against the model's variable table ([`VariableTable`]) before
//! the model sees it; an empty call (`nvr = 0`) is legal and returns fmi2OK at once.
//! fmi2GetReal never returns fmi2OK with a non-finite value.
//!
//! **Model Exchange.** A model whose [`Model::INTERFACES`] offers Model Exchange can be
//! instantiated with fmi2ModelExchange; its instance then follows the ME state machine
//! (EventMode after initialization, ContinuousTimeMode between events) and the ME
//! functions check their array lengths against [`Model::continuous_state_count`], refuse
//! non-finite states and never return fmi2OK with a non-finite derivative. There are no
//! event indicators, so fmi2NewDiscreteStates asks for nothing. A function of the other
//! interface type is an illegal call for the instance (fmi2Error, logged).
//!
//! **Partial derivatives.** fmi2GetDirectionalDerivative asks the model for the block
//! J = ∂unknowns/∂knowns ([`Model::jacobian`]) and returns J·v; with one seed entry 1 and
//! the others 0 this is a column of J exactly.

use crate::logging::{Category, Logger};
use crate::model::Interfaces;
use crate::model::{Model, ModelError};
use crate::serial::{self, Header};
use crate::state::{Func, Function, Interface, State};
use crate::variables::VariableTable;
use fmi_sys::fmi2 as sys;
use modeldescription::{BaseType as DeclaredType, Capabilities, CoSimulation};
use std::collections::HashSet;
use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;

const TAG: u64 = 0x534D_4152_5442_4D31; // "SMARTBM1"
const SNAP_TAG: u64 = 0x534D_4152_5453_4E31; // "SMARTSN1"

/// How far, in units of ε·max(|t|, |t_start|, 1), `currentCommunicationPoint` may be
/// from the FMU's own time (ε = 2⁻⁵²).
///
/// The FMU keeps t_{k+1} = fl(t_k + h_k) with the t_k the master passed, so the check
/// only ever compares the master's next time with one rounded sum of its own numbers.
/// - A master that accumulates `t += h` computes the same sum: bit-identical,
///   difference 0.
/// - A master that computes t_k = fl(t₀ + fl(k·h)) afresh (the native master,
///   tests/master.py and fmpy all do): with u = ε/2,
///   |m_k − τ_k| ≤ u(2|m_k| + |t₀|) for τ_k = t₀ + k·h exactly, and the FMU's
///   f_k = fl(m_{k−1} + h) is within u|f_k| + u(2|m_{k−1}| + |t₀|) of τ_k. For times
///   moving from t₀ towards f_k every |·| is ≤ S = max(|f_k|, |t₀|), so
///   |f_k − m_k| ≤ 7u·S = 3.5 ε·S (to first order in u).
///
/// 8 allows that worst case twice over and nothing more: a skipped, repeated or shifted
/// step (an error of a whole h, or 0.5 s at t = 1e9 s) is refused whatever h is. The
/// `1` in the max lets a master start at t₀ = 0 with steps near ε.
pub const COMMUNICATION_POINT_ULPS: f64 = 8.0;

/// The largest accepted |currentCommunicationPoint − FMU time| (see
/// [`COMMUNICATION_POINT_ULPS`]).
pub fn communication_point_tolerance(time: f64, start_time: f64) -> f64 {
    COMMUNICATION_POINT_ULPS * f64::EPSILON * time.abs().max(start_time.abs()).max(1.0)
}

/// Declares in `cs` (and, when offered, a `ModelExchange` element in `md`) what every
/// FMU built on this module can do, so that its modelDescription.xml says what
/// [`crate::export_fmu2!`] implements (each flag written out, the false ones too):
/// - any communication step size > 0 ([`do_step`] passes every h to [`Model::do_step`]);
/// - no input derivatives (fmi2SetRealInputDerivatives is refused), so no interpolation
///   and output derivative order 0; no asynchronous steps ([`cancel_step`]);
/// - fmi2Get/SetFMUstate and their serialization ([`get_fmu_state`],
///   [`serialize_fmu_state`]); directional derivatives as `offered` says;
/// - any number of instances per process (an [`Instance`] owns all its state), and no
///   use of the host's memory callbacks;
/// - Model Exchange as `offered` says, without the need of fmi2CompletedIntegratorStep
///   (it does nothing: there are no step events).
pub(crate) fn declare_interfaces(
    md: &mut modeldescription::ModelDescriptionBuilder,
    offered: Interfaces,
) {
    let cs = md.co_simulation_mut();
    declare_capabilities(cs);
    if offered.directional_derivatives {
        cs.capabilities.provides_directional_derivative = Some(true);
    }
    if offered.model_exchange {
        let capabilities = cs.capabilities.clone();
        let me = md.model_exchange_mut();
        me.completed_integrator_step_not_needed = Some(true);
        me.capabilities = capabilities;
    }
}

fn declare_capabilities(cs: &mut CoSimulation) {
    cs.can_handle_variable_communication_step_size = Some(true);
    cs.can_interpolate_inputs = Some(false);
    cs.max_output_derivative_order = Some(0);
    cs.can_run_asynchronuously = Some(false);
    cs.capabilities = Capabilities {
        can_be_instantiated_only_once_per_process: Some(false),
        can_not_use_memory_management_functions: Some(true),
        can_get_and_set_fmu_state: Some(true),
        can_serialize_fmu_state: Some(true),
        provides_directional_derivative: Some(false),
    };
}

/// A failed call: the status to return and the message to log.
#[derive(Debug, Clone)]
pub struct Failure {
    /// fmi2Discard, fmi2Error or fmi2Fatal.
    pub status: sys::fmi2Status,
    /// What went wrong, with names and values.
    pub message: String,
}

impl Failure {
    /// An fmi2Error failure.
    pub fn error(message: impl Into<String>) -> Self {
        Failure {
            status: sys::fmi2Status_fmi2Error,
            message: message.into(),
        }
    }
}

impl From<ModelError> for Failure {
    fn from(e: ModelError) -> Self {
        let status = match e {
            ModelError::Discard(_) => sys::fmi2Status_fmi2Discard,
            _ => sys::fmi2Status_fmi2Error,
        };
        Failure {
            status,
            message: e.to_string(),
        }
    }
}

/// What a body returns: a value or the failure to log and return.
pub type Res<T = ()> = Result<T, Failure>;
/// What a model setter returns.
type SetRes = Result<(), ModelError>;

/// The FMU state snapshot behind an `fmi2FMUstate` pointer.
struct Snapshot<M> {
    tag: u64,
    model: M,
    header: Header,
}

/// One FMU instance (what `fmi2Component` / `fmi3Instance` points to). `X` is what a
/// standard version keeps beside the shared parts (nothing for FMI 2.0; the array map
/// for FMI 3.0).
pub struct Instance<M: Model, X = ()> {
    tag: u64,
    logger: Logger,
    interface: Interface,
    state: State,
    model: M,
    pristine: M,
    vars: Arc<VariableTable>,
    guid: String,
    time: f64,
    start_time: f64,
    snapshots: HashSet<usize>,
    strings: Vec<CString>,
    string_ptrs: Vec<*const c_char>,
    snapshot_states: fn(State) -> bool,
    ext: X,
}

impl<M: Model, X> Instance<M, X> {
    /// Logs `msg` under `logEvents`.
    pub fn log_event(&self, msg: &str) {
        self.logger
            .log(sys::fmi2Status_fmi2OK, Category::Events, msg);
    }

    /// The model, for a version's own bodies.
    pub fn model_mut(&mut self) -> &mut M {
        &mut self.model
    }

    /// Moves the instance to `state` (a version's mode transitions).
    pub fn set_state(&mut self, state: State) {
        self.state = state;
    }

    /// The logger.
    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// What the standard version keeps beside the shared parts.
    pub fn ext(&self) -> &X {
        &self.ext
    }

    /// The model and the variable table at once (a partial-derivative body needs both).
    pub fn model_and_variables(&mut self) -> (&mut M, &VariableTable) {
        (&mut self.model, &self.vars)
    }

    /// The instance's token (the GUID or instantiationToken it was created with).
    pub fn token(&self) -> &str {
        &self.guid
    }

    fn header(&self) -> Header {
        Header {
            state: self.state,
            time: self.time,
            start_time: self.start_time,
        }
    }

    /// The model (for in-process tests and benchmarks).
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The current lifecycle state.
    pub fn state(&self) -> State {
        self.state
    }

    /// The interface type it was instantiated as.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The current simulation time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The variable table every get/set is checked against.
    pub fn variables(&self) -> &VariableTable {
        &self.vars
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// Runs `body` on the instance behind `c` with all checks (see the module doc).
///
/// # Safety
/// `c` must be null or a pointer returned by [`instantiate`] for the same `M`, not freed.
pub unsafe fn guard<M: Model>(
    c: sys::fmi2Component,
    func: Func,
    body: impl FnOnce(&mut Instance<M>) -> Res<sys::fmi2Status>,
) -> sys::fmi2Status {
    unsafe { guard_with::<M, (), Func>(c, func, body) }
}

/// [`guard`] for the functions `F` of any standard version over instances
/// `Instance<M, X>`: the same pointer, interface and state checks, the same
/// `catch_unwind`, logging and status escalation. FMI 2.0 and 3.0 status codes are the
/// same numbers, so the result is returned as either.
///
/// # Safety
/// `c` must be null or a pointer returned by [`create_instance`] for the same `M` and
/// `X`, not freed.
pub unsafe fn guard_with<M: Model, X, F: Function>(
    c: *mut std::ffi::c_void,
    func: F,
    body: impl FnOnce(&mut Instance<M, X>) -> Res<sys::fmi2Status>,
) -> sys::fmi2Status {
    if c.is_null() {
        return sys::fmi2Status_fmi2Error;
    }
    let ptr = c as *mut Instance<M, X>;
    // SAFETY: per the contract the pointer is ours; the tag catches most stale/foreign ones.
    if unsafe { (*ptr).tag } != TAG {
        return sys::fmi2Status_fmi2Error;
    }
    let outer = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: checked above; FMI forbids concurrent calls on one instance.
        let inst = unsafe { &mut *ptr };
        if !func.belongs_to(inst.interface) {
            inst.logger.log(
                sys::fmi2Status_fmi2Error,
                Category::StatusError,
                &format!(
                    "illegal call: {} is not a function of {}, the interface type this \
                     instance was instantiated as",
                    func.name(),
                    inst.interface.name()
                ),
            );
            return sys::fmi2Status_fmi2Error;
        }
        if !func.allowed_in(inst.state) {
            inst.logger.log(
                sys::fmi2Status_fmi2Error,
                Category::StatusError,
                &format!(
                    "illegal call sequence: {} in state {}",
                    func.name(),
                    inst.state
                ),
            );
            return sys::fmi2Status_fmi2Error;
        }
        if inst.logger.is_enabled(Category::Calls) {
            inst.logger
                .log(sys::fmi2Status_fmi2OK, Category::Calls, func.name());
        }
        // SAFETY: as above; the reborrow ends before `inst` is used again.
        let r = catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *ptr })));
        match r {
            Ok(Ok(s)) => s,
            Ok(Err(f)) => {
                let cat = Category::for_status(f.status).unwrap_or(Category::StatusError);
                inst.logger
                    .log(f.status, cat, &format!("{}: {}", func.name(), f.message));
                if f.status == sys::fmi2Status_fmi2Fatal {
                    inst.state = State::Fatal;
                } else if f.status == sys::fmi2Status_fmi2Error && !func.frees_instance() {
                    inst.state = State::Error;
                } else if f.status == sys::fmi2Status_fmi2Discard {
                    if let Some(next) = func.state_after_discard() {
                        inst.state = next;
                    }
                }
                f.status
            }
            Err(p) => {
                inst.state = State::Fatal;
                inst.logger.log(
                    sys::fmi2Status_fmi2Fatal,
                    Category::StatusFatal,
                    &format!("{}: internal panic: {}", func.name(), panic_message(&*p)),
                );
                sys::fmi2Status_fmi2Fatal
            }
        }
    }));
    outer.unwrap_or(sys::fmi2Status_fmi2Fatal)
}

/// The host's C string, None for NULL.
///
/// # Safety
/// `p` null or NUL-terminated.
pub unsafe fn cstr_opt(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the host passes NUL-terminated strings.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// The host's array of `n` elements (empty for n = 0; a NULL pointer with n > 0 fails
/// naming `what`).
///
/// # Safety
/// `p` null or valid for `n` reads for `'a`.
pub unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Res<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(Failure::error(format!(
            "NULL pointer argument `{what}` with n = {n}"
        )));
    }
    // SAFETY: the host guarantees n readable elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// The host's writable array of `n` elements (as [`prim@slice`]).
///
/// # Safety
/// `p` null or valid for `n` writes for `'a`.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Res<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(Failure::error(format!(
            "NULL pointer argument `{what}` with n = {n}"
        )));
    }
    // SAFETY: the host guarantees n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A body's success.
pub const OK: Res<sys::fmi2Status> = Ok(sys::fmi2Status_fmi2OK);

/// fmi2GetTypesPlatform.
pub fn get_types_platform() -> *const c_char {
    sys::fmi2TypesPlatform.as_ptr() as *const c_char
}

/// fmi2GetVersion.
pub fn get_version() -> *const c_char {
    sys::fmi2Version.as_ptr() as *const c_char
}

/// fmi2Instantiate: checks fmuType (Co-Simulation, or Model Exchange if the model offers
/// it), builds the model from its resources, checks the GUID.
///
/// # Safety
/// Pointer arguments must be null or valid per FMI 2.0.
pub unsafe fn instantiate<M: Model>(
    instance_name: sys::fmi2String,
    fmu_type: sys::fmi2Type,
    guid: sys::fmi2String,
    resource_location: sys::fmi2String,
    functions: *const sys::fmi2CallbackFunctions,
    _visible: sys::fmi2Boolean,
    logging_on: sys::fmi2Boolean,
) -> sys::fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| unsafe {
        instantiate_inner::<M>(
            instance_name,
            fmu_type,
            guid,
            resource_location,
            functions,
            logging_on,
        )
    }));
    r.unwrap_or(std::ptr::null_mut())
}

unsafe fn instantiate_inner<M: Model>(
    instance_name: sys::fmi2String,
    fmu_type: sys::fmi2Type,
    guid: sys::fmi2String,
    resource_location: sys::fmi2String,
    functions: *const sys::fmi2CallbackFunctions,
    logging_on: sys::fmi2Boolean,
) -> sys::fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: checked non-null; the host owns the struct for the instance's lifetime.
    let f = unsafe { *functions };
    let name = unsafe { cstr_opt(instance_name) }.unwrap_or_default();
    let logger = Logger::new(f.logger, f.componentEnvironment, &name, logging_on != 0);
    let fail = |msg: String| {
        logger.log(
            sys::fmi2Status_fmi2Error,
            Category::StatusError,
            &format!("fmi2Instantiate: {msg}"),
        );
        std::ptr::null_mut()
    };
    if name.is_empty() {
        return fail("instanceName is NULL or empty".into());
    }
    let interface = match fmu_type {
        sys::fmi2Type_fmi2CoSimulation => Interface::CoSimulation,
        sys::fmi2Type_fmi2ModelExchange if M::INTERFACES.model_exchange => Interface::ModelExchange,
        _ => {
            return fail(format!(
                "fmuType {fmu_type} is not supported: {} is a Co-Simulation FMU only",
                M::IDENTITY.model_identifier
            ))
        }
    };
    let Some(host_guid) = (unsafe { cstr_opt(guid) }) else {
        return fail("fmuGUID is NULL".into());
    };
    let res_dir = match unsafe { cstr_opt(resource_location) } {
        None => None,
        Some(s) if s.is_empty() => None,
        Some(s) => match crate::uri::resource_dir_from_uri(&s) {
            Ok(p) => Some(p),
            Err(e) => return fail(e.to_string()),
        },
    };
    let spec = InstanceSpec {
        func_name: "fmi2Instantiate",
        token_name: "GUID",
        logger,
        interface,
        host_token: host_guid,
        res_dir,
        snapshot_states: serial::fmi2_snapshot_state,
    };
    create_instance::<M, ()>(spec, |m| Ok((m.description().guid.clone(), ())))
}

/// What [`create_instance`] needs from a standard version's instantiate function, whose
/// own argument checks have passed.
pub struct InstanceSpec {
    /// The C function's name, prefixed to failure messages.
    pub func_name: &'static str,
    /// What the token is called in messages (`GUID`, `instantiationToken`).
    pub token_name: &'static str,
    /// The instance's logger.
    pub logger: Logger,
    /// The interface type to instantiate (offered by the model, checked by the caller).
    pub interface: Interface,
    /// The token the host passed.
    pub host_token: String,
    /// The resources directory, if the host gave one.
    pub res_dir: Option<std::path::PathBuf>,
    /// The lifecycle states this version's FMU states can be taken in.
    pub snapshot_states: fn(State) -> bool,
}

/// The shared end of every instantiate function: builds the model from its resources,
/// checks that its description agrees with [`Model::INTERFACES`], asks `token` for this
/// model's token and the version's extra data, compares the token with the host's and
/// returns the new instance (NULL after logging the reason).
pub fn create_instance<M: Model, X>(
    spec: InstanceSpec,
    token: impl FnOnce(&M) -> Result<(String, X), String>,
) -> *mut std::ffi::c_void {
    let InstanceSpec {
        func_name,
        token_name,
        logger,
        interface,
        host_token,
        res_dir,
        snapshot_states,
    } = spec;
    let fail = |msg: String| {
        logger.log(
            sys::fmi2Status_fmi2Error,
            Category::StatusError,
            &format!("{func_name}: {msg}"),
        );
        std::ptr::null_mut()
    };
    let model = match M::instantiate(res_dir.as_deref()) {
        Ok(m) => m,
        Err(e) => return fail(e.to_string()),
    };
    if model.description().model_exchange.is_some() != M::INTERFACES.model_exchange {
        return fail(format!(
            "the model's description and its INTERFACES disagree on Model Exchange \
             (description: {}, INTERFACES: {})",
            model.description().model_exchange.is_some(),
            M::INTERFACES.model_exchange
        ));
    }
    let (my_token, ext) = match token(&model) {
        Ok(t) => t,
        Err(e) => return fail(e),
    };
    if my_token != host_token {
        return fail(format!(
            "{token_name} mismatch: the host passed {host_token}, this binary with these \
             resources is {my_token} (modelDescription.xml and binary/resources do not \
             belong together)"
        ));
    }
    let inst = Instance {
        tag: TAG,
        logger,
        interface,
        state: State::Instantiated,
        vars: Arc::new(VariableTable::from_description(model.description())),
        pristine: model.clone(),
        model,
        guid: my_token,
        time: 0.0,
        start_time: 0.0,
        snapshots: HashSet::new(),
        strings: Vec::new(),
        string_ptrs: Vec::new(),
        snapshot_states,
        ext,
    };
    inst.log_event(&format!(
        "instantiated {} as {} (resources: {})",
        M::IDENTITY.model_identifier,
        interface.name(),
        res_dir
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "none".into())
    ));
    Box::into_raw(Box::new(inst)) as *mut std::ffi::c_void
}

/// fmi2FreeInstance: frees the instance and every FMU state it still owns.
///
/// # Safety
/// `c` must be null or a live instance of `M`.
pub unsafe fn free_instance<M: Model>(c: sys::fmi2Component) {
    unsafe { free_instance_with::<M, (), Func>(c, Func::FreeInstance) }
}

/// The free function of any version (`func` its FreeInstance).
///
/// # Safety
/// `c` must be null or a live instance of `M` and `X`.
pub unsafe fn free_instance_with<M: Model, X, F: Function>(c: *mut std::ffi::c_void, func: F) {
    let status = unsafe { guard_with::<M, X, F>(c, func, |_| OK) };
    if status != sys::fmi2Status_fmi2OK {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: guard accepted the pointer; ownership goes back to a Box here.
        let mut inst = unsafe { Box::from_raw(c as *mut Instance<M, X>) };
        inst.tag = 0;
        for s in inst.snapshots.drain() {
            // SAFETY: every registered pointer came from Box::into_raw in get_fmu_state.
            drop(unsafe { Box::from_raw(s as *mut Snapshot<M>) });
        }
    }));
}

/// fmi2SetDebugLogging.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn set_debug_logging<M: Model>(
    c: sys::fmi2Component,
    on: sys::fmi2Boolean,
    n: usize,
    categories: *const sys::fmi2String,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::SetDebugLogging, |inst| {
            set_debug_logging_body(inst, on != 0, n, categories)
        })
    }
}

/// The body of fmi2SetDebugLogging / fmi3SetDebugLogging.
///
/// # Safety
/// `categories` null or valid for `n` C strings.
pub unsafe fn set_debug_logging_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Res<sys::fmi2Status> {
    let cats = unsafe { slice(categories, n, "categories") }?;
    let mut names = Vec::with_capacity(n);
    for &p in cats {
        names.push(unsafe { cstr_opt(p) }.ok_or_else(|| Failure::error("NULL category name"))?);
    }
    inst.logger
        .set_debug_logging(on, &names)
        .map_err(|bad| Failure::error(format!("unknown log category `{bad}`")))?;
    OK
}

/// fmi2SetupExperiment.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn setup_experiment<M: Model>(
    c: sys::fmi2Component,
    tol_defined: sys::fmi2Boolean,
    tol: f64,
    start: f64,
    stop_defined: sys::fmi2Boolean,
    stop: f64,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::SetupExperiment, |inst| {
            let stop = (stop_defined != 0).then_some(stop);
            setup_experiment_body(inst, (tol_defined != 0).then_some(tol), start, stop)
        })
    }
}

/// The body of fmi2SetupExperiment (and of the experiment part of
/// fmi3EnterInitializationMode): a finite start time, a stop time not before it.
pub fn setup_experiment_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    tol: Option<f64>,
    start: f64,
    stop: Option<f64>,
) -> Res<sys::fmi2Status> {
    if !start.is_finite() {
        return Err(Failure::error(format!("startTime = {start} is not finite")));
    }
    if let Some(s) = stop {
        if s.is_nan() || s < start {
            return Err(Failure::error(format!(
                "stopTime = {s} < startTime = {start}"
            )));
        }
    }
    inst.model.setup_experiment(start, stop, tol)?;
    inst.start_time = start;
    inst.time = start;
    OK
}

/// fmi2EnterInitializationMode.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn enter_initialization_mode<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    unsafe { guard::<M>(c, Func::EnterInitializationMode, enter_initialization_body) }
}

/// The body of fmi2EnterInitializationMode.
pub fn enter_initialization_body<M: Model, X>(inst: &mut Instance<M, X>) -> Res<sys::fmi2Status> {
    inst.model.enter_initialization()?;
    inst.state = State::InitializationMode;
    OK
}

/// fmi2ExitInitializationMode: the model rebuilds from its parameters.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn exit_initialization_mode<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::ExitInitializationMode, |inst| {
            let next = inst.interface.after_initialization();
            exit_initialization_body(inst, next)
        })
    }
}

/// The body of fmi2ExitInitializationMode / fmi3ExitInitializationMode: the model
/// builds, the instance enters `next`.
pub fn exit_initialization_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    next: State,
) -> Res<sys::fmi2Status> {
    inst.model.exit_initialization()?;
    inst.state = next;
    inst.log_event("initialization done, model built");
    OK
}

/// fmi2Terminate.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn terminate<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::Terminate, |inst| {
            inst.state = State::Terminated;
            OK
        })
    }
}

/// fmi2Reset: back to the state right after fmi2Instantiate.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn reset<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    unsafe { guard::<M>(c, Func::Reset, reset_body) }
}

/// The body of fmi2Reset / fmi3Reset.
pub fn reset_body<M: Model, X>(inst: &mut Instance<M, X>) -> Res<sys::fmi2Status> {
    inst.model = inst.pristine.clone();
    inst.time = 0.0;
    inst.start_time = 0.0;
    inst.state = State::Instantiated;
    inst.log_event("reset to the instantiated state");
    OK
}

/// An FMI 2.0 base type as it crosses the C ABI: the element type of the host's value
/// array, the [`Func`]s of its fmi2Get/fmi2Set, and the conversion between the host's
/// values and the [`Model`]'s getter/setter. [`get`] and [`set`] hold everything else
/// (instance, call-sequence and pointer checks) once for all four types.
pub trait BaseType {
    /// The element type of the host's value array (`fmi2Real`, `fmi2Integer`, ...).
    type C;
    /// The declared type of the variables this type reads and writes.
    const TYPE: DeclaredType;
    /// The fmi2Get function of this type.
    const GET: Func;
    /// The fmi2Set function of this type.
    const SET: Func;
    /// Fills `out` (one element per vr, every vr declared with this type) from the model.
    fn read<M: Model, X>(inst: &mut Instance<M, X>, vrs: &[u32], out: &mut [Self::C]) -> Res;
    /// The host's value as the number the variable table's range check reads (None:
    /// the type has no declared range, only declaration and settability are checked).
    fn numeric(value: &Self::C) -> Option<f64>;
    /// Converts the host's `vals` (one per vr, already checked against the variable
    /// table by [`set`]) and hands them to the model's setter.
    ///
    /// # Safety
    /// The elements of `vals` satisfy the FMI 2.0 pointer contract (for String:
    /// NUL-terminated or NULL).
    unsafe fn write<M: Model>(model: &mut M, vrs: &[u32], vals: &[Self::C]) -> SetRes;
}

/// fmi2Real: fmi2SetReal refuses NaN/inf and values outside the declared min/max before
/// the model sees anything; fmi2GetReal refuses to return a non-finite value (an output
/// beyond double range is an fmi2Error naming the variable, never NaN with fmi2OK).
#[derive(Debug)]
pub enum Real {}

/// fmi2Integer: values pass through.
#[derive(Debug)]
pub enum Integer {}

/// fmi2Boolean: the model's `bool`s become fmi2True/fmi2False; any nonzero host value
/// is true.
#[derive(Debug)]
pub enum Boolean {}

/// fmi2String: returned pointers stay valid until the next call on the instance (a
/// value with a NUL byte cannot cross as a C string and is refused); a NULL string
/// given to fmi2SetString is refused, naming its vr.
#[derive(Debug)]
pub enum Str {}

impl BaseType for Real {
    type C = f64;
    const TYPE: DeclaredType = DeclaredType::Real;
    const GET: Func = Func::GetReal;
    const SET: Func = Func::SetReal;
    fn read<M: Model, X>(inst: &mut Instance<M, X>, vrs: &[u32], out: &mut [f64]) -> Res {
        inst.model.get_real(vrs, out)?;
        if let Some(k) = out.iter().position(|v| !v.is_finite()) {
            return Err(Failure::error(format!(
                "`{}` (Real vr {}) is {}: its value is beyond double range for the current \
                 inputs and state",
                inst.vars.name(Self::TYPE, vrs[k]),
                vrs[k],
                out[k]
            )));
        }
        Ok(())
    }
    fn numeric(value: &f64) -> Option<f64> {
        Some(*value)
    }
    unsafe fn write<M: Model>(model: &mut M, vrs: &[u32], vals: &[f64]) -> SetRes {
        model.set_real(vrs, vals)
    }
}

impl BaseType for Integer {
    type C = c_int;
    const TYPE: DeclaredType = DeclaredType::Integer;
    const GET: Func = Func::GetInteger;
    const SET: Func = Func::SetInteger;
    fn read<M: Model, X>(inst: &mut Instance<M, X>, vrs: &[u32], out: &mut [c_int]) -> Res {
        Ok(inst.model.get_integer(vrs, out)?)
    }
    fn numeric(value: &c_int) -> Option<f64> {
        Some(f64::from(*value))
    }
    unsafe fn write<M: Model>(model: &mut M, vrs: &[u32], vals: &[c_int]) -> SetRes {
        model.set_integer(vrs, vals)
    }
}

impl BaseType for Boolean {
    type C = c_int;
    const TYPE: DeclaredType = DeclaredType::Boolean;
    const GET: Func = Func::GetBoolean;
    const SET: Func = Func::SetBoolean;
    fn read<M: Model, X>(inst: &mut Instance<M, X>, vrs: &[u32], out: &mut [c_int]) -> Res {
        let mut b = vec![false; vrs.len()];
        inst.model.get_boolean(vrs, &mut b)?;
        for (o, v) in out.iter_mut().zip(b) {
            *o = c_int::from(v);
        }
        Ok(())
    }
    fn numeric(_: &c_int) -> Option<f64> {
        None
    }
    unsafe fn write<M: Model>(model: &mut M, vrs: &[u32], vals: &[c_int]) -> SetRes {
        let b: Vec<bool> = vals.iter().map(|&v| v != 0).collect();
        model.set_boolean(vrs, &b)
    }
}

impl BaseType for Str {
    type C = sys::fmi2String;
    const TYPE: DeclaredType = DeclaredType::String;
    const GET: Func = Func::GetString;
    const SET: Func = Func::SetString;
    fn read<M: Model, X>(
        inst: &mut Instance<M, X>,
        vrs: &[u32],
        out: &mut [sys::fmi2String],
    ) -> Res {
        let mut s = Vec::with_capacity(vrs.len());
        inst.model.get_string(vrs, &mut s)?;
        if s.len() != vrs.len() {
            return Err(Failure::error(format!(
                "model returned {} strings for {} vrs",
                s.len(),
                vrs.len()
            )));
        }
        inst.strings = s
            .into_iter()
            .zip(vrs)
            .map(|(x, vr)| {
                CString::new(x).map_err(|_| {
                    Failure::error(format!("String value of vr {vr} contains a NUL byte"))
                })
            })
            .collect::<Res<Vec<CString>>>()?;
        inst.string_ptrs = inst.strings.iter().map(|x| x.as_ptr()).collect();
        out.copy_from_slice(&inst.string_ptrs);
        Ok(())
    }
    fn numeric(_: &sys::fmi2String) -> Option<f64> {
        None
    }
    unsafe fn write<M: Model>(model: &mut M, vrs: &[u32], ptrs: &[sys::fmi2String]) -> SetRes {
        let vals = vrs
            .iter()
            .zip(ptrs)
            .map(|(&vr, &p)| {
                // SAFETY: per this function's contract.
                unsafe { cstr_opt(p) }
                    .ok_or_else(|| ModelError::Other(format!("NULL string for vr {vr}")))
            })
            .collect::<Result<Vec<String>, ModelError>>()?;
        model.set_string(vrs, &vals)
    }
}

/// fmi2GetReal, fmi2GetInteger, fmi2GetBoolean, fmi2GetString (`T` = [`Real`],
/// [`Integer`], [`Boolean`], [`Str`]): checks the instance, the call sequence, both
/// array pointers and that every vr is a declared variable of `T`, then lets the model
/// fill the host's `n` values. `n = 0` is an empty call: fmi2OK, nothing read.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn get<M: Model, T: BaseType>(
    c: sys::fmi2Component,
    vr: *const u32,
    n: usize,
    value: *mut T::C,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, T::GET, |inst| {
            if n == 0 {
                return OK;
            }
            let vrs = slice(vr, n, "vr")?;
            let out = slice_mut(value, n, "value")?;
            get_checked::<M, (), T>(inst, vrs, out)
        })
    }
}

/// The checked part of a get: every vr a declared variable of `T`, then the model fills
/// `out` (one value per vr).
pub fn get_checked<M: Model, X, T: BaseType>(
    inst: &mut Instance<M, X>,
    vrs: &[u32],
    out: &mut [T::C],
) -> Res<sys::fmi2Status> {
    inst.vars.check_get(T::TYPE, vrs)?;
    T::read(inst, vrs, out)?;
    OK
}

/// fmi2SetReal, fmi2SetInteger, fmi2SetBoolean, fmi2SetString (`T` as for [`get`]):
/// checks the instance, the call sequence, both array pointers and every vr and value
/// against the variable table, then hands the host's `n` values to the model's setter.
/// `n = 0` is an empty call: fmi2OK, nothing changed.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn set<M: Model, T: BaseType>(
    c: sys::fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const T::C,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, T::SET, |inst| {
            if n == 0 {
                return OK;
            }
            let vrs = slice(vr, n, "vr")?;
            let vals = slice(value, n, "value")?;
            set_checked::<M, (), T>(inst, vrs, vals)
        })
    }
}

/// The checked part of a set: every vr and value against the variable table in the
/// instance's state, then the model's setter (one value per vr).
///
/// # Safety
/// As [`BaseType::write`].
pub unsafe fn set_checked<M: Model, X, T: BaseType>(
    inst: &mut Instance<M, X>,
    vrs: &[u32],
    vals: &[T::C],
) -> Res<sys::fmi2Status> {
    inst.vars
        .check_set(T::TYPE, vrs, inst.state, |i| T::numeric(&vals[i]))?;
    unsafe { T::write(&mut inst.model, vrs, vals) }?;
    OK
}

unsafe fn snapshot_ref<'a, M: Model, X>(
    inst: &Instance<M, X>,
    s: *mut std::ffi::c_void,
) -> Res<&'a mut Snapshot<M>> {
    if s.is_null() {
        return Err(Failure::error("FMUstate is NULL"));
    }
    if !inst.snapshots.contains(&(s as usize)) {
        return Err(Failure::error(
            "FMUstate was not created by this instance (or was already freed)",
        ));
    }
    // SAFETY: registered pointers are live Box<Snapshot<M>> owned by this instance.
    let snap = unsafe { &mut *(s as *mut Snapshot<M>) };
    debug_assert_eq!(snap.tag, SNAP_TAG);
    Ok(snap)
}

/// fmi2GetFMUstate: a new snapshot, or overwrite the one `*state` points to.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn get_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    unsafe { guard::<M>(c, Func::GetFMUstate, |inst| get_fmu_state_body(inst, state)) }
}

/// The body of fmi2GetFMUstate / fmi3GetFMUState.
///
/// # Safety
/// `state` null or valid for reading and writing one pointer.
pub unsafe fn get_fmu_state_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    state: *mut *mut std::ffi::c_void,
) -> Res<sys::fmi2Status> {
    unsafe {
        if state.is_null() {
            return Err(Failure::error("NULL pointer argument `FMUstate`"));
        }
        if (*state).is_null() {
            let snap = Box::new(Snapshot {
                tag: SNAP_TAG,
                model: inst.model.clone(),
                header: inst.header(),
            });
            let p = Box::into_raw(snap) as *mut std::ffi::c_void;
            inst.snapshots.insert(p as usize);
            *state = p;
        } else {
            let snap = snapshot_ref(inst, *state)?;
            snap.model.clone_from(&inst.model);
            snap.header = inst.header();
        }
        OK
    }
}

/// fmi2SetFMUstate: the model, the time and the lifecycle state of the snapshot become
/// the instance's (so it also restarts an instance in the Error state, see the module
/// doc).
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn set_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
) -> sys::fmi2Status {
    unsafe { guard::<M>(c, Func::SetFMUstate, |inst| set_fmu_state_body(inst, state)) }
}

/// The body of fmi2SetFMUstate / fmi3SetFMUState.
///
/// # Safety
/// `state` null or any pointer (only registered snapshots are used).
pub unsafe fn set_fmu_state_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    state: *mut std::ffi::c_void,
) -> Res<sys::fmi2Status> {
    let snap = unsafe { snapshot_ref(inst, state) }?;
    check_snapshot_interface(inst, snap.header.state)?;
    let from = inst.state;
    inst.model.clone_from(&snap.model);
    inst.time = snap.header.time;
    inst.start_time = snap.header.start_time;
    inst.state = snap.header.state;
    if from != inst.state {
        inst.log_event(&format!(
            "FMU state restored: {from} -> {} at t = {}",
            inst.state, inst.time
        ));
    }
    OK
}

/// fmi2FreeFMUstate (a NULL `*state` is a no-op, per the standard).
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn free_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::FreeFMUstate, |inst| {
            free_fmu_state_body(inst, state)
        })
    }
}

/// The body of fmi2FreeFMUstate / fmi3FreeFMUState.
///
/// # Safety
/// `state` null or valid for reading and writing one pointer.
pub unsafe fn free_fmu_state_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    state: *mut *mut std::ffi::c_void,
) -> Res<sys::fmi2Status> {
    unsafe {
        if state.is_null() || (*state).is_null() {
            return OK;
        }
        snapshot_ref(inst, *state)?;
        inst.snapshots.remove(&(*state as usize));
        drop(Box::from_raw(*state as *mut Snapshot<M>));
        *state = std::ptr::null_mut();
        OK
    }
}

/// Refuses a snapshot whose lifecycle state is one of the other interface type (a
/// Co-Simulation state restored into a Model Exchange instance, or back).
fn check_snapshot_interface<M: Model, X>(inst: &Instance<M, X>, state: State) -> Res {
    if state.belongs_to(inst.interface) {
        Ok(())
    } else {
        Err(Failure::error(format!(
            "the FMU state was taken in state {state}, which a {} instance cannot be in",
            inst.interface.name()
        )))
    }
}

/// The serialized bytes of a snapshot: its header and the model's state fields.
fn encode_snapshot<M: Model>(
    guid: &str,
    snap: &mut Snapshot<M>,
    allowed: fn(State) -> bool,
) -> Res<Vec<u8>> {
    let payload = serial::encode_payload(&snap.model.state_fields());
    payload
        .and_then(|p| serial::encode_with(guid, &snap.header, &p, allowed))
        .map_err(|e| Failure::error(format!("cannot serialize this FMU state: {e}")))
}

/// fmi2SerializedFMUstateSize.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    size: *mut usize,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::SerializedFMUstateSize, |inst| {
            serialized_fmu_state_size_body(inst, state, size)
        })
    }
}

/// The body of fmi2SerializedFMUstateSize / fmi3SerializedFMUStateSize.
///
/// # Safety
/// `size` null or valid for writing.
pub unsafe fn serialized_fmu_state_size_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    state: *mut std::ffi::c_void,
    size: *mut usize,
) -> Res<sys::fmi2Status> {
    unsafe {
        if size.is_null() {
            return Err(Failure::error("NULL pointer argument `size`"));
        }
        let snap = snapshot_ref(inst, state)?;
        *size = encode_snapshot(&inst.guid, snap, inst.snapshot_states)?.len();
        OK
    }
}

/// fmi2SerializeFMUstate.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    bytes: *mut sys::fmi2Byte,
    size: usize,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::SerializeFMUstate, |inst| {
            serialize_fmu_state_body(inst, state, bytes as *mut u8, size)
        })
    }
}

/// The body of fmi2SerializeFMUstate / fmi3SerializeFMUState.
///
/// # Safety
/// `bytes` null or valid for `size` writes.
pub unsafe fn serialize_fmu_state_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    state: *mut std::ffi::c_void,
    bytes: *mut u8,
    size: usize,
) -> Res<sys::fmi2Status> {
    unsafe {
        let snap = snapshot_ref(inst, state)?;
        let data = encode_snapshot(&inst.guid, snap, inst.snapshot_states)?;
        if size < data.len() {
            return Err(Failure::error(format!(
                "buffer of {size} bytes is too small for the serialized state ({} bytes)",
                data.len()
            )));
        }
        let out = slice_mut(bytes, data.len(), "serializedState")?;
        out.copy_from_slice(&data);
        OK
    }
}

/// fmi2DeSerializeFMUstate: checks the format, then restores into a new snapshot.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: sys::fmi2Component,
    bytes: *const sys::fmi2Byte,
    size: usize,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::DeSerializeFMUstate, |inst| {
            deserialize_fmu_state_body(inst, bytes as *const u8, size, state)
        })
    }
}

/// The body of fmi2DeSerializeFMUstate / fmi3DeserializeFMUState.
///
/// # Safety
/// `bytes` null or valid for `size` reads; `state` null or valid for one pointer.
pub unsafe fn deserialize_fmu_state_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    bytes: *const u8,
    size: usize,
    state: *mut *mut std::ffi::c_void,
) -> Res<sys::fmi2Status> {
    unsafe {
        if state.is_null() {
            return Err(Failure::error("NULL pointer argument `FMUstate`"));
        }
        let data = slice(bytes, size, "serializedState")?;
        let (header, payload) = serial::decode_with(data, &inst.guid, inst.snapshot_states)
            .map_err(|e| Failure::error(e.to_string()))?;
        check_snapshot_interface(inst, header.state)?;
        // Restore into a copy: on any error the instance and its snapshots are as
        // they were.
        let mut model = inst.model.clone();
        serial::decode_payload(payload, &mut model.state_fields())
            .map_err(|e| Failure::error(e.to_string()))?;
        model.state_restored()?;
        if (*state).is_null() {
            let p = Box::into_raw(Box::new(Snapshot {
                tag: SNAP_TAG,
                model,
                header,
            })) as *mut std::ffi::c_void;
            inst.snapshots.insert(p as usize);
            *state = p;
        } else {
            let snap = snapshot_ref(inst, *state)?;
            snap.model = model;
            snap.header = header;
        }
        OK
    }
}

/// fmi2DoStep: a synchronous step after checking that h is finite and > 0, that the
/// communication point is finite and the FMU's time (to
/// [`communication_point_tolerance`]), and that t + h is finite. On an error of the
/// model the model is unchanged (its contract) and so is the time.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn do_step<M: Model>(
    c: sys::fmi2Component,
    t: f64,
    h: f64,
    _no_set_prior: sys::fmi2Boolean,
) -> sys::fmi2Status {
    unsafe { guard::<M>(c, Func::DoStep, |inst| do_step_body(inst, t, h)) }
}

/// The body of fmi2DoStep / fmi3DoStep (see [`do_step`]).
pub fn do_step_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    t: f64,
    h: f64,
) -> Res<sys::fmi2Status> {
    if !(h.is_finite() && h > 0.0) {
        return Err(Failure::error(format!(
            "communicationStepSize = {h} must be > 0 and finite"
        )));
    }
    if !t.is_finite() {
        return Err(Failure::error(format!(
            "currentCommunicationPoint = {t} is not finite"
        )));
    }
    let tol = communication_point_tolerance(inst.time, inst.start_time);
    if (t - inst.time).abs() > tol {
        return Err(Failure::error(format!(
            "currentCommunicationPoint = {t} does not match the FMU time {} (steps \
             must be contiguous; tolerance {tol:e} s)",
            inst.time
        )));
    }
    let end = t + h;
    if !end.is_finite() {
        return Err(Failure::error(format!(
            "currentCommunicationPoint + communicationStepSize = {t} + {h} is beyond \
             double range"
        )));
    }
    inst.model.do_step(inst.time, h)?;
    inst.time = end;
    OK
}

/// fmi2CancelStep (steps are synchronous, so this is never legal: its mask is
/// StepInProgress, which is never entered).
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn cancel_step<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::CancelStep, |_| {
            Err(Failure::error(
                "fmi2CancelStep: steps are synchronous, nothing to cancel",
            ))
        })
    }
}

/// Unsupported optional function: log, fmi2Error.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn unsupported<M: Model>(
    c: sys::fmi2Component,
    func: Func,
    why: &'static str,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, func, |_| {
            Err(Failure::error(format!("not supported: {why}")))
        })
    }
}

/// Checks an ME array length against the model's number of continuous states.
fn check_state_count<M: Model, X>(inst: &Instance<M, X>, n: usize, what: &str) -> Res {
    let nx = inst.model.continuous_state_count();
    if n == nx {
        Ok(())
    } else {
        Err(Failure::error(format!(
            "{what} has {n} elements, the model has {nx} continuous states"
        )))
    }
}

/// Fails naming the first non-finite element of `values` (`what[k]`).
fn check_finite_out(values: &[f64], what: &str) -> Res {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(Failure::error(format!(
            "{what}[{k}] = {} is beyond double range for the current states and inputs",
            values[k]
        ))),
    }
}

/// fmi2SetTime (Model Exchange): `t` must be finite.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn set_time<M: Model>(c: sys::fmi2Component, t: f64) -> sys::fmi2Status {
    unsafe { guard::<M>(c, Func::SetTime, |inst| set_time_body(inst, t)) }
}

/// The body of fmi2SetTime / fmi3SetTime.
pub fn set_time_body<M: Model, X>(inst: &mut Instance<M, X>, t: f64) -> Res<sys::fmi2Status> {
    if !t.is_finite() {
        return Err(Failure::error(format!("time = {t} is not finite")));
    }
    inst.model.set_time(t)?;
    inst.time = t;
    OK
}

/// fmi2SetContinuousStates (Model Exchange): `nx` states, every one finite.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn set_continuous_states<M: Model>(
    c: sys::fmi2Component,
    x: *const f64,
    nx: usize,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::SetContinuousStates, |inst| {
            set_continuous_states_body(inst, x, nx)
        })
    }
}

/// The body of fmi2SetContinuousStates / fmi3SetContinuousStates.
///
/// # Safety
/// `x` null or valid for `nx` reads.
pub unsafe fn set_continuous_states_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    x: *const f64,
    nx: usize,
) -> Res<sys::fmi2Status> {
    check_state_count(inst, nx, "x")?;
    let x = unsafe { slice(x, nx, "x") }?;
    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
        return Err(Failure::error(format!("x[{k}] = {} is not finite", x[k])));
    }
    inst.model.set_continuous_states(x)?;
    OK
}

/// A vector of the continuous states that the host reads in Model Exchange, filled by
/// the model's getter of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateVector {
    /// The continuous states x ([`Model::get_continuous_states`]).
    States,
    /// Their derivatives dx/dt ([`Model::get_derivatives`]).
    Derivatives,
    /// Their nominal values ([`Model::get_nominals_of_continuous_states`]).
    Nominals,
}

impl StateVector {
    fn fill<M: Model>(self, model: &mut M, out: &mut [f64]) -> Result<(), ModelError> {
        match self {
            StateVector::States => model.get_continuous_states(out),
            StateVector::Derivatives => model.get_derivatives(out),
            StateVector::Nominals => model.get_nominals_of_continuous_states(out),
        }
    }
}

/// fmi2GetContinuousStates, fmi2GetDerivatives and fmi2GetNominalsOfContinuousStates
/// (Model Exchange), by `vector`: the host's array of `nx` values, checked as
/// [`state_vector_body`] does.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn get_state_vector<M: Model>(
    c: sys::fmi2Component,
    vector: StateVector,
    out: *mut f64,
    nx: usize,
) -> sys::fmi2Status {
    let (func, what) = match vector {
        StateVector::States => (Func::GetContinuousStates, "x"),
        StateVector::Derivatives => (Func::GetDerivatives, "derivatives"),
        StateVector::Nominals => (Func::GetNominalsOfContinuousStates, "x_nominal"),
    };
    unsafe {
        guard::<M>(c, func, |inst| {
            state_vector_body(inst, vector, out, nx, what)
        })
    }
}

/// The body of the state-vector getters of either version: checks the length and the
/// pointer (`what` the array's name in messages), lets the model fill the array,
/// refuses non-finite results.
///
/// # Safety
/// `out` null or valid for `n` writes.
pub unsafe fn state_vector_body<M: Model, X>(
    inst: &mut Instance<M, X>,
    vector: StateVector,
    out: *mut f64,
    n: usize,
    what: &'static str,
) -> Res<sys::fmi2Status> {
    check_state_count(inst, n, what)?;
    let out = unsafe { slice_mut(out, n, what) }?;
    vector.fill(&mut inst.model, out)?;
    check_finite_out(out, what)?;
    OK
}

/// fmi2GetEventIndicators (Model Exchange): the FMU declares none
/// (`numberOfEventIndicators="0"`), so only `ni = 0` is accepted.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn get_event_indicators<M: Model>(
    c: sys::fmi2Component,
    _indicators: *mut f64,
    ni: usize,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::GetEventIndicators, |_| {
            if ni != 0 {
                return Err(Failure::error(format!(
                    "ni = {ni}: the model has no event indicators (numberOfEventIndicators=0)"
                )));
            }
            OK
        })
    }
}

/// Checks an array length against the model's number of continuous states (for the
/// version layers' own functions).
pub fn check_continuous_state_count<M: Model, X>(
    inst: &Instance<M, X>,
    n: usize,
    what: &str,
) -> Res {
    check_state_count(inst, n, what)
}

/// fmi2EnterEventMode (Model Exchange).
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn enter_event_mode<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::EnterEventMode, |inst| {
            inst.state = State::EventMode;
            OK
        })
    }
}

/// fmi2NewDiscreteStates (Model Exchange): the model has no discrete states and no time
/// events, so one iteration settles everything and nothing changed.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn new_discrete_states<M: Model>(
    c: sys::fmi2Component,
    info: *mut sys::fmi2EventInfo,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::NewDiscreteStates, |_| {
            if info.is_null() {
                return Err(Failure::error("NULL pointer argument `fmi2eventInfo`"));
            }
            *info = sys::fmi2EventInfo::default();
            OK
        })
    }
}

/// fmi2EnterContinuousTimeMode (Model Exchange).
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn enter_continuous_time_mode<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::EnterContinuousTimeMode, |inst| {
            inst.state = State::ContinuousTimeMode;
            OK
        })
    }
}

/// fmi2CompletedIntegratorStep (Model Exchange): no step events, no termination request.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn completed_integrator_step<M: Model>(
    c: sys::fmi2Component,
    _no_set_prior: sys::fmi2Boolean,
    enter_event_mode: *mut sys::fmi2Boolean,
    terminate_simulation: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::CompletedIntegratorStep, |_| {
            if enter_event_mode.is_null() || terminate_simulation.is_null() {
                return Err(Failure::error(
                    "NULL pointer argument `enterEventMode` or `terminateSimulation`",
                ));
            }
            *enter_event_mode = sys::fmi2False as sys::fmi2Boolean;
            *terminate_simulation = sys::fmi2False as sys::fmi2Boolean;
            OK
        })
    }
}

/// Which product of the block J = ∂unknowns/∂knowns the model gives a partial-derivative
/// call computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Derivative {
    /// The directional derivative J·v: `seed` one value per known, `out[i] = Σ_j J[i][j]
    /// · seed[j]` one per unknown (fmi2GetDirectionalDerivative,
    /// fmi3GetDirectionalDerivative).
    Directional,
    /// The adjoint derivative vᵀ·J: `seed` one value per unknown, `out[j] = Σ_i seed[i] ·
    /// J[i][j]` one per known (fmi3GetAdjointDerivative).
    Adjoint,
}

impl Derivative {
    /// The name of the output array in messages.
    const fn output_name(self) -> &'static str {
        match self {
            Derivative::Directional => "dvUnknown",
            Derivative::Adjoint => "sensitivity",
        }
    }
}

/// The partial derivative `kind` of the block J = ∂unknowns/∂knowns the model gives,
/// after checking that the model offers partial derivatives and that every vr is a
/// declared Real and every seed finite; a non-finite result is refused.
pub fn partial_derivative<M: Model>(
    kind: Derivative,
    model: &mut M,
    vars: &VariableTable,
    unknowns: &[u32],
    knowns: &[u32],
    seed: &[f64],
    out: &mut [f64],
) -> Result<(), Failure> {
    let j = jacobian_block(model, vars, unknowns, knowns, seed)?;
    let nk = knowns.len();
    // The index into the row-major J of output element `o` and seed element `s`.
    let entry = |o: usize, s: usize| match kind {
        Derivative::Directional => o * nk + s,
        Derivative::Adjoint => s * nk + o,
    };
    for (o, v) in out.iter_mut().enumerate() {
        *v = seed
            .iter()
            .enumerate()
            .map(|(s, &x)| j[entry(o, s)] * x)
            .sum();
    }
    check_finite_out(out, kind.output_name())
}

fn jacobian_block<M: Model>(
    model: &mut M,
    vars: &VariableTable,
    unknowns: &[u32],
    knowns: &[u32],
    seed: &[f64],
) -> Result<Vec<f64>, Failure> {
    if !M::INTERFACES.directional_derivatives {
        return Err(Failure::error(
            "not supported: providesDirectionalDerivative=false",
        ));
    }
    vars.check_get(DeclaredType::Real, unknowns)?;
    vars.check_get(DeclaredType::Real, knowns)?;
    if let Some(k) = seed.iter().position(|v| !v.is_finite()) {
        return Err(Failure::error(format!(
            "seed[{k}] = {} is not finite",
            seed[k]
        )));
    }
    let mut j = vec![0.0; unknowns.len() * knowns.len()];
    model.jacobian(unknowns, knowns, &mut j)?;
    Ok(j)
}

/// fmi2GetDirectionalDerivative: J·dvKnown for the unknowns (state derivatives and
/// outputs) and knowns (states and inputs) given.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn get_directional_derivative<M: Model>(
    c: sys::fmi2Component,
    unknown: *const u32,
    n_unknown: usize,
    known: *const u32,
    n_known: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, Func::GetDirectionalDerivative, |inst| {
            let unknowns = slice(unknown, n_unknown, "vUnknown_ref")?;
            let knowns = slice(known, n_known, "vKnown_ref")?;
            let seed = slice(dv_known, n_known, "dvKnown")?;
            let out = slice_mut(dv_unknown, n_unknown, "dvUnknown")?;
            let (model, vars) = (&mut inst.model, &inst.vars);
            let kind = Derivative::Directional;
            partial_derivative(kind, model, vars, unknowns, knowns, seed, out)?;
            OK
        })
    }
}

/// The one body behind fmi2Get{,Real,Integer,Boolean,String}Status: checks `value`,
/// then writes what `read` answers for `kind`, or returns fmi2Discard ("status kind …
/// not available`why`") when it answers None (FMI 2.0 §4.2.3).
unsafe fn status_value<M: Model, T>(
    c: sys::fmi2Component,
    func: Func,
    kind: sys::fmi2StatusKind,
    value: *mut T,
    why: &str,
    read: impl FnOnce(&Instance<M>, sys::fmi2StatusKind) -> Option<T>,
) -> sys::fmi2Status {
    unsafe {
        guard::<M>(c, func, |inst| {
            if value.is_null() {
                return Err(Failure::error("NULL pointer argument `value`"));
            }
            match read(inst, kind) {
                Some(v) => {
                    *value = v;
                    OK
                }
                None => Err(Failure {
                    status: sys::fmi2Status_fmi2Discard,
                    message: format!("status kind {kind} not available{why}"),
                }),
            }
        })
    }
}

/// fmi2GetStatus: only fmi2DoStepStatus is defined for a synchronous slave, and it is
/// only meaningful while a step is pending, so every kind returns fmi2Discard
/// (FMI 2.0 §4.2.3: "fmi2Discard if the status is not available").
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn get_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2Status,
) -> sys::fmi2Status {
    let why = " (no asynchronous steps)";
    unsafe { status_value::<M, _>(c, Func::GetStatus, kind, value, why, |_, _| None) }
}

/// fmi2GetRealStatus: fmi2LastSuccessfulTime is the FMU time; other kinds Discard.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn get_real_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut f64,
) -> sys::fmi2Status {
    unsafe {
        status_value::<M, _>(
            c,
            Func::GetRealStatus,
            kind,
            value,
            " for Real",
            |inst, k| (k == sys::fmi2StatusKind_fmi2LastSuccessfulTime).then_some(inst.time),
        )
    }
}

/// fmi2GetIntegerStatus: no Integer status kind exists in FMI 2.0 → Discard.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn get_integer_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut c_int,
) -> sys::fmi2Status {
    let why = " for Integer";
    unsafe { status_value::<M, _>(c, Func::GetIntegerStatus, kind, value, why, |_, _| None) }
}

/// fmi2GetBooleanStatus: fmi2Terminated → fmi2False (the slave never asks to stop).
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn get_boolean_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut c_int,
) -> sys::fmi2Status {
    unsafe {
        status_value::<M, _>(
            c,
            Func::GetBooleanStatus,
            kind,
            value,
            " for Boolean",
            |_, k| (k == sys::fmi2StatusKind_fmi2Terminated).then_some(sys::fmi2False as c_int),
        )
    }
}

/// fmi2GetStringStatus: fmi2PendingStatus is only meaningful for a pending step → Discard.
///
/// # Safety
/// FMI 2.0 pointer contract.
pub unsafe fn get_string_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2String,
) -> sys::fmi2Status {
    let why = " (no pending step)";
    unsafe { status_value::<M, _>(c, Func::GetStringStatus, kind, value, why, |_, _| None) }
}

/// The packaging hook: builds the model from `resource_uri` (a `file:` URI or a path)
/// and returns its modelDescription.xml, or an error message, as a heap C string in
/// `*out` (free it with [`free_string`]). Returns 0 on success, 1 on error.
///
/// # Safety
/// `resource_uri` null or NUL-terminated; `out` valid for writing.
pub unsafe fn model_description_hook<M: Model>(
    resource_uri: *const c_char,
    out: *mut *mut c_char,
) -> c_int {
    unsafe {
        model_description_hook_with::<M>(resource_uri, out, |m| Ok(m.description().to_xml_string()))
    }
}

/// The packaging hook of any version: as [`model_description_hook`], with `xml` making
/// the document from the model (or the error message).
///
/// # Safety
/// As [`model_description_hook`].
pub unsafe fn model_description_hook_with<M: Model>(
    resource_uri: *const c_char,
    out: *mut *mut c_char,
    xml: impl FnOnce(&M) -> Result<String, String>,
) -> c_int {
    if out.is_null() {
        return 1;
    }
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<String, String> {
        let dir = match unsafe { cstr_opt(resource_uri) } {
            None => None,
            Some(s) => Some(crate::uri::resource_dir_from_uri(&s).map_err(|e| e.to_string())?),
        };
        let m = M::instantiate(dir.as_deref()).map_err(|e| e.to_string())?;
        xml(&m)
    }))
    .unwrap_or_else(|p| Err(format!("internal panic: {}", panic_message(&*p))));
    let (code, s) = match r {
        Ok(s) => (0, s),
        Err(e) => (1, e),
    };
    let c = CString::new(s.replace('\0', "")).unwrap_or_default();
    unsafe { *out = c.into_raw() };
    code
}

/// Frees a string returned by [`model_description_hook`] or
/// [`model_description_hook_with`].
///
/// # Safety
/// `s` null or from `model_description_hook`.
pub unsafe fn free_string(s: *mut c_char) {
    if !s.is_null() {
        drop(unsafe { CString::from_raw(s) });
    }
}
