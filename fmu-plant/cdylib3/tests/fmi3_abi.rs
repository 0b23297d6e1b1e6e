//! In-process C-ABI tests of the plant's FMI 3.0 library.
//!
//! Independent truths: the FMI 2.0 layer over the same model (stepping must agree bit
//! for bit on the same inputs), the beam's own matrices (`Beam::plant_system`: the ME
//! derivatives are A x + B u, unit seeds give the columns of [A B; C D], adjoint seeds
//! its rows), and `modeldescription`'s FMI 3.0 validator for the hook's XML.
use fmi3::host::Log;
use fmi3::sys;
use fmu_plant::config::BeamConfig;
use fmu_plant::fmu::*;
use fmu_plant::Beam;
use fmu_plant_cdylib3::*;
use modeldescription::fmi3::{from_fmi2, ModelDescription3};
use nalgebra::DVector;
use std::ffi::{c_char, CString};

const OK: sys::fmi3Status = sys::fmi3Status_fmi3OK;
const ERROR: sys::fmi3Status = sys::fmi3Status_fmi3Error;

struct TempDir(std::path::PathBuf);
impl TempDir {
    fn new() -> Self {
        static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("sb-plant3-{}-{k} x", std::process::id()));
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
}
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn config() -> BeamConfig {
    BeamConfig {
        elements: 4,
        ..BeamConfig::default()
    }
}

fn pattern(n: usize, scale: f64) -> Vec<f64> {
    (0..n)
        .map(|k| scale * ((k as f64 * 0.7 + 0.3).sin() + 0.1 * k as f64))
        .collect()
}

struct Fmu {
    c: sys::fmi3Instance,
    log: Box<Log>,
    md: ModelDescription3,
    layout: PlantLayout,
    _dir: TempDir,
}

impl Fmu {
    fn try_new(cfg: &BeamConfig, me: bool, token: Option<&str>) -> (sys::fmi3Instance, Fmu) {
        let dir = TempDir::new();
        std::fs::write(dir.0.join("beam.toml"), cfg.to_toml_string()).unwrap();
        let model = PlantFmu::from_config(cfg.clone()).unwrap();
        let md = from_fmi2(fmi2::Model::description(&model)).unwrap().md;
        let log = Log::new();
        let name = CString::new("plant3").unwrap();
        let tok = CString::new(token.unwrap_or(&md.instantiation_token)).unwrap();
        let res = CString::new(format!("{}/", dir.0.display())).unwrap();
        let c = unsafe {
            if me {
                fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    tok.as_ptr(),
                    res.as_ptr(),
                    false,
                    false,
                    log.env(),
                    log.callback(),
                )
            } else {
                fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    tok.as_ptr(),
                    res.as_ptr(),
                    false,
                    false,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    log.env(),
                    log.callback(),
                    None,
                )
            }
        };
        let f = Fmu {
            c,
            log,
            md,
            layout: model.layout().clone(),
            _dir: dir,
        };
        (c, f)
    }
    fn new(cfg: &BeamConfig, me: bool) -> Fmu {
        let (c, f) = Self::try_new(cfg, me, None);
        assert!(!c.is_null(), "{:?}", f.log.records());
        f
    }
    fn vr(&self, name: &str) -> u32 {
        self.md.variable(name).unwrap().value_reference
    }
    fn vrs(&self, names: &[&str]) -> Vec<u32> {
        names.iter().map(|n| self.vr(n)).collect()
    }
    fn init(&self) {
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(self.c, false, 0.0, 0.0, false, 0.0),
                OK
            );
            assert_eq!(fmi3ExitInitializationMode(self.c), OK);
        }
    }
    fn err(&self) -> String {
        self.log.last_error().unwrap_or_default()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.c) };
    }
}

const INPUTS: [&str; 4] = ["u", "p_wind", "d", "a_base"];
const OUTPUTS: [&str; 5] = ["w", "psi", "v_sensor", "base_shear", "base_moment"];

