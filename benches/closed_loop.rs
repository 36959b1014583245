//! Criterion benches of the closed loop at 1 kHz: the controller step, one
//! tick (controller plus plant) with 1 and 10 RK4 substeps, the paper
//! scenario planned and simulated, and a batch of 1000 runs of 1000 ticks
//! on 1 and on 2 threads.
//!
//! Run with `cargo bench --bench closed_loop`; one group with, e.g.,
//! `cargo bench --bench closed_loop -- tick`.

use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use cspr::batch::{simulate_batch, BatchControl, ModelError, Run, Source};
use cspr::nalgebra::Vector4;
use cspr::sim::{self, SimOptions};
use cspr::{
    CascadePd, ControlLoop, ControllerConfig, Plan, RefSample, Reference, Robot, SampledReference,
    Scenario, State,
};

/// The paper robot, its default controller, the paper plan, and a plant
/// state near the plan 1.0 s in (on the rise to waypoint 1a), a little off it.
fn setup() -> (Robot, CascadePd, Plan, f64, State) {
    let robot = Robot::paper();
    let pd = CascadePd::new(&robot, &ControllerConfig::default()).expect("controller");
    let plan = Scenario::paper().plan(&robot).expect("paper plan");
    let t = 1.0;
    let r = plan.sample(t);
    let x = State {
        q: r.q + Vector4::new(1e-3, -2e-3, 1.5e-3, 0.01),
        qd: r.qd + Vector4::new(0.01, 0.02, -0.01, 0.05),
    };
    (robot, pd, plan, t, x)
}

fn controller(c: &mut Criterion) {
    let (robot, pd, plan, t, x) = setup();
    let r: RefSample = plan.sample(t);
    let alpha = robot.motor_angles(&x.q);
    let alpha_d = robot.motor_rates(&x.q, &x.qd);
    c.bench_function("controller/compute", |b| {
        b.iter(|| {
            pd.compute(black_box(&r), black_box(&alpha), black_box(&alpha_d))
                .expect("controller")
        })
    });
}

fn tick(c: &mut Criterion) {
    let (robot, pd, plan, t, x) = setup();
    let mut control = ControlLoop::new(&pd, &plan, 1e-3).expect("control loop");
    for substeps in [1, 10] {
        c.bench_function(&format!("tick/{substeps} substeps"), |b| {
            b.iter(|| {
                // Forget the held output so that every tick runs the controller.
                control.reset();
                sim::tick(
                    &robot,
                    &mut control,
                    black_box(t),
                    black_box(&x),
                    1e-3,
                    substeps,
                    |_, _, _| {},
                )
                .expect("tick")
            })
        });
    }
}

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
                q0_offset: Vector4::new(1e-3 * f, 0.0, -1e-3 * f, 0.0),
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

criterion_group!(benches, controller, tick, scenario, batch);
criterion_main!(benches);
