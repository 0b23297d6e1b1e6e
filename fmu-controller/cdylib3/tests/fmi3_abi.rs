//! In-process C-ABI tests of the controller's FMI 3.0 library: Co-Simulation steps equal
//! the FMI 2.0 layer's over the same model bit for bit, Model Exchange is refused, the
//! 3.0 XML from the hook passes the 3.0 rules with `u` and `y` as arrays, and misuse is
//! refused with a message.
use fmi3::host::Log;
use fmi3::sys;
use fmu_controller::fmu::ControllerModel;
use fmu_controller_cdylib3::*;
use modeldescription::fmi3::{from_fmi2, ModelDescription3};
use std::ffi::{c_char, CString};

const OK: sys::fmi3Status = sys::fmi3Status_fmi3OK;
const ERROR: sys::fmi3Status = sys::fmi3Status_fmi3Error;

struct TempDir(std::path::PathBuf);
impl TempDir {
    fn new() -> Self {
        static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("sb-ctl3-{}-{k} x", std::process::id()));
        std::fs::create_dir_all(&p).unwrap();
        let json = include_str!("../../../fmi2/fuzz/controller.json");
        std::fs::write(p.join(fmu_controller::fmu::IDENTITY.resource_file), json).unwrap();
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

fn instantiate(dir: &TempDir, me: bool, log: &Log) -> (sys::fmi3Instance, ModelDescription3) {
    let model = <ControllerModel as fmi2::Model>::instantiate(Some(&dir.0)).unwrap();
    let md = from_fmi2(fmi2::Model::description(&model)).unwrap().md;
    let name = CString::new("ctl3").unwrap();
    let tok = CString::new(md.instantiation_token.clone()).unwrap();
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
    (c, md)
}

/// Co-Simulation equals FMI 2.0 Co-Simulation bit for bit; `y` in, `u` out as arrays.
#[test]
fn co_simulation_equals_fmi2_bit_for_bit() {
    type C = ControllerModel;
    let dir = TempDir::new();
    let log = Log::new();
    let (c3, md) = instantiate(&dir, false, &log);
    assert!(!c3.is_null(), "{:?}", log.records());
    let cb = fmi2::host::HostCallbacks::new(fmi2::host::Recorder::new());
    let model = <C as fmi2::Model>::instantiate(Some(&dir.0)).unwrap();
    let md2 = fmi2::Model::description(&model).clone();
    let name = CString::new("ctl2").unwrap();
    let guid = CString::new(md2.guid.clone()).unwrap();
    let uri = CString::new(fmi2::uri::uri_from_dir(&dir.0)).unwrap();
    let c2 = unsafe {
        fmi2::abi::instantiate::<C>(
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
    let scalars = |prefix: &str| -> Vec<u32> {
        md2.model_variables
            .iter()
            .filter(|v| v.name.starts_with(&format!("{prefix}[")))
            .map(|v| v.value_reference)
            .collect()
    };
    let (yvr2, uvr2) = (scalars("y"), scalars("u"));
    let (ny, nu) = (yvr2.len(), uvr2.len());
    assert!(ny > 0 && nu > 0);
    let y3 = md.variable("y").unwrap().value_reference;
    let u3 = md.variable("u").unwrap().value_reference;
    assert!(!md.variable("y").unwrap().dimensions.is_empty());
    unsafe {
        assert_eq!(fmi2::abi::setup_experiment::<C>(c2, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2::abi::enter_initialization_mode::<C>(c2), 0);
        assert_eq!(fmi2::abi::exit_initialization_mode::<C>(c2), 0);
        assert_eq!(
            fmi3EnterInitializationMode(c3, false, 0.0, 0.0, false, 0.0),
            OK
        );
        assert_eq!(fmi3ExitInitializationMode(c3), OK);
    }
    let h = md2
        .default_experiment
        .as_ref()
        .and_then(|d| d.step_size)
        .unwrap_or(1e-3);
    let (mut t2, mut t3) = (0.0, 0.0);
    for k in 0..100 {
        let y: Vec<f64> = (0..ny)
            .map(|j| 1e-3 * ((k * 7 + j) as f64 * 0.37).sin())
            .collect();
        let (mut a, mut b) = (vec![f64::NAN; nu], vec![f64::NAN; nu]);
        let (mut e, mut t, mut r, mut l) = (true, true, true, 0.0);
        unsafe {
            assert_eq!(
                fmi2::abi::set::<C, fmi2::abi::Real>(c2, yvr2.as_ptr(), ny, y.as_ptr()),
                0
            );
            assert_eq!(fmi2::abi::do_step::<C>(c2, t2, h, 1), 0);
            t2 += h;
            assert_eq!(
                fmi2::abi::get::<C, fmi2::abi::Real>(c2, uvr2.as_ptr(), nu, a.as_mut_ptr()),
                0
            );
            assert_eq!(fmi3SetFloat64(c3, &y3, 1, y.as_ptr(), ny), OK);
            assert_eq!(
                fmi3DoStep(c3, t3, h, true, &mut e, &mut t, &mut r, &mut l),
                OK,
                "{:?}",
                log.last_error()
            );
            t3 += h;
            assert_eq!(fmi3GetFloat64(c3, &u3, 1, b.as_mut_ptr(), nu), OK);
        }
        assert_eq!(bits(&a), bits(&b), "step {k}");
    }
    // The controller offers no directional derivatives.
    let mut out = vec![0.0; nu];
    let seed = vec![1.0; ny];
    let st = unsafe {
        fmi3GetDirectionalDerivative(c3, &u3, 1, &y3, 1, seed.as_ptr(), ny, out.as_mut_ptr(), nu)
    };
    assert_eq!(st, ERROR);
    unsafe {
        fmi3FreeInstance(c3);
        fmi2::abi::free_instance::<C>(c2);
    }
}

/// Model Exchange is refused at instantiation; a NULL instance and ME functions are
/// refused without a crash.
#[test]
fn model_exchange_is_refused() {
    let dir = TempDir::new();
    let log = Log::new();
    let (c, _) = instantiate(&dir, true, &log);
    assert!(c.is_null());
    assert!(log
        .last_error()
        .unwrap()
        .contains("does not offer Model Exchange"));
    let (c, _) = instantiate(&dir, false, &log);
    assert!(!c.is_null());
    let mut n = 0;
    unsafe {
        assert_eq!(fmi3GetNumberOfContinuousStates(c, &mut n), ERROR);
        assert_eq!(
            fmi3GetNumberOfContinuousStates(std::ptr::null_mut(), &mut n),
            ERROR
        );
        fmi3FreeInstance(c);
        fmi3FreeInstance(std::ptr::null_mut());
    }
}

/// The hook's 3.0 XML passes the 3.0 rules: Co-Simulation only, `u` and `y` arrays.
#[test]
fn hook_xml_passes_the_fmi3_rules() {
    let dir = TempDir::new();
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
    assert!(md.model_exchange.is_none() && md.co_simulation.is_some());
    for a in ["u", "y"] {
        assert!(!md.variable(a).unwrap().dimensions.is_empty(), "{a}");
    }
}
