//! `smartbeam config` (not yet implemented).

/// Arguments of `smartbeam config`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `smartbeam config`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`smartbeam config` is not implemented yet")
}
