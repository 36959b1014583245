//! Kinematics: cable vectors, lengths and unit vectors, motor angles (eq 6),
//! the structure matrix A(Q) (eq 10 with the corrected lever arm), its time
//! derivative, and forward kinematics alpha -> Q.
//!
//! Pose `q = [x, y, z, delta]` (m, m, m, rad). The cable vector of pair `i`
//! is `l_i = f_i - (p + R_z(delta) b_i)`, from the end-effector to the frame;
//! upper and lower cable share it.

use nalgebra::{Matrix4, Vector3, Vector4};

use crate::error::{check_all_finite, Error, Result};
use crate::robot::Robot;

/// Cable geometry of the four pairs at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cables {
    /// Unit vectors u_i, from the end-effector to the frame.
    pub unit: [Vector3<f64>; 4],
    /// Lengths L_i, m.
    pub length: Vector4<f64>,
    /// Attachment offsets R_z(delta) b_i in world axes, m.
    pub lever: [Vector3<f64>; 4],
}

/// Options of [`Robot::forward_kinematics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Stop when every |length residual| is below this, m. Default 1e-12.
    pub tolerance: f64,
    /// Iteration cap. Default 50.
    pub max_iterations: usize,
    /// Largest position change per Newton step, m. Default 0.05.
    pub max_step_position: f64,
    /// Largest yaw change per Newton step, rad. Default 0.1.
    pub max_step_yaw: f64,
}

impl Default for FkOptions {
    fn default() -> Self {
        FkOptions {
            tolerance: 1e-12,
            max_iterations: 50,
            max_step_position: 0.05,
            max_step_yaw: 0.1,
        }
    }
}

impl Robot {
    /// Unit vectors, lengths and levers of the four pairs at pose `q`.
    #[inline]
    pub fn cables(&self, q: &Vector4<f64>) -> Cables {
        let lever = self.levers(q.w);
        let l = self.vectors_from_levers(q, &lever);
        let length = Vector4::from_fn(|i, _| l[i].norm());
        let inv_length = length.map(|x| 1.0 / x);
        let unit = std::array::from_fn(|i| l[i] * inv_length[i]);
        Cables {
            unit,
            length,
            lever,
        }
    }

    /// Cable vectors l_i (end-effector to frame) at pose `q`, m.
    pub fn cable_vectors(&self, q: &Vector4<f64>) -> [Vector3<f64>; 4] {
        self.vectors_from_levers(q, &self.levers(q.w))
    }

    /// Attachment offsets R_z(delta) b_i in world axes, one sin/cos for all four.
    #[inline]
    fn levers(&self, delta: f64) -> [Vector3<f64>; 4] {
        let (s, c) = delta.sin_cos();
        self.attach
            .map(|b| Vector3::new(c * b.x - s * b.y, s * b.x + c * b.y, b.z))
    }

    /// l_i = f_i - p - R_z(delta) b_i from the levers of [`Robot::levers`].
    #[inline]
    fn vectors_from_levers(
        &self,
        q: &Vector4<f64>,
        lever: &[Vector3<f64>; 4],
    ) -> [Vector3<f64>; 4] {
        let p = q.xyz();
        std::array::from_fn(|i| self.exits[i] - p - lever[i])
    }

    /// Cable lengths L_i at pose `q`, m.
    pub fn cable_lengths(&self, q: &Vector4<f64>) -> Vector4<f64> {
        self.cables(q).length
    }

    /// Motor angles alpha_i = (L_i(q) - L0_i) / r_i, eq (6), rad.
    /// alpha > 0 pays cable out.
    pub fn motor_angles(&self, q: &Vector4<f64>) -> Vector4<f64> {
        (self.cable_lengths(q) - self.home_lengths).component_div(&self.radius)
    }

    /// Structure matrix A(q): column i is `[u_i ; (R_z(delta) b_i x u_i) . z]`,
    /// so that the cable wrench on the end-effector is `A T`. The moment row
    /// uses the true lever (rho = sqrt(w^2 + l^2)/2 for the paper's box), not
    /// eq (11)'s d. Duality: dL/dt = -A^T dq/dt.
    pub fn structure_matrix(&self, q: &Vector4<f64>) -> Matrix4<f64> {
        structure_from(&self.cables(q))
    }

    /// Time derivative of the structure matrix, dA/dt at pose `q` and pose
    /// rate `qd`.
    pub fn structure_matrix_dot(&self, q: &Vector4<f64>, qd: &Vector4<f64>) -> Matrix4<f64> {
        structure_dot_from(&self.cables(q), qd)
    }

