//! `smartbeam-fuzz`: random FMI 2.0 and FMI 3.0 call sequences against packaged FMUs.
//!
//! ```text
//! smartbeam-fuzz --fmu SmartBeamPlant.fmu --fmu SmartBeamController.fmu --trials 400
//! ```
//!
//! The FMUs are unpacked once; trial `k` (k = 0 … trials−1) runs with seed `seed + k` on
//! one of them, picked by the seed, so the trials split evenly among the FMUs given. An
//! FMU's `fmiVersion` decides the trial: [`trial`] (FMI 2.0) and [`trial3`] (FMI 3.0) say
//! what a trial does and which invariants it checks, [`common`] holds what both share.
//! Trials run in batches, each batch in a child process (this same binary, `--child`),
//! `--jobs` children at a time: a crash (the child dies on a signal) or a hang (no answer within
//! `--timeout` seconds, the child is killed) is a failure of the trial the child was
//! running, which it announced on its stdout before starting it, so the report names the
//! seed. Rerun one trial with `--seed SEED --trials 1`.
//!
//! The last line of the output is a JSON summary: trials, calls, failures, seconds and
//! calls per second. The exit status is 1 if anything failed.
//!
//! Like `fmi2`, whose harness it is, this crate does not forbid `unsafe` code: it calls
//! the FMUs' C functions with deliberately wrong sequences and arguments (null and
//! dangling handles among them), which no safe wrapper would let through.

mod common;
mod target;
mod trial;
mod trial3;

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use clap::Parser;

use target::Loaded;

/// Random FMI 2.0 and 3.0 call sequences against packaged FMUs (see the crate doc).
#[derive(Debug, Parser)]
#[command(name = "smartbeam-fuzz")]
struct Args {
    /// An FMU archive to fuzz (give one or more).
    #[arg(long = "fmu", required = true)]
    fmus: Vec<PathBuf>,
    /// Number of trials.
    #[arg(long, default_value_t = 200)]
    trials: u64,
    /// Seed of the first trial (trial k uses seed + k).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// FMI calls per trial.
    #[arg(long, default_value_t = 150)]
    calls: usize,
    /// Trials per child process.
    #[arg(long, default_value_t = 25)]
    batch: u64,
    /// Child processes at a time.
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// Seconds a batch may take before it counts as hung.
    #[arg(long, default_value_t = 60)]
    timeout: u64,
    /// Internal: run the trials in this process, the FMUs already unpacked in `--fmu`.
    #[arg(long, hide = true)]
    child: bool,
}

/// A child's per-trial messages on stdout (one line each).
const START: &str = "trial";
const FAIL: &str = "failure";
const DONE: &str = "done";

fn main() {
    let args = Args::parse();
    if args.child {
        std::process::exit(child(&args));
    }
    std::process::exit(parent(&args));
}

/// Runs trials seed .. seed + trials on the unpacked FMUs in `args.fmus`, announcing each.
fn child(args: &Args) -> i32 {
    let targets: Vec<Loaded> = match args.fmus.iter().map(|d| Loaded::load(d)).collect() {
        Ok(t) => t,
        Err(e) => {
            println!("{FAIL} {} load {e}", args.seed);
            return 2;
        }
    };
    let out = std::io::stdout();
    let mut calls = 0;
    for s in args.seed..args.seed + args.trials {
        let _ = writeln!(out.lock(), "{START} {s}");
        let o = run_trial(&targets, s, args.calls);
        calls += o.calls;
        for f in o.failures {
            let _ = writeln!(
                out.lock(),
                "{FAIL} {} {} call {}: {}",
                f.seed,
                f.fmu,
                f.call,
                f.what.replace('\n', " ")
            );
        }
    }
    let _ = writeln!(out.lock(), "{DONE} {calls}");
    0
}

/// Trial `seed` on the FMU the seed picks (a SplitMix64 hash of the seed, independent of
/// the trial's own random stream).
fn run_trial(targets: &[Loaded], seed: u64, calls: usize) -> common::Outcome {
    let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    match &targets[(z % targets.len() as u64) as usize] {
        Loaded::V2(t) => trial::run(std::slice::from_ref(&**t), seed, calls),
        Loaded::V3(t) => trial3::run(t, seed, calls),
    }
}

/// What one batch reported.
struct Batch {
    calls: u64,
    failures: Vec<String>,
}

