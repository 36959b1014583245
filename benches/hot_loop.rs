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

use common::setup;

mod common;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let paths: Vec<&str> = match args.first() {
        Some(p) => vec![p.as_str()],
        None => vec!["cables", "accel", "rk4"],
    };
    let count: usize = args
        .get(1)
        .map_or(2000, |n| n.parse().expect("count: a whole number"));
    let (robot, x, payload, tau) = setup();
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
                other => panic!("unknown path {other}: cables, accel or rk4"),
            };
        }
        black_box(sum);
    }
}
