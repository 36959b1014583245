//! The paper's constants that the tests, benches, scripts and docs use: one
//! home for each (Python: `cspr.paper`).
//!
//! ```
//! use cspr_core::model::paper;
//! assert_eq!(paper::fig6_torques()[3], paper::FIG6_TAU0 + 3.0 * paper::FIG6_TAU_STEP);
//! ```

use crate::model::sizes::{PairVector, DOF};

/// Fig. 6: the start pose, at rest, m and rad.
pub const FIG6_Q0: [f64; DOF] = [0.6, 0.6, 0.2, 0.0];

/// Fig. 6: the torque of motor 1, N m.
pub const FIG6_TAU0: f64 = 0.4956;

/// Fig. 6: the torque step from one motor to the next, N m
/// (`tau_i = FIG6_TAU0 + (i - 1) FIG6_TAU_STEP`).
pub const FIG6_TAU_STEP: f64 = 0.1;

/// The held torques of Fig. 6, N m.
pub fn fig6_torques() -> PairVector {
    PairVector::from_fn(|i, _| FIG6_TAU0 + FIG6_TAU_STEP * i as f64)
}

/// Eq (30): the proportional gain the paper prints, N m/rad.
pub const EQ30_KP: f64 = 40.46;

/// Eq (30): the derivative gain the paper prints, N m s/rad.
pub const EQ30_KD: f64 = 0.1537;

/// Eq (26) at the paper's tuning point: the gain crossover, rad/s.
pub const CROSSOVER: f64 = 260.0;

/// Eq (26) at the paper's tuning point: the phase margin, degrees.
pub const PHASE_MARGIN_DEG: f64 = 72.0;
