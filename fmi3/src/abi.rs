//! The generic bodies of the FMI 3.0 functions, one per C function, parameterized by the
//! [`Model`]. [`crate::export_fmu3!`] wraps them in `#[no_mangle] extern "C"` symbols.
//!
//! Every body runs in [`fmi2::abi::guard_with`] over an `Instance<M, Arrays>`: the same
//! pointer check, state machine ([`Func3`]), `catch_unwind`, logging and escalation as
//! FMI 2.0, and the same shared bodies (initialization, stepping, FMU states, Model
//! Exchange vectors, partial derivatives). What is FMI 3.0's own is here: the
//! instantiate functions, the typed get/set of array variables, which expand each 3.0
//! value reference into its 2.0 scalars ([`Arrays`]) and check `nValues` against them
//! before the same checked model calls, `time` as a readable variable, and the refusals
//! of what is not offered (clocks, configuration mode, event mode in Co-Simulation,
//! Scheduled Execution, output derivatives).

use std::ffi::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use fmi2::abi::{
    self as core, slice, slice_mut, Derivative, Failure, Instance, Res, StateVector, OK,
};
use fmi2::logging::{Category, Logger};
use fmi2::state::{Interface, State};
use fmi2::Model;
use fmi_sys::fmi3 as sys3;
use modeldescription::fmi3::{from_fmi2, Type3};

use crate::arrays::Arrays;
use crate::state::{snapshot_state, Func3};

/// An FMI 3.0 instance: the shared instance with the array map.
pub type Inst<M> = Instance<M, Arrays>;
type Status = sys3::fmi3Status;

/// The names of the get and set functions and of the type, for every [`Type`].
macro_rules! type_names {
    ($($t:ident),*) => {
        impl Type {
            /// The name of its get function.
            pub const fn get_name(self) -> &'static str {
                match self { $(Type::$t => concat!("fmi3Get", stringify!($t)),)* }
            }
            /// The name of its set function.
            pub const fn set_name(self) -> &'static str {
                match self { $(Type::$t => concat!("fmi3Set", stringify!($t)),)* }
            }
            /// The type's name (`Float64`).
            pub const fn name(self) -> &'static str {
                match self { $(Type::$t => stringify!($t),)* }
            }
        }
    };
}

/// [`Type`] from the names of the [`Type3`] types (the one list of them): those types
/// and `Binary`, which the description model does not model.
macro_rules! define_type {
    ($($t:ident),*) => {
        /// The FMI 3.0 value types with typed get/set functions.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Type {
            $(#[doc = concat!("`fmi3", stringify!($t), "`.")] $t,)*
            /// `fmi3Binary`.
            Binary,
        }

        type_names!($($t,)* Binary);

        impl Type {
            /// The type element of its variables in the description model (None for
            /// Binary, which it does not model).
            pub const fn type3(self) -> Option<Type3> {
                match self {
                    $(Type::$t => Some(Type3::$t),)*
                    Type::Binary => None,
                }
            }
        }
    };
}
modeldescription::with_fmi3_types!(define_type);

unsafe fn guard<M: Model>(
    c: sys3::fmi3Instance,
    func: Func3,
    body: impl FnOnce(&mut Inst<M>) -> Res<Status>,
) -> Status {
    unsafe { core::guard_with::<M, Arrays, Func3>(c, func, body) }
}

/// fmi3GetVersion.
pub fn get_version() -> *const c_char {
    sys3::fmi3Version.as_ptr() as *const c_char
}

/// The resources directory of an FMI 3.0 `resourcePath` (an absolute path, usually
/// ending in a separator); a `file:` URI is accepted too. Empty or NULL: none.
pub fn resource_dir(s: Option<&str>) -> Result<Option<PathBuf>, String> {
    let Some(s) = s.filter(|s| !s.is_empty()) else {
        return Ok(None);
    };
    if s.get(..5).is_some_and(|p| p.eq_ignore_ascii_case("file:")) {
        return fmi2::uri::resource_dir_from_uri(s)
            .map(Some)
            .map_err(|e| e.to_string());
    }
    let p = Path::new(s);
    if p.is_absolute() {
        Ok(Some(p.to_path_buf()))
    } else {
        Err(format!("resourcePath `{s}` is not an absolute path"))
    }
}

