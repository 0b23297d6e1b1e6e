//! What the FMI 2.0 and FMI 3.0 trials ([`crate::trial`], [`crate::trial3`]) share: the
//! report of a trial, the invariants every call on an instance keeps, the harness's
//! model of an instance and of the FMU states it holds, the choice of the next call,
//! and the FMU-state calls whose checks are the same in both versions.
//!
//! One [`Fuzzer`] type serves both versions: [`Fmi`] says what differs (the library,
//! the function names, the limits), [`Calls`] is what each version's trial does.

use std::ffi::{c_char, c_uint, c_void, CString};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::target::Counter;

/// An FMI status (fmi2Status, fmi3Status).
pub type Status = c_uint;
/// An instance handle (fmi2Component, fmi3Instance).
pub type Handle = *mut c_void;
/// An FMU state (fmi2FMUstate, fmi3FMUState).
pub type State = *mut c_void;

/// The log categories the FMUs declare, and two they do not.
pub const CATEGORIES: [&str; 8] = [
    "logEvents",
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
    "logStatusFatal",
    "logCalls",
    "logNope",
    "log%s%n",
];

/// A violated invariant.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// The trial's seed (rerun it with `--seed SEED --trials 1`).
    pub seed: u64,
    /// The FMU.
    pub fmu: String,
    /// The index of the call in the trial's sequence.
    pub call: u64,
    /// What went wrong.
    pub what: String,
}

/// What a trial did.
#[derive(Debug, Default)]
pub struct Outcome {
    /// FMI calls made.
    pub calls: u64,
    /// Invariants violated.
    pub failures: Vec<Failure>,
    /// A hash of every status and value returned (for the serial/threaded comparison).
    pub trace: u64,
}

/// FNV-1a over 64-bit words.
pub struct Trace(pub u64);

impl Trace {
    /// The hash of nothing.
    pub const EMPTY: Trace = Trace(0xcbf2_9ce4_8422_2325);

    /// Hashes in one word.
    pub fn add(&mut self, v: u64) {
        for b in v.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// The harness's estimate of an instance's state (from the statuses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Instantiated (or reset), not yet initializing.
    Instantiated,
    /// Initialization mode.
    Initialization,
    /// Co-Simulation step mode, or Model Exchange event mode.
    Running,
    /// Model Exchange continuous-time mode (FMI 3.0 only).
    Continuous,
    /// Terminated.
    Terminated,
    /// After fmi2Error/fmi3Error or worse.
    Failed,
}

impl Phase {
    /// Whether the variables can be read in this phase.
    pub fn values_readable(self) -> bool {
        matches!(
            self,
            Phase::Initialization | Phase::Running | Phase::Continuous | Phase::Terminated
        )
    }
}

/// An FMU state the harness holds, with what the instance read when it was taken.
pub struct Snap {
    /// The state.
    pub ptr: State,
    /// The phase the instance was in.
    pub phase: Phase,
    /// The instance's time.
    pub time: f64,
    /// Bits of every value the trial reads (see [`Calls::snapshot_values`]) right after
    /// the state was taken (None if they could not be read in that phase).
    pub values: Option<Vec<u64>>,
}

/// One instance of the FMU under test, as the harness sees it.
pub struct Inst<L> {
    /// The handle (NULL once freed).
    pub c: Handle,
    /// What receives the instance's log messages (and counts the errors).
    pub log: L,
    /// Whether it is a Model Exchange instance (FMI 3.0 only).
    pub me: bool,
    /// Its estimated phase.
    pub phase: Phase,
    /// Its estimated time.
    pub time: f64,
    /// Whether `logStatusError` is on (the error-message invariant holds only then).
    pub log_error: bool,
    /// The FMU states it holds.
    pub snaps: Vec<Snap>,
}

/// What differs between the FMI versions for the shared parts of a trial.
pub trait Fmi: Sized {
    /// The FMU under test.
    type Target;
    /// What an instance logs to (it owns the [`Counter`]).
    type Log;
    /// `fmiVersion`, as a failure message names it.
    const VERSION: &'static str;
    /// The prefix of the function and status names: `fmi2` or `fmi3`.
    const PREFIX: &'static str;
    /// fmi2OK / fmi3OK.
    const OK: Status;
    /// fmi2Error / fmi3Error.
    const ERROR: Status;
    /// fmi2Fatal / fmi3Fatal.
    const FATAL: Status;
    /// Fewer instances than this, and a trial now and then instantiates another one.
    const MAX_INSTANCES: usize;
    /// The probability that a call on a live instance is a careful one.
    const SENSIBLE: f64;
    /// The most FMU states one instance holds; beyond, GET_STATE overwrites one and a
    /// state deserialized into a new one frees the oldest.
    const MAX_SNAPS: usize;
    /// The name of the function that takes an FMU state.
    const GET_STATE: &'static str;
    /// The name of the function that restores an FMU state.
    const SET_STATE: &'static str;
    /// The name of the function that frees an FMU state.
    const FREE_STATE: &'static str;
    /// The name of the function that deserializes an FMU state.
    const DESERIALIZE: &'static str;
    /// The name of the function that sets the log categories.
    const SET_DEBUG_LOGGING: &'static str;

