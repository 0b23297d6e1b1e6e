//! In-process tests of the C ABI with a toy model, dx/dt = −a·x + u, whose exact
//! step is x₊ = e^{−ah} x + (1 − e^{−ah}) u / a (inputs held). Besides its Reals it has
//! one variable of each other base type, to exercise their conversions across the ABI:
//! Integer vr 4 `steps` (steps taken, read-only), Boolean vr 5 `flag`, String vr 6
//! `label`.

use fmi2::host::{HostCallbacks, Recorder};
use fmi2::sys;
use fmi2::{BaseType, Model, ModelError, StateField};
use modeldescription::{ModelDescription, ModelDescriptionBuilder, ScalarVariable};
use std::ffi::{c_char, CStr, CString};
use std::path::Path;
use std::sync::OnceLock;

#[derive(Clone, Debug)]
struct Decay {
    a: f64,
    u: f64,
    x: f64,
    panic_next: f64,
    steps: u64,
    flag: bool,
    label: String,
}

/// The toy's variable table: what the layer checks every call against.
fn md() -> &'static ModelDescription {
    static MD: OnceLock<ModelDescription> = OnceLock::new();
    MD.get_or_init(|| {
        let mut b = ModelDescriptionBuilder::new("Decay", "Decay");
        b.add_variable(
            ScalarVariable::real("a", 0)
                .fixed_parameter()
                .start(2.0)
                .min(1e-3)
                .max(1e3),
        );
        b.add_variable(ScalarVariable::real("u", 1).input().start(0.0));
        b.add_variable(ScalarVariable::real("x", 2).output());
        b.add_variable(ScalarVariable::real("panic", 3).input().start(0.0));
        b.add_variable(ScalarVariable::integer("steps", 4).output());
        b.add_variable(
            ScalarVariable::boolean("flag", 5)
                .input()
                .start_boolean(false),
        );
        b.add_variable(
            ScalarVariable::string("label", 6)
                .parameter()
                .start_string(""),
        );
        b.build().unwrap()
    })
}

fn guid() -> &'static str {
    &md().guid
}

impl Model for Decay {
    const IDENTITY: fmi2::FmuIdentity = fmi2::FmuIdentity {
        model_name: "Decay",
        model_identifier: "Decay",
        cdylib_crate: "abi_toy",
        resource_file: "none",
    };
    fn instantiate(_r: Option<&Path>) -> Result<Self, ModelError> {
        Ok(Decay {
            a: 2.0,
            u: 0.0,
            x: 1.0,
            panic_next: 0.0,
            steps: 0,
            flag: false,
            label: String::new(),
        })
    }
    fn description(&self) -> &ModelDescription {
        md()
    }
    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ModelError> {
        for (v, &vr) in values.iter_mut().zip(vrs) {
            *v = match vr {
                0 => self.a,
                1 => self.u,
                2 => self.x,
                3 => self.panic_next,
                _ => {
                    return Err(ModelError::UnknownValueReference {
                        vr,
                        ty: BaseType::Real,
                    })
                }
            };
        }
        Ok(())
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ModelError> {
        for (&vr, &v) in vrs.iter().zip(values) {
            match vr {
                0 => self.a = v,
                1 => self.u = v,
                _ => self.panic_next = v,
            }
        }
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), ModelError> {
        if self.panic_next != 0.0 {
            panic!("toy model asked to panic (100% on purpose)");
        }
        let e = (-self.a * h).exp();
        let x = e * self.x + (1.0 - e) * self.u / self.a;
        if !x.is_finite() {
            return Err(ModelError::Other(format!("x = {x} after the step")));
        }
        self.x = x;
        self.steps += 1;
        Ok(())
    }
    fn get_integer(&mut self, _vrs: &[u32], values: &mut [i32]) -> Result<(), ModelError> {
        values.fill(self.steps as i32);
        Ok(())
    }
    fn get_boolean(&mut self, _vrs: &[u32], values: &mut [bool]) -> Result<(), ModelError> {
        values.fill(self.flag);
        Ok(())
    }
    fn set_boolean(&mut self, _vrs: &[u32], v: &[bool]) -> Result<(), ModelError> {
        if let Some(&x) = v.last() {
            self.flag = x;
        }
        Ok(())
    }
    fn get_string(&mut self, vrs: &[u32], values: &mut Vec<String>) -> Result<(), ModelError> {
        values.extend(vrs.iter().map(|_| self.label.clone()));
        Ok(())
    }
    fn set_string(&mut self, _vrs: &[u32], v: &[String]) -> Result<(), ModelError> {
        if let Some(x) = v.last() {
            self.label = x.clone();
        }
        Ok(())
    }
    fn state_fields(&mut self) -> Vec<StateField<'_>> {
        vec![
            StateField::real("a", &mut self.a),
            StateField::real("u", &mut self.u),
            StateField::real("x", &mut self.x),
            StateField::count("steps", &mut self.steps),
        ]
    }
}

