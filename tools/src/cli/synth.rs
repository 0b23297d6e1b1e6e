//! `smartbeam synth` (not yet implemented).

/// Arguments of `smartbeam synth`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `smartbeam synth`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`smartbeam synth` is not implemented yet")
}
