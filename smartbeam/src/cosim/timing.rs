//! Timers of the master loop: the exchange alone and one FMU's bare doStep, which
//! split a co-simulation step into the FMUs' stepping and the master's overhead.

use std::path::Path;
use std::time::Instant;

use super::master::start;
use super::record::InMemory;
use super::{open_fmu, run_loop, CosimError, CosimSpec};
use fmi2::import::LogSink;

/// Wall-clock seconds per communication point of the loop of [`run`](super::run) with the
/// `fmi2DoStep` calls left out: every get/set exchange between the FMUs (and the
/// master's bookkeeping around it) at the same N + 1 points, on the same two
/// instances, without advancing them. With [`bare_do_step_seconds`] of both FMUs it
/// splits a step of [`run`](super::run) into the FMUs' stepping and the exchange.
pub fn exchange_only_seconds(spec: &CosimSpec) -> Result<f64, CosimError> {
    let (_, rows, loop_seconds) = run_loop(spec, false, &mut InMemory::default())?;
    Ok(loop_seconds / rows.max(1) as f64)
}

/// Wall-clock seconds per `fmi2DoStep` of one FMU stepped alone (inputs at
/// their start values) for `n` steps of size `h`: the floor the master's own
/// per-step overhead is compared against.
pub fn bare_do_step_seconds(fmu: &Path, h: f64, n: usize) -> Result<f64, CosimError> {
    let f = open_fmu(fmu)?;
    let mut s = f.instantiate("bench", LogSink::default())?;
    start(&mut *s, 0.0, &[])?;
    let began = Instant::now();
    for k in 0..n {
        s.do_step(k as f64 * h, h)?;
    }
    let per = began.elapsed().as_secs_f64() / n.max(1) as f64;
    s.terminate()?;
    Ok(per)
}
