//! One FMI 3.0 trial: a seeded random sequence of FMI 3.0 calls on one FMU, with the
//! invariants of the FMI 2.0 trials ([`crate::trial`]) checked after every call.
//!
//! The sequence mixes what a careful importer does with hostile calls. The careful part:
//! fmi3InstantiateCoSimulation or, where the FMU offers it, fmi3InstantiateModelExchange;
//! parameters and inputs set as whole arrays; fmi3EnterInitializationMode /
//! fmi3ExitInitializationMode; fmi3DoStep at contiguous points; fmi3GetFloat64 and
//! fmi3GetInt32; FMU states taken, overwritten, restored and freed (fmi3GetFMUState,
//! fmi3SetFMUState, fmi3FreeFMUState), serialized and deserialized
//! (fmi3SerializedFMUStateSize, fmi3SerializeFMUState, fmi3DeserializeFMUState), also
//! from one instance into another; fmi3GetNumberOfVariableDependencies and
//! fmi3GetVariableDependencies; in Model Exchange fmi3EnterContinuousTimeMode,
//! fmi3EnterEventMode, fmi3UpdateDiscreteStates, fmi3SetTime, fmi3SetContinuousStates,
//! fmi3GetContinuousStates, fmi3GetNominalsOfContinuousStates,
//! fmi3GetContinuousStateDerivatives, fmi3CompletedIntegratorStep,
//! fmi3GetNumberOfContinuousStates, fmi3GetNumberOfEventIndicators,
//! fmi3GetEventIndicators, fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative;
//! fmi3Terminate, fmi3Reset, fmi3FreeInstance. The hostile part: unknown value
//! references, `nValues` one too many or too few for the arrays, `nValueReferences = 0`,
//! NULL value-reference, value, instance and out-pointers, NaN, ±inf and huge values, bad
//! step sizes and communication points, wrong state, event-indicator and dependency
//! counts and unknown/known lists, calls of the other interface; FMU-state calls with a
//! NULL state, a NULL state pointer, size or buffer, a buffer one byte short, a state of
//! another instance, serialized bytes with a flipped bit, truncated, one byte longer or
//! random; fmi3SetDebugLogging with unknown categories; fmi3SetInt32 on what cannot be
//! set; the functions our FMUs refuse by design (get/set of the types no variable has,
//! Float32, Int8, UInt8, Int16, UInt16, UInt32, Int64, UInt64 and Binary, and of Boolean
//! and String with value references of other types; the clock functions fmi3GetClock,
//! fmi3SetClock, fmi3GetInterval…, fmi3GetShift…, fmi3SetInterval…, fmi3SetShift…;
//! fmi3EnterConfigurationMode, fmi3ExitConfigurationMode, fmi3EvaluateDiscreteStates,
//! fmi3EnterStepMode, fmi3ActivateModelPartition, fmi3GetOutputDerivatives);
//! instantiation with a wrong or NULL token, a missing resource path, no logger, event
//! mode in Co-Simulation, and fmi3InstantiateScheduledExecution.
//!
//! Invariants (a violation is a [`crate::common::Failure`]):
//! - every status is one of fmi3OK … fmi3Fatal, and never fmi3Fatal (an internal panic);
//! - a call that returns fmi3Error logs a message with status ≥ fmi3Error during the call
//!   (unless the host switched `logStatusError` off), and a refused instantiation (NULL)
//!   logs why;
//! - fmi3GetFloat64, fmi3GetContinuousStates, fmi3GetNominalsOfContinuousStates,
//!   fmi3GetContinuousStateDerivatives, fmi3GetDirectionalDerivative and
//!   fmi3GetAdjointDerivative never return fmi3OK with a non-finite value, and the
//!   nominals are > 0;
//! - a state taken with fmi3GetFMUState (non-NULL; overwritten in place when given one)
//!   and restored with fmi3SetFMUState gives back every Float64 and Int32 bit for bit,
//!   also through fmi3SerializeFMUState and fmi3DeserializeFMUState, which must accept
//!   what the FMU wrote (also when another instance of the same interface wrote it) and
//!   write the same bytes again; fmi3FreeFMUState sets the state to NULL;
//! - a hostile FMU-state call (NULL state or pointer, a too-small buffer, a state of
//!   another instance, corrupted or random bytes) is fmi3Error;
//! - the functions refused by design return fmi3Error whenever they name a value
//!   reference (an empty get/set or clock call may be fmi3OK); so do fmi3GetEventIndicators
//!   with `nEventIndicators > 0`, wrong counts and NULL out-pointers;
//! - fmi3GetNumberOfContinuousStates gives the number of state elements of the model
//!   description, fmi3GetNumberOfEventIndicators 0; fmi3UpdateDiscreteStates and
//!   fmi3CompletedIntegratorStep report no update, no event, no termination request and
//!   no next event time (the models have no discrete states and no events);
//! - fmi3GetVariableDependencies accepts the count fmi3GetNumberOfVariableDependencies
//!   gave and names declared independents with element indices within their sizes;
//! - row r of the Jacobian from fmi3GetAdjointDerivative (seed e_r) times a seed v equals
//!   element r of fmi3GetDirectionalDerivative's J·v to the rounding of the sums.

use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

use fmi3::host::{callback, environment};
use fmi3::sys;
use rand::seq::SliceRandom;
use rand::Rng;

use crate::common::{
    library_calls, Calls, Fmi, Fuzzer, Handle, Inst, Outcome, Phase, Snap, State, Status,
    CATEGORIES,
};
use crate::target::{Counter, Target3, Var3};

const OK: sys::fmi3Status = sys::fmi3Status_fmi3OK;
const ERROR: sys::fmi3Status = sys::fmi3Status_fmi3Error;
const FATAL: sys::fmi3Status = sys::fmi3Status_fmi3Fatal;

/// FMI 3.0 (Co-Simulation and Model Exchange), for the shared parts of a trial.
pub struct Fmi3;

impl Fmi for Fmi3 {
    type Target = Target3;
    type Log = Box<Counter>;
    const VERSION: &'static str = "3.0";
    const PREFIX: &'static str = "fmi3";
    const OK: Status = OK;
    const ERROR: Status = ERROR;
    const FATAL: Status = FATAL;
    const MAX_INSTANCES: usize = 2;
    const SENSIBLE: f64 = 0.65;
    const MAX_SNAPS: usize = 4;

    fn counter(log: &Self::Log) -> &Counter {
        log
    }

    library_calls! {
        free_instance: fmi3FreeInstance,
        get_state: fmi3GetFMUState,
        set_state: fmi3SetFMUState,
        free_state: fmi3FreeFMUState,
        deserialize: fmi3DeserializeFMUState,
        set_debug_logging: fmi3SetDebugLogging,
    }
}

/// Runs FMI 3.0 trial `seed` of `calls` calls on `t`.
pub fn run(t: &Target3, seed: u64, calls: usize) -> Outcome {
    let mut f = Fuzzer::<Fmi3>::new(t, seed, seed, &["inst3"]);
    // SAFETY: a static NUL-terminated string.
    let v = unsafe { CStr::from_ptr(t.lib.fmi3GetVersion()) };
    f.calls += 1;
    if v.to_bytes() != b"3.0" {
        f.fail(format!("fmi3GetVersion gave {v:?}"));
    }
    f.run(calls)
}

