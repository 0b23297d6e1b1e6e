//! `smartbeam config`: prints the default configuration as commented TOML.
//!
//! The output is a valid config file: every key with its default value and a
//! comment on its meaning and unit; `smartbeam config > my.toml` is the usual
//! starting point for a custom beam or design.

/// Arguments of `smartbeam config` (none).
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `smartbeam config`: writes [`smartbeam::config::Config::default_toml`] to stdout.
pub fn run(_args: Args) -> anyhow::Result<()> {
    use std::io::Write;
    let text = smartbeam::config::Config::default_toml();
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()?;
    Ok(())
}
