//! Cost of one fmi2DoStep of the plant FMU through the C ABI (in-process calls of the
//! exported functions) next to its floor, the bare dense matrix–vector product
//! x⁺ = A_d x + B_d u of the same discretized system, for ne = 4, 20, 100.
//! Target: doStep ≤ 2× the floor. Run: `cargo bench -p fmu-plant --features fmu-export`.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use fmi2::sys;
use fmu_plant::config::BeamConfig;
use fmu_plant::fmu::*;
use nalgebra::DVector;
use std::ffi::CString;

const H: f64 = 1e-3;

fn config(ne: usize) -> BeamConfig {
    BeamConfig {
        elements: ne,
        ..BeamConfig::default()
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_dostep");
    for ne in [4usize, 20, 100] {
        let cfg = config(ne);
        // --- the FMU through its C ABI
        let dir = std::env::temp_dir().join(format!("sb-bench-{}-{ne}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(RESOURCE_FILE), cfg.to_toml_string()).unwrap();
        let model = PlantFmu::from_config(cfg.clone()).unwrap();
        let guid = CString::new(fmi2::Model::guid(&model)).unwrap();
        let uri = CString::new(format!("file://{}/", dir.display())).unwrap();
        let name = CString::new("bench").unwrap();
        let cb = sys::fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let comp = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                &cb,
                0,
                0,
            )
        };
        assert!(!comp.is_null());
        unsafe {
            assert_eq!(fmi2SetupExperiment(comp, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!(fmi2EnterInitializationMode(comp), 0);
            assert_eq!(fmi2ExitInitializationMode(comp), 0);
        }
        let vr_u1 = model.layout().input_vr0();
        unsafe { assert_eq!(fmi2SetReal(comp, &vr_u1, 1, &100.0), 0) };
        let mut t = 0.0;
        unsafe { assert_eq!(fmi2DoStep(comp, t, H, 1), 0) }; // computes and caches the ZOH
        t += H;
        g.bench_with_input(BenchmarkId::new("fmi2DoStep", ne), &ne, |b, _| {
            b.iter(|| {
                let s = unsafe { fmi2DoStep(comp, black_box(t), H, 1) };
                t += H;
                s
            })
        });
        // --- the floor: the same product, no ABI, no bookkeeping
        let beam = fmu_plant::Beam::from_config(&cfg).unwrap();
        let ss = beam.plant_system();
        let z = lti::discretize::zoh(&ss.a, &ss.b, H).unwrap();
        let mut x = DVector::from_element(ss.a.nrows(), 1e-6);
        let mut tmp = DVector::zeros(ss.a.nrows());
        let mut u = DVector::zeros(ss.b.ncols());
        u[0] = 100.0;
        g.bench_with_input(BenchmarkId::new("dense_matvec", ne), &ne, |b, _| {
            b.iter(|| {
                tmp.gemv(1.0, &z.ad, &x, 0.0);
                tmp.gemv(1.0, &z.bd, black_box(&u), 1.0);
                std::mem::swap(&mut x, &mut tmp);
            })
        });
        unsafe { fmi2FreeInstance(comp) };
        let _ = std::fs::remove_dir_all(&dir);
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