impl Calls for Fuzzer<'_, Fmi3> {
    fn instantiate(&mut self) {
        let log = Box::<Counter>::default();
        let me = self.t.model_exchange && self.rng.gen_bool(0.4);
        let logging_on = self.rng.gen_bool(0.2);
        // SAFETY: valid strings; the environment is the boxed counter, kept with the
        // instance.
        let c = unsafe {
            if me {
                self.t.lib.fmi3InstantiateModelExchange(
                    self.names[0].as_ptr(),
                    self.t.token.as_ptr(),
                    self.t.resources.as_ptr(),
                    false,
                    logging_on,
                    environment(&*log),
                    callback::<Counter>(),
                )
            } else {
                self.t.lib.fmi3InstantiateCoSimulation(
                    self.names[0].as_ptr(),
                    self.t.token.as_ptr(),
                    self.t.resources.as_ptr(),
                    false,
                    logging_on,
                    false,
                    false,
                    null(),
                    0,
                    environment(&*log),
                    callback::<Counter>(),
                    None,
                )
            }
        };
        self.calls += 1;
        if c.is_null() {
            let m = log.last();
            self.fail(format!("a valid instantiation returned NULL: {m}"));
            return;
        }
        self.add_instance(Inst {
            c,
            log,
            me,
            phase: Phase::Instantiated,
            time: 0.0,
            log_error: true,
            snaps: Vec::new(),
        });
    }

    fn sensible(&mut self, i: usize) {
        let r = self.rng.gen_range(0..100);
        let me = self.insts[i].me;
        let snaps = !self.insts[i].snaps.is_empty();
        match self.insts[i].phase {
            Phase::Instantiated => match r {
                0..=34 => self.set_floats(i, false, false),
                35..=39 => self.get_state(i),
                40..=42 if me => self.counts(i, false),
                43..=44 if me => self.state_vector(i, true, false),
                _ => self.enter_initialization(i, false),
            },
            Phase::Initialization => match r {
                0..=24 => self.set_floats(i, true, false),
                25..=29 => self.get_state(i),
                30..=32 if me => self.state_vector(i, false, false),
                33..=34 if me => self.event_indicators(i, false),
                _ => self.simple(i, "fmi3ExitInitializationMode"),
            },
            Phase::Running if me => match r {
                0..=39 => self.simple(i, "fmi3EnterContinuousTimeMode"),
                40..=49 => self.update_discrete(i, false),
                50..=59 => self.get_floats(i, false),
                60..=63 => self.get_state(i),
                64..=67 => self.set_state(i),
                68..=71 => self.serialize_round_trip(i),
                72..=74 => {
                    let nominals = self.rng.gen();
                    self.state_vector(i, nominals, false);
                }
                75..=76 => self.event_indicators(i, false),
                77..=78 => self.counts(i, false),
                79..=80 => self.dependencies(i, false),
                81 => self.free_state(i),
                _ => self.simple(i, "fmi3Terminate"),
            },
            Phase::Running => match r {
                0..=21 => self.set_floats(i, true, false),
                22..=59 => {
                    let t = self.insts[i].time;
                    self.do_step(i, t, 1e-3, false);
                }
                60..=71 => self.get_floats(i, false),
                72..=77 => self.get_ints(i, false),
                78..=81 => self.get_state(i),
                82..=85 => self.set_state(i),
                86..=90 => self.serialize_round_trip(i),
                91 => self.free_state(i),
                92..=93 => self.dependencies(i, false),
                94..=96 => self.simple(i, "fmi3Terminate"),
                _ => self.simple(i, "fmi3Reset"),
            },
            Phase::Continuous => match r {
                0..=11 => self.set_time(i, false),
                12..=27 => self.set_states(i, false),
                28..=43 => self.derivatives(i, false),
                44..=53 => self.partial(i, false, false),
                54..=57 => self.partial(i, true, false),
                58..=60 => self.transpose(i),
                61..=65 => self.completed_step(i, false),
                66..=68 => {
                    let nominals = self.rng.gen();
                    self.state_vector(i, nominals, false);
                }
                69..=73 => self.set_floats(i, true, false),
                74..=78 => self.get_floats(i, false),
                79..=81 => self.get_state(i),
                82..=84 => self.set_state(i),
                85..=86 => self.serialize_round_trip(i),
                87 => self.counts(i, false),
                88 => self.event_indicators(i, false),
                89..=97 => self.simple(i, "fmi3EnterEventMode"),
                _ => self.simple(i, "fmi3Terminate"),
            },
            Phase::Terminated => match r {
                0..=44 => self.simple(i, "fmi3Reset"),
                45..=59 => self.set_state(i),
                60..=64 => self.get_state(i),
                65..=69 => self.serialize_round_trip(i),
                _ => self.free_instance(i),
            },
            Phase::Failed => match r {
                0..=39 if snaps => self.set_state(i),
                0..=69 => self.simple(i, "fmi3Reset"),
                _ => self.free_instance(i),
            },
        }
    }

    fn hostile(&mut self, i: usize) {
        match self.rng.gen_range(0..37) {
            0 => self.enter_initialization(i, true),
            1 => self.simple(i, "fmi3ExitInitializationMode"),
            2 => self.simple(i, "fmi3EnterContinuousTimeMode"),
            3 => self.simple(i, "fmi3Terminate"),
            4 => self.simple(i, "fmi3Reset"),
            5 | 6 => self.get_floats(i, true),
            7 => self.get_ints(i, true),
            8 | 9 => {
                let inputs = self.rng.gen();
                self.set_floats(i, inputs, true);
            }
            10 => {
                let time = self.insts[i].time;
                let t = *[time, f64::NAN, time - 1.0, time + 0.5]
                    .choose(&mut self.rng)
                    .expect("non-empty");
                let h = *[1e-3, 0.0, -1e-3, f64::NAN, f64::INFINITY, 1e300]
                    .choose(&mut self.rng)
                    .expect("non-empty");
                self.do_step(i, t, h, true);
            }
            11 => self.set_time(i, true),
            12 => self.set_states(i, true),
            13 => self.derivatives(i, true),
            14 => self.partial(i, false, true),
            15 => self.null_instance(),
            16 => self.bad_instantiate(),
            17 => self.free_instance(i),
            18 => self.get_state(i),
            19 => self.set_state(i),
            20 => self.free_state(i),
            21 => self.serialize_round_trip(i),
            22 => self.deserialize_junk(i),
            23 | 24 => self.hostile_state(i),
            25 => self.foreign_state(i),
            26 => self.partial(i, true, true),
            27 => {
                let nominals = self.rng.gen();
                self.state_vector(i, nominals, true);
            }
            28 => {
                if self.rng.gen() {
                    self.counts(i, true);
                } else {
                    self.event_indicators(i, true);
                }
            }
            29 => self.completed_step(i, true),
            30 => self.update_discrete(i, true),
            31 => self.simple(i, "fmi3EnterEventMode"),
            32 => self.refused(i),
            33 => self.dependencies(i, true),
            34 => self.set_debug_logging(i),
            35 => self.set_ints(i),
            _ => self.free_instance(i),
        }
    }

    /// Every Float64 and Int32 value, as bits (None if they cannot be read now).
    fn snapshot_values(&mut self, i: usize) -> Option<Vec<u64>> {
        if !self.insts[i].phase.values_readable() {
            return None;
        }
        let c = self.insts[i].c;
        let t = self.t;
        let vrs: Vec<u32> = t.floats.iter().map(|v| v.vr).collect();
        let n: usize = t.floats.iter().map(|v| v.len).sum();
        let mut floats = vec![f64::NAN; n];
        let before = self.errors(i);
        // SAFETY: floats holds the n values of the vrs.
        let s = unsafe {
            t.lib
                .fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), floats.as_mut_ptr(), n)
        };
        self.checked(i, "fmi3GetFloat64", s, before);
        self.finite_or_fail("fmi3GetFloat64", s, &floats);
        if s != OK {
            return None;
        }
        let mut bits: Vec<u64> = floats.iter().map(|x| x.to_bits()).collect();
        if !t.ints.is_empty() {
            let vrs: Vec<u32> = t.ints.iter().map(|v| v.vr).collect();
            let n: usize = t.ints.iter().map(|v| v.len).sum();
            let mut ints = vec![-12345i32; n];
            let before = self.errors(i);
            // SAFETY: ints holds the n values of the vrs.
            let s = unsafe {
                t.lib
                    .fmi3GetInt32(c, vrs.as_ptr(), vrs.len(), ints.as_mut_ptr(), n)
            };
            self.checked(i, "fmi3GetInt32", s, before);
            if s != OK {
                return None;
            }
            bits.extend(ints.iter().map(|&x| u64::from(x as u32)));
        }
        Some(bits)
    }

    /// FMI 3.0: fmi3GetFMUState never gives NULL, and overwrites a given state in place.
    fn check_new_state(&mut self, p: State, given: Option<State>) -> bool {
        if p.is_null() {
            self.fail("fmi3GetFMUState returned fmi3OK and a NULL state".into());
            return false;
        }
        if given.is_some_and(|old| p != old) {
            self.fail("fmi3GetFMUState did not overwrite the state it was given".into());
        }
        true
    }
}

