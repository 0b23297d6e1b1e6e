//! `fmu-controller`: LTI controller runtime and the controller FMU.
