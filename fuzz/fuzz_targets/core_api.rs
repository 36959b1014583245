//! The core API on arbitrary f64 input (raw bit patterns: NaN, inf,
//! subnormals, huge; or values spread over and around the frame box):
//! inverse and forward kinematics, the structure matrix and its rate,
//! forward and inverse dynamics, holding torques, one RK4 step and the
//! gain tuning. Property: no panic, and every result is finite or a typed
//! error; the infallible geometry functions are finite wherever the
//! checks the bindings apply (finite input, pose in the frame, cables
//! long enough, rates below 1e100) pass.
#![no_main]

use cspr_core::control::tune_cascade_pd;
use cspr_core::nalgebra::Vector4;
use cspr_core::{FkOptions, Payload, Robot, State};
use libfuzzer_sys::fuzz_target;

/// Reads numbers from the fuzz input: a tag byte, then either the 8 bytes
/// of a raw f64 (odd tag) or 2 bytes spread over [-0.3, 1.5] (even tag).
struct Numbers<'a>(&'a [u8]);

impl Numbers<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        if self.0.len() < n {
            return None;
        }
        let (head, rest) = self.0.split_at(n);
        self.0 = rest;
        Some(head)
    }

    fn next(&mut self) -> f64 {
        let Some(&[tag]) = self.take(1) else {
            return 0.5;
        };
        if tag & 1 == 1 {
            self.take(8)
                .map_or(0.0, |b| f64::from_le_bytes(b.try_into().unwrap()))
        } else {
            self.take(2).map_or(0.0, |b| {
                -0.3 + 1.8 * f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0
            })
        }
    }

    fn vec4(&mut self) -> Vector4<f64> {
        Vector4::new(self.next(), self.next(), self.next(), self.next())
    }
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fuzz_target!(|data: &[u8]| {
    let robot = Robot::paper();
    let mut n = Numbers(data);
    let (q, qd, tau, qdd) = (n.vec4(), n.vec4(), n.vec4(), n.vec4());
    let mass = n.next();
    let payload = Payload::point(mass);

    let q_ok = finite(q.as_slice()) && robot.check_pose("q", &q).is_ok();
    let cables_ok = q_ok && robot.check_cable_lengths(&q, &robot.cables(&q)).is_ok();
    if cables_ok {
        assert!(finite(robot.cable_lengths(&q).as_slice()));
        assert!(finite(robot.motor_angles(&q).as_slice()));
        assert!(finite(robot.structure_matrix(&q).as_slice()));
        if finite(qd.as_slice()) && qd.amax() < 1e100 {
            assert!(finite(robot.structure_matrix_dot(&q, &qd).as_slice()));
            assert!(finite(robot.motor_rates(&q, &qd).as_slice()));
        }
    }
    if payload.validate().is_ok() {
        if let Ok(v) = robot.forward_dynamics(&q, &qd, &tau, payload) {
            assert!(finite(v.as_slice()));
        }
        if let Ok(v) = robot.cable_tensions(&q, &qd, &tau, payload) {
            assert!(finite(v.as_slice()));
        }
        if let Ok(v) = robot.inverse_dynamics(&q, &qd, &qdd, payload) {
            assert!(finite(v.as_slice()));
        }
        if let Ok(v) = robot.holding_torques(&q, payload) {
            assert!(finite(v.as_slice()));
        }
        let h = n.next();
        if h.is_finite() && h > 0.0 {
            if let Ok(x) = robot.rk4_step(&State { q, qd }, &tau, h, payload) {
                assert!(finite(x.q.as_slice()) && finite(x.qd.as_slice()));
            }
        }
    }
    // Forward kinematics of arbitrary angles, from an arbitrary guess.
    let guess = n.vec4();
    let opts = FkOptions {
        max_iterations: 60,
        ..Default::default()
    };
    if let Ok(p) = robot.forward_kinematics(&tau, Some(&guess), &opts) {
        assert!(finite(p.as_slice()) && robot.check_pose("fk", &p).is_ok());
    }
    if let Ok(p) = robot.forward_kinematics(&robot.motor_angles(&q), None, &opts) {
        assert!(finite(p.as_slice()));
    }
    let (inertia, friction, crossover, margin) = (n.next(), n.next(), n.next(), n.next());
    if let Ok((kp, kd)) = tune_cascade_pd(inertia, friction, crossover, margin) {
        assert!(kp.is_finite() && kd.is_finite() && kp > 0.0 && kd >= 0.0);
    }
});
