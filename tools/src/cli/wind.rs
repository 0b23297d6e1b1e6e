//! `smartbeam wind` (not yet implemented).

/// Arguments of `smartbeam wind`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `smartbeam wind`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`smartbeam wind` is not implemented yet")
}
