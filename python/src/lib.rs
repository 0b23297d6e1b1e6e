//! `smartbeam._native`: the PyO3 extension module behind the `smartbeam` Python package.
//!
//! Thin bindings over the `smartbeam` library crate (never the command-line tool): the
//! native co-simulation master ([`cosim`], the same code path as `smartbeam cosim`, so
//! the same bits), a reusable [`Master`] for sweep workers (FMUs opened once, seeded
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
use smartbeam::wind::{self, WindConfig};

fn err(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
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

/// `smartbeam cosim` as a function: returns (columns, data, loop_seconds).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (plant, controller, wind, step, duration, config, plant_set, controller_set))]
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
) -> PyResult<(Vec<String>, Bound<'py, PyArray2<f64>>, f64)> {
    let r = py
        .detach(|| -> anyhow::Result<CosimResult> {
            let cfg = smartbeam::config::Config::load(config.as_deref())?;
            let mut spec = CosimSpec::new(plant, controller);
            spec.step = step.unwrap_or(cfg.simulation.step);
            spec.duration = duration.unwrap_or(cfg.simulation.duration);
            spec.plant_start = plant_set;
            spec.controller_start = controller_set;
            if let Some(w) = &wind {
                spec.wind = Some(WindPressure::read(w, spec.step, &cfg.wind)?);
            }
            Ok(master::run(&spec)?)
        })
        .map_err(|e| err(format!("{e:#}")))?;
    let (columns, secs) = (r.columns.clone(), r.loop_seconds);
    Ok((columns, data_array(py, r)?, secs))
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
    /// The controller's `u_max` start value [V] (for the saturation summary).
    u_max: f64,
}

/// The start value of the Real variable `name` of `fmu`, if it has one.
fn start_value(fmu: &Fmu, name: &str) -> Option<f64> {
    match &fmu.md.variable(name)?.var_type {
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
            let u_max = controller
                .as_ref()
                .and_then(|c| start_value(c, "u_max"))
                .unwrap_or(f64::INFINITY);
            Ok(Master {
                plant,
                controller,
                u_max,
            })
        })
        .map_err(|e: smartbeam::cosim::ImportError| err(e))
    }

    /// The plant's parameters and their start values.
    fn nominal_parameters(&self) -> Vec<(String, f64)> {
        self.plant
            .md
            .parameters()
            .iter()
            .filter_map(|v| start_value(&self.plant, &v.name).map(|s| (v.name.clone(), s)))
            .collect()
    }

    /// One run: (summary dict, columns or None, data or None).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (duration, step, wind, ramp, plant_set, controller_set, signals))]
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
    ) -> PyResult<RunOutput<'py>> {
        let wind_cfg = wind.map(|d| wind_config(&d, duration, step)).transpose()?;
        let u_max = controller_set
            .iter()
            .find(|(k, _)| k == "u_max")
            .map(|(_, v)| *v)
            .unwrap_or(self.u_max);
        let r = py
            .detach(|| -> anyhow::Result<CosimResult> {
                let mut spec = CosimSpec::new(self.plant.path.clone(), None);
                spec.controller = self.controller.as_ref().map(|c| c.path.clone());
                spec.step = step;
                spec.duration = duration;
                spec.plant_start = plant_set;
                spec.controller_start = controller_set;
                if let Some(cfg) = &wind_cfg {
                    let series = wind::synthesize(cfg)?;
                    let mut p = WindPressure::from_speed(&series, cfg);
                    p.fade_in(ramp);
                    spec.wind = Some(p);
                }
                Ok(master::run_opened(
                    &self.plant,
                    self.controller.as_ref(),
                    &spec,
                )?)
            })
            .map_err(|e| err(format!("{e:#}")))?;
        let s = RunSummary::of(&r, step, u_max);
        let d = PyDict::new(py);
        d.set_item("tip_peak", s.tip_peak)?;
        d.set_item("tip_rms", s.tip_rms)?;
        d.set_item("peak_voltage", s.peak_voltage)?;
        d.set_item("saturation_time", s.saturation_time)?;
        d.set_item("saturation_count", s.saturation_count)?;
        d.set_item("base_shear_peak", s.base_shear_peak)?;
        d.set_item("steps", r.rows.saturating_sub(1))?;
        d.set_item("loop_seconds", r.loop_seconds)?;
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
    .map_err(|e| err(format!("{e:#}")))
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
    .map_err(|e| err(format!("{e:#}")))
}

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(cosim, m)?)?;
    m.add_function(wrap_pyfunction!(model_json, m)?)?;
    m.add_function(wrap_pyfunction!(synthesize, m)?)?;
    m.add_class::<Master>()?;
    Ok(())
}
