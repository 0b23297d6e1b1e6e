//! The wiring of the controller FMU to the plant FMU: the nodes a controller declares,
//! and the refusals when they do not fit the plant.

use fmi2::Model;
use modeldescription::ModelDescription;
use nalgebra::DMatrix;
use smartbeam::coupling::Coupling;

fn plant(elements: usize) -> ModelDescription {
    let c = fmu_plant::BeamConfig {
        elements,
        ..Default::default()
    };
    fmu_plant::fmu::PlantFmu::from_config(c)
        .unwrap()
        .description()
        .clone()
}

/// A static-gain controller with 4 actuators and `ny` inputs measuring `nodes`.
fn controller(ny: usize, nodes: Option<Vec<usize>>) -> ModelDescription {
    let k = lti::statespace::StateSpace {
        a: DMatrix::zeros(0, 0),
        b: DMatrix::zeros(0, ny),
        c: DMatrix::zeros(4, 0),
        d: DMatrix::from_element(4, ny, 1.0),
    };
    let provenance = fmu_controller::Provenance::new(
        "test",
        None,
        0,
        String::new(),
        1e-3,
        String::new(),
        serde_json::Map::new(),
    );
    let mut f = fmu_controller::ControllerFile::new(&k, 10.0, provenance).unwrap();
    if let Some(n) = nodes {
        f.set_measured_nodes(n).unwrap();
    }
    fmu_controller::fmu::model_description(&f).unwrap()
}

fn wired(p: &ModelDescription, c: &ModelDescription) -> Result<Vec<(String, String)>, String> {
    Coupling::new(p, c)
        .map(|k| {
            k.measurements
                .iter()
                .map(|(w, y)| (w.name.clone(), y.name.clone()))
                .collect()
        })
        .map_err(|e| e.to_string())
}

#[test]
fn inputs_read_the_nodes_the_controller_declares() {
    let (p8, p4) = (plant(8), plant(4));
    let c = controller(4, Some(vec![2, 4, 6, 8]));
    let pairs = wired(&p8, &c).unwrap();
    let want: Vec<(String, String)> = [(2, 1), (4, 2), (6, 3), (8, 4)]
        .iter()
        .map(|(w, y)| (format!("w[{w}]"), format!("y[{y}]")))
        .collect();
    assert_eq!(pairs, want);
    // The same controller on a 4-element plant: node 6 does not exist there.
    let e = wired(&p4, &c).unwrap_err();
    assert!(e.contains("y[3] measures plant node 6"), "{e}");
    // Without the constants input i reads node i, and the counts must agree.
    let first = controller(4, Some(vec![1, 2, 3, 4]));
    assert!(first
        .model_variables
        .iter()
        .all(|v| !v.name.starts_with("measured_node")));
    assert_eq!(wired(&p4, &first).unwrap()[3].0, "w[4]");
    let e = wired(&p8, &first).unwrap_err();
    assert!(
        e.contains("4 inputs y[i]") && e.contains("8 deflection outputs"),
        "{e}"
    );
}