    /// Forward kinematics: the pose whose motor angles are `alpha`.
    ///
    /// Newton on the four length equations `L_i(q) = L0_i + r_i alpha_i`,
    /// seeded by `guess` (default: home), with each step limited by
    /// [`FkOptions`] so that it does not jump to a mirrored root (delta + pi,
    /// or z reflected about the exit plane).
    ///
    /// Errors: [`Error::NonFinite`] for non-finite input,
    /// [`Error::NoConvergence`] after `max_iterations`, [`Error::OutsideFrame`]
    /// when the solution lies outside the frame, [`Error::Singular`] at a
    /// singular iterate.
    ///
    /// ```
    /// use nalgebra::Vector4;
    /// let robot = cspr_core::Robot::paper();
    /// let q = Vector4::new(0.3, 0.8, 0.4, 0.2);
    /// let alpha = robot.motor_angles(&q);
    /// let back = robot.forward_kinematics(&alpha, None, &Default::default()).unwrap();
    /// assert!((back - q).amax() < 1e-10);
    /// ```
    pub fn forward_kinematics(
        &self,
        alpha: &Vector4<f64>,
        guess: Option<&Vector4<f64>>,
        opts: &FkOptions,
    ) -> Result<Vector4<f64>> {
        check_all_finite("alpha", alpha.as_slice())?;
        if let Some(g) = guess {
            check_all_finite("guess", g.as_slice())?;
        }
        let target = self.home_lengths + self.radius.component_mul(alpha);
        let mut q = guess.copied().unwrap_or(self.home);
        let mut residual = f64::INFINITY;
        for _ in 0..opts.max_iterations {
            let c = self.cables(&q);
            let r = c.length - target;
            residual = r.amax();
            if residual <= opts.tolerance {
                self.check_pose("forward_kinematics", &q)?;
                return Ok(q);
            }
            // L(q + dq) ~ L(q) - A^T dq  =>  A^T dq = L(q) - target.
            let at = structure_from(&c).transpose();
            let mut dq = at.lu().solve(&r).ok_or(Error::Singular {
                what: "structure matrix",
                q: q.into(),
            })?;
            let sp = dq.xyz().norm() / opts.max_step_position;
            let sy = dq.w.abs() / opts.max_step_yaw;
            let s = sp.max(sy);
            if s > 1.0 {
                dq /= s;
            }
            q += dq;
        }
        Err(Error::NoConvergence {
            iterations: opts.max_iterations,
            residual,
            tolerance: opts.tolerance,
            q: q.into(),
        })
    }
}

/// Structure matrix from precomputed cable geometry.
#[inline]
pub(crate) fn structure_from(c: &Cables) -> Matrix4<f64> {
    // Column-major: entry i is column i, [u_i ; (b_i x u_i) . z].
    Matrix4::from(std::array::from_fn(|i| {
        let u = &c.unit[i];
        let b = &c.lever[i];
        [u.x, u.y, u.z, b.x * u.y - b.y * u.x]
    }))
}

/// dA/dt from precomputed cable geometry and the pose rate.
#[inline]
pub(crate) fn structure_dot_from(c: &Cables, qd: &Vector4<f64>) -> Matrix4<f64> {
    let pd = qd.xyz();
    let wd = qd.w;
    let inv_length = c.length.map(|x| 1.0 / x);
    Matrix4::from(std::array::from_fn(|i| {
        let u = &c.unit[i];
        let b = &c.lever[i];
        // d(R b)/dt = delta' z x (R b)
        let bd = Vector3::new(-wd * b.y, wd * b.x, 0.0);
        // l' = -p' - (R b)', u' = (l' - u (u . l')) / L
        let ld = -pd - bd;
        let ud = (ld - u * u.dot(&ld)) * inv_length[i];
        [
            ud.x,
            ud.y,
            ud.z,
            bd.x * u.y - bd.y * u.x + b.x * ud.y - b.y * ud.x,
        ]
    }))
}

