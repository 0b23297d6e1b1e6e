//! The controller FMU under hostile use, through its C symbols.
//!
//! Truths: the FMI 2.0 contract (empty calls are legal, fmi2Error comes with a message,
//! fmi2SetFMUstate restarts after fmi2Error, declared minimums are inclusive), and the
//! saturation law u = clamp(C x + D y, ±u_max) evaluated by hand on values whose exact
//! sum is known.
use std::ffi::{c_char, CStr, CString};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use fmi2::host::{HostCallbacks, Recorder};
use fmi2::sys;
use fmu_controller_cdylib::*;
use modeldescription::{ModelDescription, VariableType};
use serde_json::json;

#[macro_use]
#[path = "../../../fmi2/tests/support/hardening.rs"]
mod support;
use support::*;

const OK: u32 = sys::fmi2Status_fmi2OK;
const ERR: u32 = sys::fmi2Status_fmi2Error;

/// A controller.json document; `extra` goes into the provenance.
fn controller_json(
    a: serde_json::Value,
    b: serde_json::Value,
    c: serde_json::Value,
    d: serde_json::Value,
    u_max: f64,
    extra: serde_json::Value,
) -> String {
    let nu = d.as_array().unwrap().len();
    let ny = d[0].as_array().unwrap().len();
    let n = a.as_array().unwrap().len();
    let mut prov = json!({"gamma": null, "method": "test", "created": "2026-12-14T00:00:00Z",
        "plant_config_hash": "", "order": n});
    for (k, v) in extra.as_object().unwrap() {
        prov[k] = v.clone();
    }
    json!({
        "format": "smartbeam-controller", "version": 1,
        "A": a, "B": b, "C": c, "D": d,
        "inputs": (1..=ny).map(|j| format!("y[{j}]")).collect::<Vec<_>>(),
        "outputs": (1..=nu).map(|i| format!("u[{i}]")).collect::<Vec<_>>(),
        "u_max": u_max,
        "provenance": prov,
    })
    .to_string()
}

/// The 2-state controller of tests/test_controller_fmu.py (feedthrough from y[2]).
fn two_state(extra: serde_json::Value) -> String {
    controller_json(
        json!([[-3.0, 1.0], [-2.0, -0.5]]),
        json!([[1.0, 0.0], [0.5, 2.0]]),
        json!([[1.0, -1.0]]),
        json!([[0.0, 4.0]]),
        10.0,
        extra,
    )
}

fn description(uri: &CString) -> ModelDescription {
    let mut out: *mut c_char = std::ptr::null_mut();
    let code = unsafe { smartbeam_fmu_model_description(uri.as_ptr(), &mut out) };
    let text = unsafe { CStr::from_ptr(out) }
        .to_string_lossy()
        .into_owned();
    unsafe { smartbeam_fmu_free_string(out) };
    assert_eq!(code, 0, "{text}");
    ModelDescription::from_xml_str(&text).unwrap()
}

struct Ctl {
    c: sys::fmi2Component,
    cb: HostCallbacks<Recorder>,
    md: ModelDescription,
    _dir: TempDir,
}

impl Ctl {
    fn new(json: &str) -> Ctl {
        let dir = TempDir::new("sb-ctl-hard");
        std::fs::write(dir.0.join("controller.json"), json).unwrap();
        let uri = CString::new(fmi2::uri::uri_from_dir(&dir.0)).unwrap();
        let md = description(&uri);
        let guid = CString::new(md.guid.clone()).unwrap();
        let cb = HostCallbacks::new(Recorder::new());
        let name = CString::new("ctl").unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                cb.functions(),
                0,
                0,
            )
        };
        assert!(!c.is_null(), "{:?}", cb.sink().records());
        Ctl {
            c,
            cb,
            md,
            _dir: dir,
        }
    }

    fn initialized(json: &str) -> Ctl {
        let k = Ctl::new(json);
        unsafe {
            assert_eq!(fmi2SetupExperiment(k.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(k.c), OK);
            assert_eq!(fmi2ExitInitializationMode(k.c), OK);
        }
        k
    }

    fn vr(&self, name: &str) -> u32 {
        self.md.value_reference(name).unwrap()
    }

    fn set(&self, name: &str, v: f64) -> u32 {
        let vr = self.vr(name);
        unsafe { fmi2SetReal(self.c, &vr, 1, &v) }
    }

    fn get(&self, name: &str) -> (u32, f64) {
        let vr = self.vr(name);
        let mut v = f64::NAN;
        let s = unsafe { fmi2GetReal(self.c, &vr, 1, &mut v) };
        (s, v)
    }

    fn count(&self) -> i32 {
        let mut n = -1;
        assert_eq!(unsafe { fmi2GetInteger(self.c, &0, 1, &mut n) }, OK);
        n
    }

    fn step(&self, t: f64, h: f64) -> u32 {
        unsafe { fmi2DoStep(self.c, t, h, 0) }
    }

    fn last_error(&self) -> String {
        self.cb
            .sink()
            .last_error()
            .map(|r| r.message)
            .unwrap_or_default()
    }
}