/// The FMI 3.0 description of a model and its array map.
pub fn converted<M: Model>(m: &M) -> Result<(String, Arrays), String> {
    let conv = from_fmi2(m.description())
        .map_err(|e| format!("the FMI 3.0 form of the model description: {e}"))?;
    let arrays = Arrays::new(&conv, m.description());
    Ok((conv.md.instantiation_token.clone(), arrays))
}

/// The common part of fmi3InstantiateModelExchange / fmi3InstantiateCoSimulation:
/// `refusal` is a reason found in the interface-specific arguments.
///
/// # Safety
/// String arguments null or NUL-terminated.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    func_name: &'static str,
    interface: Interface,
    instance_name: sys3::fmi3String,
    token: sys3::fmi3String,
    resource_path: sys3::fmi3String,
    logging_on: bool,
    env: sys3::fmi3InstanceEnvironment,
    log: sys3::fmi3LogMessageCallback,
    refusal: Option<String>,
) -> sys3::fmi3Instance {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let name = unsafe { core::cstr_opt(instance_name) }.unwrap_or_default();
        let logger = Logger::new_fmi3(log, env, &name, logging_on);
        let fail = |msg: String| {
            logger.log(
                sys3::fmi3Status_fmi3Error,
                Category::StatusError,
                &format!("{func_name}: {msg}"),
            );
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return fail("instanceName is NULL or empty".into());
        }
        if interface == Interface::ModelExchange && !M::INTERFACES.model_exchange {
            return fail(format!(
                "{} does not offer Model Exchange (a Co-Simulation FMU only)",
                M::IDENTITY.model_identifier
            ));
        }
        if let Some(r) = refusal {
            return fail(r);
        }
        let Some(host_token) = (unsafe { core::cstr_opt(token) }) else {
            return fail("instantiationToken is NULL".into());
        };
        let res_dir = match resource_dir(unsafe { core::cstr_opt(resource_path) }.as_deref()) {
            Ok(d) => d,
            Err(e) => return fail(e),
        };
        let spec = core::InstanceSpec {
            func_name,
            token_name: "instantiationToken",
            logger,
            interface,
            host_token,
            res_dir,
            snapshot_states: snapshot_state,
        };
        core::create_instance::<M, Arrays>(spec, converted::<M>)
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// fmi3InstantiateScheduledExecution: not offered; logs why and returns NULL.
///
/// # Safety
/// String arguments null or NUL-terminated.
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    instance_name: sys3::fmi3String,
    env: sys3::fmi3InstanceEnvironment,
    log: sys3::fmi3LogMessageCallback,
) -> sys3::fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let name = unsafe { core::cstr_opt(instance_name) }.unwrap_or_default();
        Logger::new_fmi3(log, env, &name, false).log(
            sys3::fmi3Status_fmi3Error,
            Category::StatusError,
            &format!(
                "fmi3InstantiateScheduledExecution: {} does not offer Scheduled Execution",
                M::IDENTITY.model_identifier
            ),
        );
    }));
    std::ptr::null_mut()
}

/// fmi3FreeInstance.
///
/// # Safety
/// `c` null or a live instance of `M`.
pub unsafe fn free_instance<M: Model>(c: sys3::fmi3Instance) {
    unsafe { core::free_instance_with::<M, Arrays, Func3>(c, Func3::FreeInstance) }
}

/// fmi3SetDebugLogging.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn set_debug_logging<M: Model>(
    c: sys3::fmi3Instance,
    on: bool,
    n: usize,
    categories: *const sys3::fmi3String,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::SetDebugLogging, |inst| {
            core::set_debug_logging_body(inst, on, n, categories)
        })
    }
}

/// fmi3EnterInitializationMode: the experiment (as fmi2SetupExperiment), then
/// initialization mode.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: sys3::fmi3Instance,
    tol_defined: bool,
    tol: f64,
    start: f64,
    stop_defined: bool,
    stop: f64,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::EnterInitializationMode, |inst| {
            let stop = stop_defined.then_some(stop);
            core::setup_experiment_body(inst, tol_defined.then_some(tol), start, stop)?;
            core::enter_initialization_body(inst)
        })
    }
}

