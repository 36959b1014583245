//! The end-effector as a rigid body: unit quaternion (w, x, y, z) of the
//! rotation R (EE to world), its rate, the Z-Y-X angles, the body inertia.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

use crate::dynamics::Payload;
use crate::error::{Error, Result};
use crate::model::robot::Robot;
use crate::model::sizes::{QuaternionVector, DOF};

/// Iteration cap of the rotation extraction in [`quaternion`] (an
/// orthonormal matrix converges in a few; the cap only bounds the loop).
const MAX_ROTATION_ITERATIONS: usize = 100;

/// R of the quaternion `q` = (w, x, y, z), normalised first (the stages of
/// an RK4 step carry a quaternion that is unit only to O(h^5)).
#[inline]
pub fn rotation(q: &QuaternionVector) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
        .to_rotation_matrix()
        .into_inner()
}

/// The quaternion (w, x, y, z) of a rotation matrix `r` (its rotation
/// part, by a bounded iteration). Errors: an entry of `r` that is not
/// finite ([`Error::NonFiniteResult`] naming `what` at pose `q`), on which
/// the iteration would never converge.
pub fn quaternion(
    what: &'static str,
    q: &[f64; DOF],
    r: &Matrix3<f64>,
) -> Result<QuaternionVector> {
    if !r.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFiniteResult { what, q: *q });
    }
    let u: UnitQuaternion<f64> = Rotation3::from_matrix_eps(
        r,
        f64::EPSILON,
        MAX_ROTATION_ITERATIONS,
        Rotation3::identity(),
    )
    .into();
    let u = u.quaternion();
    let v = QuaternionVector::new(u.w, u.i, u.j, u.k);
    // One sign convention: w >= 0.
    Ok(if v[0] < 0.0 { -v } else { v })
}

/// q' = 1/2 [0, omega] (x) q, omega in world axes (Hamilton product).
#[inline]
pub fn quaternion_rate(q: &QuaternionVector, omega: &Vector3<f64>) -> QuaternionVector {
    let v = Vector3::new(q[1], q[2], q[3]);
    let w = -omega.dot(&v);
    let xyz = omega * q[0] + omega.cross(&v);
    QuaternionVector::new(w, xyz.x, xyz.y, xyz.z) * 0.5
}

/// `exp([theta]x)`: the rotation by the vector `theta` (rad).
pub fn exp_rotation(theta: &Vector3<f64>) -> Matrix3<f64> {
    UnitQuaternion::from_scaled_axis(*theta)
        .to_rotation_matrix()
        .into_inner()
}

/// R_z(yaw).
pub fn rotation_z(yaw: f64) -> Matrix3<f64> {
    exp_rotation(&Vector3::new(0.0, 0.0, yaw))
}

/// (roll, pitch, yaw) with R = R_z(yaw) R_y(pitch) R_x(roll), rad.
#[inline]
pub fn roll_pitch_yaw(r: &Matrix3<f64>) -> Vector3<f64> {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    Vector3::new(roll, pitch, yaw)
}

/// d(yaw)/dt for the world angular velocity `omega` at rotation `r`.
#[inline]
pub fn yaw_rate(r: &Matrix3<f64>, omega: &Vector3<f64>) -> f64 {
    // omega = yaw' e_z + pitch' R_z e_y + roll' R_z R_y e_x; in the R_z frame
    // c = R_z^T omega: c1 = roll' cos(pitch), c3 = yaw' - roll' sin(pitch).
    let rpy = roll_pitch_yaw(r);
    let (s, c) = rpy.z.sin_cos();
    let c1 = c * omega.x + s * omega.y;
    omega.z + c1 * rpy.y.tan()
}

/// Diagonal of the body inertia I_b (EE frame, about the box centre) with
/// the payload: box values about x and y (MODEL: m_e (l^2 + h^2) / 12,
/// m_e (w^2 + h^2) / 12), I_z of the robot plus the payload's, kg m^2.
pub fn body_inertia(robot: &Robot, payload: Payload) -> Vector3<f64> {
    let ee = &robot.params().end_effector;
    let (w, l, h, m) = (ee.width, ee.length, ee.height, ee.mass);
    Vector3::new(
        m * (l * l + h * h) / 12.0,
        m * (w * w + h * h) / 12.0,
        ee.inertia_z + payload.inertia_z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_round_trip_and_yaw_rate_by_differences() {
        let (roll, pitch, yaw) = (0.1, -0.2, 0.7);
        let r = exp_rotation(&Vector3::new(0.0, 0.0, yaw))
            * exp_rotation(&Vector3::new(0.0, pitch, 0.0))
            * exp_rotation(&Vector3::new(roll, 0.0, 0.0));
        let a = roll_pitch_yaw(&r);
        assert!((a - Vector3::new(roll, pitch, yaw)).amax() < 1e-14);
        let q = quaternion("r", &[0.0; 4], &r).unwrap();
        assert!((rotation(&q) - r).amax() < 1e-14);
        // yaw' against a difference of yaw along R(t) = exp(t [omega]) R.
        let omega = Vector3::new(0.3, -0.5, 0.9);
        let eps = 1e-6;
        let yaw_at = |t: f64| roll_pitch_yaw(&(exp_rotation(&(omega * t)) * r)).z;
        let fd = (yaw_at(eps) - yaw_at(-eps)) / (2.0 * eps);
        assert!((yaw_rate(&r, &omega) - fd).abs() < 1e-8);
        // q' against a difference of the quaternion.
        let q_at = |t: f64| quaternion("r", &[0.0; 4], &(exp_rotation(&(omega * t)) * r)).unwrap();
        let fd = (q_at(eps) - q_at(-eps)) / (2.0 * eps);
        assert!((quaternion_rate(&q, &omega) - fd).amax() < 1e-8);
    }

    #[test]
    fn a_non_finite_rotation_is_an_error_not_a_hang() {
        for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY] {
            let mut r = exp_rotation(&Vector3::new(0.2, -0.1, 0.4));
            r[(1, 2)] = bad;
            let e = quaternion("rotation", &[0.5, 0.5, 0.5, 0.0], &r).unwrap_err();
            assert!(
                matches!(
                    e,
                    Error::NonFiniteResult {
                        what: "rotation",
                        ..
                    }
                ),
                "{e:?}"
            );
        }
        // A matrix far from a rotation still ends (bounded iteration).
        let q = quaternion("r", &[0.0; 4], &(Matrix3::from_element(1e300))).unwrap();
        assert!(q.iter().all(|v| v.is_finite()));
    }
}
