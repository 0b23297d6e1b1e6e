//! μ bounds over a frequency grid.
//!
//! At each grid frequency ω the bounds of `M(jω) = C (jωI − A)⁻¹ B + D` are
//! computed. The grid is cut into [`MuOptions::segments`] contiguous runs,
//! solved in parallel; the cut does not follow the thread count, because a
//! warm start's result depends on where its run began, and the bounds must
//! not change with the machine. Along a run each frequency's upper-bound
//! search starts from the previous frequency's D scalings (the optimal D is
//! continuous in ω away from the few frequencies where the active
//! constraints change; G starts at zero, see [`super::upper`]), which
//! leaves it only the warm smoothing stages to do. Near the peak of the
//! upper bound a cold start is also run and the better certificate kept, in
//! rounds until the peak point has had one, so a warm start dragged across a
//! sharp real-μ peak cannot inflate the number that gets reported.

use std::sync::atomic::{AtomicBool, Ordering};

use num_complex::Complex64;
use rayon::prelude::*;

use super::lower::mu_lower_hinted;
use super::structure::{BlockStructure, CMatrix, MuError};
use super::upper::{mu_upper, Scalings, UpperBound};
use super::MuOptions;
use crate::freqresp::FreqEvaluator;
use crate::statespace::StateSpace;

/// μ bounds of a state-space system `M(jω)` over a frequency grid.
#[derive(Debug, Clone, PartialEq)]
pub struct MuSweep {
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Lower bound per frequency.
    pub lower: Vec<f64>,
    /// Upper bound per frequency.
    pub upper: Vec<f64>,
    /// The upper-bound certificates per frequency (used by D-K iteration).
    pub scalings: Vec<Scalings>,
    /// Index of the largest upper bound.
    pub peak_index: usize,
    /// Worst-case perturbation: the Δ of the largest lower bound over the grid.
    pub worst_delta: CMatrix,
    /// Frequency (rad/s) of the worst-case perturbation.
    pub worst_omega: f64,
    /// Largest lower bound over the grid.
    pub worst_lower: f64,
    /// Upper-bound objective evaluations spent, summed over the grid.
    pub evaluations: usize,
}

impl MuSweep {
    /// Peak of the upper bound over the grid.
    pub fn peak_upper(&self) -> f64 {
        self.upper[self.peak_index]
    }
    /// Peak of the lower bound over the grid.
    pub fn peak_lower(&self) -> f64 {
        self.worst_lower
    }
}

/// Progress and cancellation hooks of a sweep.
#[derive(Default, Clone, Copy)]
pub struct SweepControl<'a> {
    /// Called once per finished grid point (from worker threads).
    pub progress: Option<&'a (dyn Fn() + Sync)>,
    /// When raised, the sweep stops at the next grid point with
    /// [`MuError::Cancelled`].
    pub cancel: Option<&'a AtomicBool>,
}

impl SweepControl<'_> {
    fn tick(&self) {
        if let Some(p) = self.progress {
            p();
        }
    }
    /// `Err(Cancelled)` once the flag is raised.
    pub fn check(&self) -> Result<(), MuError> {
        match self.cancel {
            Some(c) if c.load(Ordering::Relaxed) => Err(MuError::Cancelled),
            _ => Ok(()),
        }
    }
}

/// Frequency response `C (jωI − A)⁻¹ B + D` of a real state-space system at
/// one frequency ([`StateSpace::eval`]); an error names ω if it is a pole.
pub fn freq_response(sys: &StateSpace, omega: f64) -> Result<CMatrix, MuError> {
    sys.eval(Complex64::new(0.0, omega))
        .ok_or(MuError::SingularResolvent { omega })
}