/// fmi3ExitInitializationMode: Co-Simulation enters StepMode, Model Exchange EventMode.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn exit_initialization_mode<M: Model>(c: sys3::fmi3Instance) -> Status {
    unsafe {
        guard::<M>(c, Func3::ExitInitializationMode, |inst| {
            let next = match inst.interface() {
                Interface::CoSimulation => State::StepMode,
                Interface::ModelExchange => State::EventMode,
            };
            core::exit_initialization_body(inst, next)
        })
    }
}

/// A mode change without model work (fmi3EnterEventMode, fmi3Terminate,
/// fmi3EnterContinuousTimeMode).
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn enter_state<M: Model>(c: sys3::fmi3Instance, func: Func3, next: State) -> Status {
    unsafe {
        guard::<M>(c, func, |inst| {
            inst.set_state(next);
            OK
        })
    }
}

/// fmi3Reset.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn reset<M: Model>(c: sys3::fmi3Instance) -> Status {
    unsafe { guard::<M>(c, Func3::Reset, core::reset_body) }
}

/// A function that is not offered: logs `why`, fmi3Error.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn refuse<M: Model>(c: sys3::fmi3Instance, func: Func3, why: &str) -> Status {
    unsafe {
        guard::<M>(c, func, |_| {
            Err(Failure::error(format!("not supported: {why}")))
        })
    }
}

/// Expands 3.0 value references of type `ty` into their 2.0 scalars (None for `time`),
/// checking that each is declared with `ty` and that they hold `n_values` values.
fn expand(arrays: &Arrays, ty: Type, vrs: &[u32], n_values: usize) -> Res<Vec<Option<u32>>> {
    let mut out = Vec::with_capacity(n_values);
    for &vr in vrs {
        let none = if ty.type3().is_some_and(|t| arrays.declares(t)) {
            String::new()
        } else {
            format!(" (this FMU declares no {} variables)", ty.name())
        };
        let Some(v) = arrays.get(vr) else {
            return Err(Failure::error(format!(
                "unknown value reference {vr}{none}"
            )));
        };
        if Some(v.ty) != ty.type3() {
            return Err(Failure::error(format!(
                "`{}` (vr {vr}) is a {} variable, not {}{none}",
                v.name,
                v.ty.as_str(),
                ty.name()
            )));
        }
        if Arrays::is_time(vr) {
            out.push(None);
        } else {
            out.extend(v.scalars.iter().map(|&s| Some(s)));
        }
    }
    if out.len() != n_values {
        return Err(Failure::error(format!(
            "nValues = {n_values}, but the {} value references hold {} values",
            vrs.len(),
            out.len()
        )));
    }
    Ok(out)
}

/// The 2.0 scalars of a get or set of type `ty` ([`expand`] of the `nvr` value references
/// at `vr`, holding `n_values` values); None for an empty call (`nvr = nValues = 0`:
/// fmi3OK, nothing read or written).
///
/// # Safety
/// `vr` null or valid for `nvr` reads.
unsafe fn call_scalars(
    arrays: &Arrays,
    ty: Type,
    vr: *const u32,
    nvr: usize,
    n_values: usize,
) -> Res<Option<Vec<Option<u32>>>> {
    if nvr == 0 && n_values == 0 {
        return Ok(None);
    }
    let vrs = unsafe { slice(vr, nvr, "valueReferences") }?;
    expand(arrays, ty, vrs, n_values).map(Some)
}

fn time_not_settable() -> Failure {
    Failure::error("`time` (vr 0) is the independent variable: fmi3SetTime and fmi3DoStep move it")
}

/// The 2.0 type behind a 3.0 type with values that cross unchanged (`C` the same
/// element type).
trait Direct: fmi2::abi::BaseType {
    const T: Type;
    /// A placeholder value (overwritten before it reaches the host).
    fn zero() -> Self::C;
    /// The value of `time` (only a Float64 variable can be `time`).
    fn time(t: f64) -> Self::C;
}
impl Direct for fmi2::abi::Real {
    const T: Type = Type::Float64;
    fn zero() -> f64 {
        0.0
    }
    fn time(t: f64) -> f64 {
        t
    }
}
impl Direct for fmi2::abi::Integer {
    const T: Type = Type::Int32;
    fn zero() -> c_int {
        0
    }
    fn time(_: f64) -> c_int {
        0
    }
}
impl Direct for fmi2::abi::Str {
    const T: Type = Type::String;
    fn zero() -> *const c_char {
        std::ptr::null()
    }
    fn time(_: f64) -> *const c_char {
        std::ptr::null()
    }
}

