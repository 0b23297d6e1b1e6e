//! One trial: a seeded random sequence of FMI calls on one FMU, with the invariants
//! checked after every call.
//!
//! The sequence mixes calls a careful importer would make (instantiate, set parameters
//! and inputs, initialize, step contiguously, take and restore FMU states) with hostile
//! ones: unknown value references, `nvr = 0`, NULL pointers, NaN, ±inf, 1.7e308 and
//! subnormal values, zero, negative, huge and non-finite step sizes, time going
//! backwards or jumping, states restored across instances, serialized states truncated
//! or with a bit flipped, unknown log categories, bad instantiation arguments. Some
//! trials drive several instances at once on several threads, and are then repeated
//! serially: the two runs must agree bit for bit.
//!
//! Invariants (a violation is a [`Failure`]):
//! - every status is one of fmi2OK … fmi2Fatal, and never fmi2Fatal (an internal panic);
//! - a live instance that returns fmi2Error logs a message with status ≥ fmi2Error during
//!   the call (unless the host switched `logStatusError` off), and a refused
//!   fmi2Instantiate logs why;
//! - fmi2GetReal and fmi2GetRealStatus never return fmi2OK with a non-finite value;
//! - a state taken with fmi2GetFMUstate and restored with fmi2SetFMUstate gives back
//!   every Real and Integer bit for bit, also through fmi2SerializeFMUstate and
//!   fmi2DeSerializeFMUstate, which must accept what it wrote and write the same bytes
//!   again; a corrupted serialized state is refused.

use std::ffi::{c_char, c_int, CStr, CString};

use fmi2::host::HostCallbacks;
use fmi2::sys;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::{
    library_calls, Calls, Failure, Fmi, Fuzzer, Inst, Outcome, Phase, Snap, State, Status,
};
use crate::target::{Counter, Target};

const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;

/// FMI 2.0 Co-Simulation, for the shared parts of a trial.
pub struct Fmi2;

impl Fmi for Fmi2 {
    type Target = Target;
    type Log = HostCallbacks<Counter>;
    const VERSION: &'static str = "2.0";
    const PREFIX: &'static str = "fmi2";
    const OK: Status = OK;
    const ERROR: Status = ERROR;
    const FATAL: Status = sys::fmi2Status_fmi2Fatal;
    const MAX_INSTANCES: usize = 3;
    const SENSIBLE: f64 = 0.6;
    const MAX_SNAPS: usize = usize::MAX;

    fn counter(log: &Self::Log) -> &Counter {
        log.sink()
    }

    library_calls! {
        free_instance: fmi2FreeInstance,
        get_state: fmi2GetFMUstate,
        set_state: fmi2SetFMUstate,
        free_state: fmi2FreeFMUstate,
        deserialize: fmi2DeSerializeFMUstate,
        set_debug_logging: fmi2SetDebugLogging,
    }
}

/// Runs trial `seed` on `targets` (one is picked), several threads for some seeds.
pub fn run(targets: &[Target], seed: u64, calls: usize) -> Outcome {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let t = &targets[rng.gen_range(0..targets.len())];
    if rng.gen_bool(0.1) {
        // Several instances on several threads at once, each with its own sequence;
        // then each sequence again alone: the traces must be identical.
        let n = rng.gen_range(2..=4);
        let seeds: Vec<u64> = (0..n).map(|_| rng.gen()).collect();
        let together: Vec<Outcome> = std::thread::scope(|s| {
            let hs: Vec<_> = seeds
                .iter()
                .map(|&k| s.spawn(move || sequence(t, k, seed, calls / n)))
                .collect();
            hs.into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| Outcome {
                        failures: vec![Failure {
                            seed,
                            fmu: t.name.clone(),
                            call: 0,
                            what: "a fuzz thread panicked".into(),
                        }],
                        ..Outcome::default()
                    })
                })
                .collect()
        });
        let mut out = Outcome::default();
        for (k, o) in seeds.iter().zip(together) {
            let alone = sequence(t, *k, seed, calls / n);
            out.calls += o.calls + alone.calls;
            if alone.trace != o.trace {
                out.failures.push(Failure {
                    seed,
                    fmu: t.name.clone(),
                    call: o.calls,
                    what: format!(
                        "sub-sequence {k:#x}: the run on {n} threads differs from the run alone"
                    ),
                });
            }
            out.failures.extend(o.failures);
            out.failures.extend(alone.failures);
            out.trace ^= o.trace;
        }
        out
    } else {
        let k = rng.gen();
        sequence(t, k, seed, calls)
    }
}

