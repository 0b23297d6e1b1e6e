//! `smartbeam robust` (not yet implemented).

/// Arguments of `smartbeam robust`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `smartbeam robust`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`smartbeam robust` is not implemented yet")
}
