//! The `smartbeam robust` workflow as one library call, [`run`]: the
//! uncertain plant, μ-analysis and sampled check of a controller, optionally
//! D-K iteration and balanced truncation with a fresh analysis of every
//! delivered controller. The CLI only parses, calls and prints; the demo can
//! call [`robust_controller`] for the reduced D-K controller.
//!
//! Progress goes to a [`RobustObserver`] (the CLI draws indicatif bars from
//! it); cancellation is an [`AtomicBool`] checked between grid points and
//! iterations. On cancellation [`run`] returns [`RobustError::Cancelled`]
//! and nothing of the interrupted stage, except that with
//! [`RobustRequest::keep_best_on_interrupt`] an interrupted D-K iteration
//! returns the best controller of its finished iterations (not analysed).

use std::sync::atomic::{AtomicBool, Ordering};

use fmu_plant::BeamConfig;
use lti::mu::{MuOptions, SweepControl};
use lti::reduction::{Reduced, Target};
use lti::statespace::StateSpace;

use super::analysis::{analysis_mu_options, analysis_ticks, analyze, nominal_norm, sample_check};
use super::analysis::{RobustReport, SampleCheck};
use super::lft::{build, UncertainPlant};
use super::{RobustError, UncertaintyConfig};
use crate::design::{ControlConfig, GeneralizedPlant};
use lti::musyn::{dk_iteration, DkObserver, DkOptions, DkResult};

/// What to run besides the analysis of the starting controller.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RobustRequest {
    /// Run the D-K iteration.
    pub dk: bool,
    /// Reduce the final (D-K or given) controller by balanced truncation.
    pub reduce: Option<Target>,
    /// On cancellation during D-K, return the best controller so far.
    pub keep_best_on_interrupt: bool,
}

/// Progress reports of [`run`]; every method has a do-nothing default.
pub trait RobustObserver: DkObserver {
    /// A stage starts; `ticks` calls of [`RobustObserver::tick`] will follow
    /// (0 for a stage without a count).
    fn stage(&self, _name: &str, _ticks: u64) {}
    /// One unit of the current stage is done.
    fn tick(&self) {}
}

/// An observer that ignores everything.
pub struct Silent;
impl DkObserver for Silent {}
impl RobustObserver for Silent {}

/// The D-K part of a run.
#[derive(Debug, Clone)]
pub struct DkOutcome {
    /// The iteration's result (the best controller and every iteration).
    pub result: DkResult,
    /// Fresh μ-analysis of the D-K controller (None if interrupted).
    pub report: Option<RobustReport>,
    /// Sampled check of the D-K controller (None if interrupted).
    pub samples: Option<SampleCheck>,
    /// True if the iteration was cut short by cancellation.
    pub interrupted: bool,
}

/// The reduction part of a run.
#[derive(Debug, Clone)]
pub struct ReducedOutcome {
    /// The truncation.
    pub reduction: Reduced,
    /// Order of the controller that was reduced.
    pub full_order: usize,
    /// The actual ‖K − K_r‖∞.
    pub error: f64,
    /// Whether the reduced controller stabilizes the nominal plant.
    pub nominally_stable: bool,
    /// Nominal weighted performance of the reduced and full controllers.
    pub nominal_perf: f64,
    /// Nominal weighted performance of the full controller.
    pub nominal_perf_full: f64,
    /// Fresh μ-analysis of the reduced loop (None when unstable).
    pub report: Option<RobustReport>,
    /// Sampled check of the reduced controller (None when unstable).
    pub samples: Option<SampleCheck>,
}

/// Everything a run computed.
#[derive(Debug, Clone)]
pub struct RobustRun {
    /// The uncertain plant.
    pub uncertain: UncertainPlant,
    /// The μ grid \[Hz\].
    pub grid_hz: Vec<f64>,
    /// The analysed starting controller.
    pub controller: StateSpace,
    /// Its μ-analysis.
    pub report: RobustReport,
    /// Its sampled check.
    pub samples: SampleCheck,
    /// D-K iteration, if requested.
    pub dk: Option<DkOutcome>,
    /// Reduction, if requested (not when D-K was interrupted).
    pub reduced: Option<ReducedOutcome>,
    /// Wall seconds per stage, in order (where the run's time went).
    pub timing: Vec<(String, f64)>,
}

/// Wall-clock time of each stage of a run.
#[derive(Default)]
struct StageTimes(std::cell::RefCell<Vec<(String, f64)>>);

