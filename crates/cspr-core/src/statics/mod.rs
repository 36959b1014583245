//! Statics: what the cables can hold at rest.
//!
//! - [`distribution`]: the tension distribution of any robot, for its
//!   wrench matrix and a wrench (closed form, improved closed form, least
//!   norm, max-min), and the max-min margin of a pose;
//! - [`feasible`]: wrench feasibility of many poses, in parallel;
//! - [`hull`]: the workspace hull by ray bisection, its volume and surface;
//! - [`robot`]: all of these for a [`crate::model::CableRobot`] at its poses;
//! - [`level`]: the eight cable tensions of the paper's robot held level
//!   (the drum-given split, its margin, the best split);
//! - [`workspace`]: the pair-tension statics of the paper's robot over
//!   poses, yaw ranges and maps.

mod conic;
pub mod distribution;
pub mod feasible;
pub mod hull;
pub mod level;
pub mod problem;
pub mod robot;
mod simplex;
pub mod workspace;

#[cfg(test)]
mod test_robots;
