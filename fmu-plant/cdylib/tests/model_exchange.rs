//! In-process C-ABI tests of the plant's FMI 2.0 Model Exchange interface and of its
//! directional derivatives (both interface types), through the symbols of its cdylib.
//!
//! Independent truths: the FFI-free beam model's own matrices (`Beam::plant_system`,
//! `Beam::state_space`), built here from the same configuration: the derivatives must
//! be A x + B u and the directional derivatives with unit seeds the columns of A, B, C,
//! D, bit for bit.
use fmi2::host::{HostCallbacks, Recorder};
use fmi2::sys;
use fmu_plant::config::BeamConfig;
use fmu_plant::fmu::*;
use fmu_plant::Beam;
use fmu_plant_cdylib::*;
use nalgebra::{DMatrix, DVector};
use std::ffi::CString;

use crate::support::{bits, TempDir};

const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;

struct Fmu {
    c: sys::fmi2Component,
    cb: HostCallbacks<Recorder>,
    _dir: TempDir,
    layout: PlantLayout,
}

impl Fmu {
    fn new(cfg: &BeamConfig, ty: sys::fmi2Type) -> Fmu {
        let dir = TempDir::new("sb-plant-me");
        std::fs::write(dir.0.join("beam.toml"), cfg.to_toml_string()).unwrap();
        let model = PlantFmu::from_config(cfg.clone()).unwrap();
        let cb = HostCallbacks::new(Recorder::new());
        let name = CString::new("plant").unwrap();
        let guid = CString::new(fmi2::Model::description(&model).guid.clone()).unwrap();
        let uri = CString::new(format!("file://{}/", dir.0.display()).replace(' ', "%20")).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                ty,
                guid.as_ptr(),
                uri.as_ptr(),
                cb.functions(),
                0,
                0,
            )
        };
        assert!(!c.is_null(), "{:?}", cb.sink().records());
        Fmu {
            c,
            cb,
            _dir: dir,
            layout: model.layout().clone(),
        }
    }
    fn me(cfg: &BeamConfig) -> Fmu {
        Self::new(cfg, sys::fmi2Type_fmi2ModelExchange)
    }
    fn vr(&self, name: &str) -> u32 {
        self.layout
            .names()
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("{name}")) as u32
    }
    fn last_log(&self) -> String {
        self.cb
            .sink()
            .last_error()
            .map(|r| r.message)
            .unwrap_or_default()
    }
    /// Instantiated → EventMode → ContinuousTimeMode, as an ME importer does.
    fn to_continuous_time(&self) {
        let mut info = sys::fmi2EventInfo {
            newDiscreteStatesNeeded: 1,
            ..Default::default()
        };
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(self.c), OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), OK);
            assert_eq!(fmi2NewDiscreteStates(self.c, &mut info), OK);
            assert_eq!(info.newDiscreteStatesNeeded, 0);
            assert_eq!(info.terminateSimulation, 0);
            assert_eq!(info.nextEventTimeDefined, 0);
            assert_eq!(fmi2EnterContinuousTimeMode(self.c), OK);
        }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// A small beam with two patches (so B, C, D all have actuator/sensor parts).
fn config() -> BeamConfig {
    BeamConfig {
        elements: 4,
        ..BeamConfig::default()
    }
}

/// A deterministic, non-trivial vector.
fn pattern(n: usize, scale: f64) -> Vec<f64> {
    (0..n)
        .map(|k| scale * ((k as f64 * 0.7 + 0.3).sin() + 0.1 * k as f64))
        .collect()
}

