//! A plain loop over one hot path, for instruction counts under callgrind:
//!
//! ```text
//! cargo bench --bench hot_loop --no-run
//! valgrind --tool=callgrind target/release/deps/hot_loop-<hash> accel 100000
//! ```
//!
//! `batch_lanes N` and `batch_scalar N` run a batch of N runs of
//! `scenarios/short.toml` on one thread with and without SIMD lanes.
//!
//! Divide the total by the count; the fixed start-up cost is measured by
//! running the same binary with the count 0. Under `cargo bench` it runs
//! every path a few times as a smoke test.
//!
//! Each path's loop is a function of its own, not inlined into `main`, so
//! that the compiler's inlining choices for one path do not depend on the
//! others.

use std::hint::black_box;

use common::{reference_sample, setup};
use cspr::batch::{simulate_batch_with, BatchControl, Run, Source};
use cspr::control::{CascadePd, ControlLoop};
use cspr::model::PairVector;
use cspr::{
    ControllerConfig, Payload, Reference, Robot, SampledReference, Scenario, SimOptions, State,
};

mod common;

/// Everything the paths need, built once.
struct Inputs {
    robot: Robot,
    x: State,
    payload: Payload,
    tau: PairVector,
    pd: CascadePd,
    reference: SampledReference,
    alpha: PairVector,
    alpha_d: PairVector,
    scenario: Scenario,
}

#[inline(never)]
fn cables(s: &Inputs, count: usize) -> f64 {
    (0..count)
        .map(|_| s.robot.cables(black_box(&s.x.q)).length[0])
        .sum()
}

#[inline(never)]
fn accel(s: &Inputs, count: usize) -> f64 {
    (0..count)
        .map(|_| {
            let a = s.robot.accel(
                black_box(&s.x.q),
                black_box(&s.x.qd),
                black_box(&s.tau),
                s.payload,
            );
            a.expect("accel").qdd[2]
        })
        .sum()
}

#[inline(never)]
fn rk4(s: &Inputs, count: usize) -> f64 {
    (0..count)
        .map(|_| {
            let x = s
                .robot
                .rk4_step(black_box(&s.x), black_box(&s.tau), 1e-4, s.payload);
            x.expect("rk4 step").q[2]
        })
        .sum()
}

#[inline(never)]
fn step(s: &Inputs, count: usize) -> f64 {
    let r = reference_sample();
    (0..count)
        .map(|_| {
            let out =
                s.pd.compute(black_box(&r), black_box(&s.alpha), black_box(&s.alpha_d));
            out.expect("controller step").tau[0]
        })
        .sum()
}

#[inline(never)]
fn tick(s: &Inputs, count: usize, substeps: usize) -> f64 {
    (0..count)
        .map(|_| {
            // A new loop each time, so that the controller runs in every tick.
            let mut control = ControlLoop::new(&s.pd, &s.reference, 1e-3).expect("loop");
            let out = cspr::sim::tick(
                &s.robot,
                &mut control,
                0.0,
                black_box(&s.x),
                1e-3,
                substeps,
                |_, _, _| {},
            );
            out.expect("tick").next.q[2]
        })
        .sum()
}

#[inline(never)]
fn plan(s: &Inputs, count: usize) -> f64 {
    (0..count)
        .map(|_| {
            let plan = black_box(&s.scenario).plan(&s.robot).expect("plan");
            plan.duration()
        })
        .sum()
}

#[inline(never)]
fn simulate(s: &Inputs, count: usize) -> f64 {
    let plan = s.scenario.plan(&s.robot).expect("plan");
    let pd = CascadePd::new(&s.robot, &s.scenario.controller).expect("controller");
    let options = SimOptions {
        substeps: 10,
        ..SimOptions::default()
    };
    (0..count)
        .map(|_| {
            let r = cspr::simulate(&s.robot, black_box(&plan), &pd, &options, None);
            r.expect("simulate").final_state.q[2]
        })
        .sum()
}

/// A batch of `count` runs of `scenarios/short.toml` (2 s each), payloads
/// 0 to 0.3 kg, on one thread, with or without SIMD lanes.
#[inline(never)]
fn batch(s: &Inputs, count: usize, lanes: bool) -> f64 {
    let short = include_str!("../scenarios/short.toml");
    let scenario = std::sync::Arc::new(Scenario::from_toml_str(short).expect("short.toml"));
    let runs: Vec<Run> = (0..count)
        .map(|k| Run {
            source: Source::Scenario(std::sync::Arc::clone(&scenario)),
            payloads: Some(vec![0.3 * k as f64 / count.max(1) as f64]),
            ..Default::default()
        })
        .collect();
    let out = simulate_batch_with(&s.robot, &runs, Some(1), &BatchControl::default(), lanes)
        .expect("batch");
    out.iter()
        .map(|o| {
            o.as_ref()
                .expect("run")
                .as_ref()
                .expect("run ok")
                .final_time
        })
        .sum()
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let paths: Vec<&str> = match args.first() {
        Some(p) => vec![p.as_str()],
        None => vec![
            "cables", "accel", "rk4", "step", "tick1", "tick10", "plan", "simulate",
        ],
    };
    let count: usize = args
        .get(1)
        .map_or(20, |n| n.parse().expect("count: a whole number"));
    let (robot, x, payload, tau) = setup();
    let pd = CascadePd::new(&robot, &ControllerConfig::default()).expect("controller");
    let reference = SampledReference::new(1e-3, vec![reference_sample()]).expect("reference");
    let (alpha, alpha_d) = (robot.motor_angles(&x.q), robot.motor_rates(&x.q, &x.qd));
    let s = Inputs {
        robot,
        x,
        payload,
        tau,
        pd,
        reference,
        alpha,
        alpha_d,
        scenario: Scenario::paper(),
    };
    for path in paths {
        let sum = match path {
            "cables" => cables(&s, count),
            "accel" => accel(&s, count),
            "rk4" => rk4(&s, count),
            "step" => step(&s, count),
            "tick1" => tick(&s, count, 1),
            "tick10" => tick(&s, count, 10),
            "plan" => plan(&s, count),
            "simulate" => simulate(&s, count),
            "batch_lanes" => batch(&s, count, true),
            "batch_scalar" => batch(&s, count, false),
            other => {
                panic!("unknown path {other}: cables, accel, rk4, step, tick1, tick10 or plan")
            }
        };
        black_box(sum);
    }
}