/// Runs one batch in a child process and watches it.
fn run_batch(exe: &PathBuf, dirs: &[PathBuf], args: &Args, first: u64, n: u64) -> Batch {
    let mut cmd = Command::new(exe);
    cmd.arg("--child")
        .args(["--seed", &first.to_string(), "--trials", &n.to_string()])
        .args(["--calls", &args.calls.to_string()]);
    for d in dirs {
        cmd.arg("--fmu").arg(d);
    }
    let mut child = match cmd.stdout(Stdio::piped()).stderr(Stdio::null()).spawn() {
        Ok(c) => c,
        Err(e) => {
            return Batch {
                calls: 0,
                failures: vec![format!(
                    "trials {first}..{}: cannot start a child: {e}",
                    first + n
                )],
            }
        }
    };
    let stdout = child.stdout.take().expect("piped");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let deadline = Instant::now() + Duration::from_secs(args.timeout);
    let mut current: Option<u64> = None;
    let mut batch = Batch {
        calls: 0,
        failures: Vec::new(),
    };
    let mut done = false;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left) {
            Ok(line) => {
                if let Some(s) = line.strip_prefix(START) {
                    current = s.trim().parse().ok();
                } else if let Some(f) = line.strip_prefix(FAIL) {
                    batch.failures.push(format!("seed{f}"));
                } else if let Some(c) = line.strip_prefix(DONE) {
                    batch.calls = c.trim().parse().unwrap_or(0);
                    done = true;
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let _ = child.kill();
                let _ = child.wait();
                batch.failures.push(format!(
                    "seed {}: hang: the batch did not finish within {} s (killed)",
                    current.map_or("?".into(), |s| s.to_string()),
                    args.timeout
                ));
                return batch;
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    let status = child.wait();
    if !done {
        let how = match status {
            Ok(s) => {
                use std::os::unix::process::ExitStatusExt;
                match s.signal() {
                    Some(sig) => format!("crash: killed by signal {sig}"),
                    None => format!("crash: exited with {s} before finishing"),
                }
            }
            Err(e) => format!("crash: {e}"),
        };
        batch.failures.push(format!(
            "seed {}: {how}",
            current.map_or("?".into(), |s| s.to_string())
        ));
    }
    batch
}

fn parent(args: &Args) -> i32 {
    let t0 = Instant::now();
    let scratch = std::env::temp_dir().join(format!("smartbeam-fuzz-{}", std::process::id()));
    let mut dirs = Vec::new();
    for (k, f) in args.fmus.iter().enumerate() {
        match target::unpack(f, &scratch.join(k.to_string())) {
            Ok(d) => dirs.push(d),
            Err(e) => {
                eprintln!("smartbeam-fuzz: {e}");
                let _ = std::fs::remove_dir_all(&scratch);
                return 2;
            }
        }
    }
    // Load once here too: a broken FMU is reported once, not per batch.
    for d in &dirs {
        if let Err(e) = Loaded::load(d) {
            eprintln!("smartbeam-fuzz: {e}");
            let _ = std::fs::remove_dir_all(&scratch);
            return 2;
        }
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("smartbeam-fuzz: cannot find my own executable: {e}");
            return 2;
        }
    };
    let batch = args.batch.max(1);
    let starts: Vec<u64> = (0..args.trials).step_by(batch as usize).collect();
    let (tx, rx) = mpsc::channel();
    let next = std::sync::Mutex::new(starts.into_iter());
    std::thread::scope(|s| {
        for _ in 0..args.jobs.max(1) {
            let tx = tx.clone();
            let (next, dirs, exe) = (&next, &dirs, &exe);
            s.spawn(move || {
                while let Some(k) = next.lock().ok().and_then(|mut it| it.next()) {
                    let n = batch.min(args.trials - k);
                    let _ = tx.send(run_batch(exe, dirs, args, args.seed + k, n));
                }
            });
        }
    });
    drop(tx);
    let (mut calls, mut failures) = (0u64, Vec::new());
    for b in rx {
        calls += b.calls;
        failures.extend(b.failures);
    }
    let _ = std::fs::remove_dir_all(&scratch);
    let secs = t0.elapsed().as_secs_f64();
    for f in &failures {
        println!("FAIL {f}");
    }
    println!(
        "smartbeam-fuzz: {} FMUs, {} trials (seeds {}..{}), {calls} calls in {secs:.1} s \
         ({:.0} calls/s), {} failures",
        args.fmus.len(),
        args.trials,
        args.seed,
        args.seed + args.trials,
        calls as f64 / secs,
        failures.len()
    );
    println!(
        "{}",
        serde_json::json!({
            "trials": args.trials,
            "calls": calls,
            "failures": failures.len(),
            "seconds": secs,
            "calls_per_second": calls as f64 / secs,
            "first_seed": args.seed,
        })
    );
    i32::from(!failures.is_empty())
}
