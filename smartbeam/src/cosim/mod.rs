//! Native co-simulation master: loads the plant and controller `.fmu` files, FMI 2.0
//! or 3.0 by their modelDescription.xml ([`open_fmu`]), through their C ABI
//! ([`fmi2::import`], [`fmi3::import`]) and runs the sampled-data loop.
//!
//! With communication step h and t_k = t_0 + k h (computed from k, never
//! accumulated), the order of operations at every t_k — the same as the fmpy
//! master in `tests/master.py` — is:
//!
//! 1. set the plant's `p_wind` ← p(t_k), the wind series held (zero order)
//!    at the communication points, and with ground motion its `a_base` ← a(t_k),
//!    held by the same rule;
//! 2. read the plant deflections `w[i]` = y_k (no direct feedthrough);
//! 3. set the controller inputs `y[i]` ← y_k;
//! 4. read the controller's Real outputs `u[i]` (after 3: the controller may
//!    have direct feedthrough D) and its Integer outputs (`saturation_count`);
//! 5. set the plant inputs `u[i]` ← u_k;
//! 6. read every plant output (consistent with the inputs of t_k, including the
//!    support reactions, which have feedthrough) and record the row;
//! 7. doStep(t_k, h) (`fmi2DoStep`, `fmi3DoStep`) on the plant, then on the controller.
//!
//! After the last step 1–6 run once more, so the record covers t_0 … t_N with
//! N = round(T / h). Without a controller the plant's `u[i]` stay 0
//! (the uncontrolled beam).
//!
//! The wind input is a pressure series p \[Pa\] on a uniform grid
//! ([`WindPressure`]), made from a wind-speed record ([`crate::wind::WindSeries`],
//! read by [`crate::wind::read_record`]) with the `[wind]` section's
//! p = ½ ρ_air C_u V|V| ([`crate::wind::WindSeries::pressure`]).

mod archive;
mod error;
mod master;
mod record;
mod simulation;
pub mod summary;
mod timing;
mod wind_pressure;

use std::path::{Path, PathBuf};

use crate::ground::GroundMotion;
pub use archive::name_the_archive;
pub use error::CosimError;
pub use fmi2::import::{BaseType, ImportError, Imported, Instance, LogSink};
use fmi2::FmiVersion;
use master::run_instances;
use record::{write_csv_row, CsvLines, InMemory, Record};
use simulation::checked_steps;
pub use simulation::{SimulationConfig, DEFAULT_TOML};
pub use timing::{bare_do_step_seconds, exchange_only_seconds};
pub use wind_pressure::{ramp_factor, WindPressure, DEFAULT_RAMP};

/// Reads a recorded ground motion (PEER `.AT2` or CSV, [`crate::ground::read_record`])
/// and resamples it by linear interpolation at `step`, the communication step: the base
/// acceleration [`CosimSpec::ground`] drives the plant's `a_base` with.
pub fn read_base_acceleration(path: &Path, step: f64) -> Result<GroundMotion, CosimError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(CosimError::Spec(format!(
            "step = {step} must be finite and > 0"
        )));
    }
    let g = crate::ground::read_record(path, step)?;
    let n = (g.duration() / step).floor() as usize + 1;
    let accel = (0..n)
        .map(|k| {
            let t = k as f64 * step;
            let x = t / g.dt;
            let i = (x.floor() as usize).min(g.len().saturating_sub(1));
            let f = x - i as f64;
            match g.accel.get(i + 1) {
                Some(&next) => g.accel[i] + f * (next - g.accel[i]),
                None => g.accel.get(i).copied().unwrap_or(0.0),
            }
        })
        .collect();
    Ok(GroundMotion { dt: step, accel })
}

/// An opened FMU of either FMI version, seen as FMI 2.0 scalars ([`Imported`]).
pub type Fmu = Box<dyn Imported>;

/// Unzips the `.fmu` at `path` into a scratch directory (removed when the [`Fmu`]
/// goes) and loads it with the importer of the FMI version its modelDescription.xml
/// declares (`fmiVersion` 2.0: [`fmi2::import::Fmu`], 3.0: [`fmi3::import::Fmu`]).
/// The two versions mix: a master wires them by their FMI 2.0 scalar names.
pub fn open_fmu(path: impl AsRef<Path>) -> Result<Fmu, ImportError> {
    let path = path.as_ref();
    let dir = crate::output::ScratchDir::new("fmu").map_err(|e| ImportError::Io {
        path: path.to_path_buf(),
        what: "create temporary directory",
        err: e.source,
    })?;
    let unpacked = fmi2::import::Unpacked::new(path, Box::new(dir))?;
    Ok(match unpacked.fmi_version()? {
        FmiVersion::Fmi2 => Box::new(fmi2::import::Fmu::from_unpacked(unpacked)?),
        FmiVersion::Fmi3 => Box::new(fmi3::import::Fmu::from_unpacked(unpacked)?),
    })
}

