//! Criterion bench of rule `optimal` (TOPP-RA) on one segment: Q0 to
//! waypoint 2a of the paper's Table 3, empty, tensions in [0.5, 20] N, on
//! 200 and 500 intervals of the path. `scripts/toppra_check.py --bench`
//! runs it beside the same problem solved by toppra.
//!
//! Run with `cargo bench --bench optimal`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use cspr::model::PoseVector;
use cspr::trajectory::{DurationRule, PlannerOptions, Segment};
use cspr::{Payload, Robot};

fn optimal(c: &mut Criterion) {
    let robot = Robot::paper();
    let a = PoseVector::new(0.6, 0.6, 0.6, 0.0);
    let b = PoseVector::new(0.38, 0.63, 0.25, 8f64.to_radians());
    for samples in [200, 500] {
        let o = PlannerOptions {
            rule: DurationRule::Optimal,
            tension_min: 0.5,
            tension_max: Some(20.0),
            samples,
            ..Default::default()
        };
        c.bench_function(&format!("optimal/segment_{samples}"), |bch| {
            bch.iter(|| Segment::plan(&robot, black_box(&a), black_box(&b), Payload::NONE, &o))
        });
    }
}

criterion_group!(benches, optimal);
criterion_main!(benches);
