//! The plant FMU under hostile use, through its C symbols.
//!
//! Each test names its item. The truths are the FMI 2.0 contract (an empty call is legal
//! and changes nothing; fmi2Error comes with a log message; a step that fails leaves the
//! state before it; fmi2SetFMUstate restarts after fmi2Error, §2.1.3) and bit-identity
//! with a run that never failed.
use std::ffi::{c_char, CStr, CString};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use fmi2::host::{HostCallbacks, Recorder};
use fmi2::sys;
use fmu_plant_cdylib::*;
use modeldescription::{Causality, ModelDescription};

use crate::support::*;

const OK: u32 = sys::fmi2Status_fmi2OK;
const ERR: u32 = sys::fmi2Status_fmi2Error;

/// The description the library itself reports for these resources (the packaging hook).
fn description(uri: &CString) -> Result<ModelDescription, String> {
    let mut out: *mut c_char = std::ptr::null_mut();
    let code = unsafe { smartbeam_fmu_model_description(uri.as_ptr(), &mut out) };
    let text = unsafe { CStr::from_ptr(out) }
        .to_string_lossy()
        .into_owned();
    unsafe { smartbeam_fmu_free_string(out) };
    if code != 0 {
        return Err(text);
    }
    ModelDescription::from_xml_str(&text).map_err(|e| e.to_string())
}

struct Plant {
    c: sys::fmi2Component,
    cb: HostCallbacks<Recorder>,
    md: ModelDescription,
    _dir: TempDir,
}

impl Plant {
    /// Instantiates the plant for `beam_toml` (the resources' beam.toml).
    fn try_new(beam_toml: &str) -> Result<Plant, String> {
        let dir = TempDir::new("sb-plant-hard");
        std::fs::write(dir.0.join("beam.toml"), beam_toml).unwrap();
        let uri = CString::new(fmi2::uri::uri_from_dir(&dir.0)).unwrap();
        let md = description(&uri);
        let guid = CString::new(
            md.as_ref()
                .map(|m| m.guid.clone())
                .unwrap_or_else(|_| "{none}".into()),
        )
        .unwrap();
        let cb = HostCallbacks::new(Recorder::new());
        let name = CString::new("plant").unwrap();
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
        if c.is_null() {
            let log: Vec<String> = cb.sink().records().into_iter().map(|r| r.message).collect();
            return Err(log.join("\n"));
        }
        Ok(Plant {
            c,
            cb,
            md: md.unwrap(),
            _dir: dir,
        })
    }

    fn new() -> Plant {
        Self::try_new(&fmu_plant::config::BeamConfig::default().to_toml_string()).unwrap()
    }

    fn initialized() -> Plant {
        let p = Plant::new();
        unsafe {
            assert_eq!(fmi2SetupExperiment(p.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(p.c), OK);
            assert_eq!(fmi2ExitInitializationMode(p.c), OK);
        }
        p
    }

    fn vr(&self, name: &str) -> u32 {
        self.md.value_reference(name).unwrap()
    }

    fn vrs(&self, causality: Causality) -> Vec<u32> {
        self.md
            .model_variables
            .iter()
            .filter(|v| v.effective_causality() == causality)
            .map(|v| v.value_reference)
            .collect()
    }

    fn set(&self, name: &str, v: f64) -> u32 {
        let vr = self.vr(name);
        unsafe { fmi2SetReal(self.c, &vr, 1, &v) }
    }

    /// (status, values) of fmi2GetReal on `vrs`.
    fn get(&self, vrs: &[u32]) -> (u32, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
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

    fn get_state(&self) -> sys::fmi2FMUstate {
        let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, &mut s) }, OK);
        s
    }

    fn serialize(&self, s: sys::fmi2FMUstate) -> Vec<c_char> {
        let mut n = 0usize;
        assert_eq!(unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) }, OK);
        let mut buf = vec![0 as c_char; n];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(self.c, s, buf.as_mut_ptr(), n) },
            OK
        );
        buf
    }

    fn deserialize(&self, buf: &[c_char]) -> (u32, sys::fmi2FMUstate) {
        let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
        let st = unsafe { fmi2DeSerializeFMUstate(self.c, buf.as_ptr(), buf.len(), &mut s) };
        (st, s)
    }
}