    /// The FMU's model identifier.
    fn fmu_name(t: &Self::Target) -> &str;
    /// The counter behind an instance's log.
    fn counter(log: &Self::Log) -> &Counter;

    /// fmi2FreeInstance / fmi3FreeInstance.
    ///
    /// # Safety
    /// `c` is NULL or an instance of `t`'s library, freed once.
    unsafe fn free_instance(t: &Self::Target, c: Handle);
    /// fmi2GetFMUstate / fmi3GetFMUState.
    ///
    /// # Safety
    /// `c` is NULL or a live instance of `t`'s library; `*p` is NULL or one of its states.
    unsafe fn get_state(t: &Self::Target, c: Handle, p: &mut State) -> Status;
    /// fmi2SetFMUstate / fmi3SetFMUState.
    ///
    /// # Safety
    /// `c` is NULL or a live instance of `t`'s library; the FMU must check `p`.
    unsafe fn set_state(t: &Self::Target, c: Handle, p: State) -> Status;
    /// fmi2FreeFMUstate / fmi3FreeFMUState.
    ///
    /// # Safety
    /// `c` is NULL or a live instance of `t`'s library; the FMU must check `*p`.
    unsafe fn free_state(t: &Self::Target, c: Handle, p: &mut State) -> Status;
    /// fmi2DeSerializeFMUstate / fmi3DeserializeFMUState of `bytes` into `*p`.
    ///
    /// # Safety
    /// `c` is NULL or a live instance of `t`'s library; `*p` is NULL or one of its states.
    unsafe fn deserialize(t: &Self::Target, c: Handle, bytes: &[u8], p: &mut State) -> Status;
    /// fmi2SetDebugLogging / fmi3SetDebugLogging.
    ///
    /// # Safety
    /// `c` is NULL or a live instance of `t`'s library; `categories` is NULL or holds `n`
    /// NUL-terminated strings.
    unsafe fn set_debug_logging(
        t: &Self::Target,
        c: Handle,
        on: bool,
        n: usize,
        categories: *const *const c_char,
    ) -> Status;
}

/// The items of an [`Fmi`] implementation that call one function of the version's
/// library (`t.lib`) with the trait's arguments: each name constant is the name of the
/// function called, so a report cannot name another one.
macro_rules! library_calls {
    (
        free_instance: $free_instance:ident,
        get_state: $get_state:ident,
        set_state: $set_state:ident,
        free_state: $free_state:ident,
        deserialize: $deserialize:ident,
        set_debug_logging: $set_debug_logging:ident $(,)?
    ) => {
        const GET_STATE: &'static str = stringify!($get_state);
        const SET_STATE: &'static str = stringify!($set_state);
        const FREE_STATE: &'static str = stringify!($free_state);
        const DESERIALIZE: &'static str = stringify!($deserialize);
        const SET_DEBUG_LOGGING: &'static str = stringify!($set_debug_logging);

        fn fmu_name(t: &Self::Target) -> &str {
            &t.name
        }

        unsafe fn free_instance(t: &Self::Target, c: $crate::common::Handle) {
            // SAFETY: as the caller promises.
            unsafe { t.lib.$free_instance(c) }
        }

        unsafe fn get_state(
            t: &Self::Target,
            c: $crate::common::Handle,
            p: &mut $crate::common::State,
        ) -> $crate::common::Status {
            // SAFETY: as the caller promises.
            unsafe { t.lib.$get_state(c, p) }
        }

        unsafe fn set_state(
            t: &Self::Target,
            c: $crate::common::Handle,
            p: $crate::common::State,
        ) -> $crate::common::Status {
            // SAFETY: as the caller promises.
            unsafe { t.lib.$set_state(c, p) }
        }

        unsafe fn free_state(
            t: &Self::Target,
            c: $crate::common::Handle,
            p: &mut $crate::common::State,
        ) -> $crate::common::Status {
            // SAFETY: as the caller promises.
            unsafe { t.lib.$free_state(c, p) }
        }

        unsafe fn deserialize(
            t: &Self::Target,
            c: $crate::common::Handle,
            bytes: &[u8],
            p: &mut $crate::common::State,
        ) -> $crate::common::Status {
            // SAFETY: as the caller promises.
            unsafe { t.lib.$deserialize(c, bytes.as_ptr().cast(), bytes.len(), p) }
        }

        unsafe fn set_debug_logging(
            t: &Self::Target,
            c: $crate::common::Handle,
            on: bool,
            n: usize,
            categories: *const *const std::ffi::c_char,
        ) -> $crate::common::Status {
            // SAFETY: as the caller promises.
            unsafe { t.lib.$set_debug_logging(c, on.into(), n, categories) }
        }
    };
}
pub(crate) use library_calls;

/// The calls of a version's trial, on its [`Fuzzer`].
pub trait Calls {
    /// A new instance, careful arguments.
    fn instantiate(&mut self);
    /// One call a careful importer would make on instance `i` in its phase.
    fn sensible(&mut self, i: usize);
    /// One hostile call on (or beside) instance `i`.
    fn hostile(&mut self, i: usize);
    /// Every value the state check compares, as bits (None if they cannot be read now).
    fn snapshot_values(&mut self, i: usize) -> Option<Vec<u64>>;
    /// What the version promises about a state its GET_STATE function returned with OK
    /// (`given`: the state it was asked to overwrite); false: the state is not kept.
    fn check_new_state(&mut self, p: State, given: Option<State>) -> bool;
}

/// One sequence of calls on one FMU, and what it found.
pub struct Fuzzer<'a, V: Fmi> {
    /// The FMU under test.
    pub t: &'a V::Target,
    /// The sequence's random stream.
    pub rng: ChaCha8Rng,
    /// The trial's seed (reported).
    pub seed: u64,
    /// The instances, live and freed (slots are reused).
    pub insts: Vec<Inst<V::Log>>,
    /// FMI calls made.
    pub calls: u64,
    /// Invariants violated.
    pub failures: Vec<Failure>,
    /// Every status and value returned, hashed.
    pub trace: Trace,
    /// The instance names.
    pub names: Vec<CString>,
}

