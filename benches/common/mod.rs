//! Inputs and the timing helper shared by the benches.

// Each bench target compiles this module and uses only part of it.
#![allow(dead_code)]

use std::hint::black_box;
use std::time::Duration;

use criterion::Criterion;
use cspr::fixture::Fixture;
use cspr::model::PairVector;
use cspr::{Payload, Robot, State};

/// The shared fixture ([`cspr::fixture::Fixture`]): the paper robot, a
/// state away from its symmetries, a payload and torques a little off
/// holding.
pub fn setup() -> (Robot, State, Payload, PairVector) {
    let f = Fixture::new();
    (f.robot, f.state, f.payload, f.tau)
}

/// The fixture's reference sample: near the state of [`setup`], moving and
/// accelerating, with the payload of [`setup`].
pub fn reference_sample() -> cspr::RefSample {
    Fixture::new().reference
}

/// CPU time of the clock `clock` (a Linux clock id).
#[cfg(target_os = "linux")]
fn cpu_time(clock: i32) -> Duration {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is Linux's.
    let rc = unsafe { clock_gettime(clock, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime({clock}) failed");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// CPU time consumed by the calling thread.
#[cfg(target_os = "linux")]
fn thread_cpu_time() -> Duration {
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    cpu_time(CLOCK_THREAD_CPUTIME_ID)
}

/// CPU time consumed by the whole process, all threads: the measure of
/// work done on a pool of threads (per core, when divided by the threads).
#[cfg(target_os = "linux")]
pub fn process_cpu_time() -> Duration {
    const CLOCK_PROCESS_CPUTIME_ID: i32 = 2;
    cpu_time(CLOCK_PROCESS_CPUTIME_ID)
}

/// Benches `f` under `name`, by wall clock or, with `CSPR_BENCH_CLOCK=cpu`,
/// by the thread's CPU clock.
pub fn bench<R>(c: &mut Criterion, name: &str, mut f: impl FnMut() -> R) {
    c.bench_function(name, |b| run(b, &mut f));
}

/// Times `f` in `b` by wall clock or, with `CSPR_BENCH_CLOCK=cpu`, by the
/// thread's CPU clock (for benches inside a group).
pub fn run<R>(b: &mut criterion::Bencher<'_>, f: &mut impl FnMut() -> R) {
    let cpu_clock =
        cfg!(target_os = "linux") && std::env::var("CSPR_BENCH_CLOCK").is_ok_and(|v| v == "cpu");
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
        b.iter(f);
    }
}

/// Benches the rigid closed-loop tick (`cspr::sim::tick`: the default
/// controller and `substeps` RK4 substeps of the plant) at the fixture's
/// state under `name`; each call is a new control instant, so the
/// controller runs every time.
pub fn bench_rigid_tick(c: &mut Criterion, name: &str, substeps: usize) {
    use cspr::control::{CascadePd, ControlLoop};
    let (robot, x, _, _) = setup();
    let pd = CascadePd::new(&robot, &cspr::ControllerConfig::default()).expect("controller");
    let reference = cspr::SampledReference::new(1e-3, vec![reference_sample()]).expect("reference");
    let dt = 1e-3;
    let mut control = ControlLoop::new(&pd, &reference, dt).expect("control loop");
    let mut t = 0.0;
    bench(c, name, || {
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
