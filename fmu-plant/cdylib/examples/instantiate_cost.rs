//! Wall time and peak memory of a plant FMU's start: fmi2Instantiate,
//! fmi2SetupExperiment, fmi2Enter/ExitInitializationMode and the first fmi2DoStep
//! (h = 1 ms, u[1] = 100 V), through the C ABI, for a mesh of `elements` (default 200;
//! patches on the quarter boundaries as in the default configuration).
//!
//! Run: `cargo run --release -p fmu-plant-cdylib --example instantiate_cost [elements]`.
//! The GUID comes from a first process; a second one, started fresh, does only the
//! calls above and prints their time and its peak resident memory (VmHWM) above what
//! it had before the first call (VmRSS).

use fmi2::sys;
use fmu_plant::config::BeamConfig;
use fmu_plant::fmu::{PlantFmu, RESOURCE_FILE};
use fmu_plant_cdylib::*;
use std::ffi::CString;
use std::time::Instant;

/// A line of /proc/self/status in kB.
fn status_kb(key: &str) -> u64 {
    let text = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    text.lines()
        .find(|l| l.starts_with(key))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

fn config(elements: usize) -> BeamConfig {
    BeamConfig {
        elements,
        ..BeamConfig::default()
    }
}

fn measure(elements: usize, guid: &str, dir: &std::path::Path) {
    let guid = CString::new(guid).unwrap();
    let uri = CString::new(format!("file://{}/", dir.display())).unwrap();
    let name = CString::new("cost").unwrap();
    let cb = sys::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let vr_u1 = fmu_plant::fmu::PlantLayout::of(&config(elements)).input_vr0();
    let rss0 = status_kb("VmRSS:");
    let t0 = Instant::now();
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
    assert!(!comp.is_null(), "fmi2Instantiate failed");
    let t_inst = t0.elapsed();
    unsafe {
        assert_eq!(fmi2SetupExperiment(comp, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(comp), 0);
        assert_eq!(fmi2ExitInitializationMode(comp), 0);
        assert_eq!(fmi2SetReal(comp, &vr_u1, 1, &100.0), 0);
        assert_eq!(fmi2DoStep(comp, 0.0, 1e-3, 1), 0);
    }
    let total = t0.elapsed();
    let peak = status_kb("VmHWM:");
    unsafe { fmi2FreeInstance(comp) };
    println!(
        "elements = {elements}: fmi2Instantiate {:.3} s, through the first fmi2DoStep {:.3} s; \
         peak RSS {:.1} MB above the {:.1} MB before (target: <= 1 s, <= 50 MB)",
        t_inst.as_secs_f64(),
        total.as_secs_f64(),
        (peak.saturating_sub(rss0)) as f64 / 1024.0,
        rss0 as f64 / 1024.0
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let elements: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(200);
    let dir = std::env::temp_dir().join(format!("sb-instantiate-cost-{elements}"));
    if let (Some("measure"), Some(guid)) = (args.get(2).map(String::as_str), args.get(3)) {
        measure(elements, guid, &dir);
        return;
    }
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = config(elements);
    std::fs::write(dir.join(RESOURCE_FILE), cfg.to_toml_string()).unwrap();
    let guid = fmi2::Model::description(&PlantFmu::from_config(cfg).unwrap())
        .guid
        .clone();
    let status = std::process::Command::new(std::env::current_exe().unwrap())
        .args([elements.to_string(), "measure".into(), guid])
        .status()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(status.success());
}