/// One sequence of `calls` calls on `t` from the sub-seed `k` (`seed` is reported).
fn sequence(t: &Target, k: u64, seed: u64, calls: usize) -> Outcome {
    let mut f = Fuzzer::<Fmi2>::new(t, k, seed, &["inst0", "inst1", "inst2"]);
    f.check_strings();
    f.run(calls)
}

impl Calls for Fuzzer<'_, Fmi2> {
    fn instantiate(&mut self) {
        let cb = HostCallbacks::new(Counter::default());
        let slot = self
            .insts
            .iter()
            .position(|x| x.c.is_null())
            .unwrap_or(self.insts.len());
        let name = self.names[slot.min(2)].clone();
        let logging_on = c_int::from(self.rng.gen_bool(0.2));
        // SAFETY: valid strings and a live callback struct that outlives the instance.
        let c = unsafe {
            self.lib().fmi2Instantiate(
                name.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                self.t.guid.as_ptr(),
                self.t.uri.as_ptr(),
                cb.functions(),
                0,
                logging_on,
            )
        };
        self.calls += 1;
        if c.is_null() {
            let m = cb.sink().last();
            self.fail(format!("a valid fmi2Instantiate returned NULL: {m}"));
            return;
        }
        self.add_instance(Inst {
            c,
            log: cb,
            me: false,
            phase: Phase::Instantiated,
            time: 0.0,
            log_error: true,
            snaps: Vec::new(),
        });
    }

    fn sensible(&mut self, i: usize) {
        let r = self.rng.gen_range(0..100);
        match self.insts[i].phase {
            Phase::Instantiated => match r {
                0..=29 => self.set_param(i),
                30..=54 => self.setup_experiment(i, true),
                _ => self.simple(i, "fmi2EnterInitializationMode"),
            },
            Phase::Initialization => match r {
                0..=29 => self.set_inputs(i, true),
                _ => self.simple(i, "fmi2ExitInitializationMode"),
            },
            Phase::Running => match r {
                0..=24 => self.set_inputs(i, true),
                25..=64 => {
                    let h = self.step_size();
                    let t = self.insts[i].time;
                    self.do_step(i, t, h);
                }
                65..=72 => self.get_reals(i, true),
                73..=76 => self.get_integers(i),
                77..=82 => self.get_state(i),
                83..=88 => self.set_state(i),
                89..=96 => self.serialize_round_trip(i),
                97 => self.simple(i, "fmi2Terminate"),
                _ => self.free_state(i),
            },
            Phase::Terminated => match r {
                0..=49 => self.simple(i, "fmi2Reset"),
                50..=79 => self.set_state(i),
                _ => self.free_instance(i),
            },
            Phase::Failed => match r {
                0..=59 if !self.insts[i].snaps.is_empty() => self.set_state(i),
                0..=89 => self.simple(i, "fmi2Reset"),
                _ => self.free_instance(i),
            },
            Phase::Continuous => unreachable!("FMI 2.0 Co-Simulation has no continuous-time mode"),
        }
    }

    fn hostile(&mut self, i: usize) {
        match self.rng.gen_range(0..30) {
            0 => self.set_debug_logging(i),
            1 => self.setup_experiment(i, false),
            2 => self.simple(i, "fmi2EnterInitializationMode"),
            3 => self.simple(i, "fmi2ExitInitializationMode"),
            4 => self.simple(i, "fmi2Terminate"),
            5 => self.simple(i, "fmi2Reset"),
            6 => self.get_reals(i, false),
            7 => self.get_integers(i),
            8 => self.get_booleans_strings(i),
            9 | 10 => self.set_reals_hostile(i),
            11 => self.set_others(i),
            12 => self.get_state(i),
            13 => self.set_state(i),
            14 => self.free_state(i),
            15 => self.serialize_round_trip(i),
            16 => self.deserialize_junk(i),
            17 => self.unsupported(i),
            18 | 19 => self.status_queries(i),
            20..=24 => {
                let h = self.step_size();
                let time = self.insts[i].time;
                let t = self.comm_point(time, h);
                self.do_step(i, t, h);
            }
            25 => self.foreign_state(i),
            26 => self.null_component(),
            27 => self.free_instance(i),
            28 => self.bad_instantiate(),
            _ => self.set_inputs(i, false),
        }
    }

    /// Every Real and Integer, as bits (None if they cannot be read now).
    fn snapshot_values(&mut self, i: usize) -> Option<Vec<u64>> {
        if !self.insts[i].phase.values_readable() {
            return None;
        }
        let reals = self.t.vrs[0].clone();
        let ints = self.t.vrs[1].clone();
        let r = self.read_reals(i, &reals)?;
        let n = self.read_integers(i, &ints)?;
        Some(
            r.iter()
                .map(|x| x.to_bits())
                .chain(n.iter().map(|&x| x as u64))
                .collect(),
        )
    }

    /// FMI 2.0 only says fmi2GetFMUstate "typically" reuses a given state: nothing to
    /// check.
    fn check_new_state(&mut self, _: State, _: Option<State>) -> bool {
        true
    }
}

