//! `smartbeam._native`: the PyO3 extension module behind the `smartbeam` Python package.
//!
//! Thin bindings over the `smartbeam` library crate (never the command-line tool): the
//! native co-simulation master (`smartbeam::cosim`, the same code path as `smartbeam cosim`, so
//! the same bits), a reusable `Master` for sweep workers (FMUs opened once, seeded
//! Kaimal wind, summary computed natively), the beam model and the H∞ synthesis.
//! Long computations release the GIL, so Dask's threads and the dashboard keep running.
//! Errors become `RuntimeError` with the library's message (which names the file, key
//! and value).
#![forbid(unsafe_code)]

use std::path::PathBuf;

use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use smartbeam::cosim::summary::RunSummary;
use smartbeam::cosim::{self as master, CosimResult, CosimSpec, WindPressure};
use smartbeam::cosim::{open_fmu, BaseType, Fmu};
use smartbeam::ground::GroundMotion;
use smartbeam::wind::{self, WindConfig};

fn err(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

/// An error and its causes, `: `-separated, leaving out a cause whose text the
/// message already holds (many errors quote their source, e.g. the OS error).
fn chain_err(e: anyhow::Error) -> PyErr {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if msg.is_empty() {
            msg = text;
        } else if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
    }
    err(msg)
}

/// The result rows as a (rows, columns) float64 array.
fn data_array<'py>(py: Python<'py>, r: CosimResult) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let nc = r.columns.len();
    numpy::ndarray::Array2::from_shape_vec((r.rows, nc), r.data)
        .map_err(err)
        .map(|a| a.into_pyarray(py))
}

/// The smartbeam version this extension was built from.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// The default configuration as commented TOML (`smartbeam config`).
#[pyfunction]
fn default_config() -> String {
    smartbeam::config::Config::default_toml()
}

/// The base acceleration of a run: a record file (`.AT2` or CSV, read by
/// `smartbeam::ground::read_record` at the communication step) or samples at the
/// communication points; refused when it ends before `duration`.
fn ground_motion(
    file: Option<PathBuf>,
    samples: Option<Vec<f64>>,
    step: f64,
    duration: f64,
) -> anyhow::Result<Option<GroundMotion>> {
    let (g, source) = match (file, samples) {
        (Some(_), Some(_)) => anyhow::bail!("ground motion: give a file or samples, not both"),
        (Some(f), None) => (
            smartbeam::ground::read_record(&f, step)?,
            format!("`{}`", f.display()),
        ),
        (None, Some(accel)) => (GroundMotion { dt: step, accel }, "the samples".to_string()),
        (None, None) => return Ok(None),
    };
    if let Some(bad) = g.accel.iter().find(|a| !a.is_finite()) {
        anyhow::bail!("ground motion {source}: the acceleration {bad} is not finite");
    }
    // The last communication point must have a sample of its own (not a held one).
    if g.is_empty() || g.duration() < duration * (1.0 - 1e-12) {
        anyhow::bail!(
            "ground motion {source} covers {} s (sampled every {} s), less than the duration {duration} s",
            g.duration(),
            g.dt
        );
    }
    Ok(Some(g))
}

/// The [`RunSummary`] of `r` as a dict, with `steps` and `loop_seconds`.
fn summary_dict<'py>(
    py: Python<'py>,
    r: &CosimResult,
    step: f64,
    u_max: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let s = RunSummary::of(r, step, u_max);
    let d = PyDict::new(py);
    // Every field of the summary, by its serialized name (all are numbers).
    let fields = serde_json::to_value(s).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    for (k, v) in fields.as_object().into_iter().flatten() {
        d.set_item(k, v.as_f64().unwrap_or(f64::NAN))?;
    }
    d.set_item("steps", r.rows.saturating_sub(1))?;
    d.set_item("loop_seconds", r.loop_seconds)?;
    Ok(d)
}

/// The voltage limit of a run: `u_max` of `controller_set`, else the controller's
/// start value, else none.
fn voltage_limit(controller: Option<&Fmu>, controller_set: &[(String, f64)]) -> f64 {
    controller_set
        .iter()
        .find(|(k, _)| k == "u_max")
        .map(|(_, v)| *v)
        .or_else(|| controller.and_then(|c| start_value(c, "u_max")))
        .unwrap_or(f64::INFINITY)
}

/// What `cosim` returns to Python: columns, data, loop seconds, summary dict.
type CosimOutput<'py> = (
    Vec<String>,
    Bound<'py, PyArray2<f64>>,
    f64,
    Bound<'py, PyDict>,
);

