//! Cost of one fmi2DoStep of the plant FMU through the C ABI (in-process calls of the
//! exported functions) next to its floor, the bare dense matrix–vector product
//! x⁺ = A_d x + B_d u of the same discretized system (the dense stepper's cost; the
//! modal stepper the FMU runs does three smaller products), for ne = 4, 20, 100, 200.
//! Target: doStep ≤ 2× the floor; after each ne the bench prints both per-step times
//! (median over criterion's samples), their ratio, and how long the dense A_d, B_d of
//! the floor took to compute (what the first step of a dense-stepping plant costs).
//! Run: `cargo bench -p fmu-plant-cdylib --features bench --bench dostep`.

use criterion::{black_box, criterion_main, Bencher, BenchmarkId, Criterion};
use fmi2::sys;
use fmu_plant::config::BeamConfig;
use fmu_plant::fmu::*;
use fmu_plant_cdylib::*;
use nalgebra::DVector;
use std::ffi::CString;
use std::time::{Duration, Instant};

const H: f64 = 1e-3;
/// The target on fmi2DoStep / floor.
const TARGET_RATIO: f64 = 2.0;

fn config(ne: usize) -> BeamConfig {
    BeamConfig {
        elements: ne,
        ..BeamConfig::default()
    }
}

/// Times `step` as criterion asks and also records each sample's time per iteration
/// [ns] in `per_iter`, so the ratio can be printed from the very samples criterion
/// analyses.
fn timed(b: &mut Bencher<'_>, per_iter: &mut Vec<f64>, mut step: impl FnMut()) {
    b.iter_custom(|iters| {
        let t0 = Instant::now();
        for _ in 0..iters {
            step();
        }
        let dt = t0.elapsed();
        per_iter.push(dt.as_secs_f64() * 1e9 / iters as f64);
        dt
    })
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// An instance of the plant FMU for `cfg`, initialized, with u[1] = 100 V and the ZOH
/// for `H` already cached by one step; returns it and its time.
fn plant_instance(cfg: &BeamConfig, dir: &std::path::Path) -> (sys::fmi2Component, f64) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join(RESOURCE_FILE), cfg.to_toml_string()).unwrap();
    let model = PlantFmu::from_config(cfg.clone()).unwrap();
    let guid = CString::new(fmi2::Model::description(&model).guid.clone()).unwrap();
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
    let vr_u1 = model.layout().input_vr0();
    unsafe {
        assert_eq!(fmi2SetupExperiment(comp, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(comp), 0);
        assert_eq!(fmi2ExitInitializationMode(comp), 0);
        assert_eq!(fmi2SetReal(comp, &vr_u1, 1, &100.0), 0);
        assert_eq!(fmi2DoStep(comp, 0.0, H, 1), 0); // computes and caches the ZOH
    }
    (comp, H)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_dostep");
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(50);
    let mut summary = Vec::new();
    for ne in [4usize, 20, 100, 200] {
        let cfg = config(ne);
        // --- the FMU through its C ABI
        let dir = std::env::temp_dir().join(format!("sb-bench-{}-{ne}", std::process::id()));
        let (comp, mut t) = plant_instance(&cfg, &dir);
        let mut fmu_ns = Vec::new();
        g.bench_with_input(BenchmarkId::new("fmi2DoStep", ne), &ne, |b, _| {
            timed(b, &mut fmu_ns, || {
                let s = unsafe { fmi2DoStep(comp, black_box(t), H, 1) };
                assert_eq!(s, sys::fmi2Status_fmi2OK);
                t += H;
            })
        });
        unsafe { fmi2FreeInstance(comp) };
        let _ = std::fs::remove_dir_all(&dir);
        // --- the floor: the same product, no ABI, no bookkeeping
        let beam = fmu_plant::Beam::from_config(&cfg).unwrap();
        let ss = beam.plant_system();
        let t0 = Instant::now();
        let z = lti::discretize::zoh(&ss.a, &ss.b, H).unwrap();
        let dense_zoh_s = t0.elapsed().as_secs_f64();
        let mut x = DVector::from_element(ss.a.nrows(), 1e-6);
        let mut tmp = DVector::zeros(ss.a.nrows());
        let mut u = DVector::zeros(ss.b.ncols());
        u[0] = 100.0;
        let mut floor_ns = Vec::new();
        g.bench_with_input(BenchmarkId::new("dense_matvec", ne), &ne, |b, _| {
            timed(b, &mut floor_ns, || {
                tmp.gemv(1.0, &z.ad, &x, 0.0);
                tmp.gemv(1.0, &z.bd, black_box(&u), 1.0);
                std::mem::swap(&mut x, &mut tmp);
            })
        });
        black_box(&x);
        let (f, m) = (median(&mut fmu_ns), median(&mut floor_ns));
        summary.push((ne, ss.a.nrows(), ss.b.ncols(), f, m, dense_zoh_s));
    }
    g.finish();
    println!("\nfmi2DoStep vs dense matvec floor (median of criterion's samples, h = {H} s):");
    for (ne, nx, nu, f, m, dz) in summary {
        let r = f / m;
        let verdict = if r <= TARGET_RATIO {
            "ok"
        } else {
            "ABOVE TARGET"
        };
        println!(
            "  ne = {ne:3} (nx = {nx:3}, nu = {nu:3}): fmi2DoStep {f:10.1} ns, floor {m:10.1} ns, \
             ratio {r:.2} (target <= {TARGET_RATIO}: {verdict}); dense A_d, B_d took {dz:.2} s"
        );
    }
}

// In a private module: `criterion_group!` defines an undocumented `pub fn`, which
// missing_docs (denied workspace-wide) would flag at the crate root.
mod group {
    criterion::criterion_group!(benches, super::bench);
}
criterion_main!(group::benches);