/// [`freq_response`] at every frequency of `omega` (rad/s), in parallel, with
/// the Hessenberg reduction of [`FreqEvaluator`] done once for the grid.
pub fn freq_responses(sys: &StateSpace, omega: &[f64]) -> Result<Vec<CMatrix>, MuError> {
    let ev = FreqEvaluator::new(sys);
    omega
        .par_iter()
        .map(|&w| {
            ev.try_eval_at(Complex64::new(0.0, w))
                .ok_or(MuError::SingularResolvent { omega: w })
        })
        .collect()
}

fn check_grid(omega: &[f64]) -> Result<(), MuError> {
    if omega.is_empty() {
        return Err(MuError::BadGrid {
            reason: "empty".into(),
        });
    }
    if let Some(w) = omega.iter().find(|w| !w.is_finite()) {
        return Err(MuError::BadGrid {
            reason: format!("non-finite frequency {w}"),
        });
    }
    Ok(())
}

/// μ bounds of `M(jω)` for every ω of the grid (rad/s).
pub fn mu_sweep(
    sys: &StateSpace,
    s: &BlockStructure,
    omega: &[f64],
    opts: &MuOptions,
    ctl: &SweepControl<'_>,
) -> Result<MuSweep, MuError> {
    check_grid(omega)?;
    mu_sweep_responses(&freq_responses(sys, omega)?, omega, s, opts, ctl)
}

/// μ bounds of given matrices `responses[i] = M(jω_i)`.
pub fn mu_sweep_responses(
    responses: &[CMatrix],
    omega: &[f64],
    s: &BlockStructure,
    opts: &MuOptions,
    ctl: &SweepControl<'_>,
) -> Result<MuSweep, MuError> {
    check_grid(omega)?;
    if responses.len() != omega.len() {
        return Err(MuError::BadGrid {
            reason: format!(
                "{} responses for {} frequencies",
                responses.len(),
                omega.len()
            ),
        });
    }
    sweep_with(omega, &|i| Ok(responses[i].clone()), s, opts, ctl)
}

/// Progress ticks a sweep reports per grid point (forward and backward pass).
pub const TICKS_PER_POINT: u64 = 2;

type Point = (f64, UpperBound, f64, CMatrix, usize);

/// Index of the largest value (0 for an empty slice).
fn argmax(v: &[f64]) -> usize {
    (0..v.len())
        .max_by(|&a, &b| v[a].total_cmp(&v[b]))
        .unwrap_or(0)
}

fn sweep_with(
    omega: &[f64],
    response: &(dyn Fn(usize) -> Result<CMatrix, MuError> + Sync),
    s: &BlockStructure,
    opts: &MuOptions,
    ctl: &SweepControl<'_>,
) -> Result<MuSweep, MuError> {
    let idx: Vec<usize> = (0..omega.len()).collect();
    let chunk = omega.len().div_ceil(opts.segments.max(1));
    let runs: Vec<Result<Vec<Point>, MuError>> = idx
        .par_chunks(chunk.max(1))
        .map(|run| sweep_segment(run, omega, response, s, opts, ctl))
        .collect();
    let mut lower = Vec::with_capacity(omega.len());
    let mut upper = Vec::with_capacity(omega.len());
    let mut scalings = Vec::with_capacity(omega.len());
    let mut evaluations = 0;
    let mut worst = (0.0, CMatrix::zeros(0, 0), omega[0]);
    for run in runs {
        for (lb, ub, w, delta, ev) in run? {
            if lb > worst.0 {
                worst = (lb, delta, w);
            }
            lower.push(lb);
            upper.push(ub.value);
            evaluations += ev;
            scalings.push(ub.scalings);
        }
    }
    evaluations += cold_starts_near_peak(&mut upper, &mut scalings, response, s, opts, ctl)?;
    let peak_index = argmax(&upper);
    Ok(MuSweep {
        omega: omega.to_vec(),
        lower,
        upper,
        scalings,
        peak_index,
        worst_delta: worst.1,
        worst_omega: worst.2,
        worst_lower: worst.0,
        evaluations,
    })
}