/// fmi3GetFloat64 / fmi3GetInt32 / fmi3GetString (`T` = the 2.0 type, see `Direct`).
///
/// # Safety
/// FMI 3.0 pointer contract.
#[allow(private_bounds)]
pub unsafe fn get<M: Model, T: Direct>(
    c: sys3::fmi3Instance,
    vr: *const u32,
    nvr: usize,
    values: *mut T::C,
    n_values: usize,
) -> Status
where
    T::C: Copy,
{
    unsafe {
        guard::<M>(c, Func3::Get(T::T), |inst| {
            let Some(scalars) = call_scalars(inst.ext(), T::T, vr, nvr, n_values)? else {
                return OK;
            };
            let out = slice_mut(values, n_values, "values")?;
            let model_vrs: Vec<u32> = scalars.iter().flatten().copied().collect();
            let mut tmp = vec![T::zero(); model_vrs.len()];
            if !model_vrs.is_empty() {
                core::get_checked::<M, Arrays, T>(inst, &model_vrs, &mut tmp)?;
            }
            let mut it = tmp.into_iter();
            let time = inst.time();
            for (o, s) in out.iter_mut().zip(&scalars) {
                *o = match s {
                    Some(_) => it.next().unwrap_or_else(T::zero),
                    None => T::time(time),
                };
            }
            OK
        })
    }
}

/// fmi3SetFloat64 / fmi3SetInt32 / fmi3SetString.
///
/// # Safety
/// FMI 3.0 pointer contract.
#[allow(private_bounds)]
pub unsafe fn set<M: Model, T: Direct>(
    c: sys3::fmi3Instance,
    vr: *const u32,
    nvr: usize,
    values: *const T::C,
    n_values: usize,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::Set(T::T), |inst| {
            let Some(scalars) = call_scalars(inst.ext(), T::T, vr, nvr, n_values)? else {
                return OK;
            };
            let vals = slice(values, n_values, "values")?;
            let model_vrs = scalars
                .iter()
                .map(|s| s.ok_or_else(time_not_settable))
                .collect::<Res<Vec<u32>>>()?;
            core::set_checked::<M, Arrays, T>(inst, &model_vrs, vals)
        })
    }
}

/// fmi3GetBoolean (the model's Booleans through the 2.0 type, as C `bool`).
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn get_boolean<M: Model>(
    c: sys3::fmi3Instance,
    vr: *const u32,
    nvr: usize,
    values: *mut bool,
    n_values: usize,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::Get(Type::Boolean), |inst| {
            let Some(scalars) = call_scalars(inst.ext(), Type::Boolean, vr, nvr, n_values)? else {
                return OK;
            };
            let out = slice_mut(values, n_values, "values")?;
            let model_vrs: Vec<u32> = scalars.iter().flatten().copied().collect();
            let mut tmp = vec![0 as c_int; model_vrs.len()];
            core::get_checked::<M, Arrays, fmi2::abi::Boolean>(inst, &model_vrs, &mut tmp)?;
            for (o, v) in out.iter_mut().zip(tmp) {
                *o = v != 0;
            }
            OK
        })
    }
}

/// fmi3SetBoolean.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn set_boolean<M: Model>(
    c: sys3::fmi3Instance,
    vr: *const u32,
    nvr: usize,
    values: *const bool,
    n_values: usize,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::Set(Type::Boolean), |inst| {
            let Some(scalars) = call_scalars(inst.ext(), Type::Boolean, vr, nvr, n_values)? else {
                return OK;
            };
            let vals: Vec<c_int> = slice(values as *const u8, n_values, "values")?
                .iter()
                .map(|&b| c_int::from(b != 0))
                .collect();
            let model_vrs: Vec<u32> = scalars.iter().flatten().copied().collect();
            core::set_checked::<M, Arrays, fmi2::abi::Boolean>(inst, &model_vrs, &vals)
        })
    }
}

