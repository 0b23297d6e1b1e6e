//! `smartbeam model` (not yet implemented).

/// Arguments of `smartbeam model`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `smartbeam model`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`smartbeam model` is not implemented yet")
}
