//! The plants a closed loop drives: the [`Plant`] interface, and the
//! rigid-cable plant of `docs/model.md` integrated by RK4 ([`RigidPlant`]).
//! The elastic-cable plant is [`crate::elastic::ElasticPlant`].

use crate::dynamics::Payload;
use crate::error::Result;
use crate::integrate::State;
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PAIRS};

/// A plant the closed loop drives: anything that reports its pose and its
/// drum angles and rates, and advances over a control period under held
/// torques and a carried payload.
///
/// [`RigidPlant`] is the rigid-cable model of `docs/model.md` integrated by RK4; other
/// plants (another multibody engine, hardware in the loop) implement the
/// same four methods and run in [`simulate_plant`](crate::sim::simulate_plant) with the same log and
/// summary.
pub trait Plant {
    /// The pose Q and pose rate Q' now (m, rad, m/s, rad/s).
    fn state(&self) -> Result<State>;
    /// Drum angles alpha (rad) and rates alpha' (rad/s) now, as the
    /// controller measures them.
    fn drums(&self) -> Result<(PairVector, PairVector)>;
    /// Advances the plant by `dt` (s) in `substeps` equal steps with the
    /// drum torques `tau` (N m) held and `payload` carried. Calls
    /// `observe(j, tension)` once per substep `j` (in order) with the pair
    /// tensions of that substep (N); [`RigidPlant`] gives them at the
    /// substep's start, under `tau`.
    fn advance<F: FnMut(usize, &PairVector)>(
        &mut self,
        tau: &PairVector,
        payload: Payload,
        dt: f64,
        substeps: usize,
        observe: F,
    ) -> Result<()>;
    /// Per-cable tensions now: pair `i`, `[upper, lower]`, N. Default
    /// `None`: the plant knows pair tensions only (the rigid model).
    fn cable_tensions(&self) -> Result<Option<[[f64; 2]; PAIRS]>> {
        Ok(None)
    }
    /// Roll and pitch of the end-effector now, rad. Default `None`: the
    /// plant holds them at zero (the rigid model).
    fn roll_pitch(&self) -> Result<Option<[f64; 2]>> {
        Ok(None)
    }
}

/// The rigid-cable dynamics (`docs/model.md`) of `robot` with the true mass, integrated
/// by RK4: the default plant. Exact measurements (eq 6 and
/// `alpha' = -A^T Q' / r`). Does not allocate.
#[derive(Debug, Clone, Copy)]
pub struct RigidPlant<'a> {
    robot: &'a Robot,
    x: State,
}

impl<'a> RigidPlant<'a> {
    /// The plant `robot` in state `x`.
    pub fn new(robot: &'a Robot, x: State) -> Self {
        RigidPlant { robot, x }
    }

    /// The robot model.
    pub fn robot(&self) -> &'a Robot {
        self.robot
    }
}

impl Plant for RigidPlant<'_> {
    #[inline]
    fn state(&self) -> Result<State> {
        Ok(self.x)
    }

    #[inline]
    fn drums(&self) -> Result<(PairVector, PairVector)> {
        // One cable geometry for both measurements.
        let c = self.robot.cables(&self.x.q);
        Ok((
            self.robot.motor_angles_from(&c),
            self.robot.motor_rates_from(&c, &self.x.qd),
        ))
    }

    #[inline]
    fn advance<F: FnMut(usize, &PairVector)>(
        &mut self,
        tau: &PairVector,
        payload: Payload,
        dt: f64,
        substeps: usize,
        mut observe: F,
    ) -> Result<()> {
        let h = dt / substeps as f64;
        let mut s = self.x.to_vector();
        for j in 0..substeps {
            let step = self
                .robot
                .rk4_in(&s, tau, payload.mass, payload.inertia_z, h);
            if step.failed {
                return Err(self.robot.accel_error(&step.failed_at));
            }
            s = step.next;
            observe(j, &step.tension);
        }
        self.x = State::from_vector(&s);
        Ok(())
    }
}
