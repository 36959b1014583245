//! The state the benches and the allocation tests evaluate: the paper
//! robot away from its symmetries, moving, with a payload, under torques a
//! little off holding. One fixture for `benches/` and `tests/alloc.rs`.
//!
//! ```
//! let f = cspr_core::fixture::Fixture::new();
//! assert!(f.robot.accel(&f.state.q, &f.state.qd, &f.tau, f.payload).is_ok());
//! ```

use crate::dynamics::Payload;
use crate::integrate::State;
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PoseVector, DOF, PAIRS};
use crate::reference::RefSample;

/// The pose, m and rad.
pub const Q: [f64; DOF] = [0.4, 0.7, 0.45, 0.2];
/// The pose rate, m/s and rad/s.
pub const QD: [f64; DOF] = [0.3, -0.2, 0.5, 0.7];
/// The payload, kg.
pub const PAYLOAD: f64 = 0.2;
/// The torques minus the holding torques, N m.
pub const TAU_OFFSET: [f64; PAIRS] = [0.02, -0.01, 0.015, 0.0];
/// The reference pose minus the pose, m and rad.
pub const REF_OFFSET: [f64; DOF] = [1e-3, -2e-3, 1.5e-3, 1e-3];
/// The reference acceleration, m/s^2 and rad/s^2.
pub const REF_QDD: [f64; DOF] = [0.5, -0.3, 1.0, 0.2];

/// The fixture's values.
#[derive(Debug, Clone)]
pub struct Fixture {
    /// [`Robot::paper`].
    pub robot: Robot,
    /// At [`Q`], moving at [`QD`].
    pub state: State,
    /// A point payload of [`PAYLOAD`].
    pub payload: Payload,
    /// Holding torques at the state plus [`TAU_OFFSET`], N m.
    pub tau: PairVector,
    /// A reference sample near the state, moving and accelerating
    /// ([`REF_OFFSET`], [`REF_QDD`]), with the payload.
    pub reference: RefSample,
}

impl Fixture {
    /// The fixture.
    pub fn new() -> Self {
        let robot = Robot::paper();
        let state = State {
            q: PoseVector::from(Q),
            qd: PoseVector::from(QD),
        };
        let payload = Payload::point(PAYLOAD);
        let tau = robot
            .holding_torques(&state.q, payload)
            .expect("holding torques at the fixture's pose")
            + PairVector::from(TAU_OFFSET);
        let reference = RefSample {
            q: state.q + PoseVector::from(REF_OFFSET),
            qd: state.qd,
            qdd: PoseVector::from(REF_QDD),
            payload,
            segment: 0,
        };
        Fixture {
            robot,
            state,
            payload,
            tau,
            reference,
        }
    }
}

impl Default for Fixture {
    fn default() -> Self {
        Self::new()
    }
}
