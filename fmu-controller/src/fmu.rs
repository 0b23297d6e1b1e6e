//! The controller FMU (`SmartBeamController`): the [`ControllerRuntime`] behind the
//! shared `fmi2` C-ABI layer (state machine, logging, FMU-state snapshots, panic
//! safety all come from there).
//!
//! Variables (value references per base type), generated from the
//! `resources/controller.json` read at instantiation:
//!
//! | name | vr | type | causality | unit |
//! |---|---|---|---|---|
//! | `y[j]`, j = 1…ny | j − 1 | Real | input (start 0) | m |
//! | `u[i]`, i = 1…nu | ny + i − 1 | Real | output | V |
//! | `u_max` | ny + nu | Real | parameter, tunable (start: the file's `u_max`), min 0 | V |
//! | `saturation_count` | 0 | Integer | output, discrete | – |
//!
//! `u_max` declares `min = 0`, and 0 is accepted (FMI minimums are inclusive): it
//! switches the actuators off while the controller keeps running. The `fmi2` layer
//! enforces that, and the causality and variability of every variable, before the
//! model sees a set call.
//!
//! **DefaultExperiment.** The controller's output depends on the communication step it
//! is sampled at. If `provenance.communication_step` is in the file (seconds, the step
//! the controller was designed or exported for), the description declares it as the
//! `DefaultExperiment` `stepSize`, so an importer that falls back to the FMU's default
//! uses that step. Files without it (all written before) still load and declare no
//! step.
//!
//! `u[i]` = sat(C x + D y)_i is computed from the current state and inputs, so
//! ModelStructure declares `u[i]` to depend on exactly the `y[j]` with
//! `D[i][j]` ≠ 0 (no dependencies for a strictly proper controller).
//! `saturation_count` counts (step, channel) pairs saturated (see
//! [`crate::runtime`]); it changes only in doStep. The GUID is the content
//! hash of this table (the `modeldescription` builder's), so an FMU whose XML
//! and resources disagree in dimensions is refused at instantiation.

use std::path::Path;
use std::sync::Arc;

use fmi2::{BaseType, Model, ModelError, StateField};
use modeldescription::{DefaultExperiment, ModelDescription, ScalarVariable, StructureList, Unit};

use crate::file::{ControllerFile, RESOURCE_FILE};
use crate::runtime::{ControllerRuntime, RuntimeError};

/// The controller FMU's fixed names: model identifier, cdylib crate, resource file.
pub const IDENTITY: fmi2::FmuIdentity = fmi2::FmuIdentity {
    model_name: "SmartBeamController",
    model_identifier: "SmartBeamController",
    cdylib_crate: "fmu_controller_cdylib",
    resource_file: RESOURCE_FILE,
};

/// The controller equations in brief, as an HTML fragment for the FMU's
/// `documentation/index.html` (the exporter adds the variables and the provenance).
pub const EQUATIONS_HTML: &str = "\
<p>A continuous-time LTI controller in the paper's positive-feedback convention (the \
actuator voltage is u = K(s) y), sampled with the inputs held over each communication \
step (exact zero-order hold) and saturated at &plusmn;u_max:</p>
<pre>
x&#775; = A x + B y
x_{k+1} = A_d(h) x_k + B_d(h) y_k,   [A_d B_d; 0 I] = exp([A B; 0 0] h)
u_k = sat(C x_k + D y_k),   sat(v)_i = min(max(v_i, &minus;u_max), u_max)
</pre>
<p>saturation_count counts the (step, channel) pairs that were saturated.</p>
";

/// The name of the controller FMU's Integer constants `measured_node[i]`: the plant
/// node whose deflection input `y[i]` measures (value reference i; the wiring reads
/// them, see `smartbeam::coupling`).
pub const MEASURED_NODE: &str = "measured_node";

/// The provenance key of the communication step the controller was designed for.
pub const COMMUNICATION_STEP_KEY: &str = "communication_step";