/// One of the sweep's `opts.segments` contiguous runs `run` (indices into
/// `omega`): a forward pass (cold start at the run's first point, then each
/// point warm-started from its left neighbour) and a backward pass (warm from
/// the right neighbour's better certificate); each point keeps the better of
/// its two certificates, so a warm start that stalls after a sharp peak is
/// repaired from the other side. Then the lower bounds, each hinted by its
/// left neighbour's perturbation.
fn sweep_segment(
    run: &[usize],
    omega: &[f64],
    response: &(dyn Fn(usize) -> Result<CMatrix, MuError> + Sync),
    s: &BlockStructure,
    opts: &MuOptions,
    ctl: &SweepControl<'_>,
) -> Result<Vec<Point>, MuError> {
    let mut ms = Vec::with_capacity(run.len());
    let mut ups: Vec<UpperBound> = Vec::with_capacity(run.len());
    let mut evals = vec![0usize; run.len()];
    for (p, &i) in run.iter().enumerate() {
        ctl.check()?;
        let m = response(i)?;
        let ub = mu_upper(&m, s, opts, ups.last().map(|u| &u.scalings))?;
        evals[p] += ub.evaluations;
        ups.push(ub);
        ms.push(m);
        ctl.tick();
    }
    for p in (0..run.len()).rev() {
        ctl.check()?;
        if opts.two_pass && p + 1 < run.len() {
            let ub = mu_upper(&ms[p], s, opts, Some(&ups[p + 1].scalings))?;
            evals[p] += ub.evaluations;
            if ub.value < ups[p].value {
                ups[p] = ub;
            }
        }
        ctl.tick();
    }
    let mut out: Vec<Point> = Vec::with_capacity(run.len());
    for (p, ub) in ups.into_iter().enumerate() {
        ctl.check()?;
        if !opts.lower_bound {
            out.push((0.0, ub, omega[run[p]], CMatrix::zeros(0, 0), evals[p]));
            continue;
        }
        let hint = out.last().map(|pt| &pt.3).filter(|d| d.nrows() > 0);
        let lb = mu_lower_hinted(&ms[p], s, opts, hint)?;
        out.push((lb.value, ub, omega[run[p]], lb.delta, evals[p]));
    }
    Ok(out)
}

/// Cold starts near the peak of the swept `upper` bounds: the points within
/// 0.9 of the peak (at most `opts.cold_peak_points`), then again while the
/// peak point itself has not had one (a cold start can lower the peak point
/// below a neighbour that was outside the band, which then becomes the peak;
/// at most 4 rounds). A better cold bound replaces the point's bound and
/// scalings. Returns the evaluations spent.
fn cold_starts_near_peak(
    upper: &mut [f64],
    scalings: &mut [Scalings],
    response: &(dyn Fn(usize) -> Result<CMatrix, MuError> + Sync),
    s: &BlockStructure,
    opts: &MuOptions,
    ctl: &SweepControl<'_>,
) -> Result<usize, MuError> {
    let mut evaluations = 0;
    let mut tried = vec![false; upper.len()];
    for round in 0..4 {
        let peak_at = argmax(upper);
        if round > 0 && tried[peak_at] {
            break;
        }
        let peak = upper[peak_at];
        let mut near: Vec<usize> = (0..upper.len())
            .filter(|&i| !tried[i] && upper[i] >= 0.9 * peak)
            .collect();
        near.sort_by(|&a, &b| upper[b].total_cmp(&upper[a]));
        near.truncate(opts.cold_peak_points);
        let refined: Vec<Result<(usize, UpperBound), MuError>> = near
            .par_iter()
            .map(|&i| {
                ctl.check()?;
                Ok((i, mu_upper(&response(i)?, s, opts, None)?))
            })
            .collect();
        for r in refined {
            let (i, cold) = r?;
            tried[i] = true;
            evaluations += cold.evaluations;
            if cold.value < upper[i] {
                upper[i] = cold.value;
                scalings[i] = cold.scalings;
            }
        }
    }
    Ok(evaluations)
}
