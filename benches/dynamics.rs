//! Criterion benches of the physics hot paths: inverse kinematics with the
//! structure matrix, forward dynamics, and RK4 steps of the rigid-cable model.
//!
//! Run with `cargo bench --bench dynamics`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use cspr::nalgebra::Vector4;
use cspr::{Payload, Robot, State};

/// A pose and state away from every symmetry of the paper robot.
fn state() -> State {
    State {
        q: Vector4::new(0.4, 0.7, 0.45, 0.2),
        qd: Vector4::new(0.3, -0.2, 0.5, 0.7),
    }
}

fn torques(robot: &Robot, q: &Vector4<f64>, payload: Payload) -> Vector4<f64> {
    robot.holding_torques(q, payload).expect("holding torques")
        + Vector4::new(0.02, -0.01, 0.015, 0.0)
}

fn kinematics(c: &mut Criterion) {
    let robot = Robot::paper();
    let q = state().q;
    c.bench_function("ik/motor_angles+structure_matrix", |b| {
        b.iter(|| {
            let q = black_box(&q);
            (robot.motor_angles(q), robot.structure_matrix(q))
        })
    });
    c.bench_function("ik/cables", |b| b.iter(|| robot.cables(black_box(&q))));
}

fn dynamics(c: &mut Criterion) {
    let robot = Robot::paper();
    let x = state();
    let payload = Payload::point(0.2);
    let tau = torques(&robot, &x.q, payload);
    c.bench_function("dynamics/accel", |b| {
        b.iter(|| {
            robot.accel(
                black_box(&x.q),
                black_box(&x.qd),
                black_box(&tau),
                black_box(payload),
            )
        })
    });
    c.bench_function("dynamics/forward_dynamics", |b| {
        b.iter(|| {
            robot.forward_dynamics(
                black_box(&x.q),
                black_box(&x.qd),
                black_box(&tau),
                black_box(payload),
            )
        })
    });
}

fn integration(c: &mut Criterion) {
    let robot = Robot::paper();
    let x = state();
    let payload = Payload::point(0.2);
    let tau = torques(&robot, &x.q, payload);
    let h = 1e-4;
    c.bench_function("rk4/1 substep", |b| {
        b.iter(|| {
            robot.rk4_step(
                black_box(&x),
                black_box(&tau),
                black_box(h),
                black_box(payload),
            )
        })
    });
    c.bench_function("rk4/10 substeps", |b| {
        b.iter(|| {
            let mut s = *black_box(&x);
            for _ in 0..10 {
                s = robot
                    .rk4_step(&s, black_box(&tau), h, payload)
                    .expect("rk4 step");
            }
            s
        })
    });
}

criterion_group!(benches, kinematics, dynamics, integration);
criterion_main!(benches);
