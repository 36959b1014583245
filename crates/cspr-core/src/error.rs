//! The one error type of cspr.
//!
//! Every variant carries the offending values, so that a message names the
//! field and the value that caused it.

/// Length of the pose an error reports: the reduced pose [x, y, z, delta]
/// of the paper robot (m and rad). The model's
/// [`DOF`](crate::model::sizes::DOF), named here because the errors stand
/// in the floor below the model (the model checks that the two agree).
pub const POSE_LEN: usize = 4;

/// Result alias used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in cspr.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A number that must be finite is NaN or infinite.
    #[error("`{field}` must be finite, got {}", Num(*.value))]
    NonFinite {
        /// Path of the offending field or argument, e.g. `end_effector.mass`.
        field: String,
        /// The value given.
        value: f64,
    },
    /// A number that must be strictly positive is zero or negative.
    #[error("`{field}` must be > 0, got {}", Num(*.value))]
    NonPositive {
        /// Path of the offending field or argument.
        field: String,
        /// The value given.
        value: f64,
    },
    /// A number that must be zero or positive is negative.
    #[error("`{field}` must be >= 0, got {}", Num(*.value))]
    Negative {
        /// Path of the offending field or argument.
        field: String,
        /// The value given.
        value: f64,
    },
    /// An argument or option is out of its allowed range or not one of its allowed values.
    #[error("invalid `{field}` = {value}: {reason}")]
    InvalidArgument {
        /// Name of the argument or option.
        field: String,
        /// The value given, as text.
        value: String,
        /// What is allowed.
        reason: String,
    },
    /// Two anchor points that must be distinct coincide (or nearly so).
    #[error("anchors `{first}` and `{second}` coincide (distance {distance:.3e} m)")]
    CoincidentAnchors {
        /// Path of the first anchor.
        first: String,
        /// Path of the second anchor.
        second: String,
        /// Their distance, m.
        distance: f64,
    },
    /// The upper and lower cable of a pair do not form a vertical parallelogram
    /// with the frame and the end-effector, so roll and pitch would not be held.
    #[error(
        "pair {pair}: cables do not form a vertical parallelogram: exit offset {exit_offset:?} m, \
         attachment offset {attach_offset:?} m (both must be the same vertical vector)"
    )]
    NotParallelogram {
        /// Pair index, 0-based.
        pair: usize,
        /// exit_upper - exit_lower, m.
        exit_offset: [f64; 3],
        /// attach_upper - attach_lower, m.
        attach_offset: [f64; 3],
    },
    /// The cables exert no moment about Z at home: yaw cannot be controlled
    /// (for the rectangular layout this is w/l = W/L).
    #[error(
        "yaw is uncontrollable: end-effector w/l = {ee_ratio} equals frame W/L = {frame_ratio} \
         (largest yaw lever at home {max_moment:.3e} m)"
    )]
    YawUncontrollable {
        /// End-effector width / length.
        ee_ratio: f64,
        /// Frame width / length.
        frame_ratio: f64,
        /// Largest |moment row| entry of the structure matrix at home, m.
        max_moment: f64,
    },
    /// The structure matrix (or the effective mass) is singular at this pose.
    #[error("singular {what} at pose q = {}", Nums(.q))]
    Singular {
        /// Which matrix.
        what: &'static str,
        /// The pose [x, y, z, delta], m and rad.
        q: [f64; POSE_LEN],
    },
    /// A pose is outside the frame box.
    #[error(
        "pose {field} = {} is outside the frame [0, {width}] x [0, {length}] x [0, {height}] m",
        Nums(.q)
    )]
    OutsideFrame {
        /// Which pose, e.g. `forward_kinematics` or `moves[2].to`.
        field: String,
        /// The pose [x, y, z, delta].
        q: [f64; POSE_LEN],
        /// Frame width W, m.
        width: f64,
        /// Frame length L, m.
        length: f64,
        /// Frame height H, m.
        height: f64,
    },
    /// Forward kinematics did not converge.
    #[error(
        "forward kinematics did not converge in {iterations} iterations: length residual {residual:.3e} m \
         (tolerance {tolerance:.1e} m), last pose {}",
        Nums(.q)
    )]
    NoConvergence {
        /// Iterations done.
        iterations: usize,
        /// Max |length residual| at the last iterate, m.
        residual: f64,
        /// Requested tolerance, m.
        tolerance: f64,
        /// Last iterate [x, y, z, delta].
        q: [f64; POSE_LEN],
    },
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A TOML or JSON document could not be parsed or has a bad or missing key.
    #[error("{format} parse error{}: {message}", line.map(|l| format!(" at line {l}")).unwrap_or_default())]
    Parse {
        /// `"TOML"` or `"JSON"`.
        format: &'static str,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The parser's message (names the key).
        message: String,
    },
    /// The work or memory a call asks for is above a documented limit
    /// (`docs/robustness.md`), so it is refused before anything is
    /// allocated or run.
    #[error(
        "`{field}` = {value} asks for {size:.4e} {unit}, above the limit of {limit:.4e} {unit}"
    )]
    TooLarge {
        /// The argument or option that sets the size, e.g. `dt` or `threads`.
        field: String,
        /// Its value, as text.
        value: String,
        /// The size asked for, in `unit`.
        size: f64,
        /// The limit, in `unit`.
        limit: f64,
        /// What is counted, e.g. `"bytes of log"` or `"control steps"`.
        unit: &'static str,
    },
    /// A matrix is too ill-conditioned at this pose for its solution to
    /// mean anything: its reciprocal condition number (1-norm) is below
    /// the threshold ([`crate::limits::MIN_RCOND`]), e.g. every cable
    /// horizontal, or a cable of (nearly) zero length.
    #[error(
        "singular {what} at pose q = {}: reciprocal condition number {rcond:.3e} \
         is below the threshold {threshold:.1e} (ill-conditioned)",
        Nums(.q)
    )]
    IllConditioned {
        /// Which matrix or quantity.
        what: &'static str,
        /// The pose [x, y, z, delta], m and rad.
        q: [f64; POSE_LEN],
        /// Reciprocal condition number found (0 for a zero-length cable).
        rcond: f64,
        /// The threshold it is compared with.
        threshold: f64,
    },
    /// A cable is (nearly) zero length at this pose: its direction, and
    /// with it the structure matrix, is not defined.
    #[error(
        "singular geometry at pose q = {}: the cable of pair {pair} is {length:.3e} m long, \
         below the shortest allowed, {min:.1e} m",
        Nums(.q)
    )]
    ZeroLengthCable {
        /// Pair index, 0-based.
        pair: usize,
        /// Its length, m.
        length: f64,
        /// The shortest allowed ([`crate::limits::MIN_CABLE_LENGTH`]), m.
        min: f64,
        /// The pose [x, y, z, delta], m and rad.
        q: [f64; POSE_LEN],
    },
    /// A result is not finite although every input is: the inputs are so
    /// large (a rate, a torque) that the computation overflows.
    #[error("{what} at pose q = {} is not finite: the inputs overflow it", Nums(.q))]
    NonFiniteResult {
        /// Which result.
        what: &'static str,
        /// The pose [x, y, z, delta], m and rad.
        q: [f64; POSE_LEN],
    },
    /// The plant left the frame box during a run.
    #[error(
        "the plant left the frame [0, {width}] x [0, {length}] x [0, {height}] m at t = {} s, \
         pose q = {}",
        Num(*.time),
        Nums(.q)
    )]
    LeftFrame {
        /// Control instant at which the pose was outside, s.
        time: f64,
        /// The pose [x, y, z, delta] there.
        q: [f64; POSE_LEN],
        /// Frame width W, m.
        width: f64,
        /// Frame length L, m.
        length: f64,
        /// Frame height H, m.
        height: f64,
    },
    /// The computation was interrupted through [`crate::interrupt`] (for
    /// example Ctrl-C in Python).
    #[error("{what} interrupted")]
    Interrupted {
        /// What was interrupted, e.g. `simulate`.
        what: &'static str,
    },
    /// A quaternion of a state is not of unit length.
    #[error("`{field}` must be a unit quaternion (within {tolerance:e}), got norm {}", Num(*.norm))]
    NonUnitQuaternion {
        /// Which state entry.
        field: String,
        /// Its norm.
        norm: f64,
        /// Allowed |norm - 1|.
        tolerance: f64,
    },
    /// An integration step too long for the stiffest mode of the elastic plant.
    #[error(
        "`{field}` = {timestep:e} s is unstable for the elastic plant: its highest natural frequency \
         (end-effector and drum-cable modes) is {highest_frequency:.1} Hz, so RK4 needs a step below \
         {stable_below:.3e} s (e.g. {suggested:.1e} s)"
    )]
    TimestepTooLarge {
        /// Which option, e.g. `timestep`.
        field: String,
        /// The step given, s.
        timestep: f64,
        /// Highest natural frequency, Hz.
        highest_frequency: f64,
        /// The RK4 stability limit 2 sqrt(2) / omega_max, s.
        stable_below: f64,
        /// A step with a margin of two, s.
        suggested: f64,
    },
    /// A cable attachment of the elastic plant left the frame box.
    #[error(
        "at t = {} s cable {cable} (pair {pair} {side}) attachment {} m left the frame \
         [0, {width}] x [0, {length}] x [0, {height}] m",
        Num(*.time),
        Nums(.point)
    )]
    CableLeftFrame {
        /// Simulated time, s.
        time: f64,
        /// Cable index 0..8 (pair 0 upper, pair 0 lower, ...).
        cable: usize,
        /// Pair index, 0-based.
        pair: usize,
        /// `"upper"` or `"lower"`.
        side: &'static str,
        /// The attachment point, world frame, m.
        point: [f64; 3],
        /// Frame width W, m.
        width: f64,
        /// Frame length L, m.
        length: f64,
        /// Frame height H, m.
        height: f64,
    },
    /// An array or list has the wrong number of entries, e.g. a pose of
    /// the wrong size for its platform.
    #[error("`{field}` must have {expected} entries, got {got}")]
    WrongSize {
        /// The argument or field.
        field: String,
        /// Entries expected.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A model file of another toolkit (CASPR, WireX) is malformed or uses
    /// something the importer does not support (pulleys, several links,
    /// passive cables, an unknown joint type, ...): refused, never dropped.
    #[error("{path}: <{element}>: {reason}")]
    Import {
        /// The file.
        path: String,
        /// The element (and its position or id) that is refused.
        element: String,
        /// Why.
        reason: String,
    },
    /// A cable of a general robot is (nearly) zero length at a pose: its
    /// direction, and with it the wrench matrix, is not defined.
    #[error(
        "cable {cable} is {length:.3e} m long at pose {pose:?}, below the shortest allowed, {min:.1e} m"
    )]
    CableTooShort {
        /// Cable index, 0-based.
        cable: usize,
        /// Its length, m.
        length: f64,
        /// The shortest allowed ([`crate::limits::MIN_CABLE_LENGTH`]), m.
        min: f64,
        /// The pose, in the layout of its platform.
        pose: Vec<f64>,
    },
    /// Forward kinematics of a general robot did not converge.
    #[error(
        "forward kinematics did not converge in {iterations} iterations: length residual \
         {residual:.3e} m (tolerance {tolerance:.1e} m), last pose {pose:?}"
    )]
    PoseNoConvergence {
        /// Iterations done.
        iterations: usize,
        /// Max |length residual| at the last iterate, m.
        residual: f64,
        /// Requested tolerance, m.
        tolerance: f64,
        /// Last iterate, in the layout of the platform's pose.
        pose: Vec<f64>,
    },
    /// Newton found no elastic equilibrium at a pose.
    #[error(
        "no elastic equilibrium at pose {} with payload {} kg: net wrench residual \
         {residual:.3e} after {iterations} iterations",
        Nums(.q),
        Num(*.payload)
    )]
    NoEquilibrium {
        /// The rigid pose [x, y, z, delta].
        q: [f64; POSE_LEN],
        /// Payload, kg.
        payload: f64,
        /// |net force, net moment| at the last iterate, N and N m.
        residual: f64,
        /// Iterations done.
        iterations: usize,
    },
    /// No cable tensions within their bounds balance the wrench at this
    /// pose (`docs/statics.md`), or the closed-form method found none.
    #[error(
        "no feasible tension distribution ({method}): margin {margin:.6e} N \
         (a distribution is feasible when its margin is >= 0)"
    )]
    Infeasible {
        /// The tension-distribution method, e.g. `"min_norm"`
        /// ([`crate::statics::distribution::Method::name`]).
        method: &'static str,
        /// How far from feasible, N (< 0): for `closed_form` and
        /// `improved_closed_form` the margin of the tensions they found (the
        /// smallest distance inside the bounds, negative outside them); for
        /// `min_norm` and `max_min` the max-min margin, the largest smallest
        /// tension above `f_min` (`-inf` when even `f <= f_max` cannot balance
        /// the wrench).
        margin: f64,
    },
    /// A pose of a reference or of a controller's command where no cable
    /// tensions within their bounds supply the wrench it needs: the pose
    /// lies outside the wrench-feasible workspace.
    #[error(
        "{what}: no feasible tension distribution at pose {}: max-min margin {margin:.6e} N \
         (feasible when >= 0)",
        Nums(.pose)
    )]
    WrenchInfeasible {
        /// Where, e.g. `"reference sample 12"`.
        what: String,
        /// The pose, in the layout of the platform
        /// ([`crate::model::Pose::to_vec`]).
        pose: Vec<f64>,
        /// The max-min margin there, N (< 0; `-inf` when even `f <= f_max`
        /// cannot supply the wrench).
        margin: f64,
    },
    /// The wrench matrix does not have full row rank at this pose: the
    /// cables cannot balance every wrench, and `W W^T` is singular.
    #[error(
        "the {rows}x{cols} wrench matrix of {what} does not have full row rank \
         (W W^T is singular): the cables cannot balance every wrench at this pose"
    )]
    RankDeficient {
        /// Which computation, e.g. `"closed_form"`.
        what: &'static str,
        /// Rows of the wrench matrix (degrees of freedom).
        rows: usize,
        /// Columns of the wrench matrix (cables).
        cols: usize,
    },
    /// The rigid-cable plant ([`crate::dynamics::rigid_cables`]) takes only
    /// a robot with as many cables as degrees of freedom, each on its own
    /// winch (m = n = k): only then do the winch torques determine the
    /// motion and the cable forces.
    #[error(
        "rigid cables need as many cables as degrees of freedom, each on its own winch: \
         this robot has {dof} DOF and {cables} cables on {winches_used} of its {winches} winches"
    )]
    RigidCablesNotSquare {
        /// Degrees of freedom n of the platform.
        dof: usize,
        /// Cables m.
        cables: usize,
        /// Winches k.
        winches: usize,
        /// Winches that carry at least one cable.
        winches_used: usize,
    },
    /// The interior-point solver of a tension distribution stopped without
    /// an answer or a certificate of infeasibility.
    #[error("the solver of {method} stopped without an answer: {status}")]
    SolverFailed {
        /// The tension-distribution method.
        method: &'static str,
        /// The solver's status, e.g. `MaxIterations`.
        status: String,
    },
}

