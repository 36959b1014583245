//! Criterion benches of the 1 kHz loop: one controller step (reference IK,
//! A, feedforward, PD) and one closed-loop tick (controller plus plant) with
//! 1 and 10 RK4 substeps.
//!
//! Run with `cargo bench --bench control` (`CSPR_BENCH_CLOCK=cpu` as in
//! `benches/dynamics.rs`).

use std::hint::black_box;

use common::{bench, reference_sample, setup};
use criterion::{criterion_group, criterion_main, Criterion};
use cspr::control::{CascadePd, ControlLoop};
use cspr::{ControllerConfig, SampledReference};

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
    let (robot, x, _, _) = setup();
    let pd = CascadePd::new(&robot, &ControllerConfig::default()).expect("controller");
    let reference = SampledReference::new(1e-3, vec![reference_sample()]).expect("reference");
    let dt = 1e-3;
    for substeps in [1, 10] {
        let mut control = ControlLoop::new(&pd, &reference, dt).expect("control loop");
        // Each call is a new control instant, so the controller runs every time.
        let mut t = 0.0;
        bench(c, &format!("tick/{substeps} substeps"), || {
            let out = cspr::sim::tick(
                &robot,
                &mut control,
                t,
                black_box(&x),
                dt,
                substeps,
                |_, _, _| {},
            );
            t += dt;
            out
        });
    }
}

criterion_group!(benches, controller, ticks);
criterion_main!(benches);