#[test]
fn derivatives_are_a_x_plus_b_u_exactly() {
    let cfg = config();
    let f = Fmu::me(&cfg);
    f.to_continuous_time();
    let sys = Beam::from_config(&cfg).unwrap().plant_system();
    let nx = sys.a.nrows();
    let nu = sys.b.ncols();
    assert_eq!(nx, f.layout.n_states());
    let x = pattern(nx, 1e-3);
    let u = pattern(nu, 10.0);
    let uvr: Vec<u32> = (0..nu as u32).map(|k| f.layout.input_vr0() + k).collect();
    let mut dx = vec![f64::NAN; nx];
    unsafe {
        assert_eq!(fmi2SetTime(f.c, 0.25), OK);
        assert_eq!(fmi2SetReal(f.c, uvr.as_ptr(), nu, u.as_ptr()), OK);
        assert_eq!(fmi2SetContinuousStates(f.c, x.as_ptr(), nx), OK);
        assert_eq!(fmi2GetDerivatives(f.c, dx.as_mut_ptr(), nx), OK);
    }
    // The same operations on the independently built matrices.
    let (xv, uv) = (DVector::from_vec(x.clone()), DVector::from_vec(u.clone()));
    let mut expect = DVector::zeros(nx);
    expect.gemv(1.0, &sys.a, &xv, 0.0);
    expect.gemv(1.0, &sys.b, &uv, 1.0);
    assert_eq!(bits(&dx), bits(expect.as_slice()));
    let r = &sys.a * &xv + &sys.b * &uv;
    for (a, b) in dx.iter().zip(r.iter()) {
        assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} vs {b}");
    }
    // The derivative variables read the same values; the states read back.
    let dvr: Vec<u32> = (0..nx as u32)
        .map(|k| f.layout.derivative_vr0() + k)
        .collect();
    let mut dx2 = vec![f64::NAN; nx];
    let mut x2 = vec![f64::NAN; nx];
    unsafe {
        assert_eq!(fmi2GetReal(f.c, dvr.as_ptr(), nx, dx2.as_mut_ptr()), OK);
        assert_eq!(fmi2GetContinuousStates(f.c, x2.as_mut_ptr(), nx), OK);
    }
    assert_eq!(bits(&dx2), bits(&dx));
    assert_eq!(bits(&x2), bits(&x));
    // Outputs y = C x + D u in continuous-time mode.
    let y0 = f.layout.output_vr0();
    let ny = f.layout.n_outputs();
    let yvr: Vec<u32> = (0..ny as u32).map(|k| y0 + k).collect();
    let mut y = vec![f64::NAN; ny];
    unsafe { assert_eq!(fmi2GetReal(f.c, yvr.as_ptr(), ny, y.as_mut_ptr()), OK) };
    let mut ye = DVector::zeros(ny);
    ye.gemv(1.0, &sys.c, &xv, 0.0);
    ye.gemv(1.0, &sys.d, &uv, 1.0);
    assert_eq!(bits(&y), bits(ye.as_slice()));
    // No event indicators, nothing to do after an integrator step.
    let (mut enter, mut term) = (1, 1);
    let mut nominal = vec![0.0; nx];
    unsafe {
        assert_eq!(fmi2GetEventIndicators(f.c, std::ptr::null_mut(), 0), OK);
        assert_eq!(
            fmi2CompletedIntegratorStep(f.c, 1, &mut enter, &mut term),
            OK
        );
        assert_eq!((enter, term), (0, 0));
        assert_eq!(
            fmi2GetNominalsOfContinuousStates(f.c, nominal.as_mut_ptr(), nx),
            OK
        );
        assert_eq!(fmi2EnterEventMode(f.c), OK);
        assert_eq!(fmi2Terminate(f.c), OK);
    }
    assert!(nominal.iter().all(|&v| v == 1.0));
}

/// Unit seeds give the columns of [A B; C D] bit for bit, in both interface types; a
/// general seed gives J·v.
#[test]
fn directional_derivatives_are_the_columns_of_a_b_c_d() {
    let cfg = config();
    let beam = Beam::from_config(&cfg).unwrap();
    let sys = beam.plant_system();
    let paper = beam.state_space();
    // The plant's A and its actuator columns of B are the paper's A and B.
    assert_eq!(bits(sys.a.as_slice()), bits(paper.a.as_slice()));
    let na = paper.b.ncols();
    assert_eq!(
        bits(sys.b.columns(0, na).clone_owned().as_slice()),
        bits(paper.b.as_slice())
    );
    for ty in [
        sys::fmi2Type_fmi2ModelExchange,
        sys::fmi2Type_fmi2CoSimulation,
    ] {
        let f = Fmu::new(&cfg, ty);
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(f.c), OK);
            assert_eq!(fmi2ExitInitializationMode(f.c), OK);
        }
        let (nx, nu, ny) = (sys.a.nrows(), sys.b.ncols(), sys.c.nrows());
        let unknowns: Vec<u32> = (0..nx as u32)
            .map(|k| f.layout.derivative_vr0() + k)
            .chain((0..ny as u32).map(|k| f.layout.output_vr0() + k))
            .collect();
        let knowns: Vec<u32> = (0..nx as u32)
            .map(|k| f.layout.state_vr0() + k)
            .chain((0..nu as u32).map(|k| f.layout.input_vr0() + k))
            .collect();
        let full = DMatrix::from_fn(nx + ny, nx + nu, |i, j| match (i < nx, j < nx) {
            (true, true) => sys.a[(i, j)],
            (true, false) => sys.b[(i, j - nx)],
            (false, true) => sys.c[(i - nx, j)],
            (false, false) => sys.d[(i - nx, j - nx)],
        });
        for (j, known) in knowns.iter().enumerate() {
            let mut out = vec![f64::NAN; unknowns.len()];
            let s = unsafe {
                fmi2GetDirectionalDerivative(
                    f.c,
                    unknowns.as_ptr(),
                    unknowns.len(),
                    known,
                    1,
                    &1.0,
                    out.as_mut_ptr(),
                )
            };
            assert_eq!(s, OK, "{}", f.last_log());
            let col: Vec<f64> = full.column(j).iter().copied().collect();
            assert_eq!(bits(&out), bits(&col), "column {j}");
        }
        let v = pattern(knowns.len(), 1.0);
        let mut out = vec![f64::NAN; unknowns.len()];
        let s = unsafe {
            fmi2GetDirectionalDerivative(
                f.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                v.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        assert_eq!(s, OK);
        let jv = &full * DVector::from_vec(v);
        for (a, b) in out.iter().zip(jv.iter()) {
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} vs {b}");
        }
        // A parameter is not a known of the linear model; a NaN seed is refused.
        let e = f.vr("E");
        let s = unsafe {
            fmi2GetDirectionalDerivative(f.c, unknowns.as_ptr(), 1, &e, 1, &1.0, out.as_mut_ptr())
        };
        assert_eq!(s, ERROR);
        assert!(f.last_log().contains("is not offered"), "{}", f.last_log());
    }
}

