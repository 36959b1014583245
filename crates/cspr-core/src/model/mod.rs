//! The model: the immutable description of a robot, and the paper's
//! constants.
//!
//! - [`robot`]: the paper's 8-cable, 4-drum robot (frame, end-effector,
//!   cable pairs, drums) and its files;
//! - [`elasticity`]: EA and CA of the eight cables, robot data that the
//!   elastic plant reads;
//! - [`paper`]: the constants of the paper's figures and scenario.

pub mod elasticity;
pub mod paper;
pub mod robot;

pub use robot::{CablePair, Drum, EndEffector, Frame, Robot, RobotParams};