/// A number as an error message shows it: at most six significant digits
/// (`1e300`, not 301 digits; `0.333333`), plain for magnitudes in
/// [1e-4, 1e6) (as Rust's `{:?}`: `0.6`, `12.0`), else in exponent form;
/// `NaN`, `inf`, `-inf`.
///
/// ```
/// use cspr_core::error::{Num, Nums};
/// assert_eq!(Num(1e300).to_string(), "1e300");
/// assert_eq!(Num(1.0 / 3.0).to_string(), "0.333333");
/// assert_eq!(Num(-2.5e-7).to_string(), "-2.5e-7");
/// assert_eq!(Num(12.0).to_string(), "12.0");
/// assert_eq!(Num(0.0).to_string(), "0.0");
/// assert_eq!(Nums(&[0.6, f64::NAN]).to_string(), "[0.6, NaN]");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if !v.is_finite() || v == 0.0 {
            return write!(f, "{v:?}");
        }
        // Six significant digits, then the shortest text of that value.
        let rounded = format!("{v:.5e}");
        let (mantissa, exp) = rounded.split_once('e').unwrap_or((&rounded, "0"));
        let exp: i32 = exp.parse().unwrap_or(0);
        if (-4..6).contains(&exp) {
            let r: f64 = rounded.parse().unwrap_or(v);
            write!(f, "{r:?}")
        } else {
            let m = mantissa.trim_end_matches('0').trim_end_matches('.');
            write!(f, "{m}e{exp}")
        }
    }
}