/// The velocity product A'^T Q' (m/s^2 per pair) from precomputed cable
/// geometry, without forming A'.
///
/// Since L' = -A^T Q', L'' = -(A^T Q'' + A'^T Q'), so A'^T Q' is -L'' at
/// Q'' = 0. With l' = -p' - delta' z x (R b) and, at Q'' = 0,
/// l'' = delta'^2 (R b)_xy: L'' = (|l'|^2 - (u . l')^2) / L + u . l''.
#[inline]
pub(crate) fn structure_dot_tr_mul_from(c: &Cables, qd: &Vector4<f64>) -> Vector4<f64> {
    let pd = qd.xyz();
    let wd = qd.w;
    Vector4::from_fn(|i, _| {
        let u = &c.unit[i];
        let b = &c.lever[i];
        let ld = Vector3::new(-pd.x + wd * b.y, -pd.y - wd * b.x, -pd.z);
        let ul = u.dot(&ld);
        let ldd_along = wd * wd * (u.x * b.x + u.y * b.y);
        -((ld.norm_squared() - ul * ul) / c.length[i] + ldd_along)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn workspace_pose() -> impl Strategy<Value = Vector4<f64>> {
        (0.15..1.05f64, 0.2..1.0f64, 0.1..0.9f64, -0.6..0.6f64)
            .prop_map(|(x, y, z, d)| Vector4::new(x, y, z, d))
    }

    #[test]
    fn lever_arm_is_rho_not_d() {
        // Erratum pin: the Z-moment lever is sqrt(w^2 + l^2)/2 = 0.1118 m.
        let r = Robot::paper();
        let c = r.cables(&r.home());
        let rho = (0.1f64.powi(2) + 0.2f64.powi(2)).sqrt() / 2.0;
        for b in c.lever {
            assert!((b.xy().norm() - rho).abs() < 1e-12);
        }
        // The moment row equals |b_xy x u_xy| and stays below rho |u_xy|.
        let a = r.structure_matrix(&Vector4::new(0.4, 0.7, 0.5, 0.3));
        for i in 0..4 {
            assert!(a[(3, i)].abs() <= rho * (1.0 - a[(2, i)] * a[(2, i)]).sqrt() + 1e-12);
        }
    }

    #[test]
    fn home_motor_angles_are_zero() {
        let r = Robot::paper();
        assert!(r.motor_angles(&r.home()).amax() < 1e-15);
    }

    #[test]
    fn paying_out_moves_down() {
        // alpha > 0 pays out: lower pose, larger angles.
        let r = Robot::paper();
        let low = r.motor_angles(&Vector4::new(0.6, 0.6, 0.3, 0.0));
        assert!(low.iter().all(|&a| a > 0.0));
    }

    proptest! {
        #[test]
        fn structure_matrix_is_minus_length_gradient(q in workspace_pose()) {
            let r = Robot::paper();
            let a = r.structure_matrix(&q);
            let h = 1e-6;
            for j in 0..4 {
                let mut e = Vector4::zeros();
                e[j] = h;
                let dl = (r.cable_lengths(&(q + e)) - r.cable_lengths(&(q - e))) / (2.0 * h);
                for i in 0..4 {
                    // dL_i/dq_j = -A_ji
                    prop_assert!((dl[i] + a[(j, i)]).abs() < 1e-8, "i={} j={} {} {}", i, j, dl[i], a[(j, i)]);
                }
            }
        }

        #[test]
        fn structure_matrix_dot_matches_time_difference(q in workspace_pose(),
                                                       qd in prop::array::uniform4(-2.0..2.0f64)) {
            let r = Robot::paper();
            let qd = Vector4::from(qd);
            let h = 1e-6;
            let fd = (r.structure_matrix(&(q + qd * h)) - r.structure_matrix(&(q - qd * h))) / (2.0 * h);
            let ad = r.structure_matrix_dot(&q, &qd);
            prop_assert!((fd - ad).amax() < 1e-7, "{}", (fd - ad).amax());
        }

        #[test]
        fn fk_inverts_ik_from_home(q in workspace_pose()) {
            let r = Robot::paper();
            let alpha = r.motor_angles(&q);
            let back = r.forward_kinematics(&alpha, None, &FkOptions::default()).unwrap();
            prop_assert!((back - q).amax() < 1e-9, "{:?} -> {:?}", q, back);
        }
    }

    proptest! {
        #[test]
        fn velocity_product_equals_structure_matrix_dot(q in workspace_pose(),
                                                        qd in prop::array::uniform4(-2.0..2.0f64)) {
            let r = Robot::paper();
            let qd = Vector4::from(qd);
            let c = r.cables(&q);
            let direct = structure_dot_tr_mul_from(&c, &qd);
            let matrix = r.structure_matrix_dot(&q, &qd).tr_mul(&qd);
            prop_assert!((direct - matrix).amax() < 1e-12 * (1.0 + matrix.amax()), "{direct:?} {matrix:?}");
        }
    }

    #[test]
    fn fk_reports_non_convergence_and_bad_input() {
        let r = Robot::paper();
        let alpha = r.motor_angles(&Vector4::new(0.2, 0.3, 0.2, 0.4));
        let opts = FkOptions {
            max_iterations: 2,
            ..Default::default()
        };
        assert!(matches!(
            r.forward_kinematics(&alpha, None, &opts),
            Err(Error::NoConvergence { iterations: 2, .. })
        ));
        let mut bad = alpha;
        bad[2] = f64::NAN;
        assert!(matches!(
            r.forward_kinematics(&bad, None, &FkOptions::default()),
            Err(Error::NonFinite { ref field, .. }) if field == "alpha[2]"
        ));
    }

    #[test]
    fn fk_outside_frame_is_an_error() {
        // Lengths of a pose above the exits (z > H): reachable only outside the frame.
        let r = Robot::paper();
        let alpha = r.motor_angles(&Vector4::new(0.6, 0.6, 1.5, 0.0));
        let guess = Vector4::new(0.6, 0.6, 1.5, 0.0);
        assert!(matches!(
            r.forward_kinematics(&alpha, Some(&guess), &FkOptions::default()),
            Err(Error::OutsideFrame { .. })
        ));
    }
}