/// A get or set of a type no variable has (Float32, Int8 … UInt64, Binary): an empty
/// call is fmi3OK, any value reference is refused naming what it is.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn undeclared<M: Model>(
    c: sys3::fmi3Instance,
    func: Func3,
    ty: Type,
    vr: *const u32,
    nvr: usize,
    n_values: usize,
) -> Status {
    unsafe {
        guard::<M>(c, func, |inst| {
            if call_scalars(inst.ext(), ty, vr, nvr, n_values)?.is_none() {
                return OK;
            }
            Err(Failure::error(format!(
                "{} variables are not implemented by this layer",
                ty.name()
            )))
        })
    }
}

/// The clock functions (fmi3GetClock, fmi3SetClock, intervals and shifts): the FMU
/// declares no clocks; an empty call is fmi3OK, any value reference is refused.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn no_clocks<M: Model>(
    c: sys3::fmi3Instance,
    func: Func3,
    vr: *const u32,
    nvr: usize,
) -> Status {
    unsafe {
        guard::<M>(c, func, |_| {
            if nvr == 0 {
                return OK;
            }
            let vrs = slice(vr, nvr, "valueReferences")?;
            Err(Failure::error(format!(
                "vr {} is not a clock: this FMU declares no clocks",
                vrs[0]
            )))
        })
    }
}

/// fmi3GetNumberOfVariableDependencies.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn get_number_of_variable_dependencies<M: Model>(
    c: sys3::fmi3Instance,
    vr: u32,
    n: *mut usize,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::GetNumberOfVariableDependencies, |inst| {
            if n.is_null() {
                return Err(Failure::error("NULL pointer argument `nDependencies`"));
            }
            *n = inst.ext().dependencies(vr).map_err(Failure::error)?.len();
            OK
        })
    }
}

/// fmi3GetVariableDependencies: per element, from the 2.0 ModelStructure.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn get_variable_dependencies<M: Model>(
    c: sys3::fmi3Instance,
    dependent: u32,
    element_of_dependent: *mut usize,
    independents: *mut u32,
    element_of_independents: *mut usize,
    kinds: *mut sys3::fmi3DependencyKind,
    n: usize,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::GetVariableDependencies, |inst| {
            let deps = inst.ext().dependencies(dependent).map_err(Failure::error)?;
            if n != deps.len() {
                return Err(Failure::error(format!(
                    "nDependencies = {n}, the variable has {} dependencies",
                    deps.len()
                )));
            }
            let ed = slice_mut(element_of_dependent, n, "elementIndicesOfDependent")?;
            let ind = slice_mut(independents, n, "independents")?;
            let ei = slice_mut(element_of_independents, n, "elementIndicesOfIndependents")?;
            let k = slice_mut(kinds, n, "dependencyKinds")?;
            for (j, d) in deps.iter().enumerate() {
                ed[j] = d.element_of_dependent;
                ind[j] = d.independent;
                ei[j] = d.element_of_independent;
                k[j] = d.kind;
            }
            OK
        })
    }
}

/// fmi3GetFMUState.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn get_fmu_state<M: Model>(c: sys3::fmi3Instance, s: *mut sys3::fmi3FMUState) -> Status {
    unsafe { guard::<M>(c, Func3::GetFMUState, |i| core::get_fmu_state_body(i, s)) }
}

/// fmi3SetFMUState.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn set_fmu_state<M: Model>(c: sys3::fmi3Instance, s: sys3::fmi3FMUState) -> Status {
    unsafe { guard::<M>(c, Func3::SetFMUState, |i| core::set_fmu_state_body(i, s)) }
}

/// fmi3FreeFMUState.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn free_fmu_state<M: Model>(
    c: sys3::fmi3Instance,
    s: *mut sys3::fmi3FMUState,
) -> Status {
    unsafe { guard::<M>(c, Func3::FreeFMUState, |i| core::free_fmu_state_body(i, s)) }
}

/// fmi3SerializedFMUStateSize.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: sys3::fmi3Instance,
    s: sys3::fmi3FMUState,
    size: *mut usize,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::SerializedFMUStateSize, |i| {
            core::serialized_fmu_state_size_body(i, s, size)
        })
    }
}