/// What to co-simulate.
#[derive(Debug, Clone)]
pub struct CosimSpec {
    /// The plant `.fmu` (SmartBeamPlant).
    pub plant: PathBuf,
    /// The controller `.fmu` (SmartBeamController); `None` = uncontrolled (u = 0).
    pub controller: Option<PathBuf>,
    /// The wind pressure; `None` = no wind.
    pub wind: Option<WindPressure>,
    /// The absolute base acceleration driving the plant's `a_base` \[m/s²\], held
    /// between samples by the rule of [`WindPressure::at`] and recorded as the
    /// column `a_base` after `p_wind`; `None` = a fixed base (a_base = 0, no column).
    pub ground: Option<GroundMotion>,
    /// Communication step h \[s\].
    pub step: f64,
    /// Duration T \[s\]; N = round(T / h) steps.
    pub duration: f64,
    /// Start time t_0 \[s\].
    pub start_time: f64,
    /// Real start values / parameters of the plant, set before initialization.
    pub plant_start: Vec<(String, f64)>,
    /// Real start values / parameters of the controller (e.g. `u_max`).
    pub controller_start: Vec<(String, f64)>,
    /// Echo every FMU log message to stderr (warnings and errors always are).
    pub verbose: bool,
}

impl CosimSpec {
    /// A spec with the default step and duration, no wind and no start values.
    pub fn new(plant: impl Into<PathBuf>, controller: Option<PathBuf>) -> Self {
        let sim = SimulationConfig::default();
        CosimSpec {
            plant: plant.into(),
            controller,
            wind: None,
            ground: None,
            step: sim.step,
            duration: sim.duration,
            start_time: 0.0,
            plant_start: Vec::new(),
            controller_start: Vec::new(),
            verbose: false,
        }
    }

    /// The number of steps N = round(T / h), after checking h and T
    /// (see [`SimulationConfig::validate`]).
    pub fn n_steps(&self) -> Result<usize, CosimError> {
        checked_steps(self.step, self.duration, "")
    }

    /// Checks that the wind and ground-motion records last until t_0 + T (to half a
    /// step); the loop holds a record's last value after it ends.
    pub fn check_records_cover(&self) -> Result<(), CosimError> {
        let stop = self.start_time + self.duration;
        // (end of the record, its sample time): its last sample holds for one sample
        // interval, as a record of T s written at dt has its last sample at T - dt.
        let ends = [
            ("wind", self.wind.as_ref().map(|w| (w.end(), w.dt))),
            (
                "ground-motion",
                self.ground
                    .as_ref()
                    .map(|g| (g.len().saturating_sub(1) as f64 * g.dt, g.dt)),
            ),
        ];
        for (what, end) in ends {
            if let Some((end, dt)) = end {
                let end = end + dt;
                if end + 0.5 * self.step < self.duration {
                    return Err(CosimError::ShortRecord { what, end, stop });
                }
            }
        }
        Ok(())
    }
}

/// The recorded signals: one row per communication point t_0 … t_N.
#[derive(Debug, Clone, PartialEq)]
pub struct CosimResult {
    /// Column names: `time`, `p_wind`, `a_base` (with [`CosimSpec::ground`]), every
    /// plant output, every controller
    /// output (a controller output whose name a plant output already uses is
    /// prefixed `controller.`).
    pub columns: Vec<String>,
    /// Row-major data, `rows × columns.len()`.
    pub data: Vec<f64>,
    /// Number of rows (N + 1).
    pub rows: usize,
    /// Wall-clock seconds spent in the stepping loop (after initialization).
    pub loop_seconds: f64,
}

impl CosimResult {
    /// The column named `name`, if any.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.columns.iter().position(|c| c == name)?;
        let nc = self.columns.len();
        Some((0..self.rows).map(|i| self.data[i * nc + j]).collect())
    }

    /// The CSV text: a header line, then one line per row; numbers in Rust's
    /// shortest round-trip form (reading them back gives the same bits).
    pub fn to_csv(&self) -> String {
        let nc = self.columns.len();
        let mut s = self.columns.join(",");
        s.push('\n');
        for row in self.data.chunks(nc.max(1)) {
            let mut first = true;
            for v in row {
                if !first {
                    s.push(',');
                }
                first = false;
                s.push_str(&format!("{v}"));
            }
            s.push('\n');
        }
        s
    }

    /// Writes [`CosimResult::to_csv`] to `path` atomically
    /// ([`crate::output::write_atomic_with`]), row by row (no second copy of the
    /// record as text).
    pub fn write_csv(&self, path: &Path) -> Result<(), CosimError> {
        use std::io::Write as _;
        let nc = self.columns.len().max(1);
        Ok(crate::output::write_atomic_with(path, |w| {
            writeln!(w, "{}", self.columns.join(","))?;
            for row in self.data.chunks(nc) {
                write_csv_row(w, row)?;
            }
            Ok(())
        })?)
    }
}

/// What a streamed run ([`run_to_csv`]) reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CosimRun {
    /// Number of rows written (N + 1).
    pub rows: usize,
    /// Wall-clock seconds spent in the stepping loop, without the CSV writing.
    pub loop_seconds: f64,
}

