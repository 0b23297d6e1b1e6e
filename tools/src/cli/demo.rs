//! `smartbeam demo` (not yet implemented).

/// Arguments of `smartbeam demo`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `smartbeam demo`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`smartbeam demo` is not implemented yet")
}