impl StageTimes {
    fn time<T>(&self, name: &str, f: impl FnOnce() -> T) -> T {
        let t = std::time::Instant::now();
        let out = f();
        self.0
            .borrow_mut()
            .push((name.to_string(), t.elapsed().as_secs_f64()));
        out
    }
    fn take(&self) -> Vec<(String, f64)> {
        self.0.take()
    }
}

/// The H∞ controller of the configured design (the default starting point).
pub fn hinf_controller(
    beam: &BeamConfig,
    control: &ControlConfig,
) -> Result<StateSpace, RobustError> {
    let b = fmu_plant::Beam::from_config(beam).map_err(|source| RobustError::Model {
        context: "nominal".into(),
        source,
    })?;
    let m = control.beam_realization(&b)?;
    let w = control.weights_for(&m)?;
    let p = GeneralizedPlant::build(&m, &w);
    Ok(crate::design::synthesize_plant(&p, control.gamma_tol, &control.freq_grid_hz())?.controller)
}

struct Ticks;
impl Ticks {
    fn control<'b>(
        &'b self,
        tick: &'b (dyn Fn() + Sync),
        cancel: &'b AtomicBool,
    ) -> SweepControl<'b> {
        SweepControl {
            progress: Some(tick),
            cancel: Some(cancel),
        }
    }
}

fn cancelled(cancel: &AtomicBool) -> Result<(), RobustError> {
    if cancel.load(Ordering::Relaxed) {
        Err(RobustError::Cancelled)
    } else {
        Ok(())
    }
}

/// Runs the robust workflow (see the module doc). `controller` defaults to
/// the configured H∞ design.
pub fn run(
    beam: &BeamConfig,
    control: &ControlConfig,
    uncertainty: &UncertaintyConfig,
    controller: Option<StateSpace>,
    request: &RobustRequest,
    observer: &dyn RobustObserver,
    cancel: &AtomicBool,
) -> Result<RobustRun, RobustError> {
    let times = StageTimes::default();
    let up = times.time("uncertain plant", || build(beam, control, uncertainty))?;
    let k = match controller {
        Some(k) => k,
        None => {
            observer.stage("H-inf synthesis", 0);
            times.time("H-inf synthesis", || hinf_controller(beam, control))?
        }
    };
    let b = fmu_plant::Beam::from_config(beam).map_err(|source| RobustError::Model {
        context: "nominal".into(),
        source,
    })?;
    let grid = uncertainty.mu_grid_hz(&b.modes().frequencies_hz);
    let mu_opts = analysis_mu_options();
    let ticks = Ticks;
    let tick = || observer.tick();
    let analyse =
        |name: &str, k: &StateSpace| -> Result<(RobustReport, SampleCheck), RobustError> {
            observer.stage(&format!("mu analysis ({name})"), analysis_ticks(grid.len()));
            let rep = times.time(&format!("mu analysis ({name})"), || {
                analyze(&up, k, &grid, &mu_opts, &ticks.control(&tick, cancel))
            })?;
            cancelled(cancel)?;
            observer.stage(&format!("sampled check ({name})"), 0);
            let s = times.time(&format!("sampled check ({name})"), || {
                sample_check(beam, control, &up, k, uncertainty.samples, uncertainty.seed)
            })?;
            Ok((rep, s))
        };
    let (report, samples) = analyse("H-inf", &k)?;
    let mut final_k = k.clone();
    let mut dk_out = None;
    if request.dk {
        let dko = dk_options(uncertainty, control, &grid);
        observer.stage("D-K iteration", uncertainty.dk.max_iterations as u64 + 1);
        let dk = times.time("D-K iteration", || {
            dk_iteration(
                &up.lft,
                &k,
                &dko,
                observer,
                cancel,
                request.keep_best_on_interrupt,
            )
        })?;
        if dk.interrupted {
            return Ok(RobustRun {
                uncertain: up,
                grid_hz: grid,
                controller: k,
                report,
                samples,
                dk: Some(DkOutcome {
                    result: dk.result,
                    report: None,
                    samples: None,
                    interrupted: true,
                }),
                reduced: None,
                timing: times.take(),
            });
        }
        let (rdk, sdk) = analyse("D-K", &dk.result.controller)?;
        final_k = dk.result.controller.clone();
        dk_out = Some(DkOutcome {
            result: dk.result,
            report: Some(rdk),
            samples: Some(sdk),
            interrupted: false,
        });
    }
    let reduced = match request.reduce {
        Some(target) => Some(reduce(&up, &final_k, target, &times, |k| {
            analyse("reduced", k)
        })?),
        None => None,
    };
    Ok(RobustRun {
        uncertain: up,
        grid_hz: grid,
        controller: k,
        report,
        samples,
        dk: dk_out,
        reduced,
        timing: times.take(),
    })
}

