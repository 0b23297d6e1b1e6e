//! `fmi2`: the FMI 2.0 Co-Simulation C-ABI layer shared by the plant and controller FMUs.