fmi2::export_fmu2!(Decay);

const OK: u32 = sys::fmi2Status_fmi2OK;
const ERR: u32 = sys::fmi2Status_fmi2Error;

struct Inst {
    c: sys::fmi2Component,
    cb: HostCallbacks<Recorder>,
}

impl Inst {
    fn new_with(
        guid: &str,
        ty: sys::fmi2Type,
        res: &str,
    ) -> (sys::fmi2Component, HostCallbacks<Recorder>) {
        let cb = HostCallbacks::new(Recorder::new());
        let name = CString::new("inst").unwrap();
        let g = CString::new(guid).unwrap();
        let r = CString::new(res).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                ty,
                g.as_ptr(),
                r.as_ptr(),
                cb.functions(),
                0,
                0,
            )
        };
        (c, cb)
    }
    fn new() -> Inst {
        let (c, cb) = Self::new_with(guid(), sys::fmi2Type_fmi2CoSimulation, "file:///tmp/");
        assert!(!c.is_null());
        Inst { c, cb }
    }
    fn init(&self, a: f64) {
        assert_eq!(self.set(&[0], &[a]), OK);
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(self.c), OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), OK);
        }
    }
    fn set(&self, vr: &[u32], v: &[f64]) -> u32 {
        unsafe { fmi2SetReal(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }
    fn get(&self, vr: u32) -> f64 {
        let mut v = f64::NAN;
        assert_eq!(unsafe { fmi2GetReal(self.c, &vr, 1, &mut v) }, OK);
        v
    }
    fn step(&self, t: f64, h: f64) -> u32 {
        unsafe { fmi2DoStep(self.c, t, h, 1) }
    }
    fn last_error(&self) -> String {
        self.cb
            .sink()
            .last_error()
            .map(|r| r.message)
            .unwrap_or_default()
    }
    fn count(&self, category: &str) -> usize {
        self.cb
            .sink()
            .records()
            .iter()
            .filter(|r| r.category == category)
            .count()
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

#[test]
fn steps_match_the_exact_solution() {
    let i = Inst::new();
    i.init(3.0);
    assert_eq!(i.set(&[1], &[1.5]), OK);
    let (mut t, mut x) = (0.0, 1.0);
    for h in [0.1, 0.05, 0.3, 0.01] {
        assert_eq!(i.step(t, h), OK);
        t += h;
        x = (-3.0 * h).exp() * x + (1.0 - (-3.0 * h).exp()) * 0.5;
        assert!((i.get(2) - x).abs() <= 1e-15);
    }
    let mut ts = 0.0;
    assert_eq!(
        unsafe { fmi2GetRealStatus(i.c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut ts) },
        OK
    );
    assert!((ts - t).abs() < 1e-15);
}

#[test]
fn illegal_sequences_are_logged_errors() {
    let i = Inst::new();
    assert_eq!(i.step(0.0, 0.1), ERR);
    assert!(
        i.last_error()
            .contains("illegal call sequence: fmi2DoStep in state Instantiated"),
        "{}",
        i.last_error()
    );
    let mut v = 0.0;
    assert_eq!(unsafe { fmi2GetReal(i.c, [2u32].as_ptr(), 1, &mut v) }, ERR);
    i.init(1.0);
    unsafe { assert_eq!(fmi2ExitInitializationMode(i.c), ERR) };
    assert!(i
        .last_error()
        .contains("fmi2ExitInitializationMode in state StepComplete"));
    unsafe { assert_eq!(fmi2Terminate(i.c), OK) };
    assert_eq!(i.step(0.0, 0.1), ERR);
    assert!(i.last_error().contains("in state Terminated"));
    unsafe { assert_eq!(fmi2Reset(i.c), OK) };
    i.init(1.0);
    assert_eq!(i.step(0.0, 0.1), OK);
}

#[test]
fn bad_arguments_are_errors_with_messages() {
    let i = Inst::new();
    assert_eq!(i.set(&[1], &[f64::NAN]), ERR);
    assert!(i.last_error().contains("not finite"), "{}", i.last_error());
    let i = Inst::new();
    assert_eq!(i.set(&[99], &[1.0]), ERR);
    assert!(i.last_error().contains("unknown Real value reference 99"));
    let i = Inst::new();
    assert_eq!(
        unsafe { fmi2SetReal(i.c, std::ptr::null(), 1, [1.0].as_ptr()) },
        ERR
    );
    assert!(i.last_error().contains("NULL pointer argument `vr`"));
    let i = Inst::new();
    i.init(1.0);
    assert_eq!(i.step(0.0, -0.1), ERR);
    assert!(i.last_error().contains("must be > 0"));
    let i = Inst::new();
    i.init(1.0);
    assert_eq!(i.step(0.0, 0.0), ERR);
    let i = Inst::new();
    i.init(1.0);
    assert_eq!(i.step(0.5, 0.1), ERR);
    assert!(i.last_error().contains("contiguous"));
    let i = Inst::new();
    i.init(1.0);
    assert_eq!(i.set(&[0], &[2.0]), ERR);
    assert!(i
        .last_error()
        .contains("cannot be set after initialization"));
    let i = Inst::new();
    let mut b = 0;
    assert_eq!(unsafe { fmi2SetBoolean(i.c, [7u32].as_ptr(), 1, &b) }, ERR);
    let i = Inst::new();
    i.init(1.0);
    assert_eq!(
        unsafe { fmi2GetBoolean(i.c, [7u32].as_ptr(), 1, &mut b) },
        ERR
    );
    assert!(i.last_error().contains("unknown Boolean value reference 7"));
    // NULL instance: no crash.
    assert_eq!(
        unsafe { fmi2DoStep(std::ptr::null_mut(), 0.0, 1.0, 0) },
        ERR
    );
    unsafe { fmi2FreeInstance(std::ptr::null_mut()) };
}

#[test]
fn wrong_guid_type_or_resources_refuse_instantiation() {
    let first = |cb: &HostCallbacks<Recorder>| cb.sink().records()[0].message.clone();
    let (c, cb) = Inst::new_with("{other}", sys::fmi2Type_fmi2CoSimulation, "file:///tmp");
    assert!(c.is_null());
    assert!(first(&cb).contains("GUID mismatch"));
    let (c, cb) = Inst::new_with(guid(), sys::fmi2Type_fmi2ModelExchange, "file:///tmp");
    assert!(c.is_null());
    assert!(first(&cb).contains("Co-Simulation FMU only"));
    let (c, cb) = Inst::new_with(guid(), sys::fmi2Type_fmi2CoSimulation, "http://x/");
    assert!(c.is_null());
    assert!(first(&cb).contains("unsupported scheme"));
}

#[test]
fn panic_becomes_fatal_and_percent_is_escaped() {
    let i = Inst::new();
    i.init(1.0);
    assert_eq!(i.set(&[3], &[1.0]), OK);
    assert_eq!(i.step(0.0, 0.1), sys::fmi2Status_fmi2Fatal);
    let e = i.last_error();
    assert!(
        // The FMU sends `%` as `%%`; the host's variadic logger formats it back.
        e.contains("internal panic") && e.contains("100% on purpose"),
        "{e}"
    );
    assert_eq!(i.step(0.0, 0.1), ERR); // Fatal: only free/reset allowed
}

#[test]
fn debug_logging_categories_are_honoured() {
    let i = Inst::new();
    let cat = CString::new("logCalls").unwrap();
    let cats = [cat.as_ptr()];
    assert_eq!(unsafe { fmi2SetDebugLogging(i.c, 1, 1, cats.as_ptr()) }, OK);
    i.init(1.0);
    assert_eq!(i.count("logCalls"), 4); // SetReal, SetupExperiment, Enter, Exit
    assert_eq!(i.count("logEvents"), 0);
    let bad = CString::new("logNope").unwrap();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(i.c, 1, 1, [bad.as_ptr()].as_ptr()) },
        ERR
    );
    assert!(i.last_error().contains("unknown log category `logNope`"));
}

#[test]
fn fmu_state_rollback_and_serialization_are_bit_exact() {
    let i = Inst::new();
    i.init(0.7);
    i.set(&[1], &[2.0]);
    i.step(0.0, 0.1);
    let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(i.c, &mut s), OK) };
    let run = |t0: f64| -> Vec<u64> {
        let mut out = vec![];
        let mut t = t0;
        for k in 0..5 {
            i.set(&[1], &[k as f64]);
            assert_eq!(i.step(t, 0.03), OK);
            t += 0.03;
            out.push(i.get(2).to_bits());
        }
        out
    };
    let first = run(0.1);
    unsafe { assert_eq!(fmi2SetFMUstate(i.c, s), OK) };
    assert_eq!(run(0.1), first);
    // serialize → deserialize into a fresh state → roll back
    let mut n = 0usize;
    unsafe { assert_eq!(fmi2SerializedFMUstateSize(i.c, s, &mut n), OK) };
    let mut buf = vec![0 as c_char; n];
    unsafe { assert_eq!(fmi2SerializeFMUstate(i.c, s, buf.as_mut_ptr(), n), OK) };
    let mut s2: sys::fmi2FMUstate = std::ptr::null_mut();
    unsafe { assert_eq!(fmi2DeSerializeFMUstate(i.c, buf.as_ptr(), n, &mut s2), OK) };
    unsafe { assert_eq!(fmi2SetFMUstate(i.c, s2), OK) };
    assert_eq!(run(0.1), first);
    // corrupt, truncated
    let mut bad = buf.clone();
    bad[n / 2] ^= 1;
    let mut s3: sys::fmi2FMUstate = std::ptr::null_mut();
    unsafe { assert_eq!(fmi2DeSerializeFMUstate(i.c, bad.as_ptr(), n, &mut s3), ERR) };
    assert!(i.last_error().contains("corrupted"));
    assert!(s3.is_null());
    let i2 = Inst::new();
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(i2.c, buf.as_ptr(), n - 1, &mut s3),
            ERR
        )
    };
    assert!(i2.last_error().contains("truncated") || i2.last_error().contains("header says"));
    // a state from another instance is refused, not dereferenced
    let i3 = Inst::new();
    unsafe { assert_eq!(fmi2SetFMUstate(i3.c, s), ERR) };
    assert!(i3.last_error().contains("not created by this instance"));
    unsafe {
        assert_eq!(fmi2FreeFMUstate(i.c, &mut s), OK);
        assert!(s.is_null());
        assert_eq!(fmi2FreeFMUstate(i.c, &mut s2), OK);
    }
}

