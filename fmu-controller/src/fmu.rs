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
//! | `u_max` | ny + nu | Real | parameter, tunable (start: the file's `u_max`) | V |
//! | `saturation_count` | 0 | Integer | output, discrete | – |
//!
//! `u[i]` = sat(C x + D y)_i is computed from the current state and inputs, so
//! ModelStructure declares `u[i]` to depend on exactly the `y[j]` with
//! D[i][j] ≠ 0 (no dependencies for a strictly proper controller).
//! `saturation_count` counts (step, channel) pairs saturated (see
//! [`crate::runtime`]); it changes only in doStep. The GUID is the content
//! hash of this table (the `modeldescription` builder's), so an FMU whose XML
//! and resources disagree in dimensions is refused at instantiation.

use std::path::Path;
use std::sync::Arc;

use fmi2::{Model, ModelError, Phase, VarType};
use modeldescription::{BaseUnit, ModelDescriptionBuilder, ScalarVariable, Unit};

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

/// Magic and version of the model part of a serialized FMU state.
const STATE_MAGIC: &[u8; 4] = b"SBC1";

/// What does not change after instantiation (shared by all snapshots).
#[derive(Debug)]
struct Static {
    guid: String,
    xml: String,
    ny: usize,
    nu: usize,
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
    let mut b = ModelDescriptionBuilder::new(IDENTITY.model_name, IDENTITY.model_identifier);
    b.description(format!(
        "LTI controller u = sat(K(s) y) of order {} ({} inputs, {} outputs), exact ZOH \
         discretization at the communication step; design: {}",
        file.order(),
        ny,
        nu,
        file.provenance.method
    ));
    fmi2::identity::package_metadata(&mut b);
    {
        let cs = b.co_simulation_mut();
        cs.can_handle_variable_communication_step_size = Some(true);
        cs.can_get_and_set_fmu_state = Some(true);
        cs.can_serialize_fmu_state = Some(true);
        cs.can_not_use_memory_management_functions = Some(true);
    }
    b.unit(Unit::si(
        "m",
        BaseUnit {
            m: 1,
            ..Default::default()
        },
    ));
    b.unit(Unit::si(
        "V",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -3,
            a: -1,
            ..Default::default()
        },
    ));
    for (name, desc) in fmi2::LOG_CATEGORIES {
        b.log_category(*name, *desc);
    }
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
            .start(file.u_max)
            .unit("V")
            .min(0.0)
            .description("saturation limit of every output (> 0)"),
    );
    let count = b.add_variable(
        ScalarVariable::integer("saturation_count", 0)
            .output()
            .description("number of (communication step, output channel) pairs saturated so far"),
    );
    for (i, &ui) in u_idx.iter().enumerate() {
        let deps: Vec<usize> = (0..ny)
            .filter(|&j| file.d[(i, j)] != 0.0)
            .map(|j| y_idx[j])
            .collect();
        b.output_dependencies(ui, deps, None);
    }
    b.output_dependencies(count, Vec::new(), None);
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
                guid: md.guid.clone(),
                xml: md.to_xml_string(),
                ny: file.ninputs(),
                nu: file.noutputs(),
            }),
            rt: ControllerRuntime::new(file),
        })
    }

    fn name_of(&self, vr: u32) -> String {
        let (ny, nu) = (self.st.ny as u32, self.st.nu as u32);
        match vr {
            v if v < ny => format!("y[{}]", v + 1),
            v if v < ny + nu => format!("u[{}]", v - ny + 1),
            v if v == ny + nu => "u_max".into(),
            v => format!("vr {v}"),
        }
    }
}

fn runtime_error(e: RuntimeError) -> ModelError {
    match e {
        RuntimeError::Discretize(d) => ModelError::Other(format!("controller step: {d}")),
        other => ModelError::Other(other.to_string()),
    }
}

fn take_f64(b: &[u8], at: &mut usize) -> Result<f64, ModelError> {
    let s = b
        .get(*at..*at + 8)
        .ok_or_else(|| ModelError::State("controller payload truncated".into()))?;
    *at += 8;
    Ok(f64::from_le_bytes(s.try_into().expect("8 bytes")))
}

