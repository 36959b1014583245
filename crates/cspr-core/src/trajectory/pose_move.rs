//! A pose-to-pose move of any [`CableRobot`]: the position on the straight
//! line from `a` to `b`, the orientation by slerp from `a` to `b` (the
//! shortest turn), both on one time law `σ(t / T)`, sampled every `dt`.
//!
//! ```text
//! p(t) = p_a + σ (p_b − p_a)             v = σ' Δp,   a = σ'' Δp
//! R(t) = exp(σ φ) R_a,  φ = log(R_b R_aᵀ) (rotation vector, world axes)
//! ω = σ' φ,  ω' = σ'' φ                  (world axes)
//! ```
//!
//! with `σ' = dσ/dt`. The samples are `t_k = k dt`, `k = 0 ..= ceil(T /
//! dt)`: the last one is at or after `T` and holds the end pose at rest.
//! The rows of [`PoseMove::q`] are poses in the layout of the platform
//! ([`crate::model::platform`]: 7 for spatial, `p` then the quaternion
//! `(w, x, y, z)`; 3 for point; 2 for planar), the rows of
//! [`PoseMove::qd`] and [`PoseMove::qdd`] twists and their rates (n
//! entries: `(v, ω)` world axes for spatial).
//!
//! ```
//! use cspr_core::model::CableRobot;
//! use cspr_core::trajectory::pose_move::{pose_move, MoveLaw};
//! let r = CableRobot::builtin("point4").unwrap();
//! let m = pose_move(&r, &[0.0, 0.0, 0.5], &[0.1, 0.0, 0.6], 1.0, MoveLaw::Quintic, 1e-2).unwrap();
//! assert_eq!((m.q.nrows(), m.q.ncols(), m.qd.ncols()), (101, 3, 3));
//! assert!((m.q[(100, 0)] - 0.1).abs() < 1e-15 && m.qd[(100, 0)] == 0.0);
//! ```

use std::fmt;
use std::str::FromStr;

use nalgebra::{DMatrix, UnitQuaternion, Vector3};

use super::time_law::TimeLaw;
use crate::error::{check_positive, Error, Num, Result};
use crate::limits::MAX_LOG_BYTES;
use crate::model::{CableRobot, PlatformKind, Pose};

/// The time law `σ(τ)`, `τ = t / T`, of a [`pose_move`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MoveLaw {
    /// `10 τ³ − 15 τ⁴ + 6 τ⁵`: at rest with zero acceleration at both ends.
    #[default]
    Quintic,
    /// `3 τ² − 2 τ³`: at rest at both ends; the acceleration jumps there.
    Cubic,
    /// `τ`: constant speed; the velocity jumps at both ends.
    Linear,
}

impl MoveLaw {
    /// Every law.
    pub const ALL: [MoveLaw; 3] = [MoveLaw::Quintic, MoveLaw::Cubic, MoveLaw::Linear];

    /// `"quintic"`, `"cubic"` or `"linear"`.
    pub const fn name(self) -> &'static str {
        match self {
            MoveLaw::Quintic => "quintic",
            MoveLaw::Cubic => "cubic",
            MoveLaw::Linear => "linear",
        }
    }

    /// `(σ, dσ/dτ, d²σ/dτ²)` at `τ` in `[0, 1]`.
    pub fn eval(self, tau: f64) -> [f64; 3] {
        match self {
            MoveLaw::Quintic => TimeLaw::Quintic.eval(tau),
            MoveLaw::Cubic => TimeLaw::Cubic.eval(tau),
            MoveLaw::Linear => [tau, 1.0, 0.0],
        }
    }
}

impl fmt::Display for MoveLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for MoveLaw {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        MoveLaw::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| Error::invalid("law", s, "one of \"quintic\", \"cubic\", \"linear\""))
    }
}

/// The samples of a [`pose_move`] (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseMove {
    /// Sample times `k dt`, s (N entries).
    pub t: Vec<f64>,
    /// Poses, N x P (m; the quaternion is unit).
    pub q: DMatrix<f64>,
    /// Twists, N x n (m/s, rad/s; world axes).
    pub qd: DMatrix<f64>,
    /// Twist rates, N x n (m/s^2, rad/s^2; world axes).
    pub qdd: DMatrix<f64>,
}

