//! Compiles the importer's C-variadic logger (`csrc/host_logger.c`, see `src/host.rs`):
//! stable Rust can call a variadic C function but not define one.
//! Only with the `import` feature: the FMU libraries have no importer side.
fn main() {
    #[cfg(feature = "import")]
    {
        println!("cargo:rerun-if-changed=csrc/host_logger.c");
        cc::Build::new()
            .file("csrc/host_logger.c")
            .warnings(true)
            .compile("smartbeam_fmi2_host_logger");
    }
}
