//! The model: the immutable description of a robot, and the paper's
//! constants.
//!
//! - [`sizes`]: the named sizes of the reduced model ([`DOF`], [`PAIRS`],
//!   [`CABLES`]) and its vector and matrix types ([`PoseVector`],
//!   [`PairVector`], [`StructureMatrix`], ...);
//! - [`robot`]: the paper's 8-cable, 4-drum robot (frame, end-effector,
//!   cable pairs, drums) and its files;
//! - [`elasticity`]: EA and CA of the eight cables, robot data that the
//!   elastic plant reads;
//! - [`paper`]: the constants of the paper's figures and scenario;
//! - [`platform`], [`cable_robot`], [`builtins`], [`io`]: any cable robot
//!   (a spatial, point or planar platform, m cables, k winches), its pose,
//!   its built-in instances and its files (cspr TOML/JSON, CASPR, WireX).

pub mod builtins;
pub mod cable_robot;
pub mod elasticity;
pub mod io;
pub mod paper;
pub mod platform;
pub mod robot;
pub mod sizes;

pub use cable_robot::{Cable, CableRobot, CableRobotSpec, Winch};
pub use platform::{Platform, PlatformKind, Pose};
pub use robot::{CablePair, Drum, EndEffector, Frame, Robot, RobotParams};
pub use sizes::{
    InverseStructureMatrix, PairVector, PoseMatrix, PoseVector, QuaternionVector, StateVector,
    StructureMatrix, CABLES, DOF, PAIRS, QUATERNION, STATE,
};
