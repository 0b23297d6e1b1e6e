//! The `export_fmu3!` macro: defines every FMI 3.0 C symbol a Co-Simulation and Model
//! Exchange FMU exports (common, Co-Simulation, Model Exchange, and the Scheduled
//! Execution and clock functions, which refuse) plus the FMI 3.0 packaging hooks, for
//! one [`fmi2::Model`] type. Each symbol is type-checked against the `fmi-sys`
//! function-pointer type of the standard's header.

/// Defines the FMI 3.0 C ABI for `$model` (see the module doc). Call it once, in the
/// FMU's thin FMI 3.0 cdylib crate, whose name must be `$model`'s
/// [`fmi2::FmuIdentity::cdylib3_crate`] (checked at compile time), so the FMI 2.0 and
/// 3.0 libraries stay separate and the exporter finds each.
#[macro_export]
macro_rules! export_fmu3 {
    ($model:ty) => {
        // The FMI names are the standard's (non_snake_case). Each function's safety
        // contract is FMI 3.0's for its C namesake; the `abi` function checks the
        // importer's pointers.
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        mod __fmi3_export {
            use super::*;
            use ::std::ffi::c_char;
            use $crate::abi::{self, Type};
            use $crate::state::Func3;
            use $crate::sys;
            use ::fmi2::state::{Interface, State};
            type M = $model;

            const _: () = assert!(
                <M as ::fmi2::Model>::IDENTITY.is_cdylib3_crate(env!("CARGO_CRATE_NAME")),
                "export_fmu3!: this crate's name differs from the model's IDENTITY.cdylib3_crate()"
            );

            /// `fmi3GetVersion`: returns "3.0", the FMI version this library implements.
            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                abi::get_version()
            }
            /// `fmi3SetDebugLogging`: switches log categories on or off.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(c: sys::fmi3Instance, on: bool, n: usize, cats: *const sys::fmi3String) -> sys::fmi3Status {
                unsafe { abi::set_debug_logging::<M>(c, on, n, cats) }
            }
            /// `fmi3InstantiateModelExchange`: creates a Model Exchange instance (if the model offers it), checking the instantiation token and reading the resources.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(name: sys::fmi3String, token: sys::fmi3String, res: sys::fmi3String, _visible: bool, logging_on: bool, env: sys::fmi3InstanceEnvironment, log: sys::fmi3LogMessageCallback) -> sys::fmi3Instance {
                unsafe { abi::instantiate::<M>("fmi3InstantiateModelExchange", Interface::ModelExchange, name, token, res, logging_on, env, log, None) }
            }
            /// `fmi3InstantiateCoSimulation`: creates a Co-Simulation instance (no event mode, no intermediate updates), checking the instantiation token and reading the resources.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(name: sys::fmi3String, token: sys::fmi3String, res: sys::fmi3String, _visible: bool, logging_on: bool, event_mode_used: bool, _early_return_allowed: bool, _required: *const sys::fmi3ValueReference, n_required: usize, env: sys::fmi3InstanceEnvironment, log: sys::fmi3LogMessageCallback, _intermediate: sys::fmi3IntermediateUpdateCallback) -> sys::fmi3Instance {
                let refusal = if event_mode_used {
                    Some("eventModeUsed = true: this FMU has no event mode in Co-Simulation (hasEventMode=false)".to_string())
                } else if n_required != 0 {
                    Some(format!("{n_required} required intermediate variables: this FMU provides no intermediate update"))
                } else {
                    None
                };
                unsafe { abi::instantiate::<M>("fmi3InstantiateCoSimulation", Interface::CoSimulation, name, token, res, logging_on, env, log, refusal) }
            }
            /// `fmi3InstantiateScheduledExecution`: not offered: logs why and returns NULL.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(name: sys::fmi3String, _token: sys::fmi3String, _res: sys::fmi3String, _visible: bool, _logging_on: bool, env: sys::fmi3InstanceEnvironment, log: sys::fmi3LogMessageCallback, _clock: sys::fmi3ClockUpdateCallback, _lock: sys::fmi3LockPreemptionCallback, _unlock: sys::fmi3UnlockPreemptionCallback) -> sys::fmi3Instance {
                unsafe { abi::instantiate_scheduled_execution::<M>(name, env, log) }
            }
            /// `fmi3FreeInstance`: releases the instance and everything it owns.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(c: sys::fmi3Instance) {
                unsafe { abi::free_instance::<M>(c) }
            }
            /// `fmi3EnterInitializationMode`: sets the experiment (tolerance, start and stop time) and starts initialization.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(c: sys::fmi3Instance, tol_def: bool, tol: f64, start: f64, stop_def: bool, stop: f64) -> sys::fmi3Status {
                unsafe { abi::enter_initialization_mode::<M>(c, tol_def, tol, start, stop_def, stop) }
            }
            /// `fmi3ExitInitializationMode`: ends initialization: the model is built (StepMode or EventMode).
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { abi::exit_initialization_mode::<M>(c) }
            }
            /// `fmi3EnterEventMode`: (Model Exchange) from continuous-time to event mode.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { abi::enter_state::<M>(c, Func3::EnterEventMode, State::EventMode) }
            }
            /// `fmi3Terminate`: ends the simulation run; values can still be read.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Terminate(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { abi::enter_state::<M>(c, Func3::Terminate, State::Terminated) }
            }
            /// `fmi3Reset`: returns the instance to the state right after instantiation.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Reset(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { abi::reset::<M>(c) }
            }
            /// `fmi3GetFloat32`: no Float32 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat32(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3Float32, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Get(Type::Float32), Type::Float32, vr, nvr, nv) }
            }
            /// `fmi3SetFloat32`: no Float32 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat32(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3Float32, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Set(Type::Float32), Type::Float32, vr, nvr, nv) }
            }
            /// `fmi3GetFloat64`: reads Float64 variables (arrays element by element in row-major order).
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat64(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3Float64, nv: usize) -> sys::fmi3Status {
                unsafe { abi::get::<M, fmi2::abi::Real>(c, vr, nvr, v, nv) }
            }
            /// `fmi3SetFloat64`: writes Float64 variables (arrays element by element in row-major order).
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat64(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3Float64, nv: usize) -> sys::fmi3Status {
                unsafe { abi::set::<M, fmi2::abi::Real>(c, vr, nvr, v, nv) }
            }
            /// `fmi3GetInt8`: no Int8 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt8(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3Int8, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Get(Type::Int8), Type::Int8, vr, nvr, nv) }
            }
            /// `fmi3SetInt8`: no Int8 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt8(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3Int8, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Set(Type::Int8), Type::Int8, vr, nvr, nv) }
            }
            /// `fmi3GetUInt8`: no UInt8 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt8(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3UInt8, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Get(Type::UInt8), Type::UInt8, vr, nvr, nv) }
            }
            /// `fmi3SetUInt8`: no UInt8 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt8(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3UInt8, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Set(Type::UInt8), Type::UInt8, vr, nvr, nv) }
            }
            /// `fmi3GetInt16`: no Int16 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt16(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3Int16, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Get(Type::Int16), Type::Int16, vr, nvr, nv) }
            }
            /// `fmi3SetInt16`: no Int16 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt16(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3Int16, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Set(Type::Int16), Type::Int16, vr, nvr, nv) }
            }
            /// `fmi3GetUInt16`: no UInt16 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt16(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3UInt16, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Get(Type::UInt16), Type::UInt16, vr, nvr, nv) }
            }
            /// `fmi3SetUInt16`: no UInt16 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt16(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3UInt16, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Set(Type::UInt16), Type::UInt16, vr, nvr, nv) }
            }
            /// `fmi3GetInt32`: reads Int32 variables (arrays element by element in row-major order).
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt32(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3Int32, nv: usize) -> sys::fmi3Status {
                unsafe { abi::get::<M, fmi2::abi::Integer>(c, vr, nvr, v, nv) }
            }
            /// `fmi3SetInt32`: writes Int32 variables (arrays element by element in row-major order).
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt32(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3Int32, nv: usize) -> sys::fmi3Status {
                unsafe { abi::set::<M, fmi2::abi::Integer>(c, vr, nvr, v, nv) }
            }
            /// `fmi3GetUInt32`: no UInt32 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt32(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3UInt32, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Get(Type::UInt32), Type::UInt32, vr, nvr, nv) }
            }
            /// `fmi3SetUInt32`: no UInt32 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt32(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3UInt32, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Set(Type::UInt32), Type::UInt32, vr, nvr, nv) }
            }
            /// `fmi3GetInt64`: no Int64 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt64(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3Int64, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Get(Type::Int64), Type::Int64, vr, nvr, nv) }
            }
            /// `fmi3SetInt64`: no Int64 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt64(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3Int64, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Set(Type::Int64), Type::Int64, vr, nvr, nv) }
            }
            /// `fmi3GetUInt64`: no UInt64 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetUInt64(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3UInt64, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Get(Type::UInt64), Type::UInt64, vr, nvr, nv) }
            }
            /// `fmi3SetUInt64`: no UInt64 variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetUInt64(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3UInt64, nv: usize) -> sys::fmi3Status {
                let _ = v; unsafe { abi::undeclared::<M>(c, Func3::Set(Type::UInt64), Type::UInt64, vr, nvr, nv) }
            }
            /// `fmi3GetBoolean`: reads Boolean variables.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBoolean(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3Boolean, nv: usize) -> sys::fmi3Status {
                unsafe { abi::get_boolean::<M>(c, vr, nvr, v, nv) }
            }
            /// `fmi3SetBoolean`: writes Boolean variables.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBoolean(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3Boolean, nv: usize) -> sys::fmi3Status {
                unsafe { abi::set_boolean::<M>(c, vr, nvr, v, nv) }
            }
            /// `fmi3GetString`: reads String variables (arrays element by element in row-major order).
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetString(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *mut sys::fmi3String, nv: usize) -> sys::fmi3Status {
                unsafe { abi::get::<M, fmi2::abi::Str>(c, vr, nvr, v, nv) }
            }
            /// `fmi3SetString`: writes String variables (arrays element by element in row-major order).
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetString(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, v: *const sys::fmi3String, nv: usize) -> sys::fmi3Status {
                unsafe { abi::set::<M, fmi2::abi::Str>(c, vr, nvr, v, nv) }
            }
            /// `fmi3GetBinary`: no Binary variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBinary(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _sizes: *mut usize, _v: *mut sys::fmi3Binary, nv: usize) -> sys::fmi3Status {
                unsafe { abi::undeclared::<M>(c, Func3::Get(Type::Binary), Type::Binary, vr, nvr, nv) }
            }
            /// `fmi3SetBinary`: no Binary variables are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBinary(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _sizes: *const usize, _v: *const sys::fmi3Binary, nv: usize) -> sys::fmi3Status {
                unsafe { abi::undeclared::<M>(c, Func3::Set(Type::Binary), Type::Binary, vr, nvr, nv) }
            }
            /// `fmi3GetClock`: no clocks are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetClock(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _v: *mut sys::fmi3Clock) -> sys::fmi3Status {
                unsafe { abi::no_clocks::<M>(c, Func3::GetClock, vr, nvr) }
            }
            /// `fmi3SetClock`: no clocks are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetClock(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _v: *const sys::fmi3Clock) -> sys::fmi3Status {
                unsafe { abi::no_clocks::<M>(c, Func3::SetClock, vr, nvr) }
            }
            /// `fmi3GetNumberOfVariableDependencies`: the number of element dependencies of an output or state derivative.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(c: sys::fmi3Instance, vr: sys::fmi3ValueReference, n: *mut usize) -> sys::fmi3Status {
                unsafe { abi::get_number_of_variable_dependencies::<M>(c, vr, n) }
            }
            /// `fmi3GetVariableDependencies`: the element dependencies of an output or state derivative.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(c: sys::fmi3Instance, dep: sys::fmi3ValueReference, ed: *mut usize, ind: *mut sys::fmi3ValueReference, ei: *mut usize, kinds: *mut sys::fmi3DependencyKind, n: usize) -> sys::fmi3Status {
                unsafe { abi::get_variable_dependencies::<M>(c, dep, ed, ind, ei, kinds, n) }
            }
            /// `fmi3GetFMUState`: takes a snapshot of the instance's state.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(c: sys::fmi3Instance, s: *mut sys::fmi3FMUState) -> sys::fmi3Status {
                unsafe { abi::get_fmu_state::<M>(c, s) }
            }
            /// `fmi3SetFMUState`: restores a snapshot taken by fmi3GetFMUState.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(c: sys::fmi3Instance, s: sys::fmi3FMUState) -> sys::fmi3Status {
                unsafe { abi::set_fmu_state::<M>(c, s) }
            }
            /// `fmi3FreeFMUState`: releases a snapshot.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: sys::fmi3Instance, s: *mut sys::fmi3FMUState) -> sys::fmi3Status {
                unsafe { abi::free_fmu_state::<M>(c, s) }
            }
            /// `fmi3SerializedFMUStateSize`: the byte size of a snapshot's serialized form.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: sys::fmi3Instance, s: sys::fmi3FMUState, size: *mut usize) -> sys::fmi3Status {
                unsafe { abi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            /// `fmi3SerializeFMUState`: writes a snapshot into the importer's byte buffer.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(c: sys::fmi3Instance, s: sys::fmi3FMUState, b: *mut sys::fmi3Byte, size: usize) -> sys::fmi3Status {
                unsafe { abi::serialize_fmu_state::<M>(c, s, b, size) }
            }
            /// `fmi3DeserializeFMUState`: rebuilds a snapshot from serialized bytes.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(c: sys::fmi3Instance, b: *const sys::fmi3Byte, size: usize, s: *mut sys::fmi3FMUState) -> sys::fmi3Status {
                unsafe { abi::deserialize_fmu_state::<M>(c, b, size, s) }
            }
            /// `fmi3GetDirectionalDerivative`: J·seed of the exact Jacobian blocks, if the model offers them.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(c: sys::fmi3Instance, u: *const sys::fmi3ValueReference, nu: usize, k: *const sys::fmi3ValueReference, nk: usize, seed: *const f64, ns: usize, out: *mut f64, no: usize) -> sys::fmi3Status {
                unsafe { abi::partial_derivative::<M>(c, ::fmi2::abi::Derivative::Directional, u, nu, k, nk, seed, ns, out, no) }
            }
            /// `fmi3GetAdjointDerivative`: seedᵀ·J of the same blocks, if the model offers them.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(c: sys::fmi3Instance, u: *const sys::fmi3ValueReference, nu: usize, k: *const sys::fmi3ValueReference, nk: usize, seed: *const f64, ns: usize, out: *mut f64, no: usize) -> sys::fmi3Status {
                unsafe { abi::partial_derivative::<M>(c, ::fmi2::abi::Derivative::Adjoint, u, nu, k, nk, seed, ns, out, no) }
            }
            /// `fmi3EnterConfigurationMode`: refused: there are no structural parameters.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { abi::refuse::<M>(c, Func3::EnterConfigurationMode, "the model has no structural parameters") }
            }
            /// `fmi3ExitConfigurationMode`: refused: configuration mode is never entered.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { abi::refuse::<M>(c, Func3::ExitConfigurationMode, "configuration mode is never entered") }
            }
            /// `fmi3GetIntervalDecimal`: no clocks are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _a: *mut f64, _q: *mut sys::fmi3IntervalQualifier) -> sys::fmi3Status {
                unsafe { abi::no_clocks::<M>(c, Func3::ClockProperty("fmi3GetIntervalDecimal"), vr, nvr) }
            }
            /// `fmi3GetIntervalFraction`: no clocks are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _a: *mut u64, _b: *mut u64, _q: *mut sys::fmi3IntervalQualifier) -> sys::fmi3Status {
                unsafe { abi::no_clocks::<M>(c, Func3::ClockProperty("fmi3GetIntervalFraction"), vr, nvr) }
            }
            /// `fmi3GetShiftDecimal`: no clocks are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _a: *mut f64) -> sys::fmi3Status {
                unsafe { abi::no_clocks::<M>(c, Func3::ClockProperty("fmi3GetShiftDecimal"), vr, nvr) }
            }
            /// `fmi3GetShiftFraction`: no clocks are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetShiftFraction(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _a: *mut u64, _b: *mut u64) -> sys::fmi3Status {
                unsafe { abi::no_clocks::<M>(c, Func3::ClockProperty("fmi3GetShiftFraction"), vr, nvr) }
            }
            /// `fmi3SetIntervalDecimal`: no clocks are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _a: *const f64) -> sys::fmi3Status {
                unsafe { abi::no_clocks::<M>(c, Func3::ClockProperty("fmi3SetIntervalDecimal"), vr, nvr) }
            }
            /// `fmi3SetIntervalFraction`: no clocks are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _a: *const u64, _b: *const u64) -> sys::fmi3Status {
                unsafe { abi::no_clocks::<M>(c, Func3::ClockProperty("fmi3SetIntervalFraction"), vr, nvr) }
            }
            /// `fmi3SetShiftDecimal`: no clocks are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _a: *const f64) -> sys::fmi3Status {
                unsafe { abi::no_clocks::<M>(c, Func3::ClockProperty("fmi3SetShiftDecimal"), vr, nvr) }
            }
            /// `fmi3SetShiftFraction`: no clocks are declared: refuses any value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetShiftFraction(c: sys::fmi3Instance, vr: *const sys::fmi3ValueReference, nvr: usize, _a: *const u64, _b: *const u64) -> sys::fmi3Status {
                unsafe { abi::no_clocks::<M>(c, Func3::ClockProperty("fmi3SetShiftFraction"), vr, nvr) }
            }
            /// `fmi3EvaluateDiscreteStates`: refused: providesEvaluateDiscreteStates is false.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { abi::refuse::<M>(c, Func3::EvaluateDiscreteStates, "providesEvaluateDiscreteStates=false") }
            }
            /// `fmi3UpdateDiscreteStates`: one event iteration: nothing to update.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(c: sys::fmi3Instance, a: *mut bool, b: *mut bool, d: *mut bool, e: *mut bool, f: *mut bool, t: *mut f64) -> sys::fmi3Status {
                unsafe { abi::update_discrete_states::<M>(c, a, b, d, e, f, t) }
            }
            /// `fmi3EnterContinuousTimeMode`: (Model Exchange) from event to continuous-time mode.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { abi::enter_state::<M>(c, Func3::EnterContinuousTimeMode, State::ContinuousTimeMode) }
            }
            /// `fmi3CompletedIntegratorStep`: (Model Exchange) no step events.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(c: sys::fmi3Instance, _no_prior: bool, ev: *mut bool, term: *mut bool) -> sys::fmi3Status {
                unsafe { abi::completed_integrator_step::<M>(c, ev, term) }
            }
            /// `fmi3SetTime`: (Model Exchange) the integrator's time.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetTime(c: sys::fmi3Instance, t: f64) -> sys::fmi3Status {
                unsafe { abi::set_time::<M>(c, t) }
            }
            /// `fmi3SetContinuousStates`: (Model Exchange) the state vector.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetContinuousStates(c: sys::fmi3Instance, x: *const f64, nx: usize) -> sys::fmi3Status {
                unsafe { abi::set_continuous_states::<M>(c, x, nx) }
            }
            /// `fmi3GetContinuousStateDerivatives`: (Model Exchange) dx/dt.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(c: sys::fmi3Instance, dx: *mut f64, nx: usize) -> sys::fmi3Status {
                unsafe { abi::state_vector::<M>(c, ::fmi2::abi::StateVector::Derivatives, dx, nx) }
            }
            /// `fmi3GetEventIndicators`: (Model Exchange) there are none.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetEventIndicators(c: sys::fmi3Instance, _z: *mut f64, ni: usize) -> sys::fmi3Status {
                unsafe { abi::get_event_indicators::<M>(c, ni) }
            }
            /// `fmi3GetContinuousStates`: (Model Exchange) the state vector.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetContinuousStates(c: sys::fmi3Instance, x: *mut f64, nx: usize) -> sys::fmi3Status {
                unsafe { abi::state_vector::<M>(c, ::fmi2::abi::StateVector::States, x, nx) }
            }
            /// `fmi3GetNominalsOfContinuousStates`: (Model Exchange) the states' nominal values.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(c: sys::fmi3Instance, x: *mut f64, nx: usize) -> sys::fmi3Status {
                unsafe { abi::state_vector::<M>(c, ::fmi2::abi::StateVector::Nominals, x, nx) }
            }
            /// `fmi3GetNumberOfEventIndicators`: (Model Exchange) 0.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: sys::fmi3Instance, n: *mut usize) -> sys::fmi3Status {
                unsafe { abi::get_count::<M>(c, Func3::GetNumberOfEventIndicators, n) }
            }
            /// `fmi3GetNumberOfContinuousStates`: (Model Exchange) the number of continuous states.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: sys::fmi3Instance, n: *mut usize) -> sys::fmi3Status {
                unsafe { abi::get_count::<M>(c, Func3::GetNumberOfContinuousStates, n) }
            }
            /// `fmi3EnterStepMode`: refused by the state machine: a Co-Simulation instance never enters event mode.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { abi::refuse::<M>(c, Func3::EnterStepMode, "no event mode in Co-Simulation") }
            }
            /// `fmi3GetOutputDerivatives`: refused: maxOutputDerivativeOrder = 0.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(c: sys::fmi3Instance, _vr: *const sys::fmi3ValueReference, _nvr: usize, _o: *const sys::fmi3Int32, _v: *mut f64, _nv: usize) -> sys::fmi3Status {
                unsafe { abi::refuse::<M>(c, Func3::GetOutputDerivatives, "maxOutputDerivativeOrder=0") }
            }
            /// `fmi3DoStep`: advances the instance by one communication step.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(c: sys::fmi3Instance, t: f64, h: f64, _no_prior: bool, ev: *mut bool, term: *mut bool, early: *mut bool, last: *mut f64) -> sys::fmi3Status {
                unsafe { abi::do_step::<M>(c, t, h, ev, term, early, last) }
            }
            /// `fmi3ActivateModelPartition`: refused: Scheduled Execution is not offered.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(c: sys::fmi3Instance, _clock: sys::fmi3ValueReference, _t: f64) -> sys::fmi3Status {
                unsafe { abi::refuse::<M>(c, Func3::ActivateModelPartition, "Scheduled Execution") }
            }
            ::fmi2::export_packaging_hooks! {
                /// Packaging hook (not FMI): the FMI 3.0 modelDescription.xml for the given
                /// resources (0 = ok; 1 = error, `*out` the message).
                smartbeam_fmu_model_description_fmi3 => abi::model_description_hook::<M>
            }

            // Compile-time signature check against the standard's header (via fmi-sys).
            const _: sys::fmi3GetVersionTYPE = Some(fmi3GetVersion);
            const _: sys::fmi3SetDebugLoggingTYPE = Some(fmi3SetDebugLogging);
            const _: sys::fmi3InstantiateModelExchangeTYPE = Some(fmi3InstantiateModelExchange);
            const _: sys::fmi3InstantiateCoSimulationTYPE = Some(fmi3InstantiateCoSimulation);
            const _: sys::fmi3InstantiateScheduledExecutionTYPE = Some(fmi3InstantiateScheduledExecution);
            const _: sys::fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
            const _: sys::fmi3EnterInitializationModeTYPE = Some(fmi3EnterInitializationMode);
            const _: sys::fmi3ExitInitializationModeTYPE = Some(fmi3ExitInitializationMode);
            const _: sys::fmi3EnterEventModeTYPE = Some(fmi3EnterEventMode);
            const _: sys::fmi3TerminateTYPE = Some(fmi3Terminate);
            const _: sys::fmi3ResetTYPE = Some(fmi3Reset);
            const _: sys::fmi3GetFloat32TYPE = Some(fmi3GetFloat32);
            const _: sys::fmi3SetFloat32TYPE = Some(fmi3SetFloat32);
            const _: sys::fmi3GetFloat64TYPE = Some(fmi3GetFloat64);
            const _: sys::fmi3SetFloat64TYPE = Some(fmi3SetFloat64);
            const _: sys::fmi3GetInt8TYPE = Some(fmi3GetInt8);
            const _: sys::fmi3SetInt8TYPE = Some(fmi3SetInt8);
            const _: sys::fmi3GetUInt8TYPE = Some(fmi3GetUInt8);
            const _: sys::fmi3SetUInt8TYPE = Some(fmi3SetUInt8);
            const _: sys::fmi3GetInt16TYPE = Some(fmi3GetInt16);
            const _: sys::fmi3SetInt16TYPE = Some(fmi3SetInt16);
            const _: sys::fmi3GetUInt16TYPE = Some(fmi3GetUInt16);
            const _: sys::fmi3SetUInt16TYPE = Some(fmi3SetUInt16);
            const _: sys::fmi3GetInt32TYPE = Some(fmi3GetInt32);
            const _: sys::fmi3SetInt32TYPE = Some(fmi3SetInt32);
            const _: sys::fmi3GetUInt32TYPE = Some(fmi3GetUInt32);
            const _: sys::fmi3SetUInt32TYPE = Some(fmi3SetUInt32);
            const _: sys::fmi3GetInt64TYPE = Some(fmi3GetInt64);
            const _: sys::fmi3SetInt64TYPE = Some(fmi3SetInt64);
            const _: sys::fmi3GetUInt64TYPE = Some(fmi3GetUInt64);
            const _: sys::fmi3SetUInt64TYPE = Some(fmi3SetUInt64);
            const _: sys::fmi3GetBooleanTYPE = Some(fmi3GetBoolean);
            const _: sys::fmi3SetBooleanTYPE = Some(fmi3SetBoolean);
            const _: sys::fmi3GetStringTYPE = Some(fmi3GetString);
            const _: sys::fmi3SetStringTYPE = Some(fmi3SetString);
            const _: sys::fmi3GetBinaryTYPE = Some(fmi3GetBinary);
            const _: sys::fmi3SetBinaryTYPE = Some(fmi3SetBinary);
            const _: sys::fmi3GetClockTYPE = Some(fmi3GetClock);
            const _: sys::fmi3SetClockTYPE = Some(fmi3SetClock);
            const _: sys::fmi3GetNumberOfVariableDependenciesTYPE = Some(fmi3GetNumberOfVariableDependencies);
            const _: sys::fmi3GetVariableDependenciesTYPE = Some(fmi3GetVariableDependencies);
            const _: sys::fmi3GetFMUStateTYPE = Some(fmi3GetFMUState);
            const _: sys::fmi3SetFMUStateTYPE = Some(fmi3SetFMUState);
            const _: sys::fmi3FreeFMUStateTYPE = Some(fmi3FreeFMUState);
            const _: sys::fmi3SerializedFMUStateSizeTYPE = Some(fmi3SerializedFMUStateSize);
            const _: sys::fmi3SerializeFMUStateTYPE = Some(fmi3SerializeFMUState);
            const _: sys::fmi3DeserializeFMUStateTYPE = Some(fmi3DeserializeFMUState);
            const _: sys::fmi3GetDirectionalDerivativeTYPE = Some(fmi3GetDirectionalDerivative);
            const _: sys::fmi3GetAdjointDerivativeTYPE = Some(fmi3GetAdjointDerivative);
            const _: sys::fmi3EnterConfigurationModeTYPE = Some(fmi3EnterConfigurationMode);
            const _: sys::fmi3ExitConfigurationModeTYPE = Some(fmi3ExitConfigurationMode);
            const _: sys::fmi3GetIntervalDecimalTYPE = Some(fmi3GetIntervalDecimal);
            const _: sys::fmi3GetIntervalFractionTYPE = Some(fmi3GetIntervalFraction);
            const _: sys::fmi3GetShiftDecimalTYPE = Some(fmi3GetShiftDecimal);
            const _: sys::fmi3GetShiftFractionTYPE = Some(fmi3GetShiftFraction);
            const _: sys::fmi3SetIntervalDecimalTYPE = Some(fmi3SetIntervalDecimal);
            const _: sys::fmi3SetIntervalFractionTYPE = Some(fmi3SetIntervalFraction);
            const _: sys::fmi3SetShiftDecimalTYPE = Some(fmi3SetShiftDecimal);
            const _: sys::fmi3SetShiftFractionTYPE = Some(fmi3SetShiftFraction);
            const _: sys::fmi3EvaluateDiscreteStatesTYPE = Some(fmi3EvaluateDiscreteStates);
            const _: sys::fmi3UpdateDiscreteStatesTYPE = Some(fmi3UpdateDiscreteStates);
            const _: sys::fmi3EnterContinuousTimeModeTYPE = Some(fmi3EnterContinuousTimeMode);
            const _: sys::fmi3CompletedIntegratorStepTYPE = Some(fmi3CompletedIntegratorStep);
            const _: sys::fmi3SetTimeTYPE = Some(fmi3SetTime);
            const _: sys::fmi3SetContinuousStatesTYPE = Some(fmi3SetContinuousStates);
            const _: sys::fmi3GetContinuousStateDerivativesTYPE = Some(fmi3GetContinuousStateDerivatives);
            const _: sys::fmi3GetEventIndicatorsTYPE = Some(fmi3GetEventIndicators);
            const _: sys::fmi3GetContinuousStatesTYPE = Some(fmi3GetContinuousStates);
            const _: sys::fmi3GetNominalsOfContinuousStatesTYPE = Some(fmi3GetNominalsOfContinuousStates);
            const _: sys::fmi3GetNumberOfEventIndicatorsTYPE = Some(fmi3GetNumberOfEventIndicators);
            const _: sys::fmi3GetNumberOfContinuousStatesTYPE = Some(fmi3GetNumberOfContinuousStates);
            const _: sys::fmi3EnterStepModeTYPE = Some(fmi3EnterStepMode);
            const _: sys::fmi3GetOutputDerivativesTYPE = Some(fmi3GetOutputDerivatives);
            const _: sys::fmi3DoStepTYPE = Some(fmi3DoStep);
            const _: sys::fmi3ActivateModelPartitionTYPE = Some(fmi3ActivateModelPartition);
        }
        pub use __fmi3_export::*;
    };
}