#[test]
fn model_exchange_misuse_is_refused_with_a_message() {
    let cfg = config();
    let nx = 4 * cfg.elements;
    let x = vec![0.0; nx];
    let mut buf = vec![0.0; nx];
    // NULL instance.
    unsafe {
        assert_eq!(fmi2SetTime(std::ptr::null_mut(), 0.0), ERROR);
        assert_eq!(
            fmi2GetDerivatives(std::ptr::null_mut(), buf.as_mut_ptr(), nx),
            ERROR
        );
    }
    // A Co-Simulation instance has no ME functions; an ME instance no fmi2DoStep.
    let cs = Fmu::new(&cfg, sys::fmi2Type_fmi2CoSimulation);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(cs.c), OK);
        assert_eq!(fmi2ExitInitializationMode(cs.c), OK);
        assert_eq!(fmi2GetDerivatives(cs.c, buf.as_mut_ptr(), nx), ERROR);
    }
    assert!(
        cs.last_log().contains("not a function of Co-Simulation"),
        "{}",
        cs.last_log()
    );
    let me = Fmu::me(&cfg);
    unsafe {
        // Before initialization: continuous-time functions are illegal.
        assert_eq!(fmi2SetContinuousStates(me.c, x.as_ptr(), nx), ERROR);
        assert!(me.last_log().contains("illegal call sequence"));
    }
    let me = Fmu::me(&cfg);
    me.to_continuous_time();
    unsafe {
        assert_eq!(fmi2DoStep(me.c, 0.0, 1e-3, 1), ERROR);
        assert!(me.last_log().contains("not a function of Model Exchange"));
    }
    let me = Fmu::me(&cfg);
    me.to_continuous_time();
    let mut bad = x.clone();
    bad[3] = f64::NAN;
    unsafe {
        assert_eq!(fmi2SetContinuousStates(me.c, bad.as_ptr(), nx), ERROR);
        assert!(me.last_log().contains("x[3] = NaN"), "{}", me.last_log());
    }
    for check in 0..4 {
        let me = Fmu::me(&cfg);
        me.to_continuous_time();
        let s = unsafe {
            match check {
                0 => fmi2GetDerivatives(me.c, buf.as_mut_ptr(), nx - 1),
                1 => fmi2SetContinuousStates(me.c, std::ptr::null(), nx),
                2 => fmi2GetEventIndicators(me.c, buf.as_mut_ptr(), 1),
                _ => fmi2SetTime(me.c, f64::INFINITY),
            }
        };
        assert_eq!(s, ERROR, "check {check}");
        assert!(!me.last_log().is_empty());
    }
}