/// fmi3SerializeFMUState.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: sys3::fmi3Instance,
    s: sys3::fmi3FMUState,
    bytes: *mut u8,
    size: usize,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::SerializeFMUState, |i| {
            core::serialize_fmu_state_body(i, s, bytes, size)
        })
    }
}

/// fmi3DeserializeFMUState.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: sys3::fmi3Instance,
    bytes: *const u8,
    size: usize,
    s: *mut sys3::fmi3FMUState,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::DeserializeFMUState, |i| {
            core::deserialize_fmu_state_body(i, bytes, size, s)
        })
    }
}

/// Expands Float64 value references (not `time`) into 2.0 scalars.
fn expand_float(arrays: &Arrays, vrs: &[u32], what: &str) -> Res<Vec<u32>> {
    let mut out = Vec::new();
    for &vr in vrs {
        match arrays.get(vr) {
            Some(v) if v.ty == Type3::Float64 && !Arrays::is_time(vr) => {
                out.extend_from_slice(&v.scalars)
            }
            Some(v) => {
                return Err(Failure::error(format!(
                    "{what}: `{}` (vr {vr}) is not a continuous Float64 state, derivative, \
                     input or output",
                    v.name
                )))
            }
            None => {
                return Err(Failure::error(format!(
                    "{what}: unknown value reference {vr}"
                )))
            }
        }
    }
    Ok(out)
}

/// fmi3GetDirectionalDerivative (`kind` [`Derivative::Directional`]: sensitivity =
/// J·seed, one value per element of the unknowns) and fmi3GetAdjointDerivative
/// ([`Derivative::Adjoint`]: sensitivity = seedᵀ·J, one value per element of the
/// knowns), J the model's block ∂unknowns/∂knowns over the elements.
///
/// # Safety
/// FMI 3.0 pointer contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn partial_derivative<M: Model>(
    c: sys3::fmi3Instance,
    kind: Derivative,
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> Status {
    let func = match kind {
        Derivative::Directional => Func3::GetDirectionalDerivative,
        Derivative::Adjoint => Func3::GetAdjointDerivative,
    };
    unsafe {
        guard::<M>(c, func, |inst| {
            let u = expand_float(
                inst.ext(),
                slice(unknowns, n_unknowns, "unknowns")?,
                "unknowns",
            )?;
            let k = expand_float(inst.ext(), slice(knowns, n_knowns, "knowns")?, "knowns")?;
            let (n_in, n_out) = match kind {
                Derivative::Directional => (k.len(), u.len()),
                Derivative::Adjoint => (u.len(), k.len()),
            };
            if n_seed != n_in || n_sensitivity != n_out {
                return Err(Failure::error(format!(
                    "nSeed = {n_seed} and nSensitivity = {n_sensitivity}, the unknowns have \
                     {} and the knowns {} elements (expected nSeed = {n_in}, nSensitivity = \
                     {n_out})",
                    u.len(),
                    k.len()
                )));
            }
            let seed = slice(seed, n_seed, "seed")?;
            let out = slice_mut(sensitivity, n_sensitivity, "sensitivity")?;
            let (model, vars) = inst.model_and_variables();
            core::partial_derivative(kind, model, vars, &u, &k, seed, out)?;
            OK
        })
    }
}

/// fmi3UpdateDiscreteStates: no discrete states, no time events, nothing changes.
///
/// # Safety
/// FMI 3.0 pointer contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: Model>(
    c: sys3::fmi3Instance,
    need_update: *mut bool,
    terminate: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_defined: *mut bool,
    next_time: *mut f64,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::UpdateDiscreteStates, |_| {
            let flags = [
                need_update,
                terminate,
                nominals_changed,
                values_changed,
                next_defined,
            ];
            if flags.iter().any(|p| p.is_null()) || next_time.is_null() {
                return Err(Failure::error("NULL pointer among the output arguments"));
            }
            for p in flags {
                *p = false;
            }
            *next_time = 0.0;
            OK
        })
    }
}

