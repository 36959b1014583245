//! Many closed-loop runs in parallel: Monte Carlo studies, parameter sweeps.
//!
//! A [`Run`] describes one [`simulate`](crate::sim::simulate) call and what it varies: the
//! reference ([`Source`]: a scenario or a sampled reference), the payload
//! masses of the scenario's objects, relative errors in the controller's
//! model ([`ModelError`]), the controller options (gains or their tuning,
//! modes), an offset of the initial pose, and the [`SimOptions`](crate::sim::SimOptions).
//! [`simulate_batch`] runs a list of them on a dedicated rayon pool of a
//! given size and returns one outcome per run, in input order.
//!
//! Every run is computed by one thread from its own inputs, and plans are
//! deterministic, so the results are bit-identical whatever the thread
//! count. A run's error is that run's outcome; it does not stop the batch.
//! A [`BatchControl`] lets another thread follow the progress (runs
//! finished) and cancel: runs not started when the flag is set are skipped,
//! runs under way finish.
//!
//! ```
//! use std::sync::Arc;
//! use cspr_core::batch::{simulate_batch, BatchControl, Run, Source};
//! use cspr_core::{RefSample, Robot, SampledReference};
//! use cspr_core::model::PoseVector;
//! let robot = Robot::paper();
//! let hold = RefSample { q: PoseVector::new(0.6, 0.6, 0.6, 0.0), ..Default::default() };
//! let source = Source::Reference(Arc::new(SampledReference::new(1e-3, vec![hold; 50]).unwrap()));
//! let runs: Vec<Run> = [0.0, 0.01]
//!     .iter()
//!     .map(|&dz| Run { source: source.clone(), q0_offset: PoseVector::new(0.0, 0.0, dz, 0.0), ..Default::default() })
//!     .collect();
//! let out = simulate_batch(&robot, &runs, Some(2), &BatchControl::default()).unwrap();
//! let err: Vec<f64> = out.iter().map(|o| o.as_ref().unwrap().as_ref().unwrap().summary.overall.max_error_z).collect();
//! assert!(err[0] < 1e-12 && (err[1] - 0.01).abs() < 1e-12);
//! ```
//!
//! [`lanes`] is the driver that advances four rigid runs at once, one per
//! SIMD lane.

pub mod lanes;
pub mod run;

pub use run::{ControllerSpec, ModelError, Outcome, PlantKind, Run, Source};

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::robot::Robot;
use crate::scenario::Scenario;
use crate::sim::SimResult;
use crate::trajectory::Plan;

/// Progress and cancellation of a running batch, shared with other threads.
#[derive(Debug, Default)]
pub struct BatchControl {
    cancel: AtomicBool,
    finished: AtomicUsize,
}

impl BatchControl {
    /// Asks the batch to stop: runs not yet started are skipped.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Whether [`BatchControl::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Runs finished so far (with a result or an error).
    pub fn finished(&self) -> usize {
        self.finished.load(Ordering::Relaxed)
    }
}

/// Runs `runs` on `robot` (the plant) in parallel on a pool of `threads`
/// threads (`None`: as many as the machine has), and returns one
/// [`Outcome`] per run, in input order: [`simulate_batch_with`] with SIMD
/// lanes.
pub fn simulate_batch(
    robot: &Robot,
    runs: &[Run],
    threads: Option<usize>,
    control: &BatchControl,
) -> Result<Vec<Outcome>> {
    simulate_batch_with(robot, runs, threads, control, true)
}

