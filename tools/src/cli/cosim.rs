//! `smartbeam cosim` (not yet implemented).

/// Arguments of `smartbeam cosim`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `smartbeam cosim`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`smartbeam cosim` is not implemented yet")
}