/// FMI 3.0 Co-Simulation steps equal FMI 2.0 Co-Simulation steps of the same model,
/// bit for bit, on the same varying inputs.
#[test]
fn co_simulation_equals_fmi2_bit_for_bit() {
    let cfg = config();
    let f3 = Fmu::new(&cfg, false);
    f3.init();
    // The FMI 2.0 reference: the fmi2 layer's own bodies over the same model.
    let dir = TempDir::new();
    std::fs::write(dir.0.join("beam.toml"), cfg.to_toml_string()).unwrap();
    let model = PlantFmu::from_config(cfg.clone()).unwrap();
    let cb = fmi2::host::HostCallbacks::new(fmi2::host::Recorder::new());
    let name = CString::new("plant2").unwrap();
    let guid = CString::new(fmi2::Model::description(&model).guid.clone()).unwrap();
    let uri = CString::new(fmi2::uri::uri_from_dir(&dir.0)).unwrap();
    type P = PlantFmu;
    let c2 = unsafe {
        fmi2::abi::instantiate::<P>(
            name.as_ptr(),
            fmi2::sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            cb.functions(),
            0,
            0,
        )
    };
    assert!(!c2.is_null(), "{:?}", cb.sink().records());
    unsafe {
        assert_eq!(fmi2::abi::setup_experiment::<P>(c2, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2::abi::enter_initialization_mode::<P>(c2), 0);
        assert_eq!(fmi2::abi::exit_initialization_mode::<P>(c2), 0);
    }
    let l = &f3.layout;
    let nu = l.n_inputs();
    let ny = l.n_outputs();
    let uvr2: Vec<u32> = (0..nu as u32).map(|k| l.input_vr0() + k).collect();
    let yvr2: Vec<u32> = (0..ny as u32).map(|k| l.output_vr0() + k).collect();
    let uvr3 = f3.vrs(&INPUTS);
    let yvr3 = f3.vrs(&OUTPUTS);
    let h = 1e-4;
    let (mut t2, mut t3) = (0.0, 0.0);
    for k in 0..200 {
        let u = pattern(nu, (k as f64 * 0.05).cos());
        let (mut y2, mut y3) = (vec![f64::NAN; ny], vec![f64::NAN; ny]);
        let (mut ev, mut term, mut early, mut last) = (true, true, true, f64::NAN);
        unsafe {
            assert_eq!(
                fmi2::abi::set::<P, fmi2::abi::Real>(c2, uvr2.as_ptr(), nu, u.as_ptr()),
                0
            );
            assert_eq!(fmi2::abi::do_step::<P>(c2, t2, h, 1), 0);
            t2 += h;
            assert_eq!(
                fmi2::abi::get::<P, fmi2::abi::Real>(c2, yvr2.as_ptr(), ny, y2.as_mut_ptr()),
                0
            );
            assert_eq!(fmi3SetFloat64(f3.c, uvr3.as_ptr(), 4, u.as_ptr(), nu), OK);
            assert_eq!(
                fmi3DoStep(f3.c, t3, h, true, &mut ev, &mut term, &mut early, &mut last),
                OK,
                "{}",
                f3.err()
            );
            t3 += h;
            assert_eq!(
                fmi3GetFloat64(f3.c, yvr3.as_ptr(), 5, y3.as_mut_ptr(), ny),
                OK
            );
        }
        assert_eq!((ev, term, early), (false, false, false));
        assert_eq!(last.to_bits(), t3.to_bits());
        assert_eq!(bits(&y3), bits(&y2), "step {k}");
    }
    assert!(f3.log.records().iter().all(|r| r.status == OK));
    // `time` reads the FMU's time.
    let mut t = f64::NAN;
    unsafe { assert_eq!(fmi3GetFloat64(f3.c, &f3.vr("time"), 1, &mut t, 1), OK) };
    assert_eq!(t.to_bits(), t3.to_bits());
    unsafe { fmi2::abi::free_instance::<P>(c2) };
}

/// ME derivatives are A x + B u, outputs C x + D u; directional derivatives with unit
/// seeds are the columns of [A B; C D], adjoint ones its rows, bit for bit.
#[test]
fn model_exchange_and_partial_derivatives_are_exact() {
    let cfg = config();
    let f = Fmu::new(&cfg, true);
    f.init();
    let sys = Beam::from_config(&cfg).unwrap().plant_system();
    let (nx, nu, ny) = (sys.a.nrows(), sys.b.ncols(), sys.c.nrows());
    let mut n = 0;
    unsafe {
        assert_eq!(fmi3GetNumberOfContinuousStates(f.c, &mut n), OK);
        assert_eq!(n, nx);
        assert_eq!(fmi3GetNumberOfEventIndicators(f.c, &mut n), OK);
        assert_eq!(n, 0);
    }
    let mut flags = [true; 5];
    let mut next = f64::NAN;
    unsafe {
        let [a, b, c, d, e] = &mut flags;
        assert_eq!(fmi3UpdateDiscreteStates(f.c, a, b, c, d, e, &mut next), OK);
        assert_eq!(fmi3EnterContinuousTimeMode(f.c), OK);
    }
    assert_eq!(flags, [false; 5]);
    let x = pattern(nx, 1e-3);
    let u = pattern(nu, 10.0);
    let uvr = f.vrs(&INPUTS);
    let mut dx = vec![f64::NAN; nx];
    unsafe {
        assert_eq!(fmi3SetTime(f.c, 0.25), OK);
        assert_eq!(fmi3SetFloat64(f.c, uvr.as_ptr(), 4, u.as_ptr(), nu), OK);
        assert_eq!(fmi3SetContinuousStates(f.c, x.as_ptr(), nx), OK);
        assert_eq!(
            fmi3GetContinuousStateDerivatives(f.c, dx.as_mut_ptr(), nx),
            OK
        );
    }
    let (xv, uv) = (DVector::from_vec(x.clone()), DVector::from_vec(u.clone()));
    let mut expect = DVector::zeros(nx);
    expect.gemv(1.0, &sys.a, &xv, 0.0);
    expect.gemv(1.0, &sys.b, &uv, 1.0);
    assert_eq!(bits(&dx), bits(expect.as_slice()));
    let mut y = vec![f64::NAN; ny];
    let yvr = f.vrs(&OUTPUTS);
    unsafe { assert_eq!(fmi3GetFloat64(f.c, yvr.as_ptr(), 5, y.as_mut_ptr(), ny), OK) };
    let mut ye = DVector::zeros(ny);
    ye.gemv(1.0, &sys.c, &xv, 0.0);
    ye.gemv(1.0, &sys.d, &uv, 1.0);
    assert_eq!(bits(&y), bits(ye.as_slice()));
    // J over [der(x); outputs] × [x; inputs].
    let unknowns: Vec<u32> = std::iter::once(f.vr("der(x)")).chain(yvr.clone()).collect();
    let knowns: Vec<u32> = std::iter::once(f.vr("x")).chain(uvr.clone()).collect();
    let (nun, nkn) = (nx + ny, nx + nu);
    let entry = |i: usize, j: usize| match (i < nx, j < nx) {
        (true, true) => sys.a[(i, j)],
        (true, false) => sys.b[(i, j - nx)],
        (false, true) => sys.c[(i - nx, j)],
        (false, false) => sys.d[(i - nx, j - nx)],
    };
    for j in 0..nkn {
        let mut seed = vec![0.0; nkn];
        seed[j] = 1.0;
        let mut col = vec![f64::NAN; nun];
        let st = unsafe {
            fmi3GetDirectionalDerivative(
                f.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                nkn,
                col.as_mut_ptr(),
                nun,
            )
        };
        assert_eq!(st, OK, "{}", f.err());
        let expect: Vec<f64> = (0..nun).map(|i| entry(i, j)).collect();
        assert_eq!(bits(&col), bits(&expect), "column {j}");
    }
    for i in 0..nun {
        let mut seed = vec![0.0; nun];
        seed[i] = 1.0;
        let mut row = vec![f64::NAN; nkn];
        let st = unsafe {
            fmi3GetAdjointDerivative(
                f.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                nun,
                row.as_mut_ptr(),
                nkn,
            )
        };
        assert_eq!(st, OK, "{}", f.err());
        let expect: Vec<f64> = (0..nkn).map(|j| entry(i, j)).collect();
        assert_eq!(bits(&row), bits(&expect), "row {i}");
    }
    // Wrong seed length.
    let mut out = vec![0.0; nun];
    let seed = vec![1.0; nkn];
    let st = unsafe {
        fmi3GetDirectionalDerivative(
            f.c,
            unknowns.as_ptr(),
            unknowns.len(),
            knowns.as_ptr(),
            knowns.len(),
            seed.as_ptr(),
            nkn - 1,
            out.as_mut_ptr(),
            nun,
        )
    };
    assert_eq!(st, ERROR);
    assert!(f.err().contains("nSeed"), "{}", f.err());
    // Dependencies per element: w[k] depends on states only (no feedthrough of inputs).
    let w = f.vr("w");
    let mut nd = 0;
    unsafe { assert_eq!(fmi3GetNumberOfVariableDependencies(f.c, w, &mut nd), OK) };
    assert!(nd > 0);
    let (mut ed, mut ind, mut ei, mut kinds) =
        (vec![0; nd], vec![0u32; nd], vec![0; nd], vec![0; nd]);
    unsafe {
        assert_eq!(
            fmi3GetVariableDependencies(
                f.c,
                w,
                ed.as_mut_ptr(),
                ind.as_mut_ptr(),
                ei.as_mut_ptr(),
                kinds.as_mut_ptr(),
                nd
            ),
            OK
        );
    }
    assert!(ed.iter().all(|&e| (1..=l_n(&f)).contains(&e)));
    assert!(ind.iter().all(|&v| v == f.vr("x")), "{ind:?}");
    assert!(ei.iter().all(|&e| (1..=nx).contains(&e)));
}

fn l_n(f: &Fmu) -> usize {
    f.layout.n
}

/// NULL instance, unknown vr, wrong type, empty call, NaN, wrong state, wrong array
/// length, wrong token, interface-specific refusals: fmi3Error with a message, no panic.
#[test]
fn misuse_is_refused_with_a_message() {
    let cfg = config();
    let f = Fmu::new(&cfg, false);
    let u = f.vr("u");
    let na = f.layout.na;
    let vals = vec![0.5; na];
    unsafe {
        // NULL instance.
        assert_eq!(
            fmi3DoStep(
                std::ptr::null_mut(),
                0.0,
                1e-3,
                true,
                &mut false,
                &mut false,
                &mut false,
                &mut 0.0
            ),
            ERROR
        );
        assert_eq!(
            fmi3SetFloat64(std::ptr::null_mut(), &u, 1, vals.as_ptr(), na),
            ERROR
        );
        // Wrong state: DoStep before initialization.
        let (mut a, mut b, mut c, mut t) = (false, false, false, 0.0);
        assert_eq!(
            fmi3DoStep(f.c, 0.0, 1e-3, true, &mut a, &mut b, &mut c, &mut t),
            ERROR
        );
        assert!(
            f.err()
                .contains("illegal call sequence: fmi3DoStep in state Instantiated"),
            "{}",
            f.err()
        );
        // A Model Exchange function on a Co-Simulation instance.
        assert_eq!(fmi3SetTime(f.c, 0.0), ERROR);
        assert!(
            f.err().contains("not a function of Co-Simulation"),
            "{}",
            f.err()
        );
        assert_eq!(fmi3Reset(f.c), OK);
        f.init();
        // Unknown vr, wrong type, time not settable.
        let bad = 100_000u32;
        assert_eq!(fmi3SetFloat64(f.c, &bad, 1, vals.as_ptr(), 1), ERROR);
        assert!(
            f.err().contains("unknown value reference 100000"),
            "{}",
            f.err()
        );
        let mut i = 0i32;
        assert_eq!(fmi3GetInt32(f.c, &u, 1, &mut i, 1), ERROR);
        assert!(
            f.err().contains("is a Float64 variable, not Int32"),
            "{}",
            f.err()
        );
        f.init_after_error();
        let mut x32 = 0f32;
        assert_eq!(fmi3GetFloat32(f.c, &u, 1, &mut x32, 1), ERROR);
        assert!(f.err().contains("declares no Float32"), "{}", f.err());
        f.init_after_error();
        let time = f.vr("time");
        assert_eq!(fmi3SetFloat64(f.c, &time, 1, vals.as_ptr(), 1), ERROR);
        assert!(f.err().contains("independent variable"), "{}", f.err());
        f.init_after_error();
        // Wrong array length: u has na elements.
        assert_eq!(fmi3SetFloat64(f.c, &u, 1, vals.as_ptr(), na - 1), ERROR);
        assert!(
            f.err().contains(&format!("nValues = {}", na - 1)),
            "{}",
            f.err()
        );
        f.init_after_error();
        // Empty calls are fmi3OK; nvr 0 with values is not.
        assert_eq!(
            fmi3SetFloat64(f.c, std::ptr::null(), 0, std::ptr::null(), 0),
            OK
        );
        assert_eq!(
            fmi3GetFloat64(f.c, std::ptr::null(), 0, std::ptr::null_mut(), 0),
            OK
        );
        assert_eq!(
            fmi3SetFloat64(f.c, std::ptr::null(), 0, vals.as_ptr(), 1),
            ERROR
        );
        f.init_after_error();
        // NaN input refused, the model unchanged.
        let mut nan = vals.clone();
        nan[0] = f64::NAN;
        assert_eq!(fmi3SetFloat64(f.c, &u, 1, nan.as_ptr(), na), ERROR);
        assert!(f.err().contains("not finite"), "{}", f.err());
        f.init_after_error();
        // Not offered.
        assert_eq!(fmi3EnterConfigurationMode(f.c), ERROR);
        f.init_after_error();
        assert_eq!(fmi3GetClock(f.c, &u, 1, &mut false), ERROR);
        f.init_after_error();
        assert_eq!(fmi3ActivateModelPartition(f.c, 0, 0.0), ERROR);
        f.init_after_error();
        assert_eq!(fmi3SetDebugLogging(f.c, true, 0, std::ptr::null()), OK);
    }
    // Wrong token, event mode, Scheduled Execution: NULL with a message.
    let (c, g) = Fmu::try_new(&cfg, false, Some("{wrong}"));
    assert!(c.is_null());
    assert!(
        g.err().contains("instantiationToken mismatch"),
        "{}",
        g.err()
    );
    let log = Log::new();
    let name = CString::new("se").unwrap();
    let c = unsafe {
        fmi3InstantiateScheduledExecution(
            name.as_ptr(),
            name.as_ptr(),
            std::ptr::null(),
            false,
            false,
            log.env(),
            log.callback(),
            None,
            None,
            None,
        )
    };
    assert!(c.is_null());
    assert!(log.last_error().unwrap().contains("Scheduled Execution"));
}

impl Fmu {
    /// After an fmi3Error: reset and initialize again (the state is Error).
    fn init_after_error(&self) {
        unsafe { assert_eq!(fmi3Reset(self.c), OK) };
        self.init();
    }
}

/// Get/Set/Serialize/Deserialize FMU state round trip; corrupted bytes refused.
#[test]
fn fmu_state_round_trip_and_corruption() {
    let cfg = config();
    let f = Fmu::new(&cfg, false);
    f.init();
    let nu = f.layout.n_inputs();
    let ny = f.layout.n_outputs();
    let uvr = f.vrs(&INPUTS);
    let yvr = f.vrs(&OUTPUTS);
    let h = 1e-4;
    let step = |t: f64, k: usize| unsafe {
        let u = pattern(nu, k as f64 * 0.1 + 1.0);
        assert_eq!(fmi3SetFloat64(f.c, uvr.as_ptr(), 4, u.as_ptr(), nu), OK);
        let (mut a, mut b, mut c, mut l) = (false, false, false, 0.0);
        assert_eq!(
            fmi3DoStep(f.c, t, h, false, &mut a, &mut b, &mut c, &mut l),
            OK
        );
        let mut y = vec![0.0; ny];
        assert_eq!(fmi3GetFloat64(f.c, yvr.as_ptr(), 5, y.as_mut_ptr(), ny), OK);
        y
    };
    for k in 0..10 {
        step(k as f64 * h, k);
    }
    let t0 = 10.0 * h;
    let mut s: sys::fmi3FMUState = std::ptr::null_mut();
    let mut size = 0;
    unsafe {
        assert_eq!(fmi3GetFMUState(f.c, &mut s), OK);
        assert_eq!(fmi3SerializedFMUStateSize(f.c, s, &mut size), OK);
    }
    let mut bytes = vec![0u8; size];
    unsafe { assert_eq!(fmi3SerializeFMUState(f.c, s, bytes.as_mut_ptr(), size), OK) };
    let first: Vec<Vec<f64>> = (0..5).map(|k| step(t0 + k as f64 * h, k)).collect();
    // Restore the in-memory snapshot: the same steps again, bit for bit.
    unsafe { assert_eq!(fmi3SetFMUState(f.c, s), OK) };
    let again: Vec<Vec<f64>> = (0..5).map(|k| step(t0 + k as f64 * h, k)).collect();
    assert_eq!(first, again);
    // Deserialize into a new snapshot and restore it.
    let mut s2: sys::fmi3FMUState = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            fmi3DeserializeFMUState(f.c, bytes.as_ptr(), size, &mut s2),
            OK
        );
        assert_eq!(fmi3SetFMUState(f.c, s2), OK);
    }
    let third: Vec<Vec<f64>> = (0..5).map(|k| step(t0 + k as f64 * h, k)).collect();
    assert_eq!(first, third);
    // One flipped byte: refused, no snapshot made.
    let mut bad = bytes.clone();
    bad[size / 2] ^= 0x40;
    let mut s3: sys::fmi3FMUState = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            fmi3DeserializeFMUState(f.c, bad.as_ptr(), size, &mut s3),
            ERROR
        );
    }
    assert!(s3.is_null());
    assert!(f.err().contains("corrupted"), "{}", f.err());
    unsafe {
        assert_eq!(fmi3FreeFMUState(f.c, &mut s), OK);
        assert_eq!(fmi3FreeFMUState(f.c, &mut s2), OK);
    }
    assert!(s.is_null() && s2.is_null());
}