/// `smartbeam cosim` as a function: returns (columns, data, loop_seconds, summary).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (plant, controller, wind, step, duration, config, plant_set, controller_set, ramp, ground_file, ground_samples))]
fn cosim<'py>(
    py: Python<'py>,
    plant: PathBuf,
    controller: Option<PathBuf>,
    wind: Option<PathBuf>,
    step: Option<f64>,
    duration: Option<f64>,
    config: Option<PathBuf>,
    plant_set: Vec<(String, f64)>,
    controller_set: Vec<(String, f64)>,
    ramp: f64,
    ground_file: Option<PathBuf>,
    ground_samples: Option<Vec<f64>>,
) -> PyResult<CosimOutput<'py>> {
    let (r, h, u_max) = py
        .detach(|| -> anyhow::Result<(CosimResult, f64, f64)> {
            let cfg = smartbeam::config::Config::load(config.as_deref())?;
            let mut spec = CosimSpec::new(plant, controller);
            spec.step = step.unwrap_or(cfg.simulation.step);
            spec.duration = duration.unwrap_or(cfg.simulation.duration);
            spec.n_steps()?;
            spec.plant_start = plant_set;
            spec.controller_start = controller_set;
            if let Some(w) = &wind {
                let mut p = WindPressure::read(w, spec.step, &cfg.wind)?;
                p.fade_in(ramp);
                spec.wind = Some(p);
            }
            spec.ground = ground_motion(ground_file, ground_samples, spec.step, spec.duration)?;
            let plant_fmu = open_fmu(&spec.plant)?;
            let ctrl_fmu = spec.controller.as_ref().map(open_fmu).transpose()?;
            let u_max = voltage_limit(ctrl_fmu.as_ref(), &spec.controller_start);
            let r = master::run_opened(&plant_fmu, ctrl_fmu.as_ref(), &spec)?;
            Ok((r, spec.step, u_max))
        })
        .map_err(chain_err)?;
    let summary = summary_dict(py, &r, h, u_max)?;
    let (columns, secs) = (r.columns.clone(), r.loop_seconds);
    Ok((columns, data_array(py, r)?, secs, summary))
}

/// A plant FMU and optionally a controller FMU, opened once and run many times.
/// What `Master.run` returns to Python: the summary dict, and the column names and the
/// signal matrix when they were asked for.
type RunOutput<'py> = (
    Bound<'py, PyDict>,
    Option<Vec<String>>,
    Option<Bound<'py, PyArray2<f64>>>,
);

#[pyclass(module = "smartbeam._native")]
struct Master {
    plant: Fmu,
    controller: Option<Fmu>,
}

/// The start value of the Real variable `name` of `fmu`, if it has one.
fn start_value(fmu: &Fmu, name: &str) -> Option<f64> {
    match &fmu.md().variable(name)?.var_type {
        modeldescription::VariableType::Real(r) => r.start,
        _ => None,
    }
}

#[pymethods]
impl Master {
    #[new]
    #[pyo3(signature = (plant, controller=None))]
    fn new(py: Python<'_>, plant: PathBuf, controller: Option<PathBuf>) -> PyResult<Self> {
        py.detach(|| {
            let plant = open_fmu(&plant)?;
            let controller = controller.as_ref().map(open_fmu).transpose()?;
            Ok(Master { plant, controller })
        })
        .map_err(|e: smartbeam::cosim::ImportError| chain_err(e.into()))
    }

    /// The plant's parameters and their start values.
    fn nominal_parameters(&self) -> Vec<(String, f64)> {
        self.plant
            .md()
            .parameters()
            .iter()
            .filter_map(|v| start_value(&self.plant, &v.name).map(|s| (v.name.clone(), s)))
            .collect()
    }

    /// One run: (summary dict, columns or None, data or None). The wind is a
    /// synthetic Kaimal record (`wind`, `[wind]` keys) or a wind-speed record file
    /// (`wind_file`, converted with the default `[wind]` air density and pressure
    /// coefficient), faded in over `ramp`; the base acceleration a file or samples.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (duration, step, wind, ramp, plant_set, controller_set, signals, wind_file=None, ground_file=None, ground_samples=None))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        duration: f64,
        step: f64,
        wind: Option<Bound<'py, PyDict>>,
        ramp: f64,
        plant_set: Vec<(String, f64)>,
        controller_set: Vec<(String, f64)>,
        signals: bool,
        wind_file: Option<PathBuf>,
        ground_file: Option<PathBuf>,
        ground_samples: Option<Vec<f64>>,
    ) -> PyResult<RunOutput<'py>> {
        if wind.is_some() && wind_file.is_some() {
            return Err(err("wind: give a WindSpec or a record file, not both"));
        }
        let wind_cfg = wind.map(|d| wind_config(&d, duration, step)).transpose()?;
        let u_max = voltage_limit(self.controller.as_ref(), &controller_set);
        let r = py
            .detach(|| -> anyhow::Result<CosimResult> {
                let mut spec = CosimSpec::new(self.plant.path().to_path_buf(), None);
                spec.controller = self.controller.as_ref().map(|c| c.path().to_path_buf());
                spec.step = step;
                spec.duration = duration;
                spec.n_steps()?;
                spec.plant_start = plant_set;
                spec.controller_start = controller_set;
                let pressure = match (&wind_cfg, &wind_file) {
                    (Some(cfg), _) => Some(WindPressure::from_speed(&wind::synthesize(cfg)?, cfg)),
                    (None, Some(f)) => Some(WindPressure::read(f, step, &WindConfig::default())?),
                    (None, None) => None,
                };
                spec.wind = pressure.map(|mut p| {
                    p.fade_in(ramp);
                    p
                });
                spec.ground = ground_motion(ground_file, ground_samples, step, duration)?;
                Ok(master::run_opened(
                    &self.plant,
                    self.controller.as_ref(),
                    &spec,
                )?)
            })
            .map_err(chain_err)?;
        let d = summary_dict(py, &r, step, u_max)?;
        if signals {
            let cols = r.columns.clone();
            Ok((d, Some(cols), Some(data_array(py, r)?)))
        } else {
            Ok((d, None, None))
        }
    }

    /// The names of the plant's Real outputs.
    fn plant_outputs(&self) -> Vec<String> {
        self.plant
            .outputs(BaseType::Real)
            .into_iter()
            .map(|(n, _)| n)
            .collect()
    }
}