impl Fuzzer<'_, Fmi3> {
    fn finite_or_fail(&mut self, func: &str, status: sys::fmi3Status, values: &[f64]) {
        if status == OK {
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                self.fail(format!(
                    "{func} returned fmi3OK with value {} at {k}",
                    values[k]
                ));
            }
        }
    }

    fn real(&mut self) -> f64 {
        match self.rng.gen_range(0..16) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => f64::MAX,
            4 => 5e-324,
            5 => -0.0,
            _ => self.rng.gen_range(-100.0..100.0),
        }
    }

    /// Some of `vars` (whole arrays), with the total number of values; hostile lists
    /// hold unknown references too.
    fn pick(&mut self, vars: &[Var3], hostile: bool) -> (Vec<u32>, usize) {
        let n = if vars.is_empty() {
            1
        } else {
            self.rng.gen_range(1..=vars.len().min(4))
        };
        let mut vrs = Vec::new();
        let mut len = 0;
        for _ in 0..n {
            if vars.is_empty() || (hostile && self.rng.gen_bool(0.3)) {
                vrs.push(
                    *[u32::MAX, 9999, 1 << 20]
                        .choose(&mut self.rng)
                        .expect("non-empty"),
                );
                len += 1;
            } else {
                let v = vars[self.rng.gen_range(0..vars.len())];
                vrs.push(v.vr);
                len += v.len;
            }
        }
        (vrs, len)
    }

    /// A hostile value count near `n`.
    fn wrong_count(&mut self, n: usize) -> usize {
        match self.rng.gen_range(0..4) {
            0 => n + 1,
            1 => n.saturating_sub(1),
            2 => 0,
            _ => n,
        }
    }

    /// The declared Float64 or Int32 variable `vr`.
    fn declared(&self, vr: u32) -> Option<Var3> {
        self.t
            .floats
            .iter()
            .chain(&self.t.ints)
            .find(|v| v.vr == vr)
            .copied()
    }

    /// An instantiation with one bad argument: NULL is the only answer, with a message.
    fn bad_instantiate(&mut self) {
        let log = Box::<Counter>::default();
        let wrong = CString::new("{00000000-0000-8000-8000-000000000000}").expect("no NUL");
        let missing = CString::new("/nonexistent/smartbeam/resources/").expect("no NUL");
        let (token, res) = match self.rng.gen_range(0..3) {
            0 => (wrong.as_ptr(), self.t.resources.as_ptr()),
            1 => (null(), self.t.resources.as_ptr()),
            _ => (self.t.token.as_ptr(), missing.as_ptr()),
        };
        let event_mode = self.rng.gen_bool(0.2);
        let (token, res) = if event_mode {
            (self.t.token.as_ptr(), self.t.resources.as_ptr())
        } else {
            (token, res)
        };
        // SAFETY: NULL or valid strings, a live environment.
        let c = unsafe {
            self.t.lib.fmi3InstantiateCoSimulation(
                self.names[0].as_ptr(),
                token,
                res,
                false,
                false,
                event_mode,
                false,
                null(),
                0,
                environment(&*log),
                callback::<Counter>(),
                None,
            )
        };
        // SAFETY: no logger: the FMU cannot say why, and must not crash.
        let c2 = unsafe {
            self.t.lib.fmi3InstantiateModelExchange(
                self.names[0].as_ptr(),
                wrong.as_ptr(),
                self.t.resources.as_ptr(),
                false,
                false,
                null_mut(),
                None,
            )
        };
        // Scheduled Execution is not offered: NULL even with valid arguments.
        let se_log = Box::<Counter>::default();
        // SAFETY: valid strings, a live environment, no clock callbacks.
        let c3 = unsafe {
            self.t.lib.fmi3InstantiateScheduledExecution(
                self.names[0].as_ptr(),
                self.t.token.as_ptr(),
                self.t.resources.as_ptr(),
                false,
                false,
                environment(&*se_log),
                callback::<Counter>(),
                None,
                None,
                None,
            )
        };
        self.calls += 3;
        for (what, p) in [
            ("a bad fmi3InstantiateCoSimulation", c),
            ("fmi3InstantiateModelExchange with a wrong token", c2),
            ("fmi3InstantiateScheduledExecution", c3),
        ] {
            if !p.is_null() {
                self.fail(format!("{what} returned an instance"));
                // SAFETY: the instance it returned.
                unsafe { self.t.lib.fmi3FreeInstance(p) };
            }
        }
        if c.is_null() && log.errors() == 0 {
            self.fail("a refused fmi3InstantiateCoSimulation logged no error".into());
        }
        if c3.is_null() && se_log.errors() == 0 {
            self.fail("a refused fmi3InstantiateScheduledExecution logged no error".into());
        }
    }

    /// Calls on a NULL instance: refused (there is nothing to log to), never a crash.
    fn null_instance(&mut self) {
        let mut v = [0.0; 20];
        let vr = [1u32];
        let mut n = 0usize;
        let mut flags = [false; 5];
        let mut p: sys::fmi3FMUState = null_mut();
        let bytes = [0u8; 64];
        let l = &self.t.lib;
        let c = null_mut();
        let f = flags.as_mut_ptr();
        // SAFETY: NULL instance: must be refused without a crash; the other arguments
        // are valid.
        let s = unsafe {
            match self.rng.gen_range(0..14) {
                0 => l.fmi3DoStep(c, 0.0, 1e-3, true, f, f.add(1), f.add(2), v.as_mut_ptr()),
                1 => l.fmi3GetFloat64(c, vr.as_ptr(), 1, v.as_mut_ptr(), 4),
                2 => l.fmi3SetTime(c, 0.0),
                3 => l.fmi3Reset(c),
                4 => l.fmi3GetFMUState(c, &mut p),
                5 => l.fmi3SetFMUState(c, p),
                6 => l.fmi3SerializedFMUStateSize(c, p, &mut n),
                7 => l.fmi3DeserializeFMUState(c, bytes.as_ptr(), bytes.len(), &mut p),
                8 => l.fmi3GetContinuousStates(c, v.as_mut_ptr(), self.t.nx.min(20)),
                9 => l.fmi3CompletedIntegratorStep(c, true, f, f.add(1)),
                10 => l.fmi3UpdateDiscreteStates(
                    c,
                    f,
                    f.add(1),
                    f.add(2),
                    f.add(3),
                    f.add(4),
                    v.as_mut_ptr(),
                ),
                11 => l.fmi3GetNumberOfContinuousStates(c, &mut n),
                12 => l.fmi3EnterEventMode(c),
                _ => l.fmi3SetDebugLogging(c, true, 0, null()),
            }
        };
        self.calls += 1;
        if s == OK || s > FATAL {
            self.fail(format!("a call on a NULL instance returned {s}"));
        }
        if !p.is_null() {
            self.fail("a call on a NULL instance returned an FMU state".into());
        }
    }

    fn simple(&mut self, i: usize, func: &'static str) {
        let c = self.insts[i].c;
        let before = self.errors(i);
        let l = &self.t.lib;
        // SAFETY: a live instance.
        let s = unsafe {
            match func {
                "fmi3ExitInitializationMode" => l.fmi3ExitInitializationMode(c),
                "fmi3EnterContinuousTimeMode" => l.fmi3EnterContinuousTimeMode(c),
                "fmi3EnterEventMode" => l.fmi3EnterEventMode(c),
                "fmi3Terminate" => l.fmi3Terminate(c),
                _ => l.fmi3Reset(c),
            }
        };
        self.checked(i, func, s, before);
        if s < ERROR {
            let inst = &mut self.insts[i];
            inst.phase = match (func, inst.phase) {
                ("fmi3ExitInitializationMode", _) => Phase::Running,
                ("fmi3EnterContinuousTimeMode", _) => Phase::Continuous,
                ("fmi3EnterEventMode", _) => Phase::Running,
                ("fmi3Terminate", _) => Phase::Terminated,
                ("fmi3Reset", _) => {
                    inst.time = 0.0;
                    Phase::Instantiated
                }
                (_, p) => p,
            };
        }
    }

    fn enter_initialization(&mut self, i: usize, hostile: bool) {
        let (tol_def, tol, start, stop_def, stop) = if hostile {
            (
                self.rng.gen(),
                self.real(),
                self.real(),
                self.rng.gen(),
                self.real(),
            )
        } else {
            (false, 0.0, 0.0, false, 0.0)
        };
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: a live instance.
        let s = unsafe {
            self.t
                .lib
                .fmi3EnterInitializationMode(c, tol_def, tol, start, stop_def, stop)
        };
        self.checked(i, "fmi3EnterInitializationMode", s, before);
        if s < ERROR {
            self.insts[i].phase = Phase::Initialization;
            self.insts[i].time = if start.is_finite() { start } else { 0.0 };
        }
    }

    fn set_debug_logging(&mut self, i: usize) {
        let (on, chosen) = self.debug_categories();
        let cs: Vec<CString> = chosen
            .iter()
            .map(|n| CString::new(*n).expect("no NUL"))
            .collect();
        let ptrs: Vec<sys::fmi3String> = cs.iter().map(|c| c.as_ptr()).collect();
        let null_list = !ptrs.is_empty() && self.rng.gen_bool(0.05);
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: ptrs holds ptrs.len() valid strings (or the list is NULL on purpose).
        let s = unsafe {
            self.t.lib.fmi3SetDebugLogging(
                c,
                on,
                ptrs.len(),
                if null_list { null() } else { ptrs.as_ptr() },
            )
        };
        self.checked(i, "fmi3SetDebugLogging", s, before);
        // The first six are the FMUs' categories.
        let unknown = chosen.iter().any(|n| !CATEGORIES[..6].contains(n));
        if null_list || unknown {
            self.expect_error(
                "fmi3SetDebugLogging",
                "with an unknown category or a NULL list",
                s,
            );
        } else if s == OK && (chosen.is_empty() || chosen.contains(&"logStatusError")) {
            self.insts[i].log_error = on;
        }
        self.keep_error_logging(i);
    }

    fn get_floats(&mut self, i: usize, hostile: bool) {
        let (vrs, n) = self.pick(&self.t.floats.clone(), hostile);
        let nv = if hostile { self.wrong_count(n) } else { n };
        let mut v = vec![0.0; n + 1];
        let null_ptr = hostile && self.rng.gen_bool(0.15);
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: v holds n + 1 ≥ nv values; NULL pointers are the hostile case.
        let s = unsafe {
            if null_ptr {
                if self.rng.gen() {
                    self.t
                        .lib
                        .fmi3GetFloat64(c, null(), vrs.len(), v.as_mut_ptr(), nv)
                } else {
                    self.t
                        .lib
                        .fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), null_mut(), nv)
                }
            } else {
                self.t
                    .lib
                    .fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), nv)
            }
        };
        self.checked(i, "fmi3GetFloat64", s, before);
        self.finite_or_fail("fmi3GetFloat64", s, &v[..nv.min(n)]);
    }

    fn get_ints(&mut self, i: usize, hostile: bool) {
        let (vrs, n) = self.pick(&self.t.ints.clone(), hostile);
        let nv = if hostile { self.wrong_count(n) } else { n };
        let mut v = vec![0i32; n + 1];
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: v holds n + 1 ≥ nv values.
        let s = unsafe {
            self.t
                .lib
                .fmi3GetInt32(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), nv)
        };
        self.checked(i, "fmi3GetInt32", s, before);
    }

    /// fmi3SetInt32 with hostile value references, counts and values.
    fn set_ints(&mut self, i: usize) {
        let (vrs, n) = self.pick(&self.t.ints.clone(), true);
        let nv = self.wrong_count(n);
        let v: Vec<i32> = (0..=n)
            .map(|_| {
                *[0, 1, -1, 7, i32::MAX, i32::MIN]
                    .choose(&mut self.rng)
                    .expect("non-empty")
            })
            .collect();
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: v holds n + 1 ≥ nv values.
        let s = unsafe {
            self.t
                .lib
                .fmi3SetInt32(c, vrs.as_ptr(), vrs.len(), v.as_ptr(), nv)
        };
        self.checked(i, "fmi3SetInt32", s, before);
    }

    fn set_floats(&mut self, i: usize, inputs: bool, hostile: bool) {
        let vars = if inputs {
            self.t.inputs.clone()
        } else {
            self.t.params.clone()
        };
        let (vrs, n) = self.pick(&vars, hostile);
        let nv = if hostile { self.wrong_count(n) } else { n };
        let v: Vec<f64> = (0..=n)
            .map(|_| {
                if hostile {
                    self.real()
                } else if inputs {
                    self.rng.gen_range(-100.0..100.0)
                } else {
                    self.rng.gen_range(0.5..2.0)
                }
            })
            .collect();
        let null_values = hostile && self.rng.gen_bool(0.15);
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: v holds n + 1 ≥ nv values.
        let s = unsafe {
            if null_values {
                self.t
                    .lib
                    .fmi3SetFloat64(c, vrs.as_ptr(), vrs.len(), null(), nv)
            } else {
                self.t
                    .lib
                    .fmi3SetFloat64(c, vrs.as_ptr(), vrs.len(), v.as_ptr(), nv)
            }
        };
        // A parameter set refused (out of its range) fails the call but not the instance.
        let phase = self.insts[i].phase;
        self.checked(i, "fmi3SetFloat64", s, before);
        if s == ERROR {
            self.insts[i].phase = phase;
        }
    }

    fn do_step(&mut self, i: usize, t: f64, h: f64, hostile: bool) {
        let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
        let null_out = hostile && self.rng.gen_bool(0.3);
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: a live instance; the out-pointers are locals or NULL (hostile).
        let s = unsafe {
            if null_out {
                self.t.lib.fmi3DoStep(
                    c,
                    t,
                    h,
                    true,
                    null_mut(),
                    null_mut(),
                    null_mut(),
                    null_mut(),
                )
            } else {
                self.t
                    .lib
                    .fmi3DoStep(c, t, h, true, &mut ev, &mut term, &mut early, &mut last)
            }
        };
        let phase = self.insts[i].phase;
        self.checked(i, "fmi3DoStep", s, before);
        if s == OK {
            self.insts[i].time = t + h;
        } else if s == ERROR && phase != Phase::Running {
            // A refusal in the wrong state leaves the state as it was.
            self.insts[i].phase = phase;
        }
    }

    fn set_time(&mut self, i: usize, hostile: bool) {
        let time = self.insts[i].time;
        let t = if hostile { self.real() } else { time + 1e-3 };
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: a live instance.
        let s = unsafe { self.t.lib.fmi3SetTime(c, t) };
        self.checked(i, "fmi3SetTime", s, before);
        if s == OK {
            self.insts[i].time = t;
        }
    }

    fn set_states(&mut self, i: usize, hostile: bool) {
        let nx = self.t.nx;
        let n = if hostile { self.wrong_count(nx) } else { nx };
        let x: Vec<f64> = (0..=nx)
            .map(|_| {
                if hostile {
                    self.real()
                } else {
                    self.rng.gen_range(-1e-3..1e-3)
                }
            })
            .collect();
        let null_x = hostile && self.rng.gen_bool(0.2);
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: x holds nx + 1 ≥ n values.
        let s = unsafe {
            self.t
                .lib
                .fmi3SetContinuousStates(c, if null_x { null() } else { x.as_ptr() }, n)
        };
        self.checked(i, "fmi3SetContinuousStates", s, before);
    }

    fn derivatives(&mut self, i: usize, hostile: bool) {
        let nx = self.t.nx;
        let n = if hostile { self.wrong_count(nx) } else { nx };
        let mut dx = vec![0.0; nx + 1];
        let null_dx = hostile && self.rng.gen_bool(0.2);
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: dx holds nx + 1 ≥ n values.
        let s = unsafe {
            self.t.lib.fmi3GetContinuousStateDerivatives(
                c,
                if null_dx { null_mut() } else { dx.as_mut_ptr() },
                n,
            )
        };
        self.checked(i, "fmi3GetContinuousStateDerivatives", s, before);
        self.finite_or_fail("fmi3GetContinuousStateDerivatives", s, &dx[..n.min(nx)]);
    }

    /// fmi3GetContinuousStates or (`nominals`) fmi3GetNominalsOfContinuousStates.
    fn state_vector(&mut self, i: usize, nominals: bool, hostile: bool) {
        let nx = self.t.nx;
        let n = if hostile { self.wrong_count(nx) } else { nx };
        let mut v = vec![f64::NAN; nx + 1];
        let null_v = hostile && self.rng.gen_bool(0.2);
        let out = if null_v { null_mut() } else { v.as_mut_ptr() };
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: v holds nx + 1 ≥ n values (or the pointer is NULL on purpose).
        let (func, s) = unsafe {
            if nominals {
                (
                    "fmi3GetNominalsOfContinuousStates",
                    self.t.lib.fmi3GetNominalsOfContinuousStates(c, out, n),
                )
            } else {
                (
                    "fmi3GetContinuousStates",
                    self.t.lib.fmi3GetContinuousStates(c, out, n),
                )
            }
        };
        self.checked(i, func, s, before);
        if n != nx || (null_v && n > 0) {
            self.expect_error(func, "with a wrong count or a NULL array", s);
            return;
        }
        self.finite_or_fail(func, s, &v[..n]);
        if nominals && s == OK {
            if let Some(k) = v[..n].iter().position(|&x| x.is_nan() || x <= 0.0) {
                self.fail(format!(
                    "{func} returned fmi3OK with nominal {} ≤ 0 at {k}",
                    v[k]
                ));
            }
        }
    }

    /// fmi3GetNumberOfContinuousStates or fmi3GetNumberOfEventIndicators.
    fn counts(&mut self, i: usize, hostile: bool) {
        let null_n = hostile && self.rng.gen_bool(0.3);
        let indicators: bool = self.rng.gen();
        let mut n = usize::MAX;
        let out: *mut usize = if null_n { null_mut() } else { &mut n };
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: `out` is a local or NULL on purpose.
        let (func, s, want) = unsafe {
            if indicators {
                (
                    "fmi3GetNumberOfEventIndicators",
                    self.t.lib.fmi3GetNumberOfEventIndicators(c, out),
                    0,
                )
            } else {
                (
                    "fmi3GetNumberOfContinuousStates",
                    self.t.lib.fmi3GetNumberOfContinuousStates(c, out),
                    self.t.nx,
                )
            }
        };
        self.checked(i, func, s, before);
        if null_n {
            self.expect_error(func, "with a NULL pointer", s);
        } else if s == OK && n != want {
            self.fail(format!(
                "{func} gave {n}, the model description declares {want}"
            ));
        }
    }

    /// fmi3GetEventIndicators: the models have none, so only `nEventIndicators = 0`.
    fn event_indicators(&mut self, i: usize, hostile: bool) {
        let n = if hostile {
            self.rng.gen_range(1..=3)
        } else {
            0
        };
        let mut z = [f64::NAN; 4];
        let out = if self.rng.gen_bool(0.2) {
            null_mut()
        } else {
            z.as_mut_ptr()
        };
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: z holds 4 > n values (or the pointer is NULL).
        let s = unsafe { self.t.lib.fmi3GetEventIndicators(c, out, n) };
        self.checked(i, "fmi3GetEventIndicators", s, before);
        if n > 0 {
            self.expect_error(
                "fmi3GetEventIndicators",
                "with nEventIndicators > 0 (the model has none)",
                s,
            );
        }
    }

    fn completed_step(&mut self, i: usize, hostile: bool) {
        let (mut ev, mut term) = (true, true);
        let null_at = (hostile && self.rng.gen_bool(0.5)).then(|| self.rng.gen_range(0..2));
        let pe: *mut bool = if null_at == Some(0) {
            null_mut()
        } else {
            &mut ev
        };
        let pt: *mut bool = if null_at == Some(1) {
            null_mut()
        } else {
            &mut term
        };
        let no_prior = self.rng.gen();
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: locals or NULL on purpose.
        let s = unsafe { self.t.lib.fmi3CompletedIntegratorStep(c, no_prior, pe, pt) };
        let func = "fmi3CompletedIntegratorStep";
        self.checked(i, func, s, before);
        if null_at.is_some() {
            self.expect_error(func, "with a NULL out-pointer", s);
        } else if s == OK && (ev || term) {
            self.fail(format!(
                "{func} gave enterEventMode = {ev}, terminateSimulation = {term}: the \
                 model has no step events"
            ));
        }
    }

    fn update_discrete(&mut self, i: usize, hostile: bool) {
        let mut flags = [true; 5];
        let mut next = f64::NAN;
        let null_at = (hostile && self.rng.gen_bool(0.5)).then(|| self.rng.gen_range(0..6));
        let f = flags.as_mut_ptr();
        let ptr = |k: usize| {
            if null_at == Some(k) {
                null_mut()
            } else {
                f.wrapping_add(k)
            }
        };
        let pn: *mut f64 = if null_at == Some(5) {
            null_mut()
        } else {
            &mut next
        };
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: pointers into the locals, or NULL on purpose.
        let s = unsafe {
            self.t
                .lib
                .fmi3UpdateDiscreteStates(c, ptr(0), ptr(1), ptr(2), ptr(3), ptr(4), pn)
        };
        let func = "fmi3UpdateDiscreteStates";
        self.checked(i, func, s, before);
        if null_at.is_some() {
            self.expect_error(func, "with a NULL out-pointer", s);
        } else if s == OK && flags.iter().any(|&b| b) {
            self.fail(format!(
                "{func} gave (discreteStatesNeedUpdate, terminateSimulation, \
                 nominalsChanged, valuesChanged, nextEventTimeDefined) = {flags:?}: the \
                 model has no discrete states and no time events"
            ));
        }
    }

    /// The unknowns (state derivatives or outputs) and knowns (states and inputs) of a
    /// partial derivative.
    fn partial_vars(&mut self) -> (Vec<Var3>, Vec<Var3>) {
        let unknowns = if self.rng.gen() {
            self.t.derivatives.clone()
        } else {
            self.t.outputs.clone()
        };
        let mut knowns = self.t.states.clone();
        knowns.extend(self.t.inputs.iter().copied());
        (unknowns, knowns)
    }

    /// fmi3GetDirectionalDerivative or (`adjoint`) fmi3GetAdjointDerivative.
    fn partial(&mut self, i: usize, adjoint: bool, hostile: bool) {
        let (unknown_vars, known_vars) = self.partial_vars();
        let (unknowns, nu) = self.pick(&unknown_vars, hostile);
        let (knowns, nk) = self.pick(&known_vars, hostile);
        // Directional: one seed per known element, one result per unknown; adjoint: the
        // reverse.
        let (n_in, n_out) = if adjoint { (nu, nk) } else { (nk, nu) };
        let (ns, nsens) = if hostile {
            (self.wrong_count(n_in), self.wrong_count(n_out))
        } else {
            (n_in, n_out)
        };
        let seed: Vec<f64> = (0..=n_in)
            .map(|_| {
                if hostile {
                    self.real()
                } else {
                    self.rng.gen_range(-1.0..1.0)
                }
            })
            .collect();
        let mut sens = vec![0.0; n_out + 1];
        let phase = self.insts[i].phase;
        let (func, s) = self.derivative(
            i,
            adjoint,
            (&unknowns, &knowns),
            &seed[..ns],
            &mut sens[..nsens],
        );
        if s == ERROR && hostile {
            self.insts[i].phase = phase;
        }
        self.finite_or_fail(func, s, &sens[..nsens.min(n_out)]);
    }

    /// fmi3GetDirectionalDerivative or (`adjoint`) fmi3GetAdjointDerivative of the
    /// `unknowns` with respect to the `knowns`, all of `seed` in, all of `sens` out,
    /// checked as any call: the function's name and status.
    fn derivative(
        &mut self,
        i: usize,
        adjoint: bool,
        (unknowns, knowns): (&[u32], &[u32]),
        seed: &[f64],
        sens: &mut [f64],
    ) -> (&'static str, Status) {
        let c = self.insts[i].c;
        let before = self.errors(i);
        let l = &self.t.lib;
        let (u, nu, k, nk) = (
            unknowns.as_ptr(),
            unknowns.len(),
            knowns.as_ptr(),
            knowns.len(),
        );
        let (ns, nsens) = (seed.len(), sens.len());
        let (seed, sens) = (seed.as_ptr(), sens.as_mut_ptr());
        // SAFETY: every array holds the number of elements passed with it.
        let (func, s) = unsafe {
            if adjoint {
                (
                    "fmi3GetAdjointDerivative",
                    l.fmi3GetAdjointDerivative(c, u, nu, k, nk, seed, ns, sens, nsens),
                )
            } else {
                (
                    "fmi3GetDirectionalDerivative",
                    l.fmi3GetDirectionalDerivative(c, u, nu, k, nk, seed, ns, sens, nsens),
                )
            }
        };
        self.checked(i, func, s, before);
        (func, s)
    }

    /// The transpose identity on one row: with J the block ∂unknowns/∂knowns,
    /// fmi3GetAdjointDerivative with seed e_r gives row r of J, and its product with a
    /// seed v must be element r of fmi3GetDirectionalDerivative's J·v (both sums of the
    /// same products, so equal to their rounding).
    fn transpose(&mut self, i: usize) {
        let (unknown_vars, known_vars) = self.partial_vars();
        let (unknowns, nu) = self.pick(&unknown_vars, false);
        let (knowns, nk) = self.pick(&known_vars, false);
        let v: Vec<f64> = (0..nk).map(|_| self.rng.gen_range(-1.0..1.0)).collect();
        let mut jv = vec![f64::NAN; nu];
        let (_, s) = self.derivative(i, false, (&unknowns, &knowns), &v, &mut jv);
        self.finite_or_fail("fmi3GetDirectionalDerivative", s, &jv);
        if s != OK {
            return;
        }
        let r = self.rng.gen_range(0..nu);
        let mut e = vec![0.0; nu];
        e[r] = 1.0;
        let mut row = vec![f64::NAN; nk];
        let (_, s) = self.derivative(i, true, (&unknowns, &knowns), &e, &mut row);
        self.finite_or_fail("fmi3GetAdjointDerivative", s, &row);
        if s != OK {
            let m = self.log(i).last();
            self.fail(format!(
                "fmi3GetAdjointDerivative refused the unknowns and knowns \
                 fmi3GetDirectionalDerivative accepted: {m}"
            ));
            return;
        }
        let (dot, mag) = row.iter().zip(&v).fold((0.0f64, 0.0f64), |(d, m), (a, b)| {
            (d + a * b, m + (a * b).abs())
        });
        let tol = 4.0 * (nk as f64 + 1.0) * f64::EPSILON * mag;
        if (dot - jv[r]).abs() > tol {
            self.fail(format!(
                "fmi3GetAdjointDerivative and fmi3GetDirectionalDerivative disagree: \
                 (e_{r}ᵀ·J)·v = {dot:e}, (J·v)[{r}] = {:e} (tolerance {tol:e})",
                jv[r]
            ));
        }
    }

    /// fmi3GetNumberOfVariableDependencies, then fmi3GetVariableDependencies with that
    /// count (a wrong one or NULL arrays when hostile).
    fn dependencies(&mut self, i: usize, hostile: bool) {
        let mut dependents = self.t.outputs.clone();
        dependents.extend(self.t.derivatives.iter().copied());
        dependents.extend(self.t.ints.iter().copied());
        let vr = if dependents.is_empty() || (hostile && self.rng.gen_bool(0.4)) {
            let input = self.t.inputs.first().map_or(1, |v| v.vr);
            *[u32::MAX, 9999, 0, input]
                .choose(&mut self.rng)
                .expect("non-empty")
        } else {
            dependents[self.rng.gen_range(0..dependents.len())].vr
        };
        let null_n = hostile && self.rng.gen_bool(0.2);
        let mut n = usize::MAX;
        let out: *mut usize = if null_n { null_mut() } else { &mut n };
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: a local or NULL on purpose.
        let s = unsafe { self.t.lib.fmi3GetNumberOfVariableDependencies(c, vr, out) };
        let func = "fmi3GetNumberOfVariableDependencies";
        self.checked(i, func, s, before);
        if null_n {
            self.expect_error(func, "with a NULL pointer", s);
            return;
        }
        if s != OK {
            return;
        }
        if n > 1 << 16 {
            self.fail(format!("{func} gave {n} dependencies of vr {vr}"));
            return;
        }
        let m = if hostile { self.wrong_count(n) } else { n };
        let mut ed = vec![usize::MAX; n + 1];
        let mut ind = vec![u32::MAX; n + 1];
        let mut ei = vec![usize::MAX; n + 1];
        let mut kinds = vec![sys::fmi3DependencyKind::MAX; n + 1];
        let null_arrays = hostile && m > 0 && self.rng.gen_bool(0.2);
        let before = self.errors(i);
        // SAFETY: every array holds n + 1 ≥ m elements (or one is NULL on purpose).
        let s = unsafe {
            self.t.lib.fmi3GetVariableDependencies(
                c,
                vr,
                ed.as_mut_ptr(),
                ind.as_mut_ptr(),
                ei.as_mut_ptr(),
                if null_arrays {
                    null_mut()
                } else {
                    kinds.as_mut_ptr()
                },
                m,
            )
        };
        let func = "fmi3GetVariableDependencies";
        self.checked(i, func, s, before);
        if m != n || null_arrays {
            self.expect_error(func, "with a wrong count or a NULL array", s);
            return;
        }
        if s != OK {
            let msg = self.log(i).last();
            self.fail(format!(
                "{func} refused nDependencies = {n} for vr {vr}, the count \
                 fmi3GetNumberOfVariableDependencies gave: {msg}"
            ));
            return;
        }
        let Some(dep) = self.declared(vr) else {
            return self.fail(format!(
                "{func} gave dependencies of vr {vr}, which is not a Float64 or Int32 \
                 variable"
            ));
        };
        for j in 0..n {
            let indep = self.declared(ind[j]);
            let bad = if ed[j] > dep.len {
                Some(format!("element {} of a variable of {}", ed[j], dep.len))
            } else if let Some(w) = indep {
                (ei[j] > w.len).then(|| format!("independent element {} of {}", ei[j], w.len))
            } else {
                Some(format!("undeclared independent vr {}", ind[j]))
            };
            let bad = bad.or_else(|| {
                (!(sys::fmi3DependencyKind_fmi3Constant..=sys::fmi3DependencyKind_fmi3Dependent)
                    .contains(&kinds[j]))
                .then(|| format!("dependency kind {}", kinds[j]))
            });
            if let Some(b) = bad {
                self.fail(format!("{func} of vr {vr}, dependency {j}: {b}"));
                return;
            }
        }
    }

    /// A function our FMUs refuse by design: the typed get/set of a type no variable has
    /// (or of Boolean and String with value references of other types), the clock
    /// functions, configuration mode, fmi3EvaluateDiscreteStates, fmi3EnterStepMode,
    /// fmi3ActivateModelPartition and fmi3GetOutputDerivatives. fmi3Error whenever a
    /// value reference is named; an empty typed or clock call is only checked as any.
    fn refused(&mut self, i: usize) {
        let mut vars = self.t.floats.clone();
        vars.extend(self.t.ints.iter().copied());
        let (vrs, n) = self.pick(&vars, true);
        let empty = self.rng.gen_bool(0.1);
        let (nvr, nv) = if empty { (0, 0) } else { (vrs.len(), n) };
        let args = Refused {
            vrs,
            nvr,
            nv,
            m: n + 1,
        };
        let c = self.insts[i].c;
        let l = &self.t.lib;
        let which = self.rng.gen_range(0..44);
        let before = self.errors(i);
        // SAFETY: a live instance; `args` describes its arrays.
        let (func, s) = unsafe {
            match which {
                0..=21 => refused_get_set(l, c, which, &args),
                22..=31 => refused_clock(l, c, which, &args),
                _ => refused_mode(l, c, which, &args, n, self.insts[i].time),
            }
        };
        self.checked(i, func, s, before);
        if which >= 32 || nvr > 0 {
            self.expect_error(func, "(not offered by this FMU)", s);
        }
    }

    // ---- FMU states -------------------------------------------------------------

    /// A state of another instance of the same FMU: refused by fmi3SetFMUState,
    /// fmi3SerializedFMUStateSize and fmi3FreeFMUState without being touched; its
    /// serialized bytes are accepted by an instance of the same interface.
    fn foreign_state(&mut self, i: usize) {
        let Some(j) = self.other_with_state(i) else {
            return self.get_state(i);
        };
        let k = self.rng.gen_range(0..self.insts[j].snaps.len());
        let p = self.insts[j].snaps[k].ptr;
        let c = self.insts[i].c;
        let which = self.rng.gen_range(0..4);
        if which == 3 {
            return self.transfer(i, j, k);
        }
        let mut n = 0usize;
        let mut q = p;
        let before = self.errors(i);
        // SAFETY: the FMU must refuse a state that is not its own without touching it.
        let (func, s) = unsafe {
            match which {
                0 => ("fmi3SetFMUState", self.t.lib.fmi3SetFMUState(c, p)),
                1 => (
                    "fmi3SerializedFMUStateSize",
                    self.t.lib.fmi3SerializedFMUStateSize(c, p, &mut n),
                ),
                _ => ("fmi3FreeFMUState", self.t.lib.fmi3FreeFMUState(c, &mut q)),
            }
        };
        self.checked(i, func, s, before);
        self.expect_error(func, "with a state of another instance", s);
        if s == OK && which == 2 {
            // Whatever it did, the state is not used again.
            self.insts[j].snaps.remove(k);
        }
    }

    /// Serialized bytes of instance j's state k deserialized by instance i: accepted
    /// (and then restored bit for bit) when both have the same interface.
    fn transfer(&mut self, i: usize, j: usize, k: usize) {
        let p = self.insts[j].snaps[k].ptr;
        let Some(bytes) = self.serialized(j, p) else {
            return;
        };
        let (s, q) = self.deserialize(i, &bytes, null_mut());
        let same = self.insts[i].me == self.insts[j].me;
        if s != OK {
            if same {
                let m = self.log(i).last();
                self.fail(format!(
                    "fmi3DeserializeFMUState refused bytes another instance of the same \
                     FMU and interface wrote: {m}"
                ));
            }
            return;
        }
        let from = &self.insts[j].snaps[k];
        let copy = Snap {
            ptr: q,
            phase: if same { from.phase } else { Phase::Failed },
            time: from.time,
            values: if same { from.values.clone() } else { None },
        };
        self.insts[i].snaps.push(copy);
        let last = self.insts[i].snaps.len() - 1;
        if same && self.rng.gen_bool(0.5) {
            self.restore(i, last);
        }
        self.trim_snaps(i);
    }

    /// fmi3SerializedFMUStateSize and fmi3SerializeFMUState (into a buffer one byte
    /// short, now and then: refused).
    fn serialized(&mut self, i: usize, p: sys::fmi3FMUState) -> Option<Vec<u8>> {
        let c = self.insts[i].c;
        let mut n = 0usize;
        let before = self.errors(i);
        // SAFETY: p is a live state of this instance; n is writable.
        let s = unsafe { self.t.lib.fmi3SerializedFMUStateSize(c, p, &mut n) };
        self.checked(i, "fmi3SerializedFMUStateSize", s, before);
        if s != OK {
            return None;
        }
        if n > 1 << 26 {
            self.fail(format!(
                "fmi3SerializedFMUStateSize gave {n} bytes for one state"
            ));
            return None;
        }
        let short = n > 0 && self.rng.gen_bool(0.05);
        let mut buf = vec![0u8; n];
        let before = self.errors(i);
        // SAFETY: buf holds n bytes (the FMU is told fewer on purpose when `short`).
        let s = unsafe {
            self.t
                .lib
                .fmi3SerializeFMUState(c, p, buf.as_mut_ptr(), if short { n - 1 } else { n })
        };
        self.checked(i, "fmi3SerializeFMUState", s, before);
        if short {
            self.expect_error("fmi3SerializeFMUState", "into a buffer one byte short", s);
            return None;
        }
        (s == OK).then_some(buf)
    }

    /// A held state serialized, deserialized (must be accepted: into a new state, or
    /// over a held one), serialized again (same bytes), restored (same values); then
    /// corrupted copies refused.
    fn serialize_round_trip(&mut self, i: usize) {
        if self.insts[i].snaps.is_empty() {
            return self.get_state(i);
        }
        let held = self.insts[i].snaps.len();
        let k = self.rng.gen_range(0..held);
        let p = self.insts[i].snaps[k].ptr;
        let Some(bytes) = self.serialized(i, p) else {
            return;
        };
        let over = (held >= Fmi3::MAX_SNAPS || self.rng.gen_bool(0.3))
            .then(|| self.rng.gen_range(0..held));
        let into = over.map_or(null_mut(), |m| self.insts[i].snaps[m].ptr);
        let (s, q) = self.deserialize(i, &bytes, into);
        if s != OK {
            let m = self.log(i).last();
            self.fail(format!(
                "fmi3DeserializeFMUState refused bytes the FMU wrote: {m}"
            ));
            return;
        }
        if over.is_some() && q != into {
            self.fail("fmi3DeserializeFMUState did not overwrite the state it was given".into());
        }
        let from = &self.insts[i].snaps[k];
        let copy = Snap {
            ptr: q,
            phase: from.phase,
            time: from.time,
            values: from.values.clone(),
        };
        let at = match over {
            Some(m) => {
                self.insts[i].snaps[m] = copy;
                m
            }
            None => {
                self.insts[i].snaps.push(copy);
                self.insts[i].snaps.len() - 1
            }
        };
        if let Some(again) = self.serialized(i, q) {
            if again != bytes {
                self.fail("a deserialized state serializes to different bytes".into());
            }
        }
        if self.rng.gen_bool(0.5) {
            self.restore(i, at);
        }
        // Corrupted copies: a flipped bit, a truncation, one byte short, an extra byte.
        let mut bad = bytes;
        let what = match self.rng.gen_range(0..4) {
            0 if !bad.is_empty() => {
                let at = self.rng.gen_range(0..bad.len());
                bad[at] ^= 1 << self.rng.gen_range(0..8);
                "with a flipped bit"
            }
            1 if !bad.is_empty() => {
                bad.truncate(self.rng.gen_range(0..bad.len()));
                "truncated"
            }
            2 if !bad.is_empty() => {
                bad.pop();
                "one byte short"
            }
            _ => {
                bad.push(self.rng.gen());
                "with an extra byte"
            }
        };
        let (s, q) = self.deserialize(i, &bad, null_mut());
        self.expect_error("fmi3DeserializeFMUState", what, s);
        if s == OK && !q.is_null() {
            self.hold_unchecked(i, q);
        }
    }

    fn deserialize_junk(&mut self, i: usize) {
        let n = self.rng.gen_range(0..300);
        let junk: Vec<u8> = (0..n).map(|_| self.rng.gen()).collect();
        let (s, q) = self.deserialize(i, &junk, null_mut());
        self.expect_error("fmi3DeserializeFMUState", "of random bytes", s);
        if s == OK && !q.is_null() {
            self.hold_unchecked(i, q);
        }
    }

    /// FMU-state calls with one NULL argument: fmi3Error.
    fn hostile_state(&mut self, i: usize) {
        let held = self.insts[i].snaps.len();
        let p = if held == 0 {
            null_mut()
        } else {
            self.insts[i].snaps[self.rng.gen_range(0..held)].ptr
        };
        let which = self.rng.gen_range(0..8);
        // Valid serialized bytes for the NULL-out-pointer case, where there are any.
        let bytes = if which == 7 && !p.is_null() {
            self.serialized(i, p)
        } else {
            None
        }
        .unwrap_or_else(|| vec![0u8; 64]);
        let mut buf = vec![0u8; bytes.len()];
        let mut n = 0usize;
        let mut q: sys::fmi3FMUState = null_mut();
        let c = self.insts[i].c;
        let l = &self.t.lib;
        let before = self.errors(i);
        // SAFETY: the non-NULL arguments are valid: locals, buffers of their length, a
        // state of this instance.
        let (func, what, s) = unsafe {
            match which {
                0 => (
                    "fmi3GetFMUState",
                    "with a NULL FMUState pointer",
                    l.fmi3GetFMUState(c, null_mut()),
                ),
                1 => (
                    "fmi3SetFMUState",
                    "with a NULL state",
                    l.fmi3SetFMUState(c, null_mut()),
                ),
                2 => (
                    "fmi3SerializedFMUStateSize",
                    "of a NULL state",
                    l.fmi3SerializedFMUStateSize(c, null_mut(), &mut n),
                ),
                3 if !p.is_null() => (
                    "fmi3SerializedFMUStateSize",
                    "with a NULL size pointer",
                    l.fmi3SerializedFMUStateSize(c, p, null_mut()),
                ),
                4 if !p.is_null() => (
                    "fmi3SerializeFMUState",
                    "into a NULL buffer",
                    l.fmi3SerializeFMUState(c, p, null_mut(), 1 << 16),
                ),
                5 => (
                    "fmi3SerializeFMUState",
                    "of a NULL state",
                    l.fmi3SerializeFMUState(c, null_mut(), buf.as_mut_ptr(), buf.len()),
                ),
                6 => (
                    "fmi3DeserializeFMUState",
                    "from a NULL buffer",
                    l.fmi3DeserializeFMUState(c, null(), 64, &mut q),
                ),
                _ => (
                    "fmi3DeserializeFMUState",
                    "with a NULL FMUState pointer",
                    l.fmi3DeserializeFMUState(c, bytes.as_ptr(), bytes.len(), null_mut()),
                ),
            }
        };
        self.checked(i, func, s, before);
        self.expect_error(func, what, s);
        if !q.is_null() {
            self.hold_unchecked(i, q);
        }
    }
}

