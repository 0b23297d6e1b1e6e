//! The master loop of [`super::run`]: instantiating and starting both FMUs, wiring
//! them by the one coupling rule, and the order of operations at every communication
//! point (the module doc of [`super`]).

use std::path::Path;
use std::time::Instant;

use super::archive::in_archive;
use super::record::Record;
use super::wind_pressure::hold_at;
use super::{CosimError, CosimSpec, Fmu, CONTROLLER_MODEL, PLANT_MODEL};
use crate::coupling::Coupling;
use fmi2::import::{BaseType, Imported, Instance, LogSink};

/// Sets up `slave` at `t0` with the start `values` (by name) and takes it through
/// initialization.
pub(super) fn start(
    slave: &mut dyn Instance,
    t0: f64,
    values: &[(String, f64)],
) -> Result<(), CosimError> {
    slave.setup_experiment(t0)?;
    for (name, v) in values {
        if slave.fmu().md().variable(name).is_none() {
            let md = slave.fmu().md();
            let mut names: Vec<&str> = md
                .parameters()
                .iter()
                .chain(
                    md.variables_with_causality(modeldescription::Causality::Input)
                        .iter(),
                )
                .filter(|v| matches!(v.var_type, modeldescription::VariableType::Real(_)))
                .map(|v| v.name.as_str())
                .collect();
            names.dedup();
            return Err(CosimError::UnknownStart {
                name: name.clone(),
                model: md.model_name.clone(),
                valid: names.join(", "),
            });
        }
        let vr = slave.fmu().value_reference(name)?;
        // The importer's error names the value reference; the user gave a name.
        slave
            .set_real(&[vr], &[*v])
            .map_err(|e| CosimError::Start {
                name: name.clone(),
                value: *v,
                source: Box::new(e),
            })?;
    }
    slave.enter_initialization_mode()?;
    slave.exit_initialization_mode()?;
    Ok(())
}

/// The exchange between the plant and the controller ([`Coupling`]): value references
/// and buffers of one communication point.
struct ControllerIo {
    /// Plant `w[i]`, read into `y`.
    w_vr: Vec<u32>,
    /// Controller `y[i]`, set from `y`.
    y_vr: Vec<u32>,
    /// Every Real output of the controller, read into `real`.
    real_vr: Vec<u32>,
    /// Every Integer output of the controller, read into `int`.
    int_vr: Vec<u32>,
    /// Index of each controller `u[i]` within `real_vr`.
    u_idx: Vec<usize>,
    /// Plant `u[i]`, set from `u`.
    pu_vr: Vec<u32>,
    real: Vec<f64>,
    int: Vec<i32>,
    y: Vec<f64>,
    u: Vec<f64>,
}

impl ControllerIo {
    /// Wires `controller` to `plant` by [`Coupling`] and appends the controller's
    /// output columns to `columns` (prefixed `controller.` where a plant column has
    /// the same name).
    fn wire(
        plant: &dyn Imported,
        controller: &dyn Imported,
        spec: &CosimSpec,
        columns: &mut Vec<String>,
    ) -> Result<ControllerIo, CosimError> {
        let coupling =
            Coupling::new(plant.md(), controller.md()).map_err(|e| CosimError::Mismatch {
                plant: spec.plant.clone(),
                controller: spec
                    .controller
                    .clone()
                    .unwrap_or_else(|| controller.path().to_path_buf()),
                source: e,
            })?;
        let real = controller.outputs(BaseType::Real);
        let int = controller.outputs(BaseType::Integer);
        let u_idx = coupling
            .actuators
            .iter()
            .map(|(cu, _)| {
                real.iter()
                    .position(|(m, _)| *m == cu.name)
                    .expect("the coupling's u[i] are Real outputs")
            })
            .collect();
        for (n, _) in real.iter().chain(int.iter()) {
            let name = if columns.contains(n) {
                format!("controller.{n}")
            } else {
                n.clone()
            };
            columns.push(name);
        }
        let vrs = |v: &mut dyn Iterator<Item = &modeldescription::ScalarVariable>| {
            v.map(|v| v.value_reference).collect::<Vec<u32>>()
        };
        Ok(ControllerIo {
            w_vr: vrs(&mut coupling.measurements.iter().map(|(w, _)| *w)),
            y_vr: vrs(&mut coupling.measurements.iter().map(|(_, y)| *y)),
            real: vec![0.0; real.len()],
            int: vec![0; int.len()],
            real_vr: real.iter().map(|(_, vr)| *vr).collect(),
            int_vr: int.iter().map(|(_, vr)| *vr).collect(),
            u_idx,
            pu_vr: vrs(&mut coupling.actuators.iter().map(|(_, u)| *u)),
            y: vec![0.0; coupling.measurements.len()],
            u: vec![0.0; coupling.actuators.len()],
        })
    }