/// The FMI 3.0 hook returns the converted description, which passes the 3.0 rules and
/// declares Model Exchange and Co-Simulation with arrays.
#[test]
fn hook_xml_passes_the_fmi3_rules() {
    let cfg = config();
    let dir = TempDir::new();
    std::fs::write(dir.0.join("beam.toml"), cfg.to_toml_string()).unwrap();
    let res = CString::new(format!("{}/", dir.0.display())).unwrap();
    let mut out: *mut c_char = std::ptr::null_mut();
    let code = unsafe { smartbeam_fmu_model_description_fmi3(res.as_ptr(), &mut out) };
    let xml = unsafe { std::ffi::CStr::from_ptr(out) }
        .to_string_lossy()
        .into_owned();
    unsafe { smartbeam_fmu_free_string(out) };
    assert_eq!(code, 0, "{xml}");
    let md = ModelDescription3::from_xml_str(&xml).unwrap();
    md.validate().unwrap();
    assert_eq!(md.fmi_version, "3.0");
    assert!(md.model_exchange.is_some() && md.co_simulation.is_some());
    for a in ["w", "psi", "v_sensor", "u", "d"] {
        assert!(!md.variable(a).unwrap().dimensions.is_empty(), "{a}");
    }
    let model = PlantFmu::from_config(cfg).unwrap();
    let conv = from_fmi2(fmi2::Model::description(&model)).unwrap();
    assert_eq!(xml, conv.md.to_xml_string());
    // A bad resources directory is an error message, code 1.
    let missing = CString::new("/nonexistent-smartbeam/").unwrap();
    let code = unsafe { smartbeam_fmu_model_description_fmi3(missing.as_ptr(), &mut out) };
    assert_eq!(code, 1);
    unsafe { smartbeam_fmu_free_string(out) };
}