/// What does not change after instantiation (shared by all snapshots).
#[derive(Debug)]
struct Static {
    md: ModelDescription,
    ny: usize,
    nu: usize,
    /// The `measured_node[i]` constants, if the file has them.
    measured_nodes: Option<Vec<usize>>,
}

/// `provenance.communication_step` of the file: None if absent, an error naming the
/// field if it is not a finite number > 0.
pub fn communication_step(file: &ControllerFile) -> Result<Option<f64>, String> {
    match file.provenance().extra.get(COMMUNICATION_STEP_KEY) {
        None => Ok(None),
        Some(v) => match v.as_f64() {
            Some(h) if h.is_finite() && h > 0.0 => Ok(Some(h)),
            _ => Err(format!(
                "field `provenance.{COMMUNICATION_STEP_KEY}` is {v}, expected a finite number \
                 of seconds > 0"
            )),
        },
    }
}

/// The controller FMU model.
#[derive(Debug, Clone)]
pub struct ControllerModel {
    st: Arc<Static>,
    rt: ControllerRuntime,
}

/// Builds the model description of a controller (see the module doc).
pub fn model_description(
    file: &ControllerFile,
) -> Result<modeldescription::ModelDescription, String> {
    let (ny, nu) = (file.ninputs(), file.noutputs());
    let mut b = IDENTITY.description_builder();
    b.description(format!(
        "LTI controller u = sat(K(s) y) of order {} ({} inputs, {} outputs), exact ZOH \
         discretization at the communication step; design: {}",
        file.order(),
        ny,
        nu,
        file.provenance().method
    ));
    if let Some(h) = communication_step(file)? {
        b.default_experiment(DefaultExperiment {
            start_time: Some(0.0),
            stop_time: None,
            tolerance: None,
            step_size: Some(h),
        });
    }
    b.unit(Unit::kg_m_s_a_rad("m", 0, 1, 0, 0, 0));
    b.unit(Unit::kg_m_s_a_rad("V", 1, 2, -3, -1, 0));
    let y_idx = b.add_array(
        "y",
        ny,
        0,
        ScalarVariable::real("", 0)
            .input()
            .start(0.0)
            .unit("m")
            .description("measured plant output (nodal deflection)"),
    );
    let u_idx = b.add_array(
        "u",
        nu,
        ny as u32,
        ScalarVariable::real("", 0)
            .output()
            .unit("V")
            .description("actuator voltage, saturated at +-u_max"),
    );
    b.add_variable(
        ScalarVariable::real("u_max", (ny + nu) as u32)
            .parameter()
            .start(file.u_max())
            .unit("V")
            .min(0.0)
            .description("saturation limit of every output (>= 0; 0 switches the actuators off)"),
    );
    let count = b.add_variable(
        ScalarVariable::integer("saturation_count", 0)
            .output()
            .description("number of (communication step, output channel) pairs saturated so far"),
    );
    if let Some(nodes) = file.measured_nodes() {
        let names = modeldescription::array_names(MEASURED_NODE, ny);
        for (k, (name, &node)) in names.into_iter().zip(nodes).enumerate() {
            b.add_variable(
                ScalarVariable::integer(name, (k + 1) as u32)
                    .variability(modeldescription::Variability::Constant)
                    .start_integer(i32::try_from(node).unwrap_or(i32::MAX))
                    .description(
                        "the plant node k whose deflection w[k] the input y[i] of the same \
                         index measures",
                    ),
            );
        }
    }
    for (i, &ui) in u_idx.iter().enumerate() {
        let deps: Vec<usize> = (0..ny)
            .filter(|&j| file.d()[(i, j)] != 0.0)
            .map(|j| y_idx[j])
            .collect();
        b.dependencies(StructureList::Outputs, ui, deps, None);
    }
    b.dependencies(StructureList::Outputs, count, Vec::new(), None);
    b.build().map_err(|e| e.to_string())
}