impl PoseMove {
    /// Number of samples N.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there is no sample (never: a move has at least two).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// The move of `robot`'s platform from pose `a` to pose `b` (each in the
/// layout of its kind) in `duration` s on `law`, sampled every `dt` s
/// (module docs).
///
/// Errors: poses of the wrong size, not finite or with a quaternion off
/// unit norm ([`Pose::from_slice`], named `pose_a` and `pose_b`), a
/// `duration` or `dt` not finite and positive, more samples than
/// [`MAX_LOG_BYTES`] holds ([`Error::TooLarge`]).
pub fn pose_move(
    robot: &CableRobot,
    a: &[f64],
    b: &[f64],
    duration: f64,
    law: MoveLaw,
    dt: f64,
) -> Result<PoseMove> {
    let kind = robot.kind();
    let pa = Pose::from_slice_named("pose_a", kind, a)?;
    let pb = Pose::from_slice_named("pose_b", kind, b)?;
    check_positive("duration", duration)?;
    check_positive("dt", dt)?;
    let (size, n) = (kind.pose_size(), kind.dof());
    let steps = (duration / dt).ceil();
    let row_bytes = (size + 2 * n + 1) * std::mem::size_of::<f64>();
    let bytes = (steps + 1.0) * row_bytes as f64;
    if bytes.is_nan() || bytes > MAX_LOG_BYTES as f64 {
        return Err(Error::TooLarge {
            field: "duration / dt".into(),
            value: format!("{} / {}", Num(duration), Num(dt)),
            size: bytes,
            limit: MAX_LOG_BYTES as f64,
            unit: "bytes of samples",
        });
    }
    let count = steps as usize + 1;
    let dp = pb.position() - pa.position();
    let phi = (pb.rotation() * pa.rotation().inverse()).scaled_axis();
    let mut out = PoseMove {
        t: Vec::with_capacity(count),
        q: DMatrix::zeros(count, size),
        qd: DMatrix::zeros(count, n),
        qdd: DMatrix::zeros(count, n),
    };
    let mut row = [0.0; 7];
    for k in 0..count {
        let t = k as f64 * dt;
        out.t.push(t);
        let [s, ds, dds] = if t >= duration {
            [1.0, 0.0, 0.0]
        } else {
            let [s, ds, dds] = law.eval(t / duration);
            [s, ds / duration, dds / (duration * duration)]
        };
        let p = if t >= duration {
            pb.position()
        } else {
            pa.position() + dp * s
        };
        let pose = match kind {
            PlatformKind::Spatial => {
                let rot = if t >= duration {
                    pb.rotation()
                } else {
                    UnitQuaternion::from_scaled_axis(phi * s) * pa.rotation()
                };
                Pose::spatial(p, rot)
            }
            PlatformKind::Point => Pose::point(p),
            PlatformKind::Planar => Pose::planar(p.x, p.z),
        };
        pose.write_to(&mut row[..size]);
        for (c, &v) in row[..size].iter().enumerate() {
            out.q[(k, c)] = v;
        }
        let (v, a, w, alpha) = (dp * ds, dp * dds, phi * ds, phi * dds);
        write_twist(kind, &v, &w, &mut out.qd, k);
        write_twist(kind, &a, &alpha, &mut out.qdd, k);
    }
    if out.qd.iter().chain(out.qdd.iter()).any(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "duration",
            Num(duration),
            "is too short for this move: its velocity or acceleration overflows f64",
        ));
    }
    Ok(out)
}

/// Row `k` of `m` from linear and angular parts in the layout of `kind`.
fn write_twist(
    kind: PlatformKind,
    lin: &Vector3<f64>,
    ang: &Vector3<f64>,
    m: &mut DMatrix<f64>,
    k: usize,
) {
    match kind {
        PlatformKind::Spatial => {
            for c in 0..3 {
                m[(k, c)] = lin[c];
                m[(k, 3 + c)] = ang[c];
            }
        }
        PlatformKind::Point => {
            for c in 0..3 {
                m[(k, c)] = lin[c];
            }
        }
        PlatformKind::Planar => {
            m[(k, 0)] = lin.x;
            m[(k, 1)] = lin.z;
        }
    }
}

#[cfg(test)]
#[path = "pose_move_tests.rs"]
mod tests;