impl<'a> Fuzzer<'a, Fmi2> {
    /// The library (borrowed from the target, not from the fuzzer).
    fn lib(&self) -> &'a sys::Fmi2Binding {
        &self.t.lib
    }

    fn check_strings(&mut self) {
        // SAFETY: both return static NUL-terminated strings.
        let (p, v) = unsafe {
            (
                CStr::from_ptr(self.lib().fmi2GetTypesPlatform()),
                CStr::from_ptr(self.lib().fmi2GetVersion()),
            )
        };
        self.calls += 2;
        if p.to_bytes() != b"default" || v.to_bytes() != b"2.0" {
            self.fail(format!(
                "fmi2GetTypesPlatform/fmi2GetVersion gave {p:?}/{v:?}"
            ));
        }
    }

    // ---- value generators -------------------------------------------------------

    fn real(&mut self) -> f64 {
        match self.rng.gen_range(0..24) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => f64::MAX,
            4 => -1.7e308,
            5 => 1e300,
            6 => 5e-324,
            7 => -0.0,
            8 => 0.0,
            9..=14 => self.rng.gen_range(-1.0..1.0),
            _ => self.rng.gen_range(-1e3..1e3),
        }
    }

    fn sane_input(&mut self) -> f64 {
        if self.rng.gen_bool(0.03) {
            self.rng.gen_range(1e6..1e300) * if self.rng.gen() { 1.0 } else { -1.0 }
        } else {
            self.rng.gen_range(-100.0..100.0)
        }
    }

    /// Value references for type `ty`: mostly declared ones, some unknown.
    fn vrs(&mut self, ty: usize) -> Vec<u32> {
        let declared = &self.t.vrs[ty];
        let n = match self.rng.gen_range(0..10) {
            0 => 0,
            1..=4 => 1,
            5..=8 => self.rng.gen_range(2..8),
            _ => declared.len().max(1),
        };
        (0..n)
            .map(|_| match self.rng.gen_range(0..20) {
                0..=16 if !declared.is_empty() => declared[self.rng.gen_range(0..declared.len())],
                17 => u32::MAX,
                _ => self.rng.gen_range(0..2 * declared.len() as u32 + 5),
            })
            .collect()
    }

    fn step_size(&mut self) -> f64 {
        if self.rng.gen_bool(0.85) {
            *[1e-3, 5e-4, 2e-3, 1e-4, 1e-2]
                .choose(&mut self.rng)
                .expect("non-empty")
        } else {
            *[
                0.0,
                -1e-3,
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                1e300,
                6e298,
                7.94e302,
                f64::MAX,
                5e-324,
                1e9,
                self.rng.gen_range(1e-6..10.0),
            ]
            .choose(&mut self.rng)
            .expect("non-empty")
        }
    }

    fn comm_point(&mut self, time: f64, h: f64) -> f64 {
        match self.rng.gen_range(0..40) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => time - h.abs().max(1e-3),
            3 => time + 0.5,
            4 => time * (1.0 + 1e-15) + 1e-300,
            5 => f64::from_bits(time.to_bits().wrapping_add(1)),
            6 => -time - 1.0,
            _ => time,
        }
    }

    // ---- the calls --------------------------------------------------------------

    /// fmi2Instantiate with one bad argument: NULL is the only answer, with a message.
    fn bad_instantiate(&mut self) {
        let cb = HostCallbacks::new(Counter::default());
        let good_name = self.names[0].clone();
        let wrong_guid = CString::new("{00000000-0000-8000-8000-000000000000}").expect("no NUL");
        let http = CString::new("http://example.com/resources").expect("no NUL");
        let missing = CString::new("file:///nonexistent/smartbeam/resources/").expect("no NUL");
        let empty = CString::new("").expect("no NUL");
        let (name, ty, guid, uri) = match self.rng.gen_range(0..6) {
            0 => (
                good_name.as_ptr(),
                1,
                wrong_guid.as_ptr(),
                self.t.uri.as_ptr(),
            ),
            // an fmuType that is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1):
            // refused by every FMU, whichever interface types it offers
            1 => (
                good_name.as_ptr(),
                2,
                self.t.guid.as_ptr(),
                self.t.uri.as_ptr(),
            ),
            2 => (good_name.as_ptr(), 1, std::ptr::null(), self.t.uri.as_ptr()),
            3 => (good_name.as_ptr(), 1, self.t.guid.as_ptr(), http.as_ptr()),
            4 => (
                good_name.as_ptr(),
                1,
                self.t.guid.as_ptr(),
                missing.as_ptr(),
            ),
            _ => (empty.as_ptr(), 1, self.t.guid.as_ptr(), self.t.uri.as_ptr()),
        };
        // SAFETY: every pointer is NULL or a valid string; the callbacks are live.
        let c = unsafe {
            self.lib()
                .fmi2Instantiate(name, ty, guid, uri, cb.functions(), 0, 0)
        };
        // SAFETY: NULL functions: the FMU cannot log, and must not crash.
        let c2 = unsafe {
            self.lib().fmi2Instantiate(
                good_name.as_ptr(),
                1,
                self.t.guid.as_ptr(),
                self.t.uri.as_ptr(),
                std::ptr::null(),
                0,
                0,
            )
        };
        self.calls += 2;
        for (c, what) in [
            (c, "a bad fmi2Instantiate"),
            (c2, "fmi2Instantiate with NULL functions"),
        ] {
            if !c.is_null() {
                self.fail(format!("{what} returned an instance"));
                // SAFETY: it is an instance of this library.
                unsafe { self.lib().fmi2FreeInstance(c) };
            }
        }
        if cb.sink().errors() == 0 {
            self.fail("a refused fmi2Instantiate logged nothing".into());
        }
    }

    fn simple(&mut self, i: usize, func: &'static str) {
        let c = self.insts[i].c;
        let e = self.errors(i);
        let lib = self.lib();
        // SAFETY: a live instance.
        let s = unsafe {
            match func {
                "fmi2EnterInitializationMode" => lib.fmi2EnterInitializationMode(c),
                "fmi2ExitInitializationMode" => lib.fmi2ExitInitializationMode(c),
                "fmi2Terminate" => lib.fmi2Terminate(c),
                "fmi2Reset" => lib.fmi2Reset(c),
                _ => lib.fmi2CancelStep(c),
            }
        };
        self.checked(i, func, s, e);
        if s == OK {
            let inst = &mut self.insts[i];
            match func {
                "fmi2EnterInitializationMode" => inst.phase = Phase::Initialization,
                "fmi2ExitInitializationMode" => inst.phase = Phase::Running,
                "fmi2Terminate" => inst.phase = Phase::Terminated,
                "fmi2Reset" => {
                    inst.phase = Phase::Instantiated;
                    inst.time = 0.0;
                }
                _ => {}
            }
        }
    }

    fn set_debug_logging(&mut self, i: usize) {
        let c = self.insts[i].c;
        let (on, chosen) = self.debug_categories();
        let cs: Vec<CString> = chosen
            .iter()
            .map(|n| CString::new(*n).expect("no NUL"))
            .collect();
        let ptrs: Vec<sys::fmi2String> = cs.iter().map(|c| c.as_ptr()).collect();
        let null_list = self.rng.gen_bool(0.05) && !ptrs.is_empty();
        let e = self.errors(i);
        // SAFETY: ptrs holds ptrs.len() valid strings (or the list is NULL on purpose).
        let s = unsafe {
            self.lib().fmi2SetDebugLogging(
                c,
                c_int::from(on),
                ptrs.len(),
                if null_list {
                    std::ptr::null()
                } else {
                    ptrs.as_ptr()
                },
            )
        };
        self.checked(i, "fmi2SetDebugLogging", s, e);
        if s == OK && (chosen.is_empty() || chosen.contains(&"logStatusError")) {
            self.insts[i].log_error = on;
        }
        self.keep_error_logging(i);
    }

    fn setup_experiment(&mut self, i: usize, sane: bool) {
        let c = self.insts[i].c;
        let (start, stop_def, stop, tol_def, tol) = if sane {
            let t0 = *[0.0, 0.0, 0.3, -2.0, 1e6]
                .choose(&mut self.rng)
                .expect("non-empty");
            (t0, 0, 0.0, 0, 0.0)
        } else {
            (
                self.real(),
                c_int::from(self.rng.gen::<bool>()),
                self.real(),
                c_int::from(self.rng.gen::<bool>()),
                self.real(),
            )
        };
        let e = self.errors(i);
        // SAFETY: a live instance, scalar arguments.
        let s = unsafe {
            self.lib()
                .fmi2SetupExperiment(c, tol_def, tol, start, stop_def, stop)
        };
        self.checked(i, "fmi2SetupExperiment", s, e);
        if s == OK {
            self.insts[i].time = start;
        }
    }

    fn set_param(&mut self, i: usize) {
        if self.t.params.is_empty() {
            return self.set_inputs(i, true);
        }
        let (vr, lo, hi) = self.t.params[self.rng.gen_range(0..self.t.params.len())];
        // A value inside the declared range (log-uniform between positive bounds).
        let v = match (lo, hi) {
            (Some(lo), Some(hi)) if lo > 0.0 => {
                (self.rng.gen_range(lo.ln()..=hi.ln())).exp().clamp(lo, hi)
            }
            (Some(lo), Some(hi)) => self.rng.gen_range(lo..=hi),
            (Some(lo), None) => lo + self.rng.gen_range(0.0..10.0),
            _ => self.rng.gen_range(-10.0..10.0),
        };
        self.set_real(i, &[vr], &[v]);
    }

    fn set_inputs(&mut self, i: usize, sane: bool) {
        if self.t.inputs.is_empty() {
            return;
        }
        let n = self.rng.gen_range(1..=self.t.inputs.len());
        let vrs: Vec<u32> = self
            .t
            .inputs
            .choose_multiple(&mut self.rng, n)
            .copied()
            .collect();
        let vals: Vec<f64> = (0..n)
            .map(|_| if sane { self.sane_input() } else { self.real() })
            .collect();
        self.set_real(i, &vrs, &vals);
    }

    fn set_reals_hostile(&mut self, i: usize) {
        let vrs = self.vrs(0);
        let vals: Vec<f64> = (0..vrs.len()).map(|_| self.real()).collect();
        self.set_real(i, &vrs, &vals);
    }

    fn set_real(&mut self, i: usize, vrs: &[u32], vals: &[f64]) {
        let c = self.insts[i].c;
        let null = vrs.is_empty() || self.rng.gen_bool(0.02);
        let e = self.errors(i);
        // SAFETY: both arrays hold vrs.len() elements, or are NULL on purpose.
        let s = unsafe {
            if null {
                self.lib()
                    .fmi2SetReal(c, std::ptr::null(), vrs.len(), std::ptr::null())
            } else {
                self.lib()
                    .fmi2SetReal(c, vrs.as_ptr(), vrs.len(), vals.as_ptr())
            }
        };
        self.checked(i, "fmi2SetReal", s, e);
    }

    fn set_others(&mut self, i: usize) {
        let c = self.insts[i].c;
        let which = self.rng.gen_range(1..4);
        let vrs = self.vrs(which);
        let ints: Vec<c_int> = (0..vrs.len())
            .map(|_| {
                *[0, 1, -1, c_int::MAX, c_int::MIN, 7]
                    .choose(&mut self.rng)
                    .expect("x")
            })
            .collect();
        let strs: Vec<CString> = (0..vrs.len())
            .map(|k| CString::new(format!("s{k} 100%d %s")).expect("no NUL"))
            .collect();
        let mut sptr: Vec<sys::fmi2String> = strs.iter().map(|s| s.as_ptr()).collect();
        if !sptr.is_empty() && self.rng.gen_bool(0.2) {
            sptr[0] = std::ptr::null();
        }
        let e = self.errors(i);
        let lib = self.lib();
        let n = vrs.len();
        // SAFETY: arrays of n elements (strings NUL-terminated or NULL on purpose).
        let (s, f) = unsafe {
            match which {
                1 => (
                    lib.fmi2SetInteger(c, vrs.as_ptr(), n, ints.as_ptr()),
                    "fmi2SetInteger",
                ),
                2 => (
                    lib.fmi2SetBoolean(c, vrs.as_ptr(), n, ints.as_ptr()),
                    "fmi2SetBoolean",
                ),
                _ => (
                    lib.fmi2SetString(c, vrs.as_ptr(), n, sptr.as_ptr()),
                    "fmi2SetString",
                ),
            }
        };
        self.checked(i, f, s, e);
    }

    /// fmi2GetReal on declared Reals (all of them, or hostile value references).
    fn get_reals(&mut self, i: usize, all: bool) {
        let vrs = if all {
            self.t.vrs[0].clone()
        } else {
            self.vrs(0)
        };
        let _ = self.read_reals(i, &vrs);
    }

    /// fmi2GetReal; Some(values) if OK (then checked finite).
    fn read_reals(&mut self, i: usize, vrs: &[u32]) -> Option<Vec<f64>> {
        let c = self.insts[i].c;
        let mut v = vec![f64::NAN; vrs.len()];
        let e = self.errors(i);
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe {
            self.lib()
                .fmi2GetReal(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr())
        };
        self.checked(i, "fmi2GetReal", s, e);
        if s != OK {
            return None;
        }
        for (k, x) in v.iter().enumerate() {
            self.trace.add(x.to_bits());
            if !x.is_finite() {
                self.fail(format!(
                    "fmi2GetReal returned fmi2OK with vr {} = {x}",
                    vrs[k]
                ));
            }
        }
        Some(v)
    }

    fn read_integers(&mut self, i: usize, vrs: &[u32]) -> Option<Vec<c_int>> {
        let c = self.insts[i].c;
        let mut v = vec![-12345; vrs.len()];
        let e = self.errors(i);
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe {
            self.lib()
                .fmi2GetInteger(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr())
        };
        self.checked(i, "fmi2GetInteger", s, e);
        (s == OK).then(|| {
            for x in &v {
                self.trace.add(*x as u64);
            }
            v
        })
    }

    fn get_integers(&mut self, i: usize) {
        let vrs = self.vrs(1);
        let _ = self.read_integers(i, &vrs);
    }

    fn get_booleans_strings(&mut self, i: usize) {
        let c = self.insts[i].c;
        let which = self.rng.gen_range(2..4);
        let vrs = self.vrs(which);
        let n = vrs.len();
        let mut b = vec![0 as c_int; n];
        let mut p: Vec<sys::fmi2String> = vec![std::ptr::null(); n];
        let null_out = n > 0 && self.rng.gen_bool(0.1);
        let e = self.errors(i);
        let lib = self.lib();
        // SAFETY: arrays of n elements (or a NULL output array on purpose).
        let (s, f) = unsafe {
            if which == 2 {
                let out = if null_out {
                    std::ptr::null_mut()
                } else {
                    b.as_mut_ptr()
                };
                (
                    lib.fmi2GetBoolean(c, vrs.as_ptr(), n, out),
                    "fmi2GetBoolean",
                )
            } else {
                let out = if null_out {
                    std::ptr::null_mut()
                } else {
                    p.as_mut_ptr()
                };
                (lib.fmi2GetString(c, vrs.as_ptr(), n, out), "fmi2GetString")
            }
        };
        self.checked(i, f, s, e);
        if s == OK && which == 3 {
            for q in &p {
                if q.is_null() {
                    self.fail("fmi2GetString returned fmi2OK with a NULL string".into());
                }
            }
        }
    }

    fn do_step(&mut self, i: usize, t: f64, h: f64) {
        let c = self.insts[i].c;
        let e = self.errors(i);
        // SAFETY: a live instance, scalar arguments.
        let s = unsafe {
            self.lib()
                .fmi2DoStep(c, t, h, c_int::from(self.rng.gen_bool(0.5)))
        };
        self.checked(i, "fmi2DoStep", s, e);
        if s == OK {
            let inst = &mut self.insts[i];
            inst.phase = Phase::Running;
            inst.time = t + h;
        }
    }

    /// A state of another instance of the same FMU: refused, never dereferenced.
    fn foreign_state(&mut self, i: usize) {
        let Some(j) = self.other_with_state(i) else {
            return self.get_state(i);
        };
        let p = self.insts[j].snaps[0].ptr;
        let c = self.insts[i].c;
        let e = self.errors(i);
        // SAFETY: the FMU must refuse a state that is not its own without touching it.
        let s = unsafe { self.lib().fmi2SetFMUstate(c, p) };
        self.checked(i, "fmi2SetFMUstate (foreign state)", s, e);
        if s == OK {
            self.fail("fmi2SetFMUstate accepted a state of another instance".into());
        }
    }

    fn serialized(&mut self, i: usize, p: sys::fmi2FMUstate) -> Option<Vec<u8>> {
        let c = self.insts[i].c;
        let mut n = 0usize;
        let e = self.errors(i);
        // SAFETY: p is a live state of this instance; n is writable.
        let s = unsafe { self.lib().fmi2SerializedFMUstateSize(c, p, &mut n) };
        self.checked(i, "fmi2SerializedFMUstateSize", s, e);
        if s != OK {
            return None;
        }
        let short = self.rng.gen_bool(0.05) && n > 0;
        let mut buf = vec![0 as c_char; n];
        let e = self.errors(i);
        // SAFETY: buf holds n bytes (the FMU is told fewer on purpose when `short`).
        let s = unsafe {
            self.lib()
                .fmi2SerializeFMUstate(c, p, buf.as_mut_ptr(), if short { n - 1 } else { n })
        };
        self.checked(i, "fmi2SerializeFMUstate", s, e);
        if short {
            if s == OK {
                self.fail("fmi2SerializeFMUstate wrote into a buffer too small".into());
            }
            return None;
        }
        (s == OK).then(|| buf.iter().map(|&b| b as u8).collect())
    }

    /// Serialize a held state, deserialize it (must be accepted), serialize that again
    /// (same bytes), restore it (same values), and refuse corrupted copies.
    fn serialize_round_trip(&mut self, i: usize) {
        if self.insts[i].snaps.is_empty() {
            return self.get_state(i);
        }
        let k = self.rng.gen_range(0..self.insts[i].snaps.len());
        let p = self.insts[i].snaps[k].ptr;
        let Some(bytes) = self.serialized(i, p) else {
            return;
        };
        let (s, q) = self.deserialize(i, &bytes, std::ptr::null_mut());
        if s != OK {
            let m = self.log(i).last();
            self.fail(format!(
                "fmi2DeSerializeFMUstate refused bytes the FMU wrote: {m}"
            ));
            return;
        }
        let copy = Snap {
            ptr: q,
            phase: self.insts[i].snaps[k].phase,
            time: self.insts[i].snaps[k].time,
            values: self.insts[i].snaps[k].values.clone(),
        };
        self.insts[i].snaps.push(copy);
        let last = self.insts[i].snaps.len() - 1;
        if let Some(again) = self.serialized(i, q) {
            if again != bytes {
                self.fail("a deserialized state serializes to different bytes".into());
            }
        }
        if self.rng.gen_bool(0.5) {
            self.restore(i, last);
        }
        // Corrupted copies: a flipped bit, a truncation, an extra byte.
        let mut bad = bytes.clone();
        match self.rng.gen_range(0..3) {
            0 => {
                let at = self.rng.gen_range(0..bad.len());
                bad[at] ^= 1 << self.rng.gen_range(0..8);
            }
            1 => bad.truncate(self.rng.gen_range(0..bad.len())),
            _ => bad.push(self.rng.gen()),
        }
        let (s, q) = self.deserialize(i, &bad, std::ptr::null_mut());
        if s == OK {
            self.fail("fmi2DeSerializeFMUstate accepted corrupted bytes".into());
            self.hold_unchecked(i, q);
        }
    }

    fn deserialize_junk(&mut self, i: usize) {
        let n = self.rng.gen_range(0..300);
        let junk: Vec<u8> = (0..n).map(|_| self.rng.gen()).collect();
        let (s, q) = self.deserialize(i, &junk, std::ptr::null_mut());
        if s == OK {
            self.fail("fmi2DeSerializeFMUstate accepted random bytes".into());
            self.hold_unchecked(i, q);
        }
    }

    fn unsupported(&mut self, i: usize) {
        let c = self.insts[i].c;
        let vr = [0u32];
        let mut v = [0.0f64];
        let order = [1 as c_int];
        let e = self.errors(i);
        let lib = self.lib();
        // SAFETY: one-element arrays.
        let (s, f) = unsafe {
            match self.rng.gen_range(0..4) {
                0 => (
                    lib.fmi2GetDirectionalDerivative(
                        c,
                        vr.as_ptr(),
                        1,
                        vr.as_ptr(),
                        1,
                        v.as_ptr(),
                        v.as_mut_ptr(),
                    ),
                    "fmi2GetDirectionalDerivative",
                ),
                1 => (
                    lib.fmi2SetRealInputDerivatives(c, vr.as_ptr(), 1, order.as_ptr(), v.as_ptr()),
                    "fmi2SetRealInputDerivatives",
                ),
                2 => (
                    lib.fmi2GetRealOutputDerivatives(
                        c,
                        vr.as_ptr(),
                        1,
                        order.as_ptr(),
                        v.as_mut_ptr(),
                    ),
                    "fmi2GetRealOutputDerivatives",
                ),
                _ => (lib.fmi2CancelStep(c), "fmi2CancelStep"),
            }
        };
        self.checked(i, f, s, e);
    }

    fn status_queries(&mut self, i: usize) {
        let c = self.insts[i].c;
        let kind = *[0u32, 1, 2, 3, 99].choose(&mut self.rng).expect("x");
        let null = self.rng.gen_bool(0.1);
        let mut st: sys::fmi2Status = 0;
        let mut r = f64::NAN;
        let mut n: c_int = 0;
        let mut p: sys::fmi2String = std::ptr::null();
        let e = self.errors(i);
        let lib = self.lib();
        // SAFETY: each output is a valid pointer, or NULL on purpose.
        let (s, f) = unsafe {
            match self.rng.gen_range(0..5) {
                0 => (
                    lib.fmi2GetStatus(c, kind, if null { std::ptr::null_mut() } else { &mut st }),
                    "fmi2GetStatus",
                ),
                1 => (
                    lib.fmi2GetRealStatus(
                        c,
                        kind,
                        if null { std::ptr::null_mut() } else { &mut r },
                    ),
                    "fmi2GetRealStatus",
                ),
                2 => (
                    lib.fmi2GetIntegerStatus(
                        c,
                        kind,
                        if null { std::ptr::null_mut() } else { &mut n },
                    ),
                    "fmi2GetIntegerStatus",
                ),
                3 => (
                    lib.fmi2GetBooleanStatus(
                        c,
                        kind,
                        if null { std::ptr::null_mut() } else { &mut n },
                    ),
                    "fmi2GetBooleanStatus",
                ),
                _ => (
                    lib.fmi2GetStringStatus(
                        c,
                        kind,
                        if null { std::ptr::null_mut() } else { &mut p },
                    ),
                    "fmi2GetStringStatus",
                ),
            }
        };
        self.checked(i, f, s, e);
        if s == OK && f == "fmi2GetRealStatus" && !r.is_finite() {
            self.fail(format!("fmi2GetRealStatus returned fmi2OK with {r}"));
        }
    }

    /// Calls on a NULL instance: fmi2Error (nothing to log to), never a crash.
    fn null_component(&mut self) {
        let lib = self.lib();
        let null = std::ptr::null_mut();
        let mut v = 0.0;
        let vr = 0u32;
        // SAFETY: the FMU must check for a NULL instance.
        let s = unsafe {
            match self.rng.gen_range(0..4) {
                0 => lib.fmi2DoStep(null, 0.0, 1e-3, 0),
                1 => lib.fmi2GetReal(null, &vr, 1, &mut v),
                2 => lib.fmi2Reset(null),
                _ => {
                    lib.fmi2FreeInstance(null);
                    ERROR
                }
            }
        };
        self.calls += 1;
        if s != ERROR {
            self.fail(format!("a call on a NULL instance returned {s}"));
        }
    }
}