/// A list of numbers shown as [`Num`]s: `[0.6, 0.6, 1e300, 0]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nums<'a>(pub &'a [f64]);

impl std::fmt::Display for Nums<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[")?;
        for (i, v) in self.0.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{}", Num(*v))?;
        }
        write!(f, "]")
    }
}

impl Error {
    pub(crate) fn invalid(
        field: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidArgument {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// An [`Error::InvalidArgument`] with its reason rewritten by `f` (to
    /// name where it arose: a segment, a move); any other error as it is.
    pub(crate) fn explained(self, f: impl FnOnce(String) -> String) -> Self {
        match self {
            Error::InvalidArgument {
                field,
                value,
                reason,
            } => Error::InvalidArgument {
                field,
                value,
                reason: f(reason),
            },
            e => e,
        }
    }
}

/// [`Error::WrongSize`] naming `field` unless `got == expected`.
pub fn check_len(field: &str, got: usize, expected: usize) -> Result<()> {
    if got == expected {
        Ok(())
    } else {
        Err(Error::WrongSize {
            field: field.to_string(),
            expected,
            got,
        })
    }
}

/// Checks that `value` is finite; the error names `field`.
pub fn check_finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite {
            field: field.to_string(),
            value,
        })
    }
}

/// Checks that `value` is finite and > 0; the error names `field`.
pub fn check_positive(field: &str, value: f64) -> Result<f64> {
    check_finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(Error::NonPositive {
            field: field.to_string(),
            value,
        })
    }
}

