//! Criterion benches of the physics hot paths: inverse kinematics with the
//! structure matrix, forward dynamics, and RK4 steps of the rigid-cable model.
//!
//! Run with `cargo bench --bench dynamics`. Criterion measures wall-clock
//! time; on a machine shared with other work, set `CSPR_BENCH_CLOCK=cpu` to
//! time with the thread's CPU clock instead (Linux only), which does not
//! count the time the thread waits for a core.

use std::hint::black_box;
use std::time::Duration;

use common::setup;
use criterion::{criterion_group, criterion_main, Criterion};

mod common;

/// CPU time consumed by the calling thread.
#[cfg(target_os = "linux")]
fn thread_cpu_time() -> Duration {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is Linux's.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// Benches `f` under `name`, by wall clock or, with `CSPR_BENCH_CLOCK=cpu`,
/// by the thread's CPU clock.
fn bench<R>(c: &mut Criterion, name: &str, mut f: impl FnMut() -> R) {
    let cpu_clock =
        cfg!(target_os = "linux") && std::env::var("CSPR_BENCH_CLOCK").is_ok_and(|v| v == "cpu");
    c.bench_function(name, |b| {
        if cpu_clock {
            #[cfg(target_os = "linux")]
            b.iter_custom(|iters| {
                let start = thread_cpu_time();
                for _ in 0..iters {
                    black_box(f());
                }
                thread_cpu_time() - start
            });
        } else {
            b.iter(&mut f);
        }
    });
}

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