impl Drop for Plant {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// Fmi2DoStep answers for the step sizes that would run away in a naive expm's
/// scaling-and-squaring (‖A h‖₁ overflows to inf → 2³¹ squarings). 60 s is a hang
/// detector, not a speed target (the answer takes milliseconds).
#[test]
fn huge_finite_steps_get_an_answer() {
    for h in [5.4e298, 6e298, 7e298, 8.0e298, 1e300, f64::MAX] {
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let p = Plant::initialized();
            let t0 = Instant::now();
            let s = p.step(0.0, h);
            let dt = t0.elapsed();
            let (gs, y) = p.get(&p.vrs(Causality::Output));
            let _ = tx.send((s, p.last_error(), dt, gs, y));
        });
        let (s, msg, dt, gs, y) = rx
            .recv_timeout(Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("fmi2DoStep(h = {h:e}) did not return within 60 s"));
        eprintln!("h = {h:e}: status {s} in {dt:?}: {msg}");
        assert!(s == OK || s == ERR, "h = {h:e}: status {s}");
        if s == ERR {
            assert!(!msg.is_empty(), "h = {h:e}: fmi2Error without a message");
        } else {
            assert!(
                gs != OK || y.iter().all(|v| v.is_finite()),
                "h = {h:e}: {y:?}"
            );
        }
    }
}

/// Nvr = 0 is a legal empty call for every type, in every phase a setter or
/// getter may be called; it returns fmi2OK and changes nothing.
#[test]
fn empty_calls_are_ok_and_change_nothing() {
    let p = Plant::new();
    unsafe {
        assert_empty_calls_ok!(set, p.c, p.last_error());
        assert_eq!(fmi2SetupExperiment(p.c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(p.c), OK);
        assert_eq!(fmi2ExitInitializationMode(p.c), OK);
    }
    assert_eq!(p.set("u[1]", 50.0), OK);
    assert_eq!(p.step(0.0, 1e-3), OK);
    let all: Vec<u32> =
        p.md.model_variables
            .iter()
            .map(|v| v.value_reference)
            .collect();
    let (s, before) = p.get(&all);
    assert_eq!(s, OK);
    unsafe {
        assert_empty_calls_ok!(get, p.c, p.last_error());
        assert_empty_calls_ok!(set, p.c, p.last_error());
    }
    let (s, after) = p.get(&all);
    assert_eq!(s, OK);
    assert_eq!(bits(&before), bits(&after));
    assert_eq!(p.step(1e-3, 1e-3), OK, "the instance is still usable");
}

/// A base acceleration of 1.7e308 m/s² drives the floating-point state
/// out of double range (A_d x overflows long before the exact solution would). Every
/// step either succeeds with finite outputs, or returns fmi2Error with a message and
/// leaves the state before it; the state the FMU then holds serializes into bytes the
/// FMU accepts again.
#[test]
fn a_step_leaving_double_range_is_an_error_and_keeps_the_state() {
    let p = Plant::initialized();
    let outs = p.vrs(Causality::Output);
    let w: Vec<u32> = (1..=4).map(|k| p.vr(&format!("w[{k}]"))).collect();
    assert_eq!(p.set("a_base", 1.7e308), OK);
    let mut t = 0.0;
    let mut failed = false;
    for k in 0..300 {
        let (_, w_before) = p.get(&w);
        let s = p.step(t, 1e-3);
        if s != OK {
            assert_eq!(s, ERR);
            assert!(!p.last_error().is_empty(), "step {k}: no message");
            let (gs, w_after) = p.get(&w);
            assert_eq!(gs, OK, "{}", p.last_error());
            assert_eq!(
                bits(&w_before),
                bits(&w_after),
                "step {k} changed the state"
            );
            failed = true;
            break;
        }
        t += 1e-3;
        let (gs, y) = p.get(&outs);
        if gs == OK {
            assert!(y.iter().all(|v| v.is_finite()), "step {k}: OK with {y:?}");
        } else {
            assert_eq!(gs, ERR);
            assert!(!p.last_error().is_empty());
            failed = true;
            break;
        }
    }
    assert!(failed, "1.7e308 m/s² never left double range in 300 steps");
    // The state held now round-trips through the FMU's own serialization.
    let s = p.get_state();
    let buf = p.serialize(s);
    let (st, s2) = p.deserialize(&buf);
    assert_eq!(st, OK, "{}", p.last_error());
    assert_eq!(p.serialize(s2), buf);
}

/// A serialized state whose time is NaN or ±inf is refused (so fmi2DoStep can
/// never be asked to continue from t = inf); the bytes are otherwise well formed.
#[test]
fn a_state_with_non_finite_time_is_refused() {
    let p = Plant::initialized();
    assert_eq!(p.step(0.0, 1e-3), OK);
    let s = p.get_state();
    let buf = p.serialize(s);
    let bytes: Vec<u8> = buf.iter().map(|&b| b as u8).collect();
    let guid = p.md.guid.clone();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let forged = with_time(&bytes, &guid, bad);
        let forged: Vec<c_char> = forged.iter().map(|&b| b as c_char).collect();
        let q = Plant::initialized();
        let (st, s2) = q.deserialize(&forged);
        if st == OK {
            assert_eq!(unsafe { fmi2SetFMUstate(q.c, s2) }, OK);
            assert_eq!(q.step(bad, 1e-3), ERR, "DoStep(t = {bad}) accepted");
            panic!("a state with time {bad} was accepted");
        }
        assert_eq!(st, ERR);
        assert!(q.last_error().contains("time"), "{}", q.last_error());
    }
}

