//! Criterion benches of the elastic-cable plant: one RK4 step, and the
//! 1 kHz tick (controller plus 10 elastic substeps) beside the rigid
//! 10-substep tick of the same fixture, measured in the same run so that
//! their ratio (target: at most 2) does not depend on the machine's load.
//!
//! Run with `cargo bench --bench elastic` (`CSPR_BENCH_CLOCK=cpu` for the
//! thread's CPU clock, as in `benches/dynamics.rs`);
//! `scripts/bench_table.py` writes the medians into docs/performance.md.

use std::hint::black_box;

use common::{bench, bench_rigid_tick, reference_sample, setup};
use criterion::{criterion_group, criterion_main, Criterion};
use cspr::control::{CascadePd, ControlLoop};
use cspr::{ControllerConfig, ElasticPlant, SampledReference};

mod common;

/// The RK4 step of the substeps of a 1 kHz tick with 10 substeps, s.
const H: f64 = 1e-4;

fn step(c: &mut Criterion) {
    let (robot, x, payload, tau) = setup();
    let plant = ElasticPlant::new(&robot, &x.q, payload, true).expect("elastic plant");
    let model = *plant.model();
    let xe = plant.state_vector();
    bench(c, "elastic/derivative", || {
        model.derivative(black_box(&xe), black_box(&tau), payload, false)
    });
    // Each call steps a copy of the same plant: the same work every time.
    bench(c, "elastic/rk4 step", || {
        let mut p = black_box(plant);
        p.step(black_box(&tau), H)
    });
    bench(c, "elastic/rigid rk4 step", || {
        robot.rk4_step(black_box(&x), black_box(&tau), H, payload)
    });
}

fn ticks(c: &mut Criterion) {
    let (robot, x, payload, _) = setup();
    let pd = CascadePd::new(&robot, &ControllerConfig::default()).expect("controller");
    let reference = SampledReference::new(1e-3, vec![reference_sample()]).expect("reference");
    let (dt, substeps) = (1e-3, 10);
    let plant = ElasticPlant::new(&robot, &x.q, payload, true).expect("elastic plant");
    let mut control = ControlLoop::new(&pd, &reference, dt).expect("control loop");
    // Each call is a new control instant, so the controller runs every time.
    let mut t = 0.0;
    bench(c, "elastic/tick 10 substeps", || {
        let mut p = black_box(plant);
        let out = cspr::sim::tick_plant(&mut p, &mut control, t, dt, substeps, |_, _, _| {});
        t += dt;
        out
    });
    bench_rigid_tick(c, "elastic/rigid tick 10 substeps", substeps);
}

criterion_group!(benches, step, ticks);
criterion_main!(benches);