/// The arguments of a call of a function refused by design (see `Fuzzer::refused`).
struct Refused {
    /// Value references (some unknown), `nvr` of them passed.
    vrs: Vec<u32>,
    /// `nValueReferences`.
    nvr: usize,
    /// `nValues`.
    nv: usize,
    /// The length of every value array (> nv ≥ nvr).
    m: usize,
}

/// The typed get/set (`which` 0 to 21, even: get) of a type no variable has, or of Boolean,
/// String and Binary with the value references of other types.
///
/// # Safety
/// `c` is a live instance of `l`.
unsafe fn refused_get_set(
    l: &sys::Fmi3Binding,
    c: Handle,
    which: u32,
    a: &Refused,
) -> (&'static str, Status) {
    let (vr, nvr, nv, m) = (a.vrs.as_ptr(), a.nvr, a.nv, a.m);
    macro_rules! get_set {
        ($get:ident, $set:ident, $zero:expr) => {{
            let mut v = vec![$zero; m];
            if which % 2 == 0 {
                (stringify!($get), l.$get(c, vr, nvr, v.as_mut_ptr(), nv))
            } else {
                (stringify!($set), l.$set(c, vr, nvr, v.as_ptr(), nv))
            }
        }};
    }
    let text = CString::new("x").expect("no NUL");
    let byte = [0u8; 1];
    let mut sizes = vec![1usize; m];
    // SAFETY: every array holds m > nv ≥ nvr elements; the strings and the binary values
    // point to live data.
    unsafe {
        match which {
            0 | 1 => get_set!(fmi3GetFloat32, fmi3SetFloat32, 0.0f32),
            2 | 3 => get_set!(fmi3GetInt8, fmi3SetInt8, 0i8),
            4 | 5 => get_set!(fmi3GetUInt8, fmi3SetUInt8, 0u8),
            6 | 7 => get_set!(fmi3GetInt16, fmi3SetInt16, 0i16),
            8 | 9 => get_set!(fmi3GetUInt16, fmi3SetUInt16, 0u16),
            10 | 11 => get_set!(fmi3GetUInt32, fmi3SetUInt32, 0u32),
            12 | 13 => get_set!(fmi3GetInt64, fmi3SetInt64, 0i64),
            14 | 15 => get_set!(fmi3GetUInt64, fmi3SetUInt64, 0u64),
            16 | 17 => get_set!(fmi3GetBoolean, fmi3SetBoolean, false),
            18 => {
                let mut v: Vec<sys::fmi3String> = vec![null(); m];
                let s = l.fmi3GetString(c, vr, nvr, v.as_mut_ptr(), nv);
                ("fmi3GetString", s)
            }
            19 => {
                let v: Vec<sys::fmi3String> = vec![text.as_ptr(); m];
                ("fmi3SetString", l.fmi3SetString(c, vr, nvr, v.as_ptr(), nv))
            }
            20 => {
                let mut v: Vec<sys::fmi3Binary> = vec![null(); m];
                let s = l.fmi3GetBinary(c, vr, nvr, sizes.as_mut_ptr(), v.as_mut_ptr(), nv);
                ("fmi3GetBinary", s)
            }
            _ => {
                let v: Vec<sys::fmi3Binary> = vec![byte.as_ptr(); m];
                let s = l.fmi3SetBinary(c, vr, nvr, sizes.as_ptr(), v.as_ptr(), nv);
                ("fmi3SetBinary", s)
            }
        }
    }
}

