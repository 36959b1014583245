//! Inputs shared by the benches.

use cspr::nalgebra::Vector4;
use cspr::{Payload, Robot, State};

/// The paper robot, a state away from its symmetries, a payload and
/// torques a little off holding.
pub fn setup() -> (Robot, State, Payload, Vector4<f64>) {
    let robot = Robot::paper();
    let x = State {
        q: Vector4::new(0.4, 0.7, 0.45, 0.2),
        qd: Vector4::new(0.3, -0.2, 0.5, 0.7),
    };
    let payload = Payload::point(0.2);
    let tau = robot
        .holding_torques(&x.q, payload)
        .expect("holding torques")
        + Vector4::new(0.02, -0.01, 0.015, 0.0);
    (robot, x, payload, tau)
}