/// Checks that `value` is finite and >= 0; the error names `field`.
pub fn check_non_negative(field: &str, value: f64) -> Result<f64> {
    check_finite(field, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::Negative {
            field: field.to_string(),
            value,
        })
    }
}

/// Checks that every entry of `values` is finite; the error names `field[i]`.
pub fn check_all_finite(field: &str, values: &[f64]) -> Result<()> {
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::NonFinite {
                field: format!("{field}[{i}]"),
                value: v,
            });
        }
    }
    Ok(())
}

/// Checks that a count `value` named `field` is at most `limit`; the error
/// is [`Error::TooLarge`] counting `unit`.
pub fn check_at_most(field: &str, value: usize, limit: usize, unit: &'static str) -> Result<usize> {
    if value <= limit {
        Ok(value)
    } else {
        Err(Error::TooLarge {
            field: field.to_string(),
            value: value.to_string(),
            size: value as f64,
            limit: limit as f64,
            unit,
        })
    }
}

/// `value` if every entry is finite, else [`Error::NonFiniteResult`]
/// naming `what` at pose `q`.
#[inline]
pub fn check_result<const R: usize, const C: usize>(
    what: &'static str,
    q: &[f64; POSE_LEN],
    value: nalgebra::SMatrix<f64, R, C>,
) -> Result<nalgebra::SMatrix<f64, R, C>> {
    if value.iter().all(|v| v.is_finite()) {
        Ok(value)
    } else {
        Err(Error::NonFiniteResult { what, q: *q })
    }
}