/// A clock function (`which` 22 to 31): fmi3GetClock, fmi3SetClock, fmi3GetInterval…,
/// fmi3GetShift…, fmi3SetInterval…, fmi3SetShift….
///
/// # Safety
/// `c` is a live instance of `l`.
unsafe fn refused_clock(
    l: &sys::Fmi3Binding,
    c: Handle,
    which: u32,
    a: &Refused,
) -> (&'static str, Status) {
    let (vr, nvr, m) = (a.vrs.as_ptr(), a.nvr, a.m);
    let mut f64s = vec![0.0f64; m];
    let mut u64a = vec![0u64; m];
    let mut u64b = vec![1u64; m];
    let mut quals = vec![0 as sys::fmi3IntervalQualifier; m];
    // SAFETY: every array holds m > nvr elements.
    unsafe {
        match which {
            22 | 23 => {
                let mut v = vec![false; m];
                if which == 22 {
                    ("fmi3GetClock", l.fmi3GetClock(c, vr, nvr, v.as_mut_ptr()))
                } else {
                    ("fmi3SetClock", l.fmi3SetClock(c, vr, nvr, v.as_ptr()))
                }
            }
            24 => (
                "fmi3GetIntervalDecimal",
                l.fmi3GetIntervalDecimal(c, vr, nvr, f64s.as_mut_ptr(), quals.as_mut_ptr()),
            ),
            25 => (
                "fmi3GetIntervalFraction",
                l.fmi3GetIntervalFraction(
                    c,
                    vr,
                    nvr,
                    u64a.as_mut_ptr(),
                    u64b.as_mut_ptr(),
                    quals.as_mut_ptr(),
                ),
            ),
            26 => (
                "fmi3GetShiftDecimal",
                l.fmi3GetShiftDecimal(c, vr, nvr, f64s.as_mut_ptr()),
            ),
            27 => (
                "fmi3GetShiftFraction",
                l.fmi3GetShiftFraction(c, vr, nvr, u64a.as_mut_ptr(), u64b.as_mut_ptr()),
            ),
            28 => (
                "fmi3SetIntervalDecimal",
                l.fmi3SetIntervalDecimal(c, vr, nvr, f64s.as_ptr()),
            ),
            29 => (
                "fmi3SetIntervalFraction",
                l.fmi3SetIntervalFraction(c, vr, nvr, u64a.as_ptr(), u64b.as_ptr()),
            ),
            30 => (
                "fmi3SetShiftDecimal",
                l.fmi3SetShiftDecimal(c, vr, nvr, f64s.as_ptr()),
            ),
            _ => (
                "fmi3SetShiftFraction",
                l.fmi3SetShiftFraction(c, vr, nvr, u64a.as_ptr(), u64b.as_ptr()),
            ),
        }
    }
}

