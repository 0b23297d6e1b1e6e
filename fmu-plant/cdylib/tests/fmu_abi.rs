//! In-process C-ABI tests of the plant FMU: the symbols of its cdylib crate.
//!
//! Independent truths: a bare cantilever under a static tip force P has the exact tip
//! deflection P L³/(3EI) (Hermite elements are nodally exact for nodal loads) and
//! transmits shear P and moment P·L into its support; an exact ZOH satisfies the
//! semigroup property Φ(h)Φ(h) = Φ(2h) under a held input.
use fmi2::host::{HostCallbacks, Recorder};
use fmi2::sys;
use fmu_plant::config::BeamConfig;
use fmu_plant::fmu::*;
use fmu_plant_cdylib::*;
use std::ffi::CString;

/// A unique scratch directory, removed on drop.
struct TempDir(std::path::PathBuf);

impl TempDir {
    fn new() -> Self {
        static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("sb-plant-test-{}-{k} x", std::process::id()));
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    fn path(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

struct Fmu {
    c: sys::fmi2Component,
    cb: HostCallbacks<Recorder>,
    _dir: TempDir,
    layout: PlantLayout,
}

impl Fmu {
    fn new(cfg: &BeamConfig) -> Fmu {
        Self::try_new(cfg, None).unwrap()
    }
    fn try_new(cfg: &BeamConfig, guid: Option<&str>) -> Result<Fmu, String> {
        let dir = TempDir::new();
        std::fs::write(dir.path().join("beam.toml"), cfg.to_toml_string()).unwrap();
        let model = PlantFmu::from_config(cfg.clone()).unwrap();
        let cb = HostCallbacks::new(Recorder::new());
        let name = CString::new("plant").unwrap();
        let g = CString::new(
            guid.map(str::to_string)
                .unwrap_or_else(|| fmi2::Model::description(&model).guid.clone()),
        )
        .unwrap();
        let uri =
            CString::new(format!("file://{}/", dir.path().display()).replace(' ', "%20")).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                g.as_ptr(),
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
        Ok(Fmu {
            c,
            cb,
            _dir: dir,
            layout: model.layout().clone(),
        })
    }
    fn vr(&self, name: &str) -> u32 {
        self.layout
            .names()
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("{name}")) as u32
    }
    fn set(&self, name: &str, v: f64) -> u32 {
        let vr = self.vr(name);
        unsafe { fmi2SetReal(self.c, &vr, 1, &v) }
    }
    fn get(&self, name: &str) -> f64 {
        let vr = self.vr(name);
        let mut v = f64::NAN;
        assert_eq!(unsafe { fmi2GetReal(self.c, &vr, 1, &mut v) }, 0);
        v
    }
    /// The last message the FMU logged.
    fn last_log(&self) -> String {
        self.cb
            .sink()
            .records()
            .last()
            .map(|r| r.message.clone())
            .unwrap_or_default()
    }
    fn init(&self) {
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!(fmi2EnterInitializationMode(self.c), 0);
            assert_eq!(fmi2ExitInitializationMode(self.c), 0);
        }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

fn bare() -> BeamConfig {
    BeamConfig {
        patches: vec![],
        ..BeamConfig::default()
    }
}

#[test]
fn static_tip_load_matches_beam_theory_and_reactions() {
    let cfg = bare();
    let f = Fmu::new(&cfg);
    // E set through the FMU before initialization: the model is rebuilt with it.
    assert_eq!(f.set("E", 75e9), 0);
    f.init();
    let n = cfg.elements;
    let p = 2.5;
    assert_eq!(f.set(&format!("d[{}]", 2 * n - 1), p), 0);
    // One exact ZOH step of 200 s: the transient decays like e^{-ζω t} with
    // ζω ≥ α/2 ≈ 2.5e-4 plus βω²/2 ≈ 1.4 /s for the first mode → e^{-280}, gone.
    assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, 200.0, 1) }, 0);
    let ei = 75e9 * cfg.width * cfg.thickness.powi(3) / 12.0;
    let exact = p * cfg.length.powi(3) / (3.0 * ei);
    let w = f.get(&format!("w[{n}]"));
    // expm of a matrix with ‖A h‖ ~ 1e13 loses ~ log2 squarings·eps·cond digits; 1e-6
    // relative is well inside what scaling-and-squaring delivers for a decayed state.
    assert!(((w - exact) / exact).abs() < 1e-6, "w_tip {w} vs {exact}");
    assert!((f.get("base_shear") - p).abs() < 1e-6 * p);
    assert!((f.get("base_moment") - p * cfg.length).abs() < 1e-6 * p * cfg.length);
}

