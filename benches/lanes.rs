//! SIMD lanes in `simulate_batch`, side by side in one build: 100 runs of
//! the paper scenario with random payloads (default substeps, no log), with
//! lanes (four runs per thread at once) and without (one run at a time),
//! on 1 and on 2 threads; and (group `lanes_model_errors`) 32 runs on one
//! thread with random payloads and random model errors of the controller
//! (mass, drum inertia and friction), so that every lane's controller has
//! its own model.
//!
//! ```text
//! cargo bench --bench lanes
//! CSPR_BENCH_CLOCK=cpu cargo bench --bench lanes
//! CSPR_BENCH_CLOCK=cpu cargo bench --bench lanes -- lanes_model_errors
//! ```
//!
//! With `CSPR_BENCH_CLOCK=cpu` the time is the process's CPU time (all its
//! threads: the work done, whatever else the machine runs); divide by the
//! threads for the time per core. The figures of docs/performance.md come
//! from `scripts/lanes_doc.py`, which runs this bench.

use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};

use cspr::batch::{simulate_batch_with, BatchControl, ModelError, Run, Source};
use cspr::{Robot, Scenario};

mod common;

/// 100 runs of the paper scenario, each object's mass drawn uniformly in
/// [0, 0.3] kg from a fixed generator.
fn runs() -> Vec<Run> {
    paper_runs(100, false)
}

/// `n` runs of the paper scenario, each object's mass drawn uniformly in
/// [0, 0.3] kg from a fixed generator; with `model_errors`, the
/// controller's mass, drum inertia and drum friction each off by a
/// fraction drawn uniformly in [-0.1, 0.1].
fn paper_runs(n: usize, model_errors: bool) -> Vec<Run> {
    let scenario = Arc::new(Scenario::paper());
    let objects = scenario
        .moves
        .iter()
        .filter(|m| m.payload.mass > 0.0)
        .count();
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let payloads = Some((0..objects).map(|_| 0.3 * uniform()).collect());
            let model_error = if model_errors {
                ModelError {
                    mass: 0.2 * uniform() - 0.1,
                    inertia: 0.2 * uniform() - 0.1,
                    friction: 0.2 * uniform() - 0.1,
                }
            } else {
                ModelError::NONE
            };
            Run {
                source: Source::Scenario(Arc::clone(&scenario)),
                payloads,
                model_error,
                ..Default::default()
            }
        })
        .collect()
}

fn lanes(c: &mut Criterion) {
    let robot = Robot::paper();
    let runs = runs();
    let cpu =
        cfg!(target_os = "linux") && std::env::var("CSPR_BENCH_CLOCK").is_ok_and(|v| v == "cpu");
    let mut g = c.benchmark_group("lanes");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    for threads in [1, 2] {
        for lanes in [true, false] {
            let name = format!("100 paper runs/{threads} threads/lanes={lanes}");
            let batch = || {
                let out = simulate_batch_with(
                    &robot,
                    &runs,
                    Some(threads),
                    &BatchControl::default(),
                    lanes,
                )
                .expect("batch");
                assert!(out.iter().all(|o| matches!(o, Some(Ok(_)))));
                out
            };
            g.bench_function(name, |b| b.iter_custom(|iters| timed(iters, cpu, &batch)));
        }
    }
    g.finish();
}

/// 32 runs with payloads and model errors on one thread, with lanes and
/// without.
fn lanes_model_errors(c: &mut Criterion) {
    let robot = Robot::paper();
    let runs = paper_runs(32, true);
    let cpu =
        cfg!(target_os = "linux") && std::env::var("CSPR_BENCH_CLOCK").is_ok_and(|v| v == "cpu");
    let mut g = c.benchmark_group("lanes_model_errors");
    g.sample_size(10).measurement_time(Duration::from_secs(15));
    for lanes in [true, false] {
        let batch = || {
            let out = simulate_batch_with(&robot, &runs, Some(1), &BatchControl::default(), lanes)
                .expect("batch");
            assert!(out.iter().all(|o| matches!(o, Some(Ok(_)))));
            out
        };
        g.bench_function(format!("32 paper runs/1 thread/lanes={lanes}"), |b| {
            b.iter_custom(|iters| timed(iters, cpu, &batch))
        });
    }
    g.finish();
}

/// The time of `iters` calls of `f`: CPU time of the process when `cpu`,
/// else wall time.
fn timed<T>(iters: u64, cpu: bool, f: &dyn Fn() -> T) -> Duration {
    let (wall, start_cpu) = (Instant::now(), process_cpu());
    for _ in 0..iters {
        std::hint::black_box(f());
    }
    if cpu {
        process_cpu() - start_cpu
    } else {
        wall.elapsed()
    }
}

#[cfg(target_os = "linux")]
fn process_cpu() -> Duration {
    common::process_cpu_time()
}

#[cfg(not(target_os = "linux"))]
fn process_cpu() -> Duration {
    Duration::ZERO
}

criterion_group!(benches, lanes, lanes_model_errors);
criterion_main!(benches);