/// Runs `runs` on `robot` (the plant) in parallel on a pool of `threads`
/// threads (`None`: as many as the machine has), and returns one
/// [`Outcome`] per run, in input order.
///
/// With `lanes`, each thread advances four runs at once, one per SIMD
/// lane ([`crate::batch::lanes`]); without, one run at a time. The
/// outcomes are the same bit for bit. Lanes drive the rigid plant: the
/// runs on the elastic plant run each alone, beside the lanes.
///
/// Each distinct scenario (by `Arc`) is planned once, by the first run that
/// needs it. `control` counts the finished runs and carries the
/// cancellation flag; it is checked before each run starts.
///
/// Errors (of the batch, not of a run): `threads` = 0 or a pool that
/// cannot be started.
pub fn simulate_batch_with(
    robot: &Robot,
    runs: &[Run],
    threads: Option<usize>,
    control: &BatchControl,
    lanes: bool,
) -> Result<Vec<Outcome>> {
    let threads = match threads {
        Some(0) => return Err(Error::invalid("threads", 0, "must be >= 1")),
        Some(n) => {
            crate::error::check_at_most("threads", n, crate::limits::MAX_THREADS, "threads")?
        }
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    // The logs of a batch share one log limit; each run is interrupted
    // when the batch is cancelled.
    let logged = runs.iter().filter(|r| r.options.keep_log).count().max(1);
    let log_share = crate::limits::MAX_LOG_BYTES / logged;
    let cancelled = || control.is_cancelled();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("cspr-batch-{i}"))
        .build()
        .map_err(|e| Error::invalid("threads", threads, e.to_string()))?;
    // One plan slot per distinct scenario, filled by the first run that needs it.
    let mut scenarios: Vec<&Arc<Scenario>> = Vec::new();
    let slot: Vec<Option<usize>> = runs
        .iter()
        .map(|r| match &r.source {
            Source::Scenario(s) if r.uses_shared_plan(s) => Some(
                scenarios
                    .iter()
                    .position(|q| Arc::ptr_eq(q, s))
                    .unwrap_or_else(|| {
                        scenarios.push(s);
                        scenarios.len() - 1
                    }),
            ),
            _ => None,
        })
        .collect();
    let plans: Vec<OnceLock<Result<Plan>>> = scenarios.iter().map(|_| OnceLock::new()).collect();
    let shared =
        |slot: &Option<usize>| slot.map(|k| plans[k].get_or_init(|| scenarios[k].plan(robot)));
    // A run stopped by the batch's cancellation did not finish: it is
    // reported as not run, like the runs not started.
    let settle = |out: Result<SimResult>| {
        if matches!(out, Err(Error::Interrupted { .. })) && control.is_cancelled() {
            return None;
        }
        control.finished.fetch_add(1, Ordering::Relaxed);
        Some(out)
    };
    // One run alone, on the scalar path.
    let alone = |i: usize| {
        if control.is_cancelled() {
            return None;
        }
        let out = crate::interrupt::with_hook(&cancelled, || {
            crate::limits::with_log_limit(log_share, || {
                runs[i].simulate_with(robot, shared(&slot[i]))
            })
        });
        settle(out)
    };
    let outcomes = pool.install(|| {
        if !lanes {
            return (0..runs.len()).into_par_iter().map(alone).collect();
        }
        // Lanes advance the rigid plant only: the rigid runs go four at a
        // time, the elastic runs each alone, at the same time on the pool.
        let (rigid, elastic): (Vec<usize>, Vec<usize>) =
            (0..runs.len()).partition(|&i| runs[i].plant == PlantKind::Rigid);
        let chunk = crate::batch::lanes::chunk_len(rigid.len(), threads);
        let (in_lanes, elastic_out): (Vec<Vec<Outcome>>, Vec<Outcome>) = rayon::join(
            || {
                rigid
                    .par_chunks(chunk)
                    .map(|index| {
                        crate::interrupt::with_hook(&cancelled, || {
                            crate::batch::lanes::simulate_lanes(
                                robot,
                                index.len(),
                                |k| runs[index[k]].prepared(robot, shared(&slot[index[k]])),
                                log_share,
                                &cancelled,
                                &settle,
                            )
                        })
                    })
                    .collect()
            },
            || elastic.par_iter().map(|&i| alone(i)).collect(),
        );
        // Back in input order.
        let mut outcomes: Vec<Outcome> = (0..runs.len()).map(|_| None).collect();
        let placed = rigid.iter().zip(in_lanes.into_iter().flatten());
        for (&i, out) in placed.chain(elastic.iter().zip(elastic_out)) {
            outcomes[i] = out;
        }
        outcomes
    });
    Ok(outcomes)
}

#[cfg(test)]
mod tests;