#[test]
fn status_queries() {
    let i = Inst::new();
    i.init(1.0);
    let mut st = 0u32;
    assert_eq!(
        unsafe { fmi2GetStatus(i.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut st) },
        sys::fmi2Status_fmi2Discard
    );
    let mut b = 1;
    assert_eq!(
        unsafe { fmi2GetBooleanStatus(i.c, sys::fmi2StatusKind_fmi2Terminated, &mut b) },
        OK
    );
    assert_eq!(b, 0);
    assert_eq!(
        unsafe {
            fmi2GetDirectionalDerivative(
                i.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut(),
            )
        },
        ERR
    );
    assert!(i.last_error().contains("not supported"));
    assert_eq!(
        unsafe { CStr::from_ptr(fmi2GetVersion()) }
            .to_str()
            .unwrap(),
        "2.0"
    );
    assert_eq!(
        unsafe { CStr::from_ptr(fmi2GetTypesPlatform()) }
            .to_str()
            .unwrap(),
        "default"
    );
}

#[test]
fn instances_on_many_threads_are_independent() {
    let handles: Vec<_> = (0..4)
        .map(|k| {
            std::thread::spawn(move || {
                let a = 1.0 + k as f64;
                let i = Inst::new();
                i.init(a);
                i.set(&[1], &[1.0]);
                let mut t = 0.0;
                for _ in 0..1000 {
                    assert_eq!(i.step(t, 0.001), OK);
                    t += 0.001;
                }
                let exact = (-a).exp() + (1.0 - (-a).exp()) / a;
                // 1000 exact steps: round-off ~1000·eps relative
                assert!((i.get(2) - exact).abs() < 1e-12, "k={k}");
            })
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
}

#[test]
fn integer_boolean_and_string_cross_the_abi() {
    let i = Inst::new();
    i.init(1.0);
    // Integer: the model's step count, after 3 steps.
    for k in 0..3 {
        assert_eq!(i.step(0.1 * k as f64, 0.1), OK);
    }
    let mut n = [-1i32; 2];
    assert_eq!(
        unsafe { fmi2GetInteger(i.c, [4u32, 4].as_ptr(), 2, n.as_mut_ptr()) },
        OK
    );
    assert_eq!(n, [3, 3]);
    assert_eq!(unsafe { fmi2SetInteger(i.c, [4u32].as_ptr(), 1, &7) }, ERR);
    assert!(i.last_error().contains("`steps` (vr 4) cannot be set"));
    let i = Inst::new();
    i.init(1.0);
    assert_eq!(
        unsafe { fmi2GetInteger(i.c, [9u32].as_ptr(), 1, n.as_mut_ptr()) },
        ERR
    );
    assert!(i.last_error().contains("unknown Integer value reference 9"));
    // Boolean: any nonzero fmi2Boolean is true, and true comes back as fmi2True (1).
    let i = Inst::new();
    i.init(1.0);
    let mut b = -1;
    for (set, want) in [(2, sys::fmi2True), (0, sys::fmi2False), (-5, sys::fmi2True)] {
        assert_eq!(unsafe { fmi2SetBoolean(i.c, [5u32].as_ptr(), 1, &set) }, OK);
        assert_eq!(
            unsafe { fmi2GetBoolean(i.c, [5u32].as_ptr(), 1, &mut b) },
            OK
        );
        assert_eq!(b, want as i32, "set {set}");
    }
    assert_eq!(
        unsafe { fmi2GetBoolean(i.c, [5u32].as_ptr(), 1, std::ptr::null_mut()) },
        ERR
    );
    assert!(i
        .last_error()
        .contains("NULL pointer argument `value` with n = 1"));
    // String: the value comes back unchanged (a `%` is data here, not a format).
    let i = Inst::new();
    i.init(1.0);
    let label = CString::new("beam 50% / 100%s").unwrap();
    assert_eq!(
        unsafe { fmi2SetString(i.c, [6u32].as_ptr(), 1, &label.as_ptr()) },
        OK
    );
    let mut p: sys::fmi2String = std::ptr::null();
    assert_eq!(
        unsafe { fmi2GetString(i.c, [6u32].as_ptr(), 1, &mut p) },
        OK
    );
    assert_eq!(unsafe { CStr::from_ptr(p) }, label.as_c_str());
    assert_eq!(
        unsafe { fmi2SetString(i.c, [6u32].as_ptr(), 1, &std::ptr::null()) },
        ERR
    );
    assert!(i.last_error().contains("NULL string for vr 6"));
    let i = Inst::new();
    i.init(1.0);
    assert_eq!(
        unsafe { fmi2GetString(i.c, [8u32].as_ptr(), 1, &mut p) },
        ERR
    );
    assert!(i.last_error().contains("unknown String value reference 8"));
}
