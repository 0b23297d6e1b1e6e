//! One FMI 3.0 trial: a seeded random sequence of FMI 3.0 calls on one FMU, with the
//! invariants of the FMI 2.0 trials ([`crate::trial`]) checked after every call.
//!
//! The sequence mixes what a careful importer does (fmi3InstantiateCoSimulation or, where
//! the FMU offers it, fmi3InstantiateModelExchange; parameters and inputs set as whole
//! arrays; fmi3EnterInitializationMode / fmi3ExitInitializationMode; fmi3DoStep at
//! contiguous points; fmi3GetFloat64 and fmi3GetInt32; in Model Exchange
//! fmi3EnterContinuousTimeMode, fmi3SetTime, fmi3SetContinuousStates,
//! fmi3GetContinuousStateDerivatives and fmi3GetDirectionalDerivative; fmi3Terminate,
//! fmi3Reset, fmi3FreeInstance) with hostile calls: unknown value references, `nValues`
//! one too many or too few for the arrays, `nValueReferences = 0`, NULL value-reference,
//! value and instance pointers, NaN, ±inf and huge values, bad step sizes and
//! communication points, NULL out-pointers of fmi3DoStep, wrong state counts and
//! unknown/known lists, calls of the other interface, and instantiation with a wrong or
//! NULL token, a missing resource path or no logger.
//!
//! Invariants (a violation is a [`Failure`]):
//! - every status is one of fmi3OK … fmi3Fatal, and never fmi3Fatal (an internal panic);
//! - a call that returns fmi3Error logs a message with status ≥ fmi3Error during the call,
//!   and a refused instantiation (NULL) logs why;
//! - fmi3GetFloat64, fmi3GetContinuousStateDerivatives and fmi3GetDirectionalDerivative
//!   never return fmi3OK with a non-finite value.

use std::ffi::{CStr, CString};

use fmi3::host::{callback, environment};
use fmi3::sys;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::target::{Counter, Target3, Var3};
use crate::trial::{Failure, Outcome};

const OK: sys::fmi3Status = sys::fmi3Status_fmi3OK;
const ERROR: sys::fmi3Status = sys::fmi3Status_fmi3Error;
const FATAL: sys::fmi3Status = sys::fmi3Status_fmi3Fatal;

/// The harness's estimate of an instance's state (from the statuses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialization,
    /// Co-Simulation step mode, or Model Exchange event mode.
    Running,
    /// Model Exchange continuous-time mode.
    Continuous,
    Terminated,
    Failed,
}

struct Inst {
    c: sys::fmi3Instance,
    log: Box<Counter>,
    me: bool,
    phase: Phase,
    time: f64,
}

struct Fuzzer<'a> {
    t: &'a Target3,
    rng: ChaCha8Rng,
    seed: u64,
    insts: Vec<Inst>,
    calls: u64,
    failures: Vec<Failure>,
    name: CString,
}

/// Runs FMI 3.0 trial `seed` of `calls` calls on `t`.
pub fn run(t: &Target3, seed: u64, calls: usize) -> Outcome {
    let mut f = Fuzzer {
        t,
        rng: ChaCha8Rng::seed_from_u64(seed),
        seed,
        insts: Vec::new(),
        calls: 0,
        failures: Vec::new(),
        name: CString::new("inst3").expect("no NUL"),
    };
    // SAFETY: a static NUL-terminated string.
    let v = unsafe { CStr::from_ptr(t.lib.fmi3GetVersion()) };
    f.calls += 1;
    if v.to_bytes() != b"3.0" {
        f.fail(format!("fmi3GetVersion gave {v:?}"));
    }
    for _ in 0..calls {
        f.one_call();
    }
    for i in 0..f.insts.len() {
        f.free_instance(i);
    }
    Outcome {
        calls: f.calls,
        failures: f.failures,
        trace: 0,
    }
}