/// fmi3CompletedIntegratorStep: no step events, no termination request.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn completed_integrator_step<M: Model>(
    c: sys3::fmi3Instance,
    enter_event_mode: *mut bool,
    terminate: *mut bool,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::CompletedIntegratorStep, |_| {
            if enter_event_mode.is_null() || terminate.is_null() {
                return Err(Failure::error(
                    "NULL pointer argument `enterEventMode` or `terminateSimulation`",
                ));
            }
            *enter_event_mode = false;
            *terminate = false;
            OK
        })
    }
}

/// fmi3SetTime (Model Exchange).
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn set_time<M: Model>(c: sys3::fmi3Instance, t: f64) -> Status {
    unsafe { guard::<M>(c, Func3::SetTime, |i| core::set_time_body(i, t)) }
}

/// fmi3SetContinuousStates (Model Exchange).
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn set_continuous_states<M: Model>(
    c: sys3::fmi3Instance,
    x: *const f64,
    nx: usize,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::SetContinuousStates, |i| {
            core::set_continuous_states_body(i, x, nx)
        })
    }
}

/// fmi3GetContinuousStates, fmi3GetContinuousStateDerivatives and
/// fmi3GetNominalsOfContinuousStates (Model Exchange), by `vector`.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn state_vector<M: Model>(
    c: sys3::fmi3Instance,
    vector: StateVector,
    out: *mut f64,
    n: usize,
) -> Status {
    let (func, what) = match vector {
        StateVector::States => (Func3::GetContinuousStates, "continuousStates"),
        StateVector::Derivatives => (Func3::GetContinuousStateDerivatives, "derivatives"),
        StateVector::Nominals => (Func3::GetNominalsOfContinuousStates, "nominals"),
    };
    unsafe {
        guard::<M>(c, func, |inst| {
            core::state_vector_body(inst, vector, out, n, what)
        })
    }
}

/// fmi3GetEventIndicators (Model Exchange): there are none, so only n = 0.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn get_event_indicators<M: Model>(c: sys3::fmi3Instance, n: usize) -> Status {
    unsafe {
        guard::<M>(c, Func3::GetEventIndicators, |_| {
            if n != 0 {
                return Err(Failure::error(format!(
                    "nEventIndicators = {n}: the model has no event indicators"
                )));
            }
            OK
        })
    }
}

/// fmi3GetNumberOfEventIndicators (0) and fmi3GetNumberOfContinuousStates, by `func`.
///
/// # Safety
/// FMI 3.0 pointer contract.
pub unsafe fn get_count<M: Model>(c: sys3::fmi3Instance, func: Func3, n: *mut usize) -> Status {
    unsafe {
        guard::<M>(c, func, |inst| {
            if n.is_null() {
                return Err(Failure::error("NULL pointer argument"));
            }
            *n = if func == Func3::GetNumberOfContinuousStates {
                inst.model().continuous_state_count()
            } else {
                0
            };
            OK
        })
    }
}

/// fmi3DoStep: the shared step body; never an event, an early return or a
/// termination request, `lastSuccessfulTime` the FMU's time after the step.
///
/// # Safety
/// FMI 3.0 pointer contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: sys3::fmi3Instance,
    t: f64,
    h: f64,
    event_handling_needed: *mut bool,
    terminate: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Status {
    unsafe {
        guard::<M>(c, Func3::DoStep, |inst| {
            if event_handling_needed.is_null()
                || terminate.is_null()
                || early_return.is_null()
                || last_successful_time.is_null()
            {
                return Err(Failure::error("NULL pointer among the output arguments"));
            }
            let status = core::do_step_body(inst, t, h)?;
            *event_handling_needed = false;
            *terminate = false;
            *early_return = false;
            *last_successful_time = inst.time();
            Ok(status)
        })
    }
}

/// The packaging hook for FMI 3.0: the 3.0 modelDescription.xml for the given resources
/// (see [`fmi2::abi::model_description_hook`]; same contract, 3.0 output).
///
/// # Safety
/// `res` null or NUL-terminated; `out` valid for writing.
pub unsafe fn model_description_hook<M: Model>(res: *const c_char, out: *mut *mut c_char) -> c_int {
    unsafe {
        core::model_description_hook_with::<M>(res, out, |m| {
            from_fmi2(m.description())
                .map(|c| c.md.to_xml_string())
                .map_err(|e| e.to_string())
        })
    }
}