/// The communication-point check is relative to the time, not to h. At
/// t = 1e9 s a start 0.5 s off is a skipped or repeated half second: refused, whatever
/// h is. A master that computes t_k = t₀ + k·h afresh (fmpy's way) stays within a few
/// ulps of the FMU's accumulated t + h and is accepted.
#[test]
fn the_communication_point_check_is_relative_to_the_time() {
    let p = Plant::initialized();
    assert_eq!(p.step(0.0, 1e9), OK);
    assert_eq!(p.step(1e9 + 0.5, 1e9), ERR);
    assert!(p.last_error().contains("contiguous"), "{}", p.last_error());
    let q = Plant::new();
    let t0 = 0.3;
    unsafe {
        assert_eq!(fmi2SetupExperiment(q.c, 0, 0.0, t0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(q.c), OK);
        assert_eq!(fmi2ExitInitializationMode(q.c), OK);
    }
    let h = 0.1;
    for k in 0..5000 {
        let t = t0 + k as f64 * h;
        assert_eq!(q.step(t, h), OK, "k = {k}: {}", q.last_error());
    }
    let t = t0 + 5000.0 * h;
    assert_eq!(q.step(t * (1.0 + 1e-12), h), ERR, "a 1e-12 relative jump");
}

/// A beam far beyond the size limit is refused at fmi2Instantiate with a
/// message naming `elements`; the host process survives.
#[test]
fn an_oversized_beam_is_refused_at_instantiate() {
    let toml = "elements = 100000\npatches = []\n";
    let e = Plant::try_new(toml)
        .err()
        .expect("instantiated a 100000-element beam");
    assert!(e.contains("elements"), "{e}");
    // The process is alive and a normal instance works.
    let p = Plant::initialized();
    assert_eq!(p.step(0.0, 1e-3), OK);
}

/// After fmi2Error, fmi2SetFMUstate to a state taken before restores a usable
/// instance (FMI 2.0 §2.1.3), and the run continues bit-identically to one that never
/// failed.
#[test]
fn set_fmu_state_restarts_after_an_error() {
    let outs_of = |p: &Plant| p.vrs(Causality::Output);
    let a = Plant::initialized();
    let b = Plant::initialized();
    for p in [&a, &b] {
        assert_eq!(p.set("u[2]", 120.0), OK);
        assert_eq!(p.step(0.0, 1e-3), OK);
    }
    let s = a.get_state();
    assert_eq!(a.step(0.5, 1e-3), ERR, "a non-contiguous step");
    assert_eq!(unsafe { fmi2SetFMUstate(a.c, s) }, OK, "{}", a.last_error());
    for k in 1..20 {
        let t = k as f64 * 1e-3;
        for p in [&a, &b] {
            assert_eq!(p.set("p_wind", 10.0 * k as f64), OK, "{}", p.last_error());
            assert_eq!(p.step(t, 1e-3), OK, "{}", p.last_error());
        }
        assert_eq!(bits(&a.get(&outs_of(&a)).1), bits(&b.get(&outs_of(&b)).1));
    }
}
