//! `smartbeam weights` (not yet implemented).

/// Arguments of `smartbeam weights`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `smartbeam weights`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`smartbeam weights` is not implemented yet")
}