/// A `[wind]` config for a seeded synthetic record covering `duration` at the run's
/// step, from the defaults and the keys given.
fn wind_config(d: &Bound<'_, PyDict>, duration: f64, step: f64) -> PyResult<WindConfig> {
    let mut c = WindConfig {
        duration,
        sample_time: step,
        ..WindConfig::default()
    };
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        match key.as_str() {
            "seed" => c.seed = v.extract()?,
            "mean_speed" => c.mean_speed = v.extract()?,
            "turbulence_intensity" => c.turbulence_intensity = v.extract()?,
            "length_scale" => c.length_scale = v.extract()?,
            "sample_time" => c.sample_time = v.extract()?,
            "air_density" => c.air_density = v.extract()?,
            "pressure_coefficient" => c.pressure_coefficient = v.extract()?,
            other => return Err(err(format!("wind: unknown key `{other}`"))),
        }
    }
    c.validate().map_err(err)?;
    Ok(c)
}

/// The `[wind]` defaults of the config, as the keys `Master.run` takes.
#[pyfunction]
fn wind_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let c = WindConfig::default();
    let d = PyDict::new(py);
    d.set_item("seed", c.seed)?;
    d.set_item("mean_speed", c.mean_speed)?;
    d.set_item("turbulence_intensity", c.turbulence_intensity)?;
    d.set_item("length_scale", c.length_scale)?;
    d.set_item("sample_time", c.sample_time)?;
    d.set_item("air_density", c.air_density)?;
    d.set_item("pressure_coefficient", c.pressure_coefficient)?;
    Ok(d)
}

/// The default fade-in of the wind pressure [s] (`smartbeam demo --ramp`).
#[pyfunction]
fn default_ramp() -> f64 {
    master::DEFAULT_RAMP
}

/// `smartbeam model`'s model.json text for a config file (None: defaults).
#[pyfunction]
#[pyo3(signature = (config=None))]
fn model_json(py: Python<'_>, config: Option<PathBuf>) -> PyResult<String> {
    py.detach(|| -> anyhow::Result<String> {
        let cfg = smartbeam::config::Config::load(config.as_deref())?;
        let beam = fmu_plant::Beam::from_config(&cfg.beam)?;
        Ok(serde_json::to_string(&smartbeam::model::model_json(
            &cfg, &beam,
        ))?)
    })
    .map_err(chain_err)
}

/// `smartbeam synth`'s controller.json text for a config file (None: defaults).
#[pyfunction]
#[pyo3(signature = (config=None))]
fn synthesize(py: Python<'_>, config: Option<PathBuf>) -> PyResult<String> {
    py.detach(|| -> anyhow::Result<String> {
        let cfg = smartbeam::config::Config::load(config.as_deref())?;
        let beam = fmu_plant::Beam::from_config(&cfg.beam)?;
        let d = smartbeam::design::synthesize(&cfg.control, &beam)?;
        let mut k = d.controller_file(
            cfg.control.u_max,
            &format!("sha256:{}", cfg.beam.config_hash()),
            cfg.simulation.step,
        )?;
        smartbeam::export::controller::bind_to_beam(&mut k, &cfg.beam);
        Ok(k.to_json_string())
    })
    .map_err(chain_err)
}

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(cosim, m)?)?;
    m.add_function(wrap_pyfunction!(model_json, m)?)?;
    m.add_function(wrap_pyfunction!(synthesize, m)?)?;
    m.add_function(wrap_pyfunction!(wind_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(default_ramp, m)?)?;
    m.add_class::<Master>()?;
    Ok(())
}
