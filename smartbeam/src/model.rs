//! The `model.json` document of a beam: what `smartbeam model` and the demo write.
//!
//! # `model.json` (public format, version 1)
//! All matrices are row-major nested arrays in SI units; x = [q; q̇] with
//! q = [w₁, ψ₁, …, wₙ, ψₙ] on the free nodes (the clamped node 0 removed).
//!
//! | key | what |
//! |---|---|
//! | `format`, `version` | `"smartbeam-model"`, `1` |
//! | `M`, `K`, `D` | mass, stiffness, damping on q (2n × 2n) |
//! | `A`, `B`, `G`, `C`, `J` | Eq. 15–18/30: state matrix (4n × 4n), actuators per volt (4n × n_a), generalized nodal forces (4n × 2n), deflections (n × 4n), regulated outputs (n × 4n) |
//! | `B_wind`, `B_base` | input columns of the wind pressure \[Pa\] and the base acceleration [m/s²] (4n × 1) |
//! | `frequencies_hz` | undamped natural frequencies, ascending |
//! | `node_x` | free-node positions x₁…xₙ \[m\] |
//! | `plant` | the plant FMU's system `{A, B, C, D, inputs, outputs}` (see `fmu_plant::Beam::plant_system`) |
//! | `config` | the complete configuration that produced the file |
//!
//! The file is written atomically ([`crate::output::write_atomic`]), so a failed
//! run never leaves a half-written `model.json`.

use fmu_plant::Beam;
use lti::matrix_io::to_rows;
use serde_json::json;

/// Builds the `model.json` document for a configuration's beam.
pub fn model_json(config: &crate::config::Config, beam: &Beam) -> serde_json::Value {
    let ss = beam.state_space();
    let plant = beam.plant_system();
    json!({
        "format": "smartbeam-model",
        "version": 1,
        "M": to_rows(&beam.mass()),
        "K": to_rows(&beam.stiffness()),
        "D": to_rows(&beam.damping()),
        "A": to_rows(&ss.a),
        "B": to_rows(&ss.b),
        "G": to_rows(&ss.g),
        "C": to_rows(&ss.c),
        "J": to_rows(&ss.j),
        "B_wind": to_rows(&ss.b_wind),
        "B_base": to_rows(&ss.b_base),
        "frequencies_hz": beam.modes().frequencies_hz,
        "node_x": beam.node_positions(),
        "plant": {
            "A": to_rows(&plant.a),
            "B": to_rows(&plant.b),
            "C": to_rows(&plant.c),
            "D": to_rows(&plant.d),
            "inputs": beam.plant_input_names(),
            "outputs": beam.plant_output_names(),
        },
        "config": config,
    })
}
