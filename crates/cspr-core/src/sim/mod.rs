//! Closed-loop simulation: a [`CascadePd`](crate::control::CascadePd) in a [`ControlLoop`](crate::control::ControlLoop) at the
//! control period (zero-order hold on the torques), driving the rigid-cable
//! plant of [`crate::dynamics`] integrated by RK4 with `substeps` steps per
//! control period.
//!
//! The plant carries the true payload of the reference at each control
//! instant ([`RefSample::payload`](crate::reference::RefSample::payload)): an object is picked at the start of its
//! segment and released at its end, as the reference says. Like the torque,
//! the payload is sampled at the control instants and held over each
//! period, so a switch between two instants takes effect at the next one.
//! The controller's mass model is its own ([`crate::MassModel`]).
//!
//! Pair tensions are evaluated at the start of every substep (the first
//! stage of each RK4 step, so at no extra cost). A pair whose tension is at
//! or below [`SimOptions::slack_threshold`] is slack: the rigid model no longer
//! holds there, and the run either records it and goes on
//! ([`OnSlack::Flag`]) or stops ([`OnSlack::Stop`]).
//!
//! Measurements are exact: the controller reads the plant's drum angles and
//! rates (eq 6 and `alpha' = -A^T Q' / r`) at each control instant.
//!
//! The loop runs over the [`Plant`] trait: [`simulate`] and [`tick`] drive
//! the rigid model ([`RigidPlant`]); [`simulate_plant`] and [`tick_plant`]
//! drive any other plant with the same controller, log and summary.
//!
//! One idea per file: [`options`], [`period`] (one control period: [`tick`]),
//! [`run`] (a whole run), `book` (its running figures), [`log`] (what it
//! returns), [`elastic`] (runs on the elastic plant, with the per-cable log
//! and summary).

mod book;
pub mod csv;
pub mod elastic;
pub mod log;
pub mod options;
pub mod period;
pub mod run;
pub mod track;

pub use crate::plant::{Plant, RigidPlant};
pub use log::{Log, SegmentSummary, SimResult, SlackInterval, SlackStop, Summary};
pub use options::{OnSlack, SimOptions, DEFAULT_DT, DEFAULT_SUBSTEPS};
pub(crate) use period::check_plant_state;
pub use period::{tick, tick_plant, Tick};
pub(crate) use run::{initial_state, RunState};
pub use run::{simulate, simulate_plant, step_count};
pub use track::{track, TrackOptions, TrackResult, TrackSlack, TrackSummary};

/// Small analytic references for tests.
#[cfg(test)]
pub(crate) mod testing {
    use nalgebra::Vector4;

    use crate::control::{CascadePd, Gains};
    use crate::reference::{RefSample, Reference};
    use crate::{Damping, Feedforward, MassModel, Payload, Robot};

    /// The paper robot's controller with the gains of eq (26) (260 rad/s, 72 deg).
    pub fn pd(ff: Feedforward, damping: Damping, mass: MassModel) -> CascadePd {
        let robot = Robot::paper();
        let gains = Gains::tuned(&robot, 260.0, 72.0).unwrap();
        CascadePd::with_gains(&robot, gains, ff, damping, mass).unwrap()
    }

    /// `Q*(t) = q0 + amp (1 - cos(w t)) / 2`: starts at rest on `q0`.
    pub struct Wave {
        pub q0: Vector4<f64>,
        pub amp: Vector4<f64>,
        pub w: f64,
        pub duration: f64,
        pub payload: Payload,
    }

    impl Wave {
        /// One period of 1 s through much of the workspace, peak accelerations
        /// of about 4 m/s^2 and 6 rad/s^2.
        pub fn demo(payload: Payload) -> Self {
            Wave {
                q0: Vector4::new(0.6, 0.6, 0.5, 0.0),
                amp: Vector4::new(0.2, -0.15, 0.2, 0.3),
                w: std::f64::consts::TAU,
                duration: 1.0,
                payload,
            }
        }
    }

    impl Reference for Wave {
        fn duration(&self) -> f64 {
            self.duration
        }

        fn sample(&self, t: f64) -> RefSample {
            let (s, c) = (self.w * t.clamp(0.0, self.duration)).sin_cos();
            RefSample {
                q: self.q0 + self.amp * (0.5 * (1.0 - c)),
                qd: self.amp * (0.5 * self.w * s),
                qdd: self.amp * (0.5 * self.w * self.w * c),
                payload: self.payload,
                segment: 0,
            }
        }
    }
}

#[cfg(test)]
mod tests;