impl Fuzzer<'_> {
    fn fail(&mut self, what: String) {
        self.failures.push(Failure {
            seed: self.seed,
            fmu: self.t.name.clone(),
            call: self.calls,
            what,
        });
    }

    /// The invariants of every call on instance `i`.
    fn checked(&mut self, i: usize, func: &str, status: sys::fmi3Status, errors_before: u64) {
        self.calls += 1;
        if status > FATAL {
            self.fail(format!(
                "{func} returned status {status}, not an FMI 3.0 status"
            ));
            return;
        }
        let inst = &self.insts[i];
        if status == FATAL {
            let m = inst.log.last();
            self.fail(format!(
                "{func} returned fmi3Fatal (an internal panic): {m}"
            ));
        } else if status == ERROR && inst.log.errors() == errors_before {
            self.fail(format!("{func} returned fmi3Error without a log message"));
        }
        if status >= ERROR {
            self.insts[i].phase = Phase::Failed;
        }
    }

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

    fn one_call(&mut self) {
        let live: Vec<usize> = (0..self.insts.len())
            .filter(|&i| !self.insts[i].c.is_null())
            .collect();
        if live.is_empty() || (self.insts.len() < 2 && self.rng.gen_bool(0.02)) {
            self.instantiate();
            return;
        }
        let i = live[self.rng.gen_range(0..live.len())];
        if self.rng.gen_bool(0.65) {
            self.sensible(i);
        } else {
            self.hostile(i);
        }
    }

    fn sensible(&mut self, i: usize) {
        let r = self.rng.gen_range(0..100);
        let me = self.insts[i].me;
        match self.insts[i].phase {
            Phase::Instantiated => match r {
                0..=39 => self.set_floats(i, false, false),
                _ => self.enter_initialization(i, false),
            },
            Phase::Initialization => match r {
                0..=29 => self.set_floats(i, true, false),
                _ => self.simple(i, "fmi3ExitInitializationMode"),
            },
            Phase::Running if me => match r {
                0..=59 => self.simple(i, "fmi3EnterContinuousTimeMode"),
                60..=79 => self.get_floats(i, false),
                _ => self.simple(i, "fmi3Terminate"),
            },
            Phase::Running => match r {
                0..=24 => self.set_floats(i, true, false),
                25..=69 => {
                    let t = self.insts[i].time;
                    self.do_step(i, t, 1e-3, false);
                }
                70..=84 => self.get_floats(i, false),
                85..=94 => self.get_ints(i, false),
                95..=97 => self.simple(i, "fmi3Terminate"),
                _ => self.simple(i, "fmi3Reset"),
            },
            Phase::Continuous => match r {
                0..=14 => self.set_time(i, false),
                15..=34 => self.set_states(i, false),
                35..=59 => self.derivatives(i, false),
                60..=79 => self.directional(i, false),
                80..=89 => self.set_floats(i, true, false),
                90..=97 => self.get_floats(i, false),
                _ => self.simple(i, "fmi3Terminate"),
            },
            Phase::Terminated | Phase::Failed => match r {
                0..=69 => self.simple(i, "fmi3Reset"),
                _ => self.free_instance(i),
            },
        }
    }

    fn hostile(&mut self, i: usize) {
        match self.rng.gen_range(0..18) {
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
            14 => self.directional(i, true),
            15 => self.null_instance(),
            16 => self.bad_instantiate(),
            _ => self.free_instance(i),
        }
    }

    fn instantiate(&mut self) {
        let log = Box::<Counter>::default();
        let me = self.t.model_exchange && self.rng.gen_bool(0.4);
        let logging_on = self.rng.gen_bool(0.2);
        // SAFETY: valid strings; the environment is the boxed counter, kept with the
        // instance.
        let c = unsafe {
            if me {
                self.t.lib.fmi3InstantiateModelExchange(
                    self.name.as_ptr(),
                    self.t.token.as_ptr(),
                    self.t.resources.as_ptr(),
                    false,
                    logging_on,
                    environment(&*log),
                    callback::<Counter>(),
                )
            } else {
                self.t.lib.fmi3InstantiateCoSimulation(
                    self.name.as_ptr(),
                    self.t.token.as_ptr(),
                    self.t.resources.as_ptr(),
                    false,
                    logging_on,
                    false,
                    false,
                    std::ptr::null(),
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
        let inst = Inst {
            c,
            log,
            me,
            phase: Phase::Instantiated,
            time: 0.0,
        };
        match self.insts.iter().position(|x| x.c.is_null()) {
            Some(k) => self.insts[k] = inst,
            None => self.insts.push(inst),
        }
    }

    /// An instantiation with one bad argument: NULL is the only answer, with a message.
    fn bad_instantiate(&mut self) {
        let log = Box::<Counter>::default();
        let wrong = CString::new("{00000000-0000-8000-8000-000000000000}").expect("no NUL");
        let missing = CString::new("/nonexistent/smartbeam/resources/").expect("no NUL");
        let (token, res) = match self.rng.gen_range(0..3) {
            0 => (wrong.as_ptr(), self.t.resources.as_ptr()),
            1 => (std::ptr::null(), self.t.resources.as_ptr()),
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
                self.name.as_ptr(),
                token,
                res,
                false,
                false,
                event_mode,
                false,
                std::ptr::null(),
                0,
                environment(&*log),
                callback::<Counter>(),
                None,
            )
        };
        // SAFETY: no logger: the FMU cannot say why, and must not crash.
        let c2 = unsafe {
            self.t.lib.fmi3InstantiateModelExchange(
                self.name.as_ptr(),
                wrong.as_ptr(),
                self.t.resources.as_ptr(),
                false,
                false,
                std::ptr::null_mut(),
                None,
            )
        };
        self.calls += 2;
        for (what, p) in [
            ("a bad fmi3InstantiateCoSimulation", c),
            ("fmi3InstantiateModelExchange with a wrong token", c2),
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
    }

    fn null_instance(&mut self) {
        let mut v = [0.0; 4];
        let vr = [1u32];
        // SAFETY: NULL instance: must be refused without a crash.
        let s = unsafe {
            match self.rng.gen_range(0..4) {
                0 => self.t.lib.fmi3DoStep(
                    std::ptr::null_mut(),
                    0.0,
                    1e-3,
                    true,
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
                ),
                1 => self.t.lib.fmi3GetFloat64(
                    std::ptr::null_mut(),
                    vr.as_ptr(),
                    1,
                    v.as_mut_ptr(),
                    4,
                ),
                2 => self.t.lib.fmi3SetTime(std::ptr::null_mut(), 0.0),
                _ => self.t.lib.fmi3Reset(std::ptr::null_mut()),
            }
        };
        self.calls += 1;
        if s == OK || s > FATAL {
            self.fail(format!("a call on a NULL instance returned {s}"));
        }
    }

    fn simple(&mut self, i: usize, func: &'static str) {
        let c = self.insts[i].c;
        let before = self.insts[i].log.errors();
        let l = &self.t.lib;
        // SAFETY: a live instance.
        let s = unsafe {
            match func {
                "fmi3ExitInitializationMode" => l.fmi3ExitInitializationMode(c),
                "fmi3EnterContinuousTimeMode" => l.fmi3EnterContinuousTimeMode(c),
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
        let before = self.insts[i].log.errors();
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

    fn get_floats(&mut self, i: usize, hostile: bool) {
        let (vrs, n) = self.pick(&self.t.floats.clone(), hostile);
        let nv = if hostile { self.wrong_count(n) } else { n };
        let mut v = vec![0.0; n + 1];
        let null = hostile && self.rng.gen_bool(0.15);
        let c = self.insts[i].c;
        let before = self.insts[i].log.errors();
        // SAFETY: v holds n + 1 ≥ nv values; NULL pointers are the hostile case.
        let s = unsafe {
            if null {
                if self.rng.gen() {
                    self.t
                        .lib
                        .fmi3GetFloat64(c, std::ptr::null(), vrs.len(), v.as_mut_ptr(), nv)
                } else {
                    self.t
                        .lib
                        .fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), std::ptr::null_mut(), nv)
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
        let before = self.insts[i].log.errors();
        // SAFETY: v holds n + 1 ≥ nv values.
        let s = unsafe {
            self.t
                .lib
                .fmi3GetInt32(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), nv)
        };
        self.checked(i, "fmi3GetInt32", s, before);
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
        let null = hostile && self.rng.gen_bool(0.15);
        let c = self.insts[i].c;
        let before = self.insts[i].log.errors();
        // SAFETY: v holds n + 1 ≥ nv values.
        let s = unsafe {
            if null {
                self.t
                    .lib
                    .fmi3SetFloat64(c, vrs.as_ptr(), vrs.len(), std::ptr::null(), nv)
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
        let before = self.insts[i].log.errors();
        // SAFETY: a live instance; the out-pointers are locals or NULL (hostile).
        let s = unsafe {
            if null_out {
                self.t.lib.fmi3DoStep(
                    c,
                    t,
                    h,
                    true,
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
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
        let before = self.insts[i].log.errors();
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
        let null = hostile && self.rng.gen_bool(0.2);
        let c = self.insts[i].c;
        let before = self.insts[i].log.errors();
        // SAFETY: x holds nx + 1 ≥ n values.
        let s = unsafe {
            self.t.lib.fmi3SetContinuousStates(
                c,
                if null { std::ptr::null() } else { x.as_ptr() },
                n,
            )
        };
        self.checked(i, "fmi3SetContinuousStates", s, before);
    }

    fn derivatives(&mut self, i: usize, hostile: bool) {
        let nx = self.t.nx;
        let n = if hostile { self.wrong_count(nx) } else { nx };
        let mut dx = vec![0.0; nx + 1];
        let null = hostile && self.rng.gen_bool(0.2);
        let c = self.insts[i].c;
        let before = self.insts[i].log.errors();
        // SAFETY: dx holds nx + 1 ≥ n values.
        let s = unsafe {
            self.t.lib.fmi3GetContinuousStateDerivatives(
                c,
                if null {
                    std::ptr::null_mut()
                } else {
                    dx.as_mut_ptr()
                },
                n,
            )
        };
        self.checked(i, "fmi3GetContinuousStateDerivatives", s, before);
        self.finite_or_fail("fmi3GetContinuousStateDerivatives", s, &dx[..n.min(nx)]);
    }

    fn directional(&mut self, i: usize, hostile: bool) {
        let unknown_vars = if self.rng.gen() {
            self.t.derivatives.clone()
        } else {
            self.t.outputs.clone()
        };
        let mut known_vars = self.t.states.clone();
        known_vars.extend(self.t.inputs.iter().copied());
        let (unknowns, nu) = self.pick(&unknown_vars, hostile);
        let (knowns, nk) = self.pick(&known_vars, hostile);
        let (ns, nsens) = if hostile {
            (self.wrong_count(nk), self.wrong_count(nu))
        } else {
            (nk, nu)
        };
        let seed: Vec<f64> = (0..=nk)
            .map(|_| {
                if hostile {
                    self.real()
                } else {
                    self.rng.gen_range(-1.0..1.0)
                }
            })
            .collect();
        let mut sens = vec![0.0; nu + 1];
        let c = self.insts[i].c;
        let before = self.insts[i].log.errors();
        // SAFETY: seed holds nk + 1 ≥ ns values, sens nu + 1 ≥ nsens.
        let s = unsafe {
            self.t.lib.fmi3GetDirectionalDerivative(
                c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                ns,
                sens.as_mut_ptr(),
                nsens,
            )
        };
        let phase = self.insts[i].phase;
        self.checked(i, "fmi3GetDirectionalDerivative", s, before);
        if s == ERROR && hostile {
            self.insts[i].phase = phase;
        }
        self.finite_or_fail("fmi3GetDirectionalDerivative", s, &sens[..nsens.min(nu)]);
    }

    fn free_instance(&mut self, i: usize) {
        let c = std::mem::replace(&mut self.insts[i].c, std::ptr::null_mut());
        if !c.is_null() {
            // SAFETY: a live instance, freed once (the slot is cleared).
            unsafe { self.t.lib.fmi3FreeInstance(c) };
            self.calls += 1;
        }
    }
}