/// Runs the co-simulation described by `spec` (see the module doc), keeping the
/// record in memory (refused, before the loop, when it would not fit).
pub fn run(spec: &CosimSpec) -> Result<CosimResult, CosimError> {
    let mut rec = InMemory::default();
    let (columns, rows, loop_seconds) = run_loop(spec, true, &mut rec)?;
    Ok(CosimResult {
        columns,
        data: rec.data,
        rows,
        loop_seconds,
    })
}

/// Runs the co-simulation and streams the record into the CSV file `path`
/// (atomically, [`crate::output::write_atomic_with`]; the same text as
/// [`CosimResult::write_csv`]), so the record never has to fit in memory.
/// On any failure an existing `path` is left as it was.
pub fn run_to_csv(spec: &CosimSpec, path: &Path) -> Result<CosimRun, CosimError> {
    stream_csv(path, |rec| run_loop(spec, true, rec))
}

/// [`run_to_csv`] on FMUs that are already open (see [`run_opened`]), summarizing the
/// record as it streams past ([`summary::RunSummary`] with the voltage limit `u_max`).
pub fn run_opened_to_csv(
    plant: &Fmu,
    controller: Option<&Fmu>,
    spec: &CosimSpec,
    path: &Path,
    u_max: f64,
) -> Result<(CosimRun, summary::RunSummary), CosimError> {
    let mut acc = None;
    let run = stream_csv(path, |rec| {
        let mut tee = Summarized {
            inner: rec,
            h: spec.step,
            u_max,
            acc: &mut acc,
        };
        run_instances(plant, controller, spec, true, &mut tee)
    })?;
    let acc = acc.expect("a successful run began its record");
    Ok((run, acc.finish()))
}

/// A record passed on to `inner` and summarized on the way.
struct Summarized<'a> {
    inner: &'a mut dyn Record,
    h: f64,
    u_max: f64,
    acc: &'a mut Option<summary::SummaryAccumulator>,
}

impl Record for Summarized<'_> {
    fn begin(&mut self, columns: &[String], rows: usize) -> Result<(), CosimError> {
        *self.acc = Some(summary::SummaryAccumulator::new(
            columns, self.h, self.u_max,
        ));
        self.inner.begin(columns, rows)
    }
    fn row(&mut self, row: &[f64]) -> Result<(), CosimError> {
        if let Some(a) = self.acc.as_mut() {
            a.push(row);
        }
        self.inner.row(row)
    }
    fn seconds(&self) -> f64 {
        self.inner.seconds()
    }
}

/// Streams the record of `run` into the CSV file `path` atomically (see [`run_to_csv`]).
fn stream_csv(
    path: &Path,
    mut run: impl FnMut(&mut dyn Record) -> Result<(Vec<String>, usize, f64), CosimError>,
) -> Result<CosimRun, CosimError> {
    let mut failure = None;
    let mut done = None;
    let written = crate::output::write_atomic_with(path, |w| {
        let mut rec = CsvLines { w, seconds: 0.0 };
        match run(&mut rec) {
            Ok((_, rows, loop_seconds)) => {
                done = Some(CosimRun { rows, loop_seconds });
                Ok(())
            }
            Err(CosimError::Io(e)) => Err(e),
            Err(e) => {
                failure = Some(e);
                Err(std::io::Error::other("co-simulation failed"))
            }
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    written?;
    Ok(done.expect("a successful write ran the loop"))
}

/// [`run`] on FMUs that are already open (`spec.plant` / `spec.controller` only name
/// them in errors): a caller running many co-simulations of the same FMUs (a sweep
/// worker) unzips and loads each library once. Each call instantiates afresh, so runs
/// are independent.
pub fn run_opened(
    plant: &Fmu,
    controller: Option<&Fmu>,
    spec: &CosimSpec,
) -> Result<CosimResult, CosimError> {
    let mut rec = InMemory::default();
    let (columns, rows, loop_seconds) = run_instances(plant, controller, spec, true, &mut rec)?;
    Ok(CosimResult {
        columns,
        data: rec.data,
        rows,
        loop_seconds,
    })
}

/// The loop of [`run`] into `rec`; returns the columns, the row count and the loop
/// time. `step_fmus = false` skips the doStep calls (timing only).
fn run_loop(
    spec: &CosimSpec,
    step_fmus: bool,
    rec: &mut dyn Record,
) -> Result<(Vec<String>, usize, f64), CosimError> {
    // The step count is checked before anything is unzipped.
    spec.n_steps()?;
    let plant_fmu = open_fmu(&spec.plant)?;
    let ctrl_fmu = spec.controller.as_ref().map(open_fmu).transpose()?;
    run_instances(&plant_fmu, ctrl_fmu.as_ref(), spec, step_fmus, rec)
}

/// The model name of the plant FMU.
pub const PLANT_MODEL: &str = fmu_plant::fmu::IDENTITY.model_name;
/// The model name of the controller FMU.
pub const CONTROLLER_MODEL: &str = fmu_controller::fmu::IDENTITY.model_name;

/// The start value of the Real variable `name` of `fmu`, if it declares one.
pub fn real_start(fmu: &Fmu, name: &str) -> Option<f64> {
    match &fmu.md().variable(name)?.var_type {
        modeldescription::VariableType::Real(r) => r.start,
        _ => None,
    }
}