impl Drop for Ctl {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// A stiff 2-state controller: at h = 7.94e302 every entry of A·h is finite
/// (|−2e5·h| = 1.59e308 < f64::MAX) but the first column's sum 2.38e308 overflows, so
/// ‖A h‖₁ = inf — the case that asked expm for 2³¹ squarings.
fn stiff() -> String {
    controller_json(
        json!([[-2e5, 0.0], [1e5, -1.0]]),
        json!([[1.0, 0.0], [0.0, 1.0]]),
        json!([[1.0, 1.0]]),
        json!([[0.0, 0.0]]),
        10.0,
        json!({}),
    )
}

/// The step sizes that would hang a naive expm (e^{Ah} with ‖A h‖₁ = inf) get an answer.
#[test]
fn huge_finite_steps_get_an_answer() {
    for (json, h) in [
        (stiff(), 7.94e302),
        (stiff(), 8.32e302),
        (two_state(json!({})), 7.94e302),
        (two_state(json!({})), f64::MAX),
    ] {
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let k = Ctl::initialized(&json);
            assert_eq!(k.set("y[1]", 0.1), OK);
            let t0 = Instant::now();
            let s = k.step(0.0, h);
            let _ = tx.send((s, k.last_error(), t0.elapsed(), k.get("u[1]")));
        });
        let (s, msg, dt, (gs, u)) = rx
            .recv_timeout(Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("fmi2DoStep(h = {h:e}) did not return within 60 s"));
        eprintln!("h = {h:e}: status {s} in {dt:?}: {msg}");
        assert!(s == OK || s == ERR);
        if s == ERR {
            assert!(!msg.is_empty());
        }
        assert!(gs != OK || u.is_finite());
    }
}

/// Nvr = 0 for every type returns fmi2OK and changes nothing.
#[test]
fn empty_calls_are_ok_and_change_nothing() {
    let k = Ctl::initialized(&two_state(json!({})));
    assert_eq!(k.set("y[2]", 0.7), OK);
    assert_eq!(k.step(0.0, 0.01), OK);
    let before = (k.get("u[1]").1.to_bits(), k.count());
    unsafe {
        assert_empty_calls_ok!(get, k.c, k.last_error());
        assert_empty_calls_ok!(set, k.c, k.last_error());
    }
    assert_eq!((k.get("u[1]").1.to_bits(), k.count()), before);
    assert_eq!(k.step(0.01, 0.01), OK);
}

/// A static gain u = 1e10·y₁ − 1e10·y₂ at y = (1e300, 5e299) has the exact value
/// 5e309 > u_max, although both products overflow (inf − inf = NaN in a naive sum): the
/// output saturates at +u_max and the step counts it. With y = (5e299, 1e300) it is
/// −u_max; with y = (1e300, 1e300) the exact value is 0.
#[test]
fn huge_finite_inputs_still_saturate() {
    let json = controller_json(
        json!([]),
        json!([]),
        json!([[]]),
        json!([[1e10, -1e10]]),
        10.0,
        json!({}),
    );
    let k = Ctl::initialized(&json);
    let cases = [
        ((1e300, 5e299), 10.0),
        ((5e299, 1e300), -10.0),
        ((1e300, 1e300), 0.0),
    ];
    let mut t = 0.0;
    let mut count = 0;
    for ((y1, y2), want) in cases {
        assert_eq!(k.set("y[1]", y1), OK);
        assert_eq!(k.set("y[2]", y2), OK);
        let (s, u) = k.get("u[1]");
        assert_eq!(s, OK, "{}", k.last_error());
        assert_eq!(u, want, "y = ({y1:e}, {y2:e})");
        assert_eq!(k.step(t, 0.01), OK, "{}", k.last_error());
        t += 0.01;
        count += i32::from(want != 0.0);
        assert_eq!(k.count(), count, "y = ({y1:e}, {y2:e})");
    }
}

/// Y = 1.7e308 into the 2-state controller. Every call either
/// succeeds with a finite, saturated-or-within-limit u, or is an fmi2Error with a
/// message that leaves the state before it.
#[test]
fn the_largest_double_as_input_never_gives_nan_with_ok() {
    let k = Ctl::initialized(&two_state(json!({})));
    assert_eq!(k.set("y[1]", 1.7e308), OK);
    assert_eq!(k.set("y[2]", 1.7e308), OK);
    let mut t = 0.0;
    for step in 0..200 {
        let (s, u) = k.get("u[1]");
        assert_eq!(s, OK, "step {step}: {}", k.last_error());
        assert!(u.is_finite() && u.abs() <= 10.0, "step {step}: u = {u}");
        let s = k.step(t, 0.01);
        if s != OK {
            assert_eq!(s, ERR);
            assert!(!k.last_error().is_empty());
            assert_eq!(
                k.get("u[1]").1.to_bits(),
                u.to_bits(),
                "the failed step changed x"
            );
            return;
        }
        t += 0.01;
    }
}