impl<'a, V: Fmi> Fuzzer<'a, V>
where
    Self: Calls,
{
    /// A sequence on `t` from the random stream of `k` (`seed` is reported), with these
    /// instance names.
    pub fn new(t: &'a V::Target, k: u64, seed: u64, names: &[&str]) -> Self {
        Fuzzer {
            t,
            rng: ChaCha8Rng::seed_from_u64(k),
            seed,
            insts: Vec::new(),
            calls: 0,
            failures: Vec::new(),
            trace: Trace::EMPTY,
            names: names
                .iter()
                .map(|n| CString::new(*n).expect("no NUL"))
                .collect(),
        }
    }

    /// `calls` calls, then every instance freed: what the sequence found.
    pub fn run(mut self, calls: usize) -> Outcome {
        for _ in 0..calls {
            self.one_call();
        }
        for i in 0..self.insts.len() {
            self.free_instance(i);
        }
        Outcome {
            calls: self.calls,
            failures: self.failures,
            trace: self.trace.0,
        }
    }

    /// Records a violated invariant at the current call.
    pub fn fail(&mut self, what: String) {
        self.failures.push(Failure {
            seed: self.seed,
            fmu: V::fmu_name(self.t).to_string(),
            call: self.calls,
            what,
        });
    }

    /// The invariants of every call on instance `i`: a status in range, never Fatal,
    /// Error only with a log message (while `logStatusError` is on); Error or worse
    /// makes the instance [`Phase::Failed`].
    pub fn checked(&mut self, i: usize, func: &str, status: Status, errors_before: u64) {
        self.calls += 1;
        self.trace.add(u64::from(status));
        let (p, v) = (V::PREFIX, V::VERSION);
        if status > V::FATAL {
            self.fail(format!(
                "{func} returned status {status}, not an FMI {v} status"
            ));
            return;
        }
        if status == V::FATAL {
            let m = self.log(i).last();
            self.fail(format!("{func} returned {p}Fatal (an internal panic): {m}"));
        } else if status == V::ERROR && self.insts[i].log_error && self.errors(i) == errors_before {
            self.fail(format!("{func} returned {p}Error without a log message"));
        }
        if status >= V::ERROR {
            self.insts[i].phase = Phase::Failed;
        }
    }

    /// A call that must be refused: Error (Fatal and statuses out of range are reported
    /// by [`Self::checked`] already).
    pub fn expect_error(&mut self, func: &str, what: &str, status: Status) {
        if status != V::ERROR && status < V::FATAL {
            self.fail(format!(
                "{func} {what} returned status {status}, not {}Error",
                V::PREFIX
            ));
        }
    }

    /// The counter of instance `i`'s log.
    pub fn log(&self, i: usize) -> &Counter {
        V::counter(&self.insts[i].log)
    }

    /// The errors instance `i` logged so far.
    pub fn errors(&self, i: usize) -> u64 {
        self.log(i).errors()
    }

    /// Puts a new instance into the first free slot.
    pub fn add_instance(&mut self, inst: Inst<V::Log>) {
        match self.insts.iter().position(|x| x.c.is_null()) {
            Some(k) => self.insts[k] = inst,
            None => self.insts.push(inst),
        }
    }

    /// A new instance when none is live (and now and then another one), else a careful
    /// or a hostile call on a live one.
    fn one_call(&mut self) {
        let live: Vec<usize> = (0..self.insts.len())
            .filter(|&i| !self.insts[i].c.is_null())
            .collect();
        if live.is_empty() || (self.insts.len() < V::MAX_INSTANCES && self.rng.gen_bool(0.02)) {
            self.instantiate();
            return;
        }
        let i = live[self.rng.gen_range(0..live.len())];
        if self.rng.gen_bool(V::SENSIBLE) {
            self.sensible(i);
        } else {
            self.hostile(i);
        }
    }

    /// Frees instance `i` if it is live; its FMU states die with it (forgotten).
    pub fn free_instance(&mut self, i: usize) {
        let c = std::mem::replace(&mut self.insts[i].c, std::ptr::null_mut());
        self.insts[i].snaps.clear();
        if !c.is_null() {
            // SAFETY: a live instance, freed once (the slot is cleared).
            unsafe { V::free_instance(self.t, c) };
            self.calls += 1;
        }
    }

    // ---- log categories ---------------------------------------------------------

    /// Whether to switch logging on, and for which categories (none: all).
    pub fn debug_categories(&mut self) -> (bool, Vec<&'static str>) {
        let on = self.rng.gen_bool(0.7);
        let chosen = match self.rng.gen_range(0..4) {
            0 => Vec::new(),
            _ => (0..self.rng.gen_range(1..4))
                .map(|_| CATEGORIES[self.rng.gen_range(0..CATEGORIES.len())])
                .collect(),
        };
        (on, chosen)
    }

    /// Switches `logStatusError` on again half of the times it is off, so the
    /// error-message invariant bites most of the time.
    pub fn keep_error_logging(&mut self, i: usize) {
        if !self.insts[i].log_error && self.rng.gen_bool(0.5) {
            let cat = CString::new("logStatusError").expect("no NUL");
            let p = [cat.as_ptr()];
            let c = self.insts[i].c;
            let before = self.errors(i);
            // SAFETY: one valid string.
            let s = unsafe { V::set_debug_logging(self.t, c, true, 1, p.as_ptr()) };
            self.checked(i, V::SET_DEBUG_LOGGING, s, before);
            if s == V::OK {
                self.insts[i].log_error = true;
            }
        }
    }

    // ---- FMU states -------------------------------------------------------------

    /// GET_STATE: a new state, or one held overwritten in place.
    pub fn get_state(&mut self, i: usize) {
        let held = self.insts[i].snaps.len();
        let overwrite = held >= V::MAX_SNAPS || (held > 0 && self.rng.gen_bool(0.3));
        let k = if overwrite {
            self.rng.gen_range(0..held)
        } else {
            held
        };
        let old = if overwrite {
            self.insts[i].snaps[k].ptr
        } else {
            std::ptr::null_mut()
        };
        let mut p = old;
        let c = self.insts[i].c;
        let before = self.errors(i);
        // SAFETY: p is NULL or a state of this instance.
        let s = unsafe { V::get_state(self.t, c, &mut p) };
        let (phase, time) = (self.insts[i].phase, self.insts[i].time);
        self.checked(i, V::GET_STATE, s, before);
        if s != V::OK || !self.check_new_state(p, overwrite.then_some(old)) {
            return;
        }
        let values = self.snapshot_values(i);
        let snap = Snap {
            ptr: p,
            phase,
            time,
            values,
        };
        if overwrite {
            self.insts[i].snaps[k] = snap;
        } else {
            self.insts[i].snaps.push(snap);
        }
    }

    /// SET_STATE to a held state (or, holding none, GET_STATE).
    pub fn set_state(&mut self, i: usize) {
        if self.insts[i].snaps.is_empty() {
            return self.get_state(i);
        }
        let k = self.rng.gen_range(0..self.insts[i].snaps.len());
        self.restore(i, k);
    }

    /// SET_STATE to held state `k`, then (if its values were read) the bit check.
    pub fn restore(&mut self, i: usize, k: usize) {
        let c = self.insts[i].c;
        let (p, phase, time) = {
            let s = &self.insts[i].snaps[k];
            (s.ptr, s.phase, s.time)
        };
        let before = self.errors(i);
        // SAFETY: p is a live state of this instance.
        let s = unsafe { V::set_state(self.t, c, p) };
        self.checked(i, V::SET_STATE, s, before);
        if s != V::OK {
            return;
        }
        self.insts[i].phase = phase;
        self.insts[i].time = time;
        if let Some(want) = self.insts[i].snaps[k].values.clone() {
            match self.snapshot_values(i) {
                Some(got) if got == want => {}
                Some(got) => {
                    let d = first_difference(&got, &want);
                    self.fail(format!(
                        "{} did not restore every value bit for bit: {d}",
                        V::SET_STATE
                    ));
                }
                None => self.fail(format!(
                    "values readable when the state was taken are not after {}",
                    V::SET_STATE
                )),
            }
        }
    }

    /// FREE_STATE of a held state (or of a NULL one: a no-op by the standard).
    pub fn free_state(&mut self, i: usize) {
        let c = self.insts[i].c;
        let before = self.errors(i);
        if self.insts[i].snaps.is_empty() || self.rng.gen_bool(0.1) {
            let mut p: State = std::ptr::null_mut();
            // SAFETY: freeing a NULL state is a no-op by the standard.
            let s = unsafe { V::free_state(self.t, c, &mut p) };
            self.checked(i, V::FREE_STATE, s, before);
            return;
        }
        let k = self.rng.gen_range(0..self.insts[i].snaps.len());
        let mut p = self.insts[i].snaps[k].ptr;
        // SAFETY: a live state of this instance, freed once (removed when freed).
        let s = unsafe { V::free_state(self.t, c, &mut p) };
        self.checked(i, V::FREE_STATE, s, before);
        if s == V::OK {
            if !p.is_null() {
                self.fail(format!("{} did not set the state to NULL", V::FREE_STATE));
            }
            self.insts[i].snaps.remove(k);
        }
    }

    /// Another live instance than `i` that holds a state.
    pub fn other_with_state(&self, i: usize) -> Option<usize> {
        (0..self.insts.len())
            .find(|&j| j != i && !self.insts[j].c.is_null() && !self.insts[j].snaps.is_empty())
    }

    /// DESERIALIZE of `bytes` into `into` (NULL: a new state).
    pub fn deserialize(&mut self, i: usize, bytes: &[u8], into: State) -> (Status, State) {
        let c = self.insts[i].c;
        let mut p = into;
        let before = self.errors(i);
        // SAFETY: bytes is readable for its length; p is NULL or a state of this
        // instance.
        let s = unsafe { V::deserialize(self.t, c, bytes, &mut p) };
        self.checked(i, V::DESERIALIZE, s, before);
        (s, p)
    }

    /// Keeps a state the FMU should not have made (freed with the instance).
    pub fn hold_unchecked(&mut self, i: usize, q: State) {
        self.insts[i].snaps.push(Snap {
            ptr: q,
            phase: Phase::Failed,
            time: 0.0,
            values: None,
        });
        self.trim_snaps(i);
    }

    /// Frees held states beyond [`Fmi::MAX_SNAPS`] (the oldest first).
    pub fn trim_snaps(&mut self, i: usize) {
        while self.insts[i].snaps.len() > V::MAX_SNAPS {
            let mut p = self.insts[i].snaps[0].ptr;
            let c = self.insts[i].c;
            let before = self.errors(i);
            // SAFETY: a live state of this instance, freed once.
            let s = unsafe { V::free_state(self.t, c, &mut p) };
            self.checked(i, V::FREE_STATE, s, before);
            if s != V::OK {
                // Held until the instance is freed, which frees it.
                return;
            }
            self.insts[i].snaps.remove(0);
        }
    }
}

/// Where two value lists first differ, for a failure message.
fn first_difference(got: &[u64], want: &[u64]) -> String {
    match got.iter().zip(want).position(|(a, b)| a != b) {
        Some(k) => format!(
            "value {k} has bits {:#018x} instead of {:#018x}",
            got[k], want[k]
        ),
        None => format!("{} values instead of {}", got.len(), want.len()),
    }
}