#[test]
fn zoh_semigroup_and_variable_steps() {
    let cfg = BeamConfig::default();
    let a = Fmu::new(&cfg);
    let b = Fmu::new(&cfg);
    a.init();
    b.init();
    for f in [&a, &b] {
        assert_eq!(f.set("u[1]", 100.0), 0);
        assert_eq!(f.set("p_wind", 20.0), 0);
    }
    let h = 1e-3;
    unsafe {
        assert_eq!(fmi2DoStep(a.c, 0.0, h, 1), 0);
        assert_eq!(fmi2DoStep(a.c, h, h, 1), 0);
        assert_eq!(fmi2DoStep(b.c, 0.0, 2.0 * h, 1), 0);
    }
    let n = cfg.elements;
    for k in 1..=n {
        let (wa, wb) = (a.get(&format!("w[{k}]")), b.get(&format!("w[{k}]")));
        let scale = a.get(&format!("w[{n}]")).abs();
        // two exponentials of different arguments agree to ~ 100·eps·‖state‖
        assert!((wa - wb).abs() <= 1e-10 * scale, "w[{k}] {wa} vs {wb}");
    }
}

#[test]
fn misuse_is_refused_with_a_message() {
    let cfg = BeamConfig::default();
    let e = Fmu::try_new(&cfg, Some("{00000000-0000-8000-8000-000000000000}"))
        .err()
        .unwrap();
    assert!(e.contains("GUID mismatch"), "{e}");
    let f = Fmu::new(&cfg);
    assert_eq!(
        unsafe { fmi2DoStep(f.c, 0.0, 0.1, 1) },
        sys::fmi2Status_fmi2Error
    );
    assert!(
        f.last_log().contains("illegal call sequence"),
        "{}",
        f.last_log()
    );
    // Below E's declared min (its plausibility range), refused by the fmi2 layer.
    assert_eq!(f.set("E", -1.0), sys::fmi2Status_fmi2Error);
    let m = f.last_log();
    assert!(
        m.contains("`E`") && m.contains("declared min and max"),
        "{m}"
    );
    let f = Fmu::new(&cfg);
    f.init();
    assert_eq!(f.set("E", 1e9), sys::fmi2Status_fmi2Error);
    assert!(
        f.last_log().contains("after initialization"),
        "{}",
        f.last_log()
    );
    let f = Fmu::new(&cfg);
    f.init();
    assert_eq!(f.set("w[1]", 1.0), sys::fmi2Status_fmi2Error);
    let f = Fmu::new(&cfg);
    f.init();
    let bad = 10_000u32;
    let mut v = 0.0;
    assert_eq!(
        unsafe { fmi2GetReal(f.c, &bad, 1, &mut v) },
        sys::fmi2Status_fmi2Error
    );
    assert!(
        f.last_log().contains("unknown Real value reference 10000"),
        "{}",
        f.last_log()
    );
}

#[test]
fn description_matches_the_table() {
    let m = PlantFmu::from_config(BeamConfig::default()).unwrap();
    let xml = fmi2::Model::description(&m).to_xml_string();
    for (vr, name) in m.layout().names().iter().enumerate() {
        let needle = format!("name=\"{name}\" valueReference=\"{vr}\"");
        assert!(xml.contains(&needle), "{needle} missing");
    }
    assert!(xml.contains(&fmi2::Model::description(&m).guid));
    assert!(xml.contains("canSerializeFMUstate=\"true\""));
}