/// An FMU state taken in continuous-time mode restores states, time and mode; a
/// Co-Simulation state is refused by a Model Exchange instance.
#[test]
fn model_exchange_fmu_state_round_trip() {
    let cfg = config();
    let me = Fmu::me(&cfg);
    me.to_continuous_time();
    let nx = me.layout.n_states();
    let x = pattern(nx, 1e-3);
    let mut dx0 = vec![0.0; nx];
    let mut bytes = vec![];
    unsafe {
        assert_eq!(fmi2SetTime(me.c, 0.5), OK);
        assert_eq!(fmi2SetContinuousStates(me.c, x.as_ptr(), nx), OK);
        assert_eq!(fmi2GetDerivatives(me.c, dx0.as_mut_ptr(), nx), OK);
        let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(me.c, &mut s), OK);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(me.c, s, &mut size), OK);
        bytes.resize(size, 0);
        assert_eq!(
            fmi2SerializeFMUstate(me.c, s, bytes.as_mut_ptr() as *mut _, size),
            OK
        );
        assert_eq!(fmi2FreeFMUstate(me.c, &mut s), OK);
        // Change everything, then restore from the bytes.
        let zero = vec![0.0; nx];
        assert_eq!(fmi2SetContinuousStates(me.c, zero.as_ptr(), nx), OK);
        assert_eq!(fmi2EnterEventMode(me.c), OK);
        let mut r: sys::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(me.c, bytes.as_ptr() as *const _, size, &mut r),
            OK
        );
        assert_eq!(fmi2SetFMUstate(me.c, r), OK);
        // Back in continuous-time mode: this call is legal again.
        let mut dx = vec![0.0; nx];
        assert_eq!(fmi2SetContinuousStates(me.c, x.as_ptr(), nx), OK);
        assert_eq!(fmi2GetDerivatives(me.c, dx.as_mut_ptr(), nx), OK);
        assert_eq!(bits(&dx), bits(&dx0));
        assert_eq!(fmi2FreeFMUstate(me.c, &mut r), OK);
    }
    // A Co-Simulation snapshot (state StepComplete) does not fit an ME instance.
    let cs = Fmu::new(&cfg, sys::fmi2Type_fmi2CoSimulation);
    let mut cs_bytes = vec![];
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(cs.c), OK);
        assert_eq!(fmi2ExitInitializationMode(cs.c), OK);
        let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(cs.c, &mut s), OK);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(cs.c, s, &mut size), OK);
        cs_bytes.resize(size, 0);
        assert_eq!(
            fmi2SerializeFMUstate(cs.c, s, cs_bytes.as_mut_ptr() as *mut _, size),
            OK
        );
        let mut r: sys::fmi2FMUstate = std::ptr::null_mut();
        let st =
            fmi2DeSerializeFMUstate(me.c, cs_bytes.as_ptr() as *const _, cs_bytes.len(), &mut r);
        assert_eq!(st, ERROR);
        assert!(me
            .last_log()
            .contains("Model Exchange instance cannot be in"));
    }
}

/// The description declares Model Exchange beside Co-Simulation, exact directional
/// derivatives in both, no event indicators, states with derivatives, and the
/// dependencies of the matrices' nonzero patterns; fmpy's schema and semantic checks
/// accept it.
#[test]
fn description_declares_model_exchange_and_passes_fmpy() {
    let m = PlantFmu::from_config(config()).unwrap();
    let md = fmi2::Model::description(&m);
    let me = md.model_exchange.as_ref().expect("ModelExchange element");
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(me.model_identifier, "SmartBeamPlant");
    assert_eq!(me.capabilities.provides_directional_derivative, Some(true));
    assert_eq!(cs.capabilities.provides_directional_derivative, Some(true));
    assert_eq!(md.number_of_event_indicators, Some(0));
    let l = m.layout();
    assert_eq!(md.model_structure.derivatives.len(), l.n_states());
    let xml = md.to_xml_string();
    assert!(xml.contains("name=\"der(x[1])\""));
    // w[1] = x[1]: its only dependency is the state x[1] (no feedthrough).
    let w1 = md.variable_index("w[1]").unwrap();
    let x1 = md.variable_index("x[1]").unwrap();
    let dep = md
        .model_structure
        .outputs
        .iter()
        .find(|u| u.index == w1)
        .unwrap();
    assert_eq!(dep.dependencies, Some(vec![x1]));
    fmpy_accepts(&xml);
}

/// Writes `xml` to a scratch file and has fmpy (the project venv's) read it with
/// validation: the FMI 2.0 XSD and fmpy's semantic checks.
fn fmpy_accepts(xml: &str) {
    let python = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python");
    assert!(
        python.exists(),
        "{} missing: source scripts/env.sh",
        python.display()
    );
    let dir = TempDir::new("sb-plant-md");
    let path = dir.0.join("modelDescription.xml");
    std::fs::write(&path, xml).unwrap();
    let out = std::process::Command::new(python)
        .arg("-c")
        .arg(
            "import sys\nfrom fmpy.model_description import read_model_description\n\
             read_model_description(sys.argv[1], validate=True)\nprint('ok')",
        )
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "fmpy refused the description:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