/// A mode or partition function (`which` 32 to 43): configuration mode,
/// fmi3EvaluateDiscreteStates, fmi3EnterStepMode, fmi3ActivateModelPartition (at `time`)
/// and fmi3GetOutputDerivatives (of `n` values).
///
/// # Safety
/// `c` is a live instance of `l`.
unsafe fn refused_mode(
    l: &sys::Fmi3Binding,
    c: Handle,
    which: u32,
    a: &Refused,
    n: usize,
    time: f64,
) -> (&'static str, Status) {
    let mut f64s = vec![0.0f64; a.m];
    let orders = vec![1i32; a.m];
    // SAFETY: every array holds m > n elements.
    unsafe {
        match which {
            32 | 33 => (
                "fmi3EnterConfigurationMode",
                l.fmi3EnterConfigurationMode(c),
            ),
            34 | 35 => ("fmi3ExitConfigurationMode", l.fmi3ExitConfigurationMode(c)),
            36 | 37 => (
                "fmi3EvaluateDiscreteStates",
                l.fmi3EvaluateDiscreteStates(c),
            ),
            38 | 39 => ("fmi3EnterStepMode", l.fmi3EnterStepMode(c)),
            40 | 41 => (
                "fmi3ActivateModelPartition",
                l.fmi3ActivateModelPartition(c, a.vrs[0], time),
            ),
            _ => (
                "fmi3GetOutputDerivatives",
                l.fmi3GetOutputDerivatives(
                    c,
                    a.vrs.as_ptr(),
                    a.vrs.len(),
                    orders.as_ptr(),
                    f64s.as_mut_ptr(),
                    n,
                ),
            ),
        }
    }
}