/// A serialized state whose time is NaN or ±inf is refused.
#[test]
fn a_state_with_non_finite_time_is_refused() {
    let k = Ctl::initialized(&two_state(json!({})));
    assert_eq!(k.step(0.0, 0.01), OK);
    let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(k.c, &mut s) }, OK);
    let mut n = 0usize;
    assert_eq!(unsafe { fmi2SerializedFMUstateSize(k.c, s, &mut n) }, OK);
    let mut buf = vec![0 as c_char; n];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(k.c, s, buf.as_mut_ptr(), n) },
        OK
    );
    let bytes: Vec<u8> = buf.iter().map(|&b| b as u8).collect();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let forged = with_time(&bytes, &k.md.guid, bad);
        let mut s2: sys::fmi2FMUstate = std::ptr::null_mut();
        let q = Ctl::initialized(&two_state(json!({})));
        let st = unsafe {
            fmi2DeSerializeFMUstate(q.c, forged.as_ptr() as *const c_char, forged.len(), &mut s2)
        };
        assert_eq!(st, ERR, "a state with time {bad} was accepted");
        assert!(q.last_error().contains("time"), "{}", q.last_error());
    }
}

/// At t = 1e9 s a start 0.5 s off is refused, whatever h is.
#[test]
fn the_communication_point_check_is_relative_to_the_time() {
    let k = Ctl::initialized(&two_state(json!({})));
    assert_eq!(k.step(0.0, 1e9), OK, "{}", k.last_error());
    assert_eq!(k.step(1e9 + 0.5, 1e9), ERR);
    assert!(k.last_error().contains("contiguous"));
}

/// The declared minimum of `u_max` is what the FMU enforces: the minimum itself
/// is accepted (FMI minimums are inclusive), anything below is refused.
#[test]
fn u_max_declares_what_is_enforced() {
    let k = Ctl::initialized(&two_state(json!({})));
    let var = k.md.variable("u_max").unwrap();
    let VariableType::Real(r) = &var.var_type else {
        panic!("u_max is not Real")
    };
    let min = r.min.expect("u_max declares a minimum");
    assert_eq!(k.set("u_max", min), OK, "{}", k.last_error());
    assert_eq!(k.set("y[2]", 1.0), OK);
    // u = clamp(4·1, ±min): the limit is in force.
    assert_eq!(k.get("u[1]").1.abs(), min.min(4.0));
    let below = if min == 0.0 {
        -f64::MIN_POSITIVE
    } else {
        min * (1.0 - 1e-15)
    };
    let k2 = Ctl::initialized(&two_state(json!({})));
    assert_eq!(k2.set("u_max", below), ERR);
    assert!(k2.last_error().contains("u_max"), "{}", k2.last_error());
}

/// The controller declares the communication step it was designed for as its
/// DefaultExperiment (from `provenance.communication_step`); a file without it (every
/// file written before) still loads and declares no step.
#[test]
fn the_design_step_is_the_default_experiment() {
    let k = Ctl::new(&two_state(json!({"communication_step": 2.5e-4})));
    let de =
        k.md.default_experiment
            .as_ref()
            .expect("a DefaultExperiment");
    assert_eq!(de.step_size, Some(2.5e-4));
    let old = Ctl::new(&two_state(json!({})));
    assert!(old
        .md
        .default_experiment
        .as_ref()
        .is_none_or(|d| d.step_size.is_none()));
}

/// After fmi2Error, fmi2SetFMUstate to a state taken before restarts the
/// instance (FMI 2.0 §2.1.3); the run continues bit-identically to one that never failed.
#[test]
fn set_fmu_state_restarts_after_an_error() {
    let a = Ctl::initialized(&two_state(json!({})));
    let b = Ctl::initialized(&two_state(json!({})));
    for k in [&a, &b] {
        assert_eq!(k.set("y[1]", 0.4), OK);
        assert_eq!(k.step(0.0, 0.01), OK);
    }
    let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(a.c, &mut s) }, OK);
    assert_eq!(a.set("u[1]", 1.0), ERR, "outputs are not settable");
    assert_eq!(unsafe { fmi2SetFMUstate(a.c, s) }, OK);
    for step in 1..30 {
        let t = step as f64 * 0.01;
        for k in [&a, &b] {
            assert_eq!(k.set("y[2]", (step as f64).sin()), OK, "{}", k.last_error());
            assert_eq!(k.step(t, 0.01), OK, "{}", k.last_error());
        }
        assert_eq!(a.get("u[1]").1.to_bits(), b.get("u[1]").1.to_bits());
        assert_eq!(a.count(), b.count());
    }
}
