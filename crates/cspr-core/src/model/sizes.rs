//! The named sizes of the paper robot's reduced model, and the vector and
//! matrix types spelled with them: the one home of every fixed size that
//! the rigid model, the controller, the planner and the lanes share.
//!
//! The reduced pose has [`DOF`] coordinates and the robot [`PAIRS`] cable
//! pairs (one drum and one motor each). Both are four for the paper's
//! robot, so nalgebra would accept one for the other: the names say which
//! is meant. The floor below the model keeps its own names for its sizes
//! ([`crate::math::linalg::ORDER`], [`crate::error::POSE_LEN`]), checked
//! here to agree.
//!
//! The aliases take the number type of the hot paths
//! ([`crate::math::Lane`]: `f64`, or [`crate::math::F64x4`] for four runs
//! in the SIMD lanes), `f64` unless told.

use nalgebra::{SMatrix, SVector};

/// Degrees of freedom of the reduced model: the coordinates of the pose
/// q = (x, y, z, yaw), in m, m, m, rad. Its rates, accelerations and the
/// generalised forces (wrenches: force N, moment about z N m) have as many.
pub const DOF: usize = 4;

/// Number of cable pairs of the paper's robot, and of its drums and
/// motors (one drum, one motor per pair).
pub const PAIRS: usize = 4;

/// Number of cables of the paper's robot: an upper and a lower cable per
/// pair, in the order pair 1 upper, pair 1 lower, pair 2 upper, ...
pub const CABLES: usize = 2 * PAIRS;

/// Length of the rigid model's mechanical state x = (q, q'): the pose and
/// its rate.
pub const STATE: usize = 2 * DOF;

/// Number of components of a rotation quaternion (w, i, j, k) in a state
/// vector (the elastic plant's end-effector orientation).
pub const QUATERNION: usize = 4;

/// A rotation quaternion (w, i, j, k) as it is stored in a state vector,
/// not necessarily of unit norm (nalgebra's `Quaternion` and
/// `UnitQuaternion` where it is used as a rotation).
pub type QuaternionVector = SVector<f64, QUATERNION>;

/// A vector over the pose coordinates: the pose q (m, rad), its rates
/// q' (m/s, rad/s) and accelerations q'' (m/s^2, rad/s^2), a wrench or
/// generalised force (N, N m), or the mass diagonal (kg, kg m^2).
pub type PoseVector<T = f64> = SVector<T, DOF>;

/// The rigid model's state x = (q, q') as one vector (m, rad, m/s, rad/s),
/// what the RK4 integrates.
pub type StateVector<T = f64> = SVector<T, STATE>;

/// A matrix from pose space to pose space: the (effective) mass matrix
/// (kg, kg m^2), the Jacobian of a map of the pose.
pub type PoseMatrix<T = f64> = SMatrix<T, DOF, DOF>;

/// A vector over the cable pairs (and so over the drums and motors):
/// pair tensions T_i (N), drum torques tau (N m), motor angles alpha
/// (rad) and their rates, cable lengths (m), drum radii, inertias and
/// frictions.
pub type PairVector<T = f64> = SVector<T, PAIRS>;

/// The structure (wrench) matrix A(q), [`DOF`] x [`PAIRS`]: column `i` is
/// the wrench on the end-effector of a unit tension of pair `i`, so the
/// cable wrench is `A T` (rows in N and N m per N: -, m).
pub type StructureMatrix<T = f64> = SMatrix<T, DOF, PAIRS>;

/// The inverse of a square [`StructureMatrix`], [`PAIRS`] x [`DOF`]: row
/// `i` gives the tension of pair `i` that a wrench needs.
pub type InverseStructureMatrix<T = f64> = SMatrix<T, PAIRS, DOF>;

// The floor below keeps its own names for the same sizes.
const _: () = assert!(crate::error::POSE_LEN == DOF);
const _: () = assert!(crate::math::linalg::ORDER == DOF && DOF == PAIRS);
