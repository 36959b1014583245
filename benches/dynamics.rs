//! Criterion benches of the physics hot paths: inverse kinematics with the
//! structure matrix, forward dynamics, and RK4 steps of the rigid-cable model.
//!
//! Run with `cargo bench --bench dynamics`. Criterion measures wall-clock
//! time; on a machine shared with other work, set `CSPR_BENCH_CLOCK=cpu` to
//! time with the thread's CPU clock instead (Linux only), which does not
//! count the time the thread waits for a core.

use std::hint::black_box;

use common::{bench, setup};
use criterion::{criterion_group, criterion_main, Criterion};

mod common;

fn kinematics(c: &mut Criterion) {
    let (robot, x, _, _) = setup();
    let q = x.q;
    bench(c, "ik/motor_angles+structure_matrix", || {
        let q = black_box(&q);
        (robot.motor_angles(q), robot.structure_matrix(q))
    });
    bench(c, "ik/cables", || robot.cables(black_box(&q)));
}

fn dynamics(c: &mut Criterion) {
    let (robot, x, payload, tau) = setup();
    bench(c, "dynamics/accel", || {
        robot.accel(
            black_box(&x.q),
            black_box(&x.qd),
            black_box(&tau),
            black_box(payload),
        )
    });
    bench(c, "dynamics/forward_dynamics", || {
        robot.forward_dynamics(
            black_box(&x.q),
            black_box(&x.qd),
            black_box(&tau),
            black_box(payload),
        )
    });
}

fn integration(c: &mut Criterion) {
    let (robot, x, payload, tau) = setup();
    let h = 1e-4;
    bench(c, "rk4/1 substep", || {
        robot.rk4_step(
            black_box(&x),
            black_box(&tau),
            black_box(h),
            black_box(payload),
        )
    });
    bench(c, "rk4/10 substeps", || {
        let mut s = *black_box(&x);
        for _ in 0..10 {
            s = robot
                .rk4_step(&s, black_box(&tau), h, payload)
                .expect("rk4 step");
        }
        s
    });
}

criterion_group!(benches, kinematics, dynamics, integration);
criterion_main!(benches);