    /// Steps 2–5 of one communication point: the plant's `w[i]` into the controller's
    /// `y[i]`, the controller's outputs read, its `u[i]` into the plant's. The
    /// controller's Real then Integer outputs are written to `row`.
    fn exchange(
        &mut self,
        plant: &mut dyn Instance,
        ctrl: &mut dyn Instance,
        row: &mut [f64],
    ) -> Result<(), CosimError> {
        plant.get_real(&self.w_vr, &mut self.y)?;
        ctrl.set_real(&self.y_vr, &self.y)?;
        ctrl.get_real(&self.real_vr, &mut self.real)?;
        ctrl.get_integer(&self.int_vr, &mut self.int)?;
        for (ui, &j) in self.u.iter_mut().zip(&self.u_idx) {
            *ui = self.real[j];
        }
        plant.set_real(&self.pu_vr, &self.u)?;
        row[..self.real.len()].copy_from_slice(&self.real);
        for (dst, &v) in row[self.real.len()..].iter_mut().zip(&self.int) {
            *dst = f64::from(v);
        }
        Ok(())
    }
}

/// Instantiates the opened FMUs and runs the loop of [`run`] into `rec`.
pub(super) fn run_instances(
    plant_fmu: &Fmu,
    ctrl_fmu: Option<&Fmu>,
    spec: &CosimSpec,
    step_fmus: bool,
    rec: &mut dyn Record,
) -> Result<(Vec<String>, usize, f64), CosimError> {
    let n_steps = spec.n_steps()?;
    check_role(&**plant_fmu, &spec.plant, "--plant", PLANT_MODEL)?;
    if let (Some(f), Some(path)) = (ctrl_fmu, spec.controller.as_ref()) {
        check_role(&**f, path, "--controller", CONTROLLER_MODEL)?;
    }

    let sink = || LogSink::new(spec.verbose);
    let mut plant = plant_fmu
        .instantiate("plant", sink())
        .map_err(|e| in_archive(e, &spec.plant))?;
    start(&mut *plant, spec.start_time, &spec.plant_start)?;
    let mut ctrl = match ctrl_fmu {
        Some(f) => {
            let mut c =
                f.instantiate("controller", sink())
                    .map_err(|e| match &spec.controller {
                        Some(path) => in_archive(e, path),
                        None => e,
                    })?;
            start(&mut *c, spec.start_time, &spec.controller_start)?;
            Some(c)
        }
        None => None,
    };

    let plant_out = plant_fmu.outputs(BaseType::Real);
    let out_vr: Vec<u32> = plant_out.iter().map(|(_, vr)| *vr).collect();
    let p_vr = [plant_fmu.value_reference("p_wind")?];
    let a_vr = match &spec.ground {
        Some(_) => Some([plant_fmu.value_reference("a_base")?]),
        None => None,
    };
    // The plant outputs start after time, p_wind and (with ground motion) a_base.
    let y0 = if a_vr.is_some() { 3 } else { 2 };

    let mut columns = vec!["time".to_string(), "p_wind".to_string()];
    if a_vr.is_some() {
        columns.push("a_base".to_string());
    }
    columns.extend(plant_out.iter().map(|(n, _)| n.clone()));
    let mut wiring = None;
    if let Some(f) = ctrl_fmu {
        let io = ControllerIo::wire(&**plant_fmu, &**f, spec, &mut columns)?;
        wiring = Some(io);
    }

    let nc = columns.len();
    let rows = n_steps + 1;
    rec.begin(&columns, rows)?;
    let mut row = vec![0.0; nc];
    let mut y = vec![0.0; out_vr.len()];
    let h = spec.step;
    let began = Instant::now();
    for k in 0..rows {
        let t = spec.start_time + k as f64 * h;
        let p = spec.wind.as_ref().map_or(0.0, |w| w.at(t));
        plant.set_real(&p_vr, &[p])?;
        if let (Some(vr), Some(g)) = (&a_vr, &spec.ground) {
            let a = hold_at(g.dt, &g.accel, t);
            plant.set_real(vr, &[a])?;
            row[2] = a;
        }
        if let (Some(c), Some(io)) = (ctrl.as_mut(), wiring.as_mut()) {
            io.exchange(&mut *plant, &mut **c, &mut row[y0 + y.len()..])?;
        }
        plant.get_real(&out_vr, &mut y)?;
        row[0] = t;
        row[1] = p;
        row[y0..y0 + y.len()].copy_from_slice(&y);
        rec.row(&row)?;
        if step_fmus && k < n_steps {
            plant.do_step(t, h)?;
            if let Some(c) = ctrl.as_mut() {
                c.do_step(t, h)?;
            }
        }
    }
    let loop_seconds = began.elapsed().as_secs_f64() - rec.seconds();
    plant.terminate()?;
    if let Some(c) = ctrl.as_mut() {
        c.terminate()?;
    }
    Ok((columns, rows, loop_seconds))
}

/// Refuses one of this tool's FMUs given in the other's place (`option` = where it
/// was given, `expected` = the model name that option takes); FMUs of other tools
/// pass (the coupling checks their variables).
fn check_role(
    fmu: &dyn Imported,
    path: &Path,
    option: &'static str,
    expected: &'static str,
) -> Result<(), CosimError> {
    let found = &fmu.md().model_name;
    if found != expected && [PLANT_MODEL, CONTROLLER_MODEL].contains(&found.as_str()) {
        return Err(CosimError::WrongFmu {
            option,
            path: path.to_path_buf(),
            found: found.clone(),
            expected,
        });
    }
    Ok(())
}
