//! Criterion benches of the control loop of any robot: CoGiRo (CASPR's
//! model, steel cables, its winches) holding (0, 0, 2) on its elastic
//! plant. One 1 kHz tick is one computed-torque step with the min-norm
//! distribution plus 10 RK4 substeps of 1e-4 s; the computed-torque step
//! is also timed alone.
//!
//! Run with `cargo bench --bench general_loop` (`CSPR_BENCH_CLOCK=cpu`
//! for the thread's CPU clock, as in `benches/dynamics.rs`).

use std::hint::black_box;

use common::bench;
use criterion::{criterion_group, criterion_main, Criterion};
use cspr::control::{ComputedTorque, ComputedTorqueOptions, Target, TorqueController};
use cspr::elastic::general::GeneralElasticPlant;
use cspr::model::CableRobot;

mod common;

/// Substeps of one 1 kHz tick.
const SUBSTEPS: usize = 10;
/// Their RK4 step, s.
const H: f64 = 1e-4;

fn cogiro() -> CableRobot {
    CableRobot::from_caspr_str(
        include_str!("../crates/cspr-core/data/caspr/CoGiRo_bodies.xml"),
        include_str!("../crates/cspr-core/data/caspr/CoGiRo_cables.xml"),
        None,
    )
    .expect("CoGiRo")
    .with_cable_elasticity(8.2e5, 0.0)
    .expect("cables")
    .with_winches(0.0675, 0.27, 0.0)
    .expect("winches")
}

fn ticks(c: &mut Criterion) {
    let robot = cogiro();
    let pose = robot
        .pose("pose", &[0.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0])
        .expect("pose");
    let plant0 = GeneralElasticPlant::new(&robot, &pose, &[0.0; 8], 0.0).expect("plant");
    let mut ctl =
        ComputedTorque::new(&robot, &ComputedTorqueOptions::default()).expect("controller");
    let reference = pose.to_vec();
    let target = Target {
        pose: &reference,
        twist: &[0.0; 6],
        accel: &[0.0; 6],
    };
    let mut tau = [0.0; 8];
    let x = plant0.state().clone();
    bench(c, "general/cogiro computed-torque step", || {
        ctl.torques_into(black_box(x.as_slice()), &target, &mut tau)
    });
    // Each call steps the same plant on: the controller and the plant
    // run every time, as in a closed loop.
    let mut plant = plant0.clone();
    let mut state = plant.state().clone();
    bench(
        c,
        "general/cogiro tick 10 substeps",
        || -> cspr::Result<()> {
            state.copy_from(plant.state());
            ctl.torques_into(state.as_slice(), &target, &mut tau)?;
            for _ in 0..SUBSTEPS {
                plant.step(black_box(&tau), H)?;
            }
            Ok(())
        },
    );
}

criterion_group!(benches, ticks);
criterion_main!(benches);
