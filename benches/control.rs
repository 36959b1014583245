//! Criterion benches of the 1 kHz loop: one controller step (reference IK,
//! A, feedforward, PD) and one closed-loop tick (controller plus plant) with
//! 1 and 10 RK4 substeps.
//!
//! Run with `cargo bench --bench control` (`CSPR_BENCH_CLOCK=cpu` as in
//! `benches/dynamics.rs`).

use std::hint::black_box;

use common::{bench, bench_rigid_tick, reference_sample, setup};
use criterion::{criterion_group, criterion_main, Criterion};
use cspr::control::CascadePd;
use cspr::ControllerConfig;

mod common;

fn controller(c: &mut Criterion) {
    let (robot, x, _, _) = setup();
    let pd = CascadePd::new(&robot, &ControllerConfig::default()).expect("controller");
    let r = reference_sample();
    let alpha = robot.motor_angles(&x.q);
    let alpha_d = robot.motor_rates(&x.q, &x.qd);
    bench(c, "control/step", || {
        pd.compute(black_box(&r), black_box(&alpha), black_box(&alpha_d))
    });
}

fn ticks(c: &mut Criterion) {
    for substeps in [1, 10] {
        bench_rigid_tick(c, &format!("tick/{substeps} substeps"), substeps);
    }
}

criterion_group!(benches, controller, ticks);
criterion_main!(benches);
