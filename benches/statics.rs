//! Tension distribution of an 8-cable, 6-DOF robot (the built-in IPAnema 1)
//! over 10 000 poses on one thread, each method, and IPAnema's workspace
//! hull (WireX's published case).
//!
//! ```text
//! cargo bench --bench statics                         # wall clock
//! CSPR_BENCH_CLOCK=cpu cargo bench --bench statics     # the thread's CPU clock (not the hull)
//! ```
//!
//! The poses are drawn uniformly in x in [-1.5, 1.5], y in [-1, 1], z in
//! [0.3, 1.7] m (R = I) from a fixed generator; the wrench is the weight
//! of 5 kg, the bounds f in [1, 100] N. The wrench matrices are computed
//! before the timing: the time is the distribution's alone. Each method
//! solves every pose; infeasible poses (an error) count as solved. The
//! figures of docs/statics.md come from `scripts/statics_speed.py`, which
//! runs the same problems from Python beside scipy.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use cspr::model::{CableRobot, Pose};
use cspr::nalgebra::{DMatrix, UnitQuaternion, Vector3};
use cspr::statics::distribution::{Method, Problem, TensionSolver};
use cspr::statics::feasible::feasibility;
use cspr::statics::hull::{workspace_hull_with, HullOptions};

mod common;

/// Poses of the bench.
const POSES: usize = 10_000;

/// The 6 x 8 wrench matrix of `robot` at position `r`, R = I, into `w`.
fn wrench_matrix(robot: &CableRobot, r: Vector3<f64>, w: &mut DMatrix<f64>) {
    robot
        .wrench_matrix_into(&Pose::spatial(r, UnitQuaternion::identity()), w)
        .unwrap();
}

/// The bench's poses from a fixed linear congruential generator.
fn poses(robot: &CableRobot) -> Vec<DMatrix<f64>> {
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..POSES)
        .map(|_| {
            let r = Vector3::new(-1.5 + 3.0 * next(), -1.0 + 2.0 * next(), 0.3 + 1.4 * next());
            let mut w = DMatrix::zeros(6, 8);
            wrench_matrix(robot, r, &mut w);
            w
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let robot = CableRobot::builtin("ipanema1").unwrap();
    let ws = poses(&robot);
    let wrench = [0.0, 0.0, -9.81 * 5.0, 0.0, 0.0, 0.0];
    let (f_min, f_max) = ([1.0; 8], [100.0; 8]);
    let mut out = [0.0; 8];
    let mut g = c.benchmark_group("statics");
    g.throughput(Throughput::Elements(POSES as u64));
    g.sample_size(10);
    for method in Method::ALL {
        let mut solver = TensionSolver::new(method);
        solver.set_warm_start(false);
        g.bench_function(method.name(), |b| {
            common::run(b, &mut || {
                let mut feasible = 0;
                for w in &ws {
                    let p = Problem::new(w.as_view(), &wrench, &f_min, &f_max).unwrap();
                    feasible += solver.solve_into(&p, &mut out).is_ok() as usize;
                }
                black_box(feasible)
            })
        });
    }
    let mut solver = TensionSolver::new(Method::MaxMin);
    g.bench_function("max_min_margin", |b| {
        common::run(b, &mut || {
            let mut sum = 0.0;
            for w in &ws {
                let p = Problem::new(w.as_view(), &wrench, &f_min, &f_max).unwrap();
                sum += solver.max_min_margin(&p).unwrap();
            }
            black_box(sum)
        })
    });
    // A trajectory: poses 1 mm apart, where min_norm's warm start keeps
    // its active set.
    let path: Vec<DMatrix<f64>> = (0..POSES)
        .map(|k| {
            let s = k as f64 / POSES as f64;
            let mut w = DMatrix::zeros(6, 8);
            wrench_matrix(
                &robot,
                Vector3::new(-1.0 + 2.0 * s, 0.5 * s, 0.6 + 0.6 * s),
                &mut w,
            );
            w
        })
        .collect();
    for warm in [false, true] {
        let mut solver = TensionSolver::new(Method::MinNorm);
        solver.set_warm_start(warm);
        let name = if warm {
            "min_norm_path_warm"
        } else {
            "min_norm_path_cold"
        };
        g.bench_function(name, |b| {
            common::run(b, &mut || {
                let mut feasible = 0;
                for w in &path {
                    let p = Problem::new(w.as_view(), &wrench, &f_min, &f_max).unwrap();
                    feasible += solver.solve_into(&p, &mut out).is_ok() as usize;
                }
                black_box(feasible)
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("statics_hull");
    g.sample_size(10);
    g.bench_function("ipanema_closed_form", |b| {
        b.iter(|| {
            let init = || {
                let mut s = TensionSolver::new(Method::ClosedForm);
                s.set_warm_start(false);
                (s, DMatrix::zeros(6, 8), [0.0; 8])
            };
            let test = |st: &mut (TensionSolver, DMatrix<f64>, [f64; 8]), r: &[f64; 3]| {
                wrench_matrix(&robot, Vector3::from(*r), &mut st.1);
                let p = Problem::new(st.1.as_view(), &[0.0; 6], &[1.0; 8], &[10.0; 8]).unwrap();
                feasibility(&mut st.0, &p, &mut st.2).unwrap().feasible
            };
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap();
            pool.install(|| {
                black_box(
                    workspace_hull_with([0.0, 0.0, 1.0], &HullOptions::default(), init, test)
                        .unwrap(),
                )
            })
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
