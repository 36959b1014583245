//! A plain loop over one hot path, for instruction counts under callgrind:
//!
//! ```text
//! cargo bench --bench hot_loop --no-run
//! valgrind --tool=callgrind target/release/deps/hot_loop-<hash> accel 100000
//! ```
//!
//! Divide the total by the count; the fixed start-up cost is measured by
//! running the same binary with the count 0. Under `cargo bench` it runs
//! every path a few thousand times as a smoke test.

use std::hint::black_box;

use common::{reference_sample, setup};
use cspr::control::{CascadePd, ControlLoop};
use cspr::{ControllerConfig, Reference, SampledReference, Scenario};

mod common;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let paths: Vec<&str> = match args.first() {
        Some(p) => vec![p.as_str()],
        None => vec!["cables", "accel", "rk4", "step", "tick1", "tick10", "plan"],
    };
    let count: usize = args
        .get(1)
        .map_or(2000, |n| n.parse().expect("count: a whole number"));
    let (robot, x, payload, tau) = setup();
    let pd = CascadePd::new(&robot, &ControllerConfig::default()).expect("controller");
    let r = reference_sample();
    let reference = SampledReference::new(1e-3, vec![r]).expect("reference");
    let (alpha, alpha_d) = (robot.motor_angles(&x.q), robot.motor_rates(&x.q, &x.qd));
    let scenario = Scenario::paper();
    for path in paths {
        let mut sum = 0.0;
        for _ in 0..count {
            sum += match path {
                "cables" => robot.cables(black_box(&x.q)).length[0],
                "accel" => {
                    let a =
                        robot.accel(black_box(&x.q), black_box(&x.qd), black_box(&tau), payload);
                    a.expect("accel").qdd[2]
                }
                "rk4" => {
                    let s = robot.rk4_step(black_box(&x), black_box(&tau), 1e-4, payload);
                    s.expect("rk4 step").q[2]
                }
                "step" => {
                    let out = pd.compute(black_box(&r), black_box(&alpha), black_box(&alpha_d));
                    out.expect("controller step").tau[0]
                }
                "tick1" | "tick10" => {
                    let substeps = if path == "tick1" { 1 } else { 10 };
                    // A new loop each time, so that the controller runs in every tick.
                    let mut control = ControlLoop::new(&pd, &reference, 1e-3).expect("loop");
                    let out = cspr::sim::tick(
                        &robot,
                        &mut control,
                        0.0,
                        black_box(&x),
                        1e-3,
                        substeps,
                        |_, _, _| {},
                    );
                    out.expect("tick").next.q[2]
                }
                "plan" => {
                    let plan = black_box(&scenario).plan(&robot).expect("plan");
                    plan.duration()
                }
                other => {
                    panic!("unknown path {other}: cables, accel, rk4, step, tick1, tick10 or plan")
                }
            };
        }
        black_box(sum);
    }
}