impl ControllerModel {
    /// Builds the model from a controller file (what `instantiate` does with the resources).
    pub fn from_file(file: &ControllerFile) -> Result<Self, ModelError> {
        let md = model_description(file).map_err(|message| ModelError::Resource {
            path: RESOURCE_FILE.into(),
            message,
        })?;
        Ok(ControllerModel {
            st: Arc::new(Static {
                md,
                ny: file.ninputs(),
                nu: file.noutputs(),
                measured_nodes: file.measured_nodes().map(<[usize]>::to_vec),
            }),
            rt: ControllerRuntime::new(file),
        })
    }
}

fn runtime_error(e: RuntimeError) -> ModelError {
    match e {
        RuntimeError::Discretize(d) => ModelError::failed("controller step: ", d),
        other => ModelError::failed("", other),
    }
}

impl Model for ControllerModel {
    const IDENTITY: fmi2::FmuIdentity = IDENTITY;

    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError> {
        let dir = resources.ok_or_else(|| ModelError::Resource {
            path: RESOURCE_FILE.into(),
            message: "no resource location given; the controller needs resources/controller.json"
                .into(),
        })?;
        let path = dir.join(RESOURCE_FILE);
        let file = ControllerFile::load(&path)
            .map_err(|e| ModelError::invalid_resource(path.display().to_string(), e))?;
        Self::from_file(&file)
    }

    fn description(&self) -> &ModelDescription {
        &self.st.md
    }

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ModelError> {
        let (ny, nu) = (self.st.ny, self.st.nu);
        for (&vr, v) in vrs.iter().zip(values.iter_mut()) {
            let k = vr as usize;
            *v = if k < ny {
                self.rt.inputs()[k]
            } else if k < ny + nu {
                self.rt.output(k - ny)
            } else if k == ny + nu {
                self.rt.u_max()
            } else {
                return Err(ModelError::UnknownValueReference {
                    vr,
                    ty: BaseType::Real,
                });
            };
        }
        Ok(())
    }

    /// The layer has checked every vr (an input `y[j]` or the parameter `u_max`) and
    /// value (finite; `u_max` ≥ its declared min 0). Checked again on a copy, then
    /// committed, so a failed call changes nothing.
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), ModelError> {
        let (ny, nu) = (self.st.ny, self.st.nu);
        let mut rt = self.rt.clone();
        for (&vr, &v) in vrs.iter().zip(values) {
            let k = vr as usize;
            if k < ny {
                rt.set_input(k, v).map_err(runtime_error)?;
            } else if k == ny + nu {
                rt.set_u_max(v).map_err(runtime_error)?;
            } else {
                return Err(ModelError::UnknownValueReference {
                    vr,
                    ty: BaseType::Real,
                });
            }
        }
        self.rt = rt;
        Ok(())
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), ModelError> {
        for (&vr, v) in vrs.iter().zip(values.iter_mut()) {
            *v = match (vr, &self.st.measured_nodes) {
                (0, _) => i32::try_from(self.rt.saturation_count()).unwrap_or(i32::MAX),
                (k, Some(nodes)) if (1..=nodes.len() as u32).contains(&k) => {
                    i32::try_from(nodes[k as usize - 1]).unwrap_or(i32::MAX)
                }
                _ => {
                    return Err(ModelError::UnknownValueReference {
                        vr,
                        ty: BaseType::Integer,
                    })
                }
            };
        }
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), ModelError> {
        self.rt.step(h).map_err(runtime_error)
    }

    fn state_fields(&mut self) -> Vec<StateField<'_>> {
        let p = self.rt.state_parts();
        vec![
            StateField::reals("x", p.x),
            StateField::reals("y", p.y),
            StateField::real("u_max", p.u_max),
            StateField::count("saturation_count", p.saturation_count),
        ]
    }

    fn state_restored(&mut self) -> Result<(), ModelError> {
        self.rt
            .check_restored()
            .map_err(|e| ModelError::State(e.to_string()))
    }
}
