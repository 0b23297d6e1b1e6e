//! The `export_fmu2!` macro: defines all 44 FMI 2.0 C symbols (common, Co-Simulation
//! and Model Exchange) plus the packaging hook for one [`crate::Model`] type. The Model
//! Exchange functions refuse every call on a Co-Simulation instance, and only a model
//! that offers Model Exchange can be instantiated as one, so a Co-Simulation-only model
//! behaves exactly as if they were absent. An FMU crate calls it
//! once; it never writes `extern "C"` by hand. Each symbol is type-checked against the
//! `fmi-sys` function-pointer type of the standard's header.

/// Defines the FMI 2.0 C ABI for `$model` (see the module doc). Call it once, in the
/// FMU's thin cdylib crate (never in a library other code links: two FMUs' symbols
/// would clash). The crate's name must be `$model`'s [`crate::FmuIdentity::cdylib_crate`]
/// (checked at compile time), so the exporter finds the library cargo builds.
#[macro_export]
macro_rules! export_fmu2 {
    ($model:ty) => {
        // The FMI names are the standard's (non_snake_case). Each function's safety
        // contract is FMI 2.0's for its C namesake; the `unsafe` block around each body
        // hands the importer's pointers to the `abi` function, which checks them.
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        mod __fmi2_export {
            use super::*;
            use ::std::ffi::{c_char, c_int};
            use $crate::abi;
            use $crate::state::Func;
            use $crate::sys;
            type M = $model;

            const _: () = assert!(
                $crate::identity::const_str_eq(
                    env!("CARGO_CRATE_NAME"),
                    <M as $crate::Model>::IDENTITY.cdylib_crate
                ),
                "export_fmu2!: this crate's name differs from the model's IDENTITY.cdylib_crate"
            );

            /// `fmi2GetTypesPlatform`: returns "default", the FMI 2.0 types platform this library
            /// uses.
            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                abi::get_types_platform()
            }
            /// `fmi2GetVersion`: returns "2.0", the FMI version this library implements.
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                abi::get_version()
            }
            /// `fmi2SetDebugLogging`: switches log categories on or off.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: sys::fmi2Component,
                on: sys::fmi2Boolean,
                n: usize,
                cats: *const sys::fmi2String,
            ) -> sys::fmi2Status {
                unsafe { abi::set_debug_logging::<M>(c, on, n, cats) }
            }
            /// `fmi2Instantiate`: creates an instance, checking the GUID and reading resources.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: sys::fmi2String,
                ty: sys::fmi2Type,
                guid: sys::fmi2String,
                res: sys::fmi2String,
                f: *const sys::fmi2CallbackFunctions,
                visible: sys::fmi2Boolean,
                logging_on: sys::fmi2Boolean,
            ) -> sys::fmi2Component {
                unsafe { abi::instantiate::<M>(name, ty, guid, res, f, visible, logging_on) }
            }
            /// `fmi2FreeInstance`: releases the instance and everything it owns.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: sys::fmi2Component) {
                unsafe { abi::free_instance::<M>(c) }
            }
            /// `fmi2SetupExperiment`: sets the start time, stop time and tolerance.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: sys::fmi2Component,
                tol_def: sys::fmi2Boolean,
                tol: f64,
                start: f64,
                stop_def: sys::fmi2Boolean,
                stop: f64,
            ) -> sys::fmi2Status {
                unsafe { abi::setup_experiment::<M>(c, tol_def, tol, start, stop_def, stop) }
            }
            /// `fmi2EnterInitializationMode`: starts initialization (parameters still settable).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(
                c: sys::fmi2Component,
            ) -> sys::fmi2Status {
                unsafe { abi::enter_initialization_mode::<M>(c) }
            }
            /// `fmi2ExitInitializationMode`: ends initialization: the model is built and ready to
            /// step.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(
                c: sys::fmi2Component,
            ) -> sys::fmi2Status {
                unsafe { abi::exit_initialization_mode::<M>(c) }
            }
            /// `fmi2Terminate`: ends the simulation run; values can still be read.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { abi::terminate::<M>(c) }
            }
            /// `fmi2Reset`: returns the instance to the state right after instantiation.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { abi::reset::<M>(c) }
            }
            /// `fmi2GetReal`: reads Real variables by value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut f64,
            ) -> sys::fmi2Status {
                unsafe { abi::get::<M, abi::Real>(c, vr, n, v) }
            }
            /// `fmi2GetInteger`: reads Integer variables by value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut c_int,
            ) -> sys::fmi2Status {
                unsafe { abi::get::<M, abi::Integer>(c, vr, n, v) }
            }
            /// `fmi2GetBoolean`: reads Boolean variables by value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut c_int,
            ) -> sys::fmi2Status {
                unsafe { abi::get::<M, abi::Boolean>(c, vr, n, v) }
            }
            /// `fmi2GetString`: reads String variables by value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut sys::fmi2String,
            ) -> sys::fmi2Status {
                unsafe { abi::get::<M, abi::Str>(c, vr, n, v) }
            }
            /// `fmi2SetReal`: writes Real inputs or parameters by value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const f64,
            ) -> sys::fmi2Status {
                unsafe { abi::set::<M, abi::Real>(c, vr, n, v) }
            }
            /// `fmi2SetInteger`: writes Integer inputs or parameters by value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const c_int,
            ) -> sys::fmi2Status {
                unsafe { abi::set::<M, abi::Integer>(c, vr, n, v) }
            }
            /// `fmi2SetBoolean`: writes Boolean inputs or parameters by value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const c_int,
            ) -> sys::fmi2Status {
                unsafe { abi::set::<M, abi::Boolean>(c, vr, n, v) }
            }
            /// `fmi2SetString`: writes String inputs or parameters by value reference.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: sys::fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const sys::fmi2String,
            ) -> sys::fmi2Status {
                unsafe { abi::set::<M, abi::Str>(c, vr, n, v) }
            }
            /// `fmi2GetFMUstate`: takes a snapshot of the instance's state.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: sys::fmi2Component,
                s: *mut sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                unsafe { abi::get_fmu_state::<M>(c, s) }
            }
            /// `fmi2SetFMUstate`: restores a snapshot taken by fmi2GetFMUstate.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: sys::fmi2Component,
                s: sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                unsafe { abi::set_fmu_state::<M>(c, s) }
            }
            /// `fmi2FreeFMUstate`: releases a snapshot.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: sys::fmi2Component,
                s: *mut sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                unsafe { abi::free_fmu_state::<M>(c, s) }
            }
            /// `fmi2SerializedFMUstateSize`: the byte size of a snapshot's serialized form.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: sys::fmi2Component,
                s: sys::fmi2FMUstate,
                size: *mut usize,
            ) -> sys::fmi2Status {
                unsafe { abi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            /// `fmi2SerializeFMUstate`: writes a snapshot into the importer's byte buffer.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: sys::fmi2Component,
                s: sys::fmi2FMUstate,
                b: *mut sys::fmi2Byte,
                size: usize,
            ) -> sys::fmi2Status {
                unsafe { abi::serialize_fmu_state::<M>(c, s, b, size) }
            }
            /// `fmi2DeSerializeFMUstate`: rebuilds a snapshot from serialized bytes.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: sys::fmi2Component,
                b: *const sys::fmi2Byte,
                size: usize,
                s: *mut sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                unsafe { abi::deserialize_fmu_state::<M>(c, b, size, s) }
            }
            /// `fmi2GetDirectionalDerivative`: exact partial derivatives if the model
            /// offers them, else logs and returns fmi2Error.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: sys::fmi2Component,
                u: *const u32,
                nu: usize,
                k: *const u32,
                nk: usize,
                dk: *const f64,
                du: *mut f64,
            ) -> sys::fmi2Status {
                unsafe { abi::get_directional_derivative::<M>(c, u, nu, k, nk, dk, du) }
            }
            /// `fmi2SetTime` (Model Exchange): the integrator's time.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetTime(c: sys::fmi2Component, t: f64) -> sys::fmi2Status {
                unsafe { abi::set_time::<M>(c, t) }
            }
            /// `fmi2SetContinuousStates` (Model Exchange): the state vector.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: sys::fmi2Component,
                x: *const f64,
                nx: usize,
            ) -> sys::fmi2Status {
                unsafe { abi::set_continuous_states::<M>(c, x, nx) }
            }
            /// `fmi2EnterEventMode` (Model Exchange).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { abi::enter_event_mode::<M>(c) }
            }
            /// `fmi2NewDiscreteStates` (Model Exchange): nothing to iterate.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: sys::fmi2Component,
                info: *mut sys::fmi2EventInfo,
            ) -> sys::fmi2Status {
                unsafe { abi::new_discrete_states::<M>(c, info) }
            }
            /// `fmi2EnterContinuousTimeMode` (Model Exchange).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(
                c: sys::fmi2Component,
            ) -> sys::fmi2Status {
                unsafe { abi::enter_continuous_time_mode::<M>(c) }
            }
            /// `fmi2CompletedIntegratorStep` (Model Exchange): no step events.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: sys::fmi2Component,
                no_prior: sys::fmi2Boolean,
                enter_event_mode: *mut sys::fmi2Boolean,
                terminate: *mut sys::fmi2Boolean,
            ) -> sys::fmi2Status {
                unsafe {
                    abi::completed_integrator_step::<M>(c, no_prior, enter_event_mode, terminate)
                }
            }
            /// `fmi2GetDerivatives` (Model Exchange): dx/dt.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: sys::fmi2Component,
                dx: *mut f64,
                nx: usize,
            ) -> sys::fmi2Status {
                unsafe { abi::get_state_vector::<M>(c, abi::StateVector::Derivatives, dx, nx) }
            }
            /// `fmi2GetEventIndicators` (Model Exchange): there are none.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: sys::fmi2Component,
                z: *mut f64,
                ni: usize,
            ) -> sys::fmi2Status {
                unsafe { abi::get_event_indicators::<M>(c, z, ni) }
            }
            /// `fmi2GetContinuousStates` (Model Exchange): the state vector.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: sys::fmi2Component,
                x: *mut f64,
                nx: usize,
            ) -> sys::fmi2Status {
                unsafe { abi::get_state_vector::<M>(c, abi::StateVector::States, x, nx) }
            }
            /// `fmi2GetNominalsOfContinuousStates` (Model Exchange).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: sys::fmi2Component,
                x: *mut f64,
                nx: usize,
            ) -> sys::fmi2Status {
                unsafe { abi::get_state_vector::<M>(c, abi::StateVector::Nominals, x, nx) }
            }
            /// `fmi2SetRealInputDerivatives`: unsupported (inputs are held over a step): fmi2Error.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: sys::fmi2Component,
                _vr: *const u32,
                _n: usize,
                _o: *const c_int,
                _v: *const f64,
            ) -> sys::fmi2Status {
                unsafe {
                    abi::unsupported::<M>(
                        c,
                        Func::SetRealInputDerivatives,
                        "canInterpolateInputs=false (inputs are held constant over a step)",
                    )
                }
            }
            /// `fmi2GetRealOutputDerivatives`: unsupported (no output derivatives): fmi2Error.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: sys::fmi2Component,
                _vr: *const u32,
                _n: usize,
                _o: *const c_int,
                _v: *mut f64,
            ) -> sys::fmi2Status {
                unsafe {
                    abi::unsupported::<M>(
                        c,
                        Func::GetRealOutputDerivatives,
                        "maxOutputDerivativeOrder=0",
                    )
                }
            }
            /// `fmi2DoStep`: advances the slave by one communication step.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: sys::fmi2Component,
                t: f64,
                h: f64,
                no_prior: sys::fmi2Boolean,
            ) -> sys::fmi2Status {
                unsafe { abi::do_step::<M>(c, t, h, no_prior) }
            }
            /// `fmi2CancelStep`: cancels an asynchronous step (steps are synchronous).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { abi::cancel_step::<M>(c) }
            }
            /// `fmi2GetStatus`: queries the status of an asynchronous step.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: sys::fmi2Component,
                k: sys::fmi2StatusKind,
                v: *mut sys::fmi2Status,
            ) -> sys::fmi2Status {
                unsafe { abi::get_status::<M>(c, k, v) }
            }
            /// `fmi2GetRealStatus`: queries a Real status value (the last successful time).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: sys::fmi2Component,
                k: sys::fmi2StatusKind,
                v: *mut f64,
            ) -> sys::fmi2Status {
                unsafe { abi::get_real_status::<M>(c, k, v) }
            }
            /// `fmi2GetIntegerStatus`: queries an Integer status value.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: sys::fmi2Component,
                k: sys::fmi2StatusKind,
                v: *mut c_int,
            ) -> sys::fmi2Status {
                unsafe { abi::get_integer_status::<M>(c, k, v) }
            }
            /// `fmi2GetBooleanStatus`: queries a Boolean status value (whether the slave
            /// terminated).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: sys::fmi2Component,
                k: sys::fmi2StatusKind,
                v: *mut c_int,
            ) -> sys::fmi2Status {
                unsafe { abi::get_boolean_status::<M>(c, k, v) }
            }
            /// `fmi2GetStringStatus`: queries a String status value.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: sys::fmi2Component,
                k: sys::fmi2StatusKind,
                v: *mut sys::fmi2String,
            ) -> sys::fmi2Status {
                unsafe { abi::get_string_status::<M>(c, k, v) }
            }
            $crate::export_packaging_hooks! {
                /// Packaging hook (not FMI): modelDescription.xml for the given resources.
                smartbeam_fmu_model_description => abi::model_description_hook::<M>
            }

            // Compile-time signature check against the standard's header (via fmi-sys).
            const _: sys::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
            const _: sys::fmi2GetVersionTYPE = Some(fmi2GetVersion);
            const _: sys::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
            const _: sys::fmi2InstantiateTYPE = Some(fmi2Instantiate);
            const _: sys::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
            const _: sys::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
            const _: sys::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
            const _: sys::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
            const _: sys::fmi2TerminateTYPE = Some(fmi2Terminate);
            const _: sys::fmi2ResetTYPE = Some(fmi2Reset);
            const _: sys::fmi2GetRealTYPE = Some(fmi2GetReal);
            const _: sys::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
            const _: sys::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
            const _: sys::fmi2GetStringTYPE = Some(fmi2GetString);
            const _: sys::fmi2SetRealTYPE = Some(fmi2SetReal);
            const _: sys::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
            const _: sys::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
            const _: sys::fmi2SetStringTYPE = Some(fmi2SetString);
            const _: sys::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
            const _: sys::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
            const _: sys::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
            const _: sys::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
            const _: sys::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
            const _: sys::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
            const _: sys::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
            const _: sys::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
            const _: sys::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
            const _: sys::fmi2DoStepTYPE = Some(fmi2DoStep);
            const _: sys::fmi2CancelStepTYPE = Some(fmi2CancelStep);
            const _: sys::fmi2GetStatusTYPE = Some(fmi2GetStatus);
            const _: sys::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
            const _: sys::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
            const _: sys::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
            const _: sys::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
            const _: sys::fmi2SetTimeTYPE = Some(fmi2SetTime);
            const _: sys::fmi2SetContinuousStatesTYPE = Some(fmi2SetContinuousStates);
            const _: sys::fmi2EnterEventModeTYPE = Some(fmi2EnterEventMode);
            const _: sys::fmi2NewDiscreteStatesTYPE = Some(fmi2NewDiscreteStates);
            const _: sys::fmi2EnterContinuousTimeModeTYPE = Some(fmi2EnterContinuousTimeMode);
            const _: sys::fmi2CompletedIntegratorStepTYPE = Some(fmi2CompletedIntegratorStep);
            const _: sys::fmi2GetDerivativesTYPE = Some(fmi2GetDerivatives);
            const _: sys::fmi2GetEventIndicatorsTYPE = Some(fmi2GetEventIndicators);
            const _: sys::fmi2GetContinuousStatesTYPE = Some(fmi2GetContinuousStates);
            const _: sys::fmi2GetNominalsOfContinuousStatesTYPE =
                Some(fmi2GetNominalsOfContinuousStates);
        }
        pub use __fmi2_export::*;
    };
}

/// Defines the packaging hooks (not FMI) of an FMU library, inside the export module of
/// [`crate::export_fmu2!`] or `fmi3::export_fmu3!`: `$describe`, whose body is `$hook`
/// (the `model_description_hook` of the version's `abi`: the modelDescription.xml for
/// the given resources, 0 = ok, 1 = error with `*out` the message), and
/// `smartbeam_fmu_free_string`, which frees the string it returned. The exporter finds
/// both by these names in either version's library.
#[doc(hidden)]
#[macro_export]
macro_rules! export_packaging_hooks {
    ($(#[$doc:meta])* $describe:ident => $hook:expr) => {
        $(#[$doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $describe(
            res: *const ::std::ffi::c_char,
            out: *mut *mut ::std::ffi::c_char,
        ) -> ::std::ffi::c_int {
            unsafe { ($hook)(res, out) }
        }
        #[doc = concat!("Frees a string from `", stringify!($describe), "`.")]
        #[no_mangle]
        pub unsafe extern "C" fn smartbeam_fmu_free_string(s: *mut ::std::ffi::c_char) {
            unsafe { $crate::abi::free_string(s) }
        }
    };
}
