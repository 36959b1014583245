//! Criterion benches of whole closed-loop runs at 1 kHz: the paper scenario
//! planned and simulated, and a batch of 1000 runs of 1000 ticks on 1 and on
//! 2 threads. (The controller step and one tick are in `benches/control.rs`.)
//!
//! Run with `cargo bench --bench closed_loop`; one group with, e.g.,
//! `cargo bench --bench closed_loop -- batch`. The batch speed-up needs both
//! cores free: on a machine shared with other work it is smaller.

use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use cspr::batch::{simulate_batch, BatchControl, ModelError, Run, Source};
use cspr::model::PoseVector;
use cspr::sim::{self, SimOptions};
use cspr::{CascadePd, Reference, Robot, SampledReference, Scenario};

fn scenario(c: &mut Criterion) {
    let robot = Robot::paper();
    let scenario = Scenario::paper();
    let pd = CascadePd::new(&robot, &scenario.controller).expect("controller");
    let mut g = c.benchmark_group("scenario");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("paper/plan", |b| {
        b.iter(|| black_box(&scenario).plan(&robot).expect("plan"))
    });
    for substeps in [1, 10] {
        g.bench_function(
            format!("paper/plan+simulate {substeps} substeps, log"),
            |b| {
                b.iter(|| {
                    let plan = black_box(&scenario).plan(&robot).expect("plan");
                    let o = SimOptions {
                        substeps,
                        ..Default::default()
                    };
                    sim::simulate(&robot, &plan, &pd, &o, None).expect("simulate")
                })
            },
        );
    }
    g.finish();
}

fn batch(c: &mut Criterion) {
    let robot = Robot::paper();
    let plan = Scenario::paper().plan(&robot).expect("paper plan");
    // The first second of the paper plan, sampled at 1 kHz: 1000 ticks a run.
    let samples = (0..1000).map(|k| plan.sample(k as f64 * 1e-3)).collect();
    let source = Source::Reference(Arc::new(
        SampledReference::new(1e-3, samples).expect("reference"),
    ));
    let runs: Vec<Run> = (0..1000)
        .map(|k| {
            let f = k as f64 / 1000.0;
            Run {
                source: source.clone(),
                model_error: ModelError {
                    mass: 0.2 * (f - 0.5),
                    inertia: 0.1 * (0.5 - f),
                    friction: 0.4 * (f - 0.5),
                },
                q0_offset: PoseVector::new(1e-3 * f, 0.0, -1e-3 * f, 0.0),
                ..Default::default()
            }
        })
        .collect();
    let mut g = c.benchmark_group("batch");
    g.sample_size(10).measurement_time(Duration::from_secs(15));
    for threads in [1, 2] {
        g.bench_function(format!("1000 runs x 1000 ticks/{threads} threads"), |b| {
            b.iter(|| {
                let out = simulate_batch(&robot, &runs, Some(threads), &BatchControl::default())
                    .expect("batch");
                assert!(out.iter().all(|o| matches!(o, Some(Ok(_)))));
                out
            })
        });
    }
    g.finish();
}

criterion_group!(benches, scenario, batch);
criterion_main!(benches);
