//! `smartbeam export` (not yet implemented).

/// Arguments of `smartbeam export`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `smartbeam export`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`smartbeam export` is not implemented yet")
}