/// `k` itself as its own "reduction" (nothing discarded: error bound 0),
/// with its Hankel singular values and unstable count for the report.
fn keep_whole(k: &StateSpace) -> Result<Reduced, RobustError> {
    let (_, gu) = lti::reduction::stable_unstable_split(k)?;
    Ok(Reduced {
        system: k.clone(),
        hankel_singular_values: lti::reduction::hankel_singular_values(k)?,
        unstable: gu.nstates(),
        stable_order: k.nstates() - gu.nstates(),
        error_bound: 0.0,
    })
}

/// Balanced truncation of `k` with the actual error, the nominal loop and a
/// fresh analysis and sampled check (by `analyse`) of the reduced loop when it
/// is stable.
fn reduce(
    up: &UncertainPlant,
    k: &StateSpace,
    target: Target,
    times: &StageTimes,
    analyse: impl Fn(&StateSpace) -> Result<(RobustReport, SampleCheck), RobustError>,
) -> Result<ReducedOutcome, RobustError> {
    let (red, stable, norm, norm_full, error) = times.time("reduction", || {
        // A diagonal power-of-two similarity first (same transfer function): the
        // fitted D-K scalings leave controller states that differ by orders of
        // magnitude, on which the Lyapunov solver's Schur iteration can stall.
        let kb = k.balance().0;
        // A controller already within the order asked for (D-K can keep the
        // H∞ start) is kept whole, exactly.
        let (red, error) = match target {
            Target::Order(n) if n >= kb.nstates() => (keep_whole(k)?, 0.0),
            t => {
                let red = lti::reduction::balanced_truncation(&kb, t)?;
                // Only the stable part is truncated: the error is that of the
                // stable parts (a D-K controller can be unstable).
                let error = lti::reduction::truncation_error(&kb, &red).unwrap_or(f64::NAN);
                (red, error)
            }
        };
        let (stable, norm) = nominal_norm(up, &red.system)?;
        let (_, norm_full) = nominal_norm(up, k)?;
        Ok::<_, RobustError>((red, stable, norm, norm_full, error))
    })?;
    let (report, samples) = match stable {
        true => {
            let (r, s) = analyse(&red.system)?;
            (Some(r), Some(s))
        }
        false => (None, None),
    };
    Ok(ReducedOutcome {
        full_order: k.nstates(),
        reduction: red,
        error,
        nominally_stable: stable,
        nominal_perf: norm,
        nominal_perf_full: norm_full,
        report,
        samples,
    })
}

/// The robust controller for deployment: D-K iteration from the H∞ design,
/// then balanced truncation to `order` states (the reduced loop's μ is
/// analysed by [`run`] when the report is wanted; this returns the
/// controller alone).
pub fn robust_controller(
    beam: &BeamConfig,
    control: &ControlConfig,
    uncertainty: &UncertaintyConfig,
    order: usize,
    cancel: &AtomicBool,
) -> Result<StateSpace, RobustError> {
    let up = build(beam, control, uncertainty)?;
    let k0 = hinf_controller(beam, control)?;
    let b = fmu_plant::Beam::from_config(beam).map_err(|source| RobustError::Model {
        context: "nominal".into(),
        source,
    })?;
    let grid = uncertainty.mu_grid_hz(&b.modes().frequencies_hz);
    let dko = dk_options(uncertainty, control, &grid);
    let dk = dk_iteration(&up.lft, &k0, &dko, &Silent, cancel, false)?;
    let k = dk.result.controller.balance().0;
    Ok(lti::reduction::balanced_truncation(&k, Target::Order(order))?.system)
}

/// The D-K options of the `[uncertainty.dk]` section on the μ grid `grid_hz` (one
/// place for `robust::run` and `robust_controller`).
fn dk_options(
    uncertainty: &UncertaintyConfig,
    control: &ControlConfig,
    grid_hz: &[f64],
) -> DkOptions {
    DkOptions {
        max_iterations: uncertainty.dk.max_iterations,
        fit_order: uncertainty.dk.fit_order,
        d_step: uncertainty.dk.d_step,
        g_fit_order: uncertainty.dk.g_fit_order,
        min_improvement: uncertainty.dk.min_improvement,
        patience: uncertainty.dk.patience,
        omega: grid_hz
            .iter()
            .map(|f| 2.0 * std::f64::consts::PI * f)
            .collect(),
        gamma_tol: control.gamma_tol.max(1e-3),
        // The D-step's sweeps: the default upper-bound search, one pass (the
        // D-K computes no lower bounds).
        mu: MuOptions {
            two_pass: false,
            ..Default::default()
        },
    }
}
