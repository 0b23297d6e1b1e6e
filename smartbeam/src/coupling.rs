//! How the controller FMU is wired to the plant FMU: one rule, checked once, used by the
//! native master ([`crate::cosim`]) and by the SSP system structure
//! ([`crate::export::ssp`]).
//!
//! ```text
//! plant output w[k_i]    → controller input y[i]    i = 1..n   (deflections measured)
//! controller output u[i] → plant input u[i]         i = 1..m   (actuator voltages)
//! ```
//!
//! k_i is the controller's Integer constant `measured_node[i]` (a design on stations
//! measures, say, nodes 5, 10, 15, 20 of a 20-element plant); a controller without
//! them measures the first n nodes, k_i = i, and then n must equal the plant's
//! number of deflection outputs. Both sides are found by
//! [`ModelDescription::indexed_variables`] with their causality; the wiring holds
//! when every k_i names a plant output, m = m' ≥ 1, n ≥ 1 and every wired variable
//! is Real.

use modeldescription::{BaseType, Causality, ModelDescription, ScalarVariable};

/// The wired variable pairs of a plant and a controller description.
#[derive(Debug, Clone)]
pub struct Coupling<'a> {
    /// `(plant w[i], controller y[i])`, i = 1..n.
    pub measurements: Vec<(&'a ScalarVariable, &'a ScalarVariable)>,
    /// `(controller u[i], plant u[i])`, i = 1..m.
    pub actuators: Vec<(&'a ScalarVariable, &'a ScalarVariable)>,
}

/// Why a controller cannot be wired to a plant.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "cannot wire the controller ({y} inputs y[i], {cu} outputs u[i]) to the plant \
     ({w} deflection outputs w[i], {pu} actuator inputs u[i]){detail}"
)]
pub struct CouplingError {
    /// Controller inputs `y[i]`.
    pub y: usize,
    /// Controller outputs `u[i]`.
    pub cu: usize,
    /// Plant outputs `w[i]`.
    pub w: usize,
    /// Plant inputs `u[i]`.
    pub pu: usize,
    /// The variable that is not Real, if that is the trouble (`: …`).
    pub detail: String,
}

impl<'a> Coupling<'a> {
    /// Wires `controller` to `plant` by the rule of the module doc.
    pub fn new(
        plant: &'a ModelDescription,
        controller: &'a ModelDescription,
    ) -> Result<Coupling<'a>, CouplingError> {
        let w = plant.indexed_variables("w", Causality::Output);
        let pu = plant.indexed_variables("u", Causality::Input);
        let y = controller.indexed_variables("y", Causality::Input);
        let cu = controller.indexed_variables("u", Causality::Output);
        let error = |detail: String| CouplingError {
            y: y.len(),
            cu: cu.len(),
            w: w.len(),
            pu: pu.len(),
            detail,
        };
        let nodes: Vec<Option<i32>> = controller
            .indexed_variables(fmu_controller::MEASURED_NODE, Causality::Local)
            .iter()
            .map(|v| match &v.var_type {
                modeldescription::VariableType::Integer(i) => i.start,
                _ => None,
            })
            .collect();
        if pu.len() != cu.len() || y.is_empty() || pu.is_empty() {
            return Err(error(String::new()));
        }
        let measured: Vec<&ScalarVariable> = if nodes.is_empty() {
            if w.len() != y.len() {
                return Err(error(String::new()));
            }
            w.clone()
        } else {
            if nodes.len() != y.len() {
                return Err(error(format!(
                    ": {} declares {} {}[i] for its {} inputs",
                    controller.model_name,
                    nodes.len(),
                    fmu_controller::MEASURED_NODE,
                    y.len()
                )));
            }
            nodes
                .iter()
                .enumerate()
                .map(|(i, k)| {
                    let found = k.and_then(|k| {
                        let name = format!("w[{k}]");
                        w.iter().copied().find(|v| v.name == name)
                    });
                    found.ok_or_else(|| {
                        error(format!(
                            ": the controller's input y[{}] measures plant node {} \
                             ({}[{}]), which the plant has no deflection output w[i] for",
                            i + 1,
                            k.map_or("?".to_string(), |k| k.to_string()),
                            fmu_controller::MEASURED_NODE,
                            i + 1
                        ))
                    })
                })
                .collect::<Result<_, _>>()?
        };
        let not_real = measured
            .iter()
            .chain(&pu)
            .map(|v| (v, &plant.model_name))
            .chain(y.iter().chain(&cu).map(|v| (v, &controller.model_name)))
            .find(|(v, _)| v.var_type.base_type() != BaseType::Real);
        if let Some((v, model)) = not_real {
            return Err(error(format!(": {model} `{}` is not Real", v.name)));
        }
        Ok(Coupling {
            measurements: measured.iter().copied().zip(y.iter().copied()).collect(),
            actuators: cu.iter().copied().zip(pu.iter().copied()).collect(),
        })
    }
}
