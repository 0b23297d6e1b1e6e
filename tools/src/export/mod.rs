//! Packaging of the plant and controller as FMI 2.0 Co-Simulation `.fmu` archives.