fn take_u64(b: &[u8], at: &mut usize) -> Result<u64, ModelError> {
    let s = b
        .get(*at..*at + 8)
        .ok_or_else(|| ModelError::State("controller payload truncated".into()))?;
    *at += 8;
    Ok(u64::from_le_bytes(s.try_into().expect("8 bytes")))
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
        let file = ControllerFile::load(&path).map_err(|e| ModelError::Resource {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_file(&file)
    }

    fn guid(&self) -> String {
        self.st.guid.clone()
    }

    fn model_description(&self) -> Result<String, ModelError> {
        Ok(self.st.xml.clone())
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
                    ty: VarType::Real,
                });
            };
        }
        Ok(())
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64], _phase: Phase) -> Result<(), ModelError> {
        let (ny, nu) = (self.st.ny, self.st.nu);
        // Check everything first so a failed call changes nothing.
        for (&vr, &v) in vrs.iter().zip(values) {
            let k = vr as usize;
            if k < ny {
                continue;
            } else if k < ny + nu {
                return Err(ModelError::NotSettable {
                    name: self.name_of(vr),
                    vr,
                    when: "ever (it is an output)".into(),
                });
            } else if k == ny + nu {
                if !(v.is_finite() && v > 0.0) {
                    return Err(ModelError::BadValue {
                        name: "u_max".into(),
                        value: v.to_string(),
                        reason: "the saturation limit must be > 0".into(),
                    });
                }
            } else {
                return Err(ModelError::UnknownValueReference {
                    vr,
                    ty: VarType::Real,
                });
            }
        }
        for (&vr, &v) in vrs.iter().zip(values) {
            let k = vr as usize;
            if k < ny {
                self.rt.set_input(k, v).map_err(runtime_error)?;
            } else {
                self.rt.set_u_max(v).map_err(runtime_error)?;
            }
        }
        Ok(())
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), ModelError> {
        for (&vr, v) in vrs.iter().zip(values.iter_mut()) {
            if vr != 0 {
                return Err(ModelError::UnknownValueReference {
                    vr,
                    ty: VarType::Integer,
                });
            }
            *v = i32::try_from(self.rt.saturation_count()).unwrap_or(i32::MAX);
        }
        Ok(())
    }

    fn set_integer(&mut self, vrs: &[u32], _v: &[i32], _p: Phase) -> Result<(), ModelError> {
        match vrs.first() {
            None => Ok(()),
            Some(&0) => Err(ModelError::NotSettable {
                name: "saturation_count".into(),
                vr: 0,
                when: "ever (it is an output)".into(),
            }),
            Some(&vr) => Err(ModelError::UnknownValueReference {
                vr,
                ty: VarType::Integer,
            }),
        }
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), ModelError> {
        self.rt.step(h).map_err(runtime_error)
    }

    fn save_state(&self) -> Vec<u8> {
        let (n, ny, nu) = (self.rt.order(), self.st.ny, self.st.nu);
        let mut b = Vec::with_capacity(4 + 24 + 16 + 8 * (n + ny));
        b.extend_from_slice(STATE_MAGIC);
        for d in [n, ny, nu] {
            b.extend_from_slice(&(d as u64).to_le_bytes());
        }
        b.extend_from_slice(&self.rt.u_max().to_le_bytes());
        b.extend_from_slice(&self.rt.saturation_count().to_le_bytes());
        for v in self.rt.state().iter().chain(self.rt.inputs()) {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b
    }

    fn load_state(&mut self, payload: &[u8]) -> Result<(), ModelError> {
        if payload.get(..4) != Some(&STATE_MAGIC[..]) {
            return Err(ModelError::State(
                "not a SmartBeamController state (bad magic)".into(),
            ));
        }
        let mut at = 4;
        let dims = [
            take_u64(payload, &mut at)?,
            take_u64(payload, &mut at)?,
            take_u64(payload, &mut at)?,
        ];
        let want = [self.rt.order() as u64, self.st.ny as u64, self.st.nu as u64];
        if dims != want {
            return Err(ModelError::State(format!(
                "state is for a controller with (n, ny, nu) = {dims:?}, this one is {want:?}"
            )));
        }
        let u_max = take_f64(payload, &mut at)?;
        let count = take_u64(payload, &mut at)?;
        let (n, ny) = (self.rt.order(), self.st.ny);
        let mut x = Vec::with_capacity(n);
        for _ in 0..n {
            x.push(take_f64(payload, &mut at)?);
        }
        let mut y = Vec::with_capacity(ny);
        for _ in 0..ny {
            y.push(take_f64(payload, &mut at)?);
        }
        if at != payload.len() {
            return Err(ModelError::State(format!(
                "controller payload has {} trailing bytes",
                payload.len() - at
            )));
        }
        // Validate on a copy, then commit: on error the model is unchanged.
        let mut rt = self.rt.clone();
        rt.set_u_max(u_max)
            .and_then(|_| rt.set_state(&x))
            .and_then(|_| rt.set_inputs(&y))
            .map_err(|e| ModelError::State(e.to_string()))?;
        rt.set_saturation_count(count);
        self.rt = rt;
        Ok(())
    }
}
