//! The plant FMU: value-reference table and model hooks for the shared `fmi2` layer.
