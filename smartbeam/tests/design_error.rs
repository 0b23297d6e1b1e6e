//! The design stage's errors: a beam-model error keeps its one prefix.

#[test]
fn the_beam_model_prefix_is_not_doubled() {
    let e = smartbeam::design::DesignError::from(fmu_plant::ModelError::NotPositiveDefinite {
        name: "M",
    });
    assert_eq!(
        e.to_string(),
        "beam model: matrix `M` is not positive definite"
    );
}
