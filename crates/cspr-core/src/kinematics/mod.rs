//! Kinematics: cable vectors, lengths and unit vectors, motor angles (eq 6),
//! the structure matrix A(Q) (eq 10 with the corrected lever arm), its time
//! derivative, and forward kinematics alpha -> Q.
//!
//! Pose `q = [x, y, z, delta]` (m, m, m, rad). The cable vector of pair `i`
//! is `l_i = f_i - (p + R_z(delta) b_i)`, from the end-effector to the frame;
//! upper and lower cable share it.

pub mod general;

use nalgebra::Vector3;

use crate::error::{check_all_finite, check_at_most, check_positive, Error, Result};
use crate::limits::{MAX_FK_ITERATIONS, MIN_CABLE_LENGTH, MIN_RCOND};
use crate::math::linalg::{solve4_columns, IDENTITY_ROWS};
use crate::math::{trig::sin_cos, Lane};
use crate::model::robot::Robot;
use crate::model::sizes::{InverseStructureMatrix, PairVector, PoseVector, StructureMatrix, PAIRS};

/// Cable geometry of the four pairs at one pose (of one run, or of four
/// runs in the lanes of [`crate::math::F64x4`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cables<T: Lane = f64> {
    /// Unit vectors u_i, from the end-effector to the frame.
    pub unit: [Vector3<T>; PAIRS],
    /// Lengths L_i, m.
    pub length: PairVector<T>,
    /// Attachment offsets R_z(delta) b_i in world axes, m.
    pub lever: [Vector3<T>; PAIRS],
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

impl FkOptions {
    /// Checks the options: `tolerance`, `max_step_position` and
    /// `max_step_yaw` finite and > 0, `max_iterations` in
    /// `1..=`[`MAX_FK_ITERATIONS`].
    pub fn validate(&self) -> Result<()> {
        check_positive("tol", self.tolerance)?;
        check_positive("max_step_position", self.max_step_position)?;
        check_positive("max_step_yaw", self.max_step_yaw)?;
        if self.max_iterations == 0 {
            return Err(Error::invalid("max_iter", 0, "must be >= 1"));
        }
        check_at_most(
            "max_iter",
            self.max_iterations,
            MAX_FK_ITERATIONS,
            "iterations",
        )?;
        Ok(())
    }
}

/// Reciprocal condition number of `a` in the 1-norm,
/// `1 / (|a|_1 |a^-1|_1)`: 1 for an orthogonal matrix, 0 for a singular
/// one (or one with a non-finite entry). The inverse comes from Gaussian
/// elimination with partial pivoting, the same one that solves for the
/// tensions in the inverse dynamics.
pub fn rcond(a: &StructureMatrix) -> f64 {
    rcond_from(a, solve4_columns(a, &IDENTITY_ROWS).as_ref())
}

/// [`rcond`] of `a` from its inverse `inv` (`None`: `a` is singular).
#[inline(always)]
fn rcond_from(a: &StructureMatrix, inv: Option<&InverseStructureMatrix>) -> f64 {
    // The 1-norm of `a` or of its inverse (the same type while DOF == PAIRS).
    let norm1 = |m: &StructureMatrix| {
        let col = |j: usize| m[(0, j)].abs() + m[(1, j)].abs() + m[(2, j)].abs() + m[(3, j)].abs();
        col(0).max(col(1)).max(col(2).max(col(3)))
    };
    match inv {
        Some(inv) => {
            let r = 1.0 / (norm1(a) * norm1(inv));
            if r.is_finite() {
                r
            } else {
                0.0
            }
        }
        None => 0.0,
    }
}

impl Robot {
    /// [`Error::ZeroLengthCable`] when a cable of pose `q` is shorter than
    /// [`MIN_CABLE_LENGTH`] (its direction, and with it the structure
    /// matrix and its rate, is then not defined).
    #[inline]
    pub fn check_cable_lengths(&self, q: &PoseVector, c: &Cables) -> Result<()> {
        let (pair, length) = (c.length.imin(), c.length.min());
        if length < MIN_CABLE_LENGTH {
            return Err(Error::ZeroLengthCable {
                pair,
                length,
                min: MIN_CABLE_LENGTH,
                q: (*q).into(),
            });
        }
        Ok(())
    }

    /// Checks that the structure matrix at pose `q` can be solved:
    /// every cable at least [`MIN_CABLE_LENGTH`] long and the reciprocal
    /// condition number [`rcond`] of A(q) at least [`MIN_RCOND`]
    /// ([`Error::IllConditioned`] otherwise, e.g. all cables horizontal).
    pub fn check_conditioning(&self, q: &PoseVector) -> Result<()> {
        let c = self.cables(q);
        self.check_cable_lengths(q, &c)?;
        check_rcond("structure matrix", q, &structure_from(&c))
    }

    /// Unit vectors, lengths and levers of the four pairs at pose `q`.
    ///
    /// Always inlined: it is the first part of every dynamics evaluation,
    /// and a call would pass its 28 values through memory.
    #[inline(always)]
    pub fn cables<T: Lane>(&self, q: &PoseVector<T>) -> Cables<T> {
        let lever = self.levers(q.w);
        let l = self.vectors_from_levers(q, &lever);
        let length = PairVector::new(norm(&l[0]), norm(&l[1]), norm(&l[2]), norm(&l[3]));
        let inv_length = PairVector::new(
            T::one() / length[0],
            T::one() / length[1],
            T::one() / length[2],
            T::one() / length[3],
        );
        let unit = each_pair(|i| {
            let k = inv_length[i];
            Vector3::new(l[i].x * k, l[i].y * k, l[i].z * k)
        });
        Cables {
            unit,
            length,
            lever,
        }
    }

    /// Cable vectors l_i (end-effector to frame) at pose `q`, m.
    pub fn cable_vectors(&self, q: &PoseVector) -> [Vector3<f64>; PAIRS] {
        self.vectors_from_levers(q, &self.levers(q.w))
    }

    /// Attachment offsets R_z(delta) b_i in world axes, one sin/cos for all four.
    /// The sine and cosine are [`sin_cos`], the same in the scalar path and
    /// in the lanes.
    #[inline(always)]
    fn levers<T: Lane>(&self, delta: T) -> [Vector3<T>; PAIRS] {
        let (s, c) = sin_cos(delta);
        each_pair(|i| {
            let b = &self.attach[i];
            let (bx, by) = (T::splat(b.x), T::splat(b.y));
            Vector3::new(c * bx - s * by, s * bx + c * by, T::splat(b.z))
        })
    }

    /// l_i = f_i - p - R_z(delta) b_i from the levers of [`Robot::levers`].
    #[inline(always)]
    fn vectors_from_levers<T: Lane>(
        &self,
        q: &PoseVector<T>,
        lever: &[Vector3<T>; PAIRS],
    ) -> [Vector3<T>; PAIRS] {
        each_pair(|i| {
            let (f, b) = (&self.exits[i], &lever[i]);
            Vector3::new(
                T::splat(f.x) - q.x - b.x,
                T::splat(f.y) - q.y - b.y,
                T::splat(f.z) - q.z - b.z,
            )
        })
    }

    /// Cable lengths L_i at pose `q`, m.
    pub fn cable_lengths(&self, q: &PoseVector) -> PairVector {
        self.cables(q).length
    }

    /// Motor angles alpha_i = (L_i(q) - L0_i) / r_i, eq (6), rad.
    /// alpha > 0 pays cable out.
    pub fn motor_angles(&self, q: &PoseVector) -> PairVector {
        self.motor_angles_from(&self.cables(q))
    }

    /// [`Robot::motor_angles`] from the cable geometry `c` of the pose.
    #[inline(always)]
    pub(crate) fn motor_angles_from<T: Lane>(&self, c: &Cables<T>) -> PairVector<T> {
        let (l, home, r) = (&c.length, &self.home_lengths, &self.radius);
        let angle = |i: usize| (l[i] - T::splat(home[i])) / T::splat(r[i]);
        PairVector::new(angle(0), angle(1), angle(2), angle(3))
    }

    /// Structure matrix A(q): column i is `[u_i ; (R_z(delta) b_i x u_i) . z]`,
    /// so that the cable wrench on the end-effector is `A T`. The moment row
    /// uses the true lever (rho = sqrt(w^2 + l^2)/2 for the paper's box), not
    /// eq (11)'s d. Duality: dL/dt = -A^T dq/dt.
    pub fn structure_matrix(&self, q: &PoseVector) -> StructureMatrix {
        structure_from(&self.cables(q))
    }

    /// Time derivative of the structure matrix, dA/dt at pose `q` and pose
    /// rate `qd`.
    pub fn structure_matrix_dot(&self, q: &PoseVector, qd: &PoseVector) -> StructureMatrix {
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
    /// use cspr_core::model::PoseVector;
    /// let robot = cspr_core::Robot::paper();
    /// let q = PoseVector::new(0.3, 0.8, 0.4, 0.2);
    /// let alpha = robot.motor_angles(&q);
    /// let back = robot.forward_kinematics(&alpha, None, &Default::default()).unwrap();
    /// assert!((back - q).amax() < 1e-10);
    /// ```
    pub fn forward_kinematics(
        &self,
        alpha: &PairVector,
        guess: Option<&PoseVector>,
        opts: &FkOptions,
    ) -> Result<PoseVector> {
        check_all_finite("alpha", alpha.as_slice())?;
        if let Some(g) = guess {
            check_all_finite("guess", g.as_slice())?;
        }
        opts.validate()?;
        let target = self.home_lengths + self.radius.component_mul(alpha);
        let mut q = guess.copied().unwrap_or(self.home);
        let mut residual = f64::INFINITY;
        for k in 0..opts.max_iterations {
            crate::interrupt::poll(k, "forward_kinematics")?;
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

/// [`Error::IllConditioned`] naming `what` when [`rcond`] of `a` is below
/// [`MIN_RCOND`].
pub(crate) fn check_rcond(what: &'static str, q: &PoseVector, a: &StructureMatrix) -> Result<()> {
    check_rcond_from(what, q, a, solve4_columns(a, &IDENTITY_ROWS).as_ref())
}

/// [`check_rcond`] with the inverse `inv` of `a` already computed.
#[inline(always)]
pub(crate) fn check_rcond_from(
    what: &'static str,
    q: &PoseVector,
    a: &StructureMatrix,
    inv: Option<&InverseStructureMatrix>,
) -> Result<()> {
    let r = rcond_from(a, inv);
    if r >= MIN_RCOND {
        Ok(())
    } else {
        Err(Error::IllConditioned {
            what,
            q: (*q).into(),
            rcond: r,
            threshold: MIN_RCOND,
        })
    }
}

/// Structure matrix from precomputed cable geometry.
#[inline(always)]
pub(crate) fn structure_from<T: Lane>(c: &Cables<T>) -> StructureMatrix<T> {
    // Column-major: entry i is column i, [u_i ; (b_i x u_i) . z].
    StructureMatrix::from(each_pair(|i| {
        let u = &c.unit[i];
        let b = &c.lever[i];
        [u.x, u.y, u.z, b.x * u.y - b.y * u.x]
    }))
}

/// `[f(0), f(1), f(2), f(3)]`, one entry per pair, written out (not
/// `std::array::from_fn` or `map`, which the compiler may leave as calls:
/// a hot path at [`crate::math::F64x4`] must be one function).
#[inline(always)]
pub(crate) fn each_pair<V>(f: impl Fn(usize) -> V) -> [V; PAIRS] {
    [f(0), f(1), f(2), f(3)]
}

/// dA/dt from precomputed cable geometry and the pose rate.
#[inline]
pub(crate) fn structure_dot_from(c: &Cables, qd: &PoseVector) -> StructureMatrix {
    let pd = qd.xyz();
    let wd = qd.w;
    let inv_length = c.length.map(|x| 1.0 / x);
    StructureMatrix::from(std::array::from_fn(|i| {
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
#[inline(always)]
pub(crate) fn structure_dot_tr_mul_from<T: Lane>(
    c: &Cables<T>,
    qd: &PoseVector<T>,
) -> PairVector<T> {
    let pair = |i| velocity_product(c, qd, i);
    PairVector::new(pair(0), pair(1), pair(2), pair(3))
}

/// Entry `i` of [`structure_dot_tr_mul_from`].
#[inline(always)]
fn velocity_product<T: Lane>(c: &Cables<T>, qd: &PoseVector<T>, i: usize) -> T {
    let (pd, wd) = (Vector3::new(qd.x, qd.y, qd.z), qd.w);
    let u = &c.unit[i];
    let b = &c.lever[i];
    let ld = Vector3::new(-pd.x + wd * b.y, -pd.y - wd * b.x, -pd.z);
    let ul = u.x * ld.x + u.y * ld.y + u.z * ld.z;
    let ldd_along = wd * wd * (u.x * b.x + u.y * b.y);
    -((norm_squared(&ld) - ul * ul) / c.length[i] + ldd_along)
}

/// `|v|^2`, summed in the order of nalgebra's `norm_squared`.
#[inline(always)]
fn norm_squared<T: Lane>(v: &Vector3<T>) -> T {
    v.x * v.x + v.y * v.y + v.z * v.z
}

/// `|v|`, as nalgebra's `norm`.
#[inline(always)]
fn norm<T: Lane>(v: &Vector3<T>) -> T {
    norm_squared(v).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix4, Vector4};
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

    proptest! {
        #[test]
        fn workspace_poses_are_well_conditioned(q in workspace_pose()) {
            let r = Robot::paper();
            prop_assert!(rcond(&r.structure_matrix(&q)) > 1e3 * MIN_RCOND);
            prop_assert!(r.check_conditioning(&q).is_ok());
        }

        #[test]
        fn near_horizontal_cables_are_singular(x in 0.2..1.0f64, y in 0.2..1.0f64,
                                                 d in -0.3..0.3f64, dz in -1e-10..1e-10f64) {
            // Upper exits at H, upper attachments at +h/2: every cable is
            // horizontal at z = H - h/2 (1.1 m), whatever x, y and delta.
            let r = Robot::paper();
            let q = Vector4::new(x, y, 1.1 + dz, d);
            let e = r.check_conditioning(&q).unwrap_err();
            prop_assert!(matches!(e, Error::IllConditioned { rcond, .. } if rcond < MIN_RCOND), "{e}");
        }
    }

    #[test]
    fn zero_length_cable_is_singular() {
        // Pair 0's upper attachment on its exit (0, 0, 1.2): p = exit - b.
        let r = Robot::paper();
        for eps in [0.0, 1e-12, 1e-9] {
            let q = Vector4::new(0.05 + eps, 0.1, 1.1, 0.0);
            assert!(matches!(
                r.check_conditioning(&q),
                Err(Error::ZeroLengthCable { pair: 0, .. })
            ));
        }
        assert!(rcond(&Matrix4::identity()) == 1.0);
        assert!(rcond(&Matrix4::zeros()) == 0.0);
        assert!(rcond(&Matrix4::repeat(f64::NAN)) == 0.0);
    }

    #[test]
    fn fk_options_are_bounded() {
        let r = Robot::paper();
        let alpha = Vector4::zeros();
        for (max_iterations, tolerance) in [(0, 1e-12), (MAX_FK_ITERATIONS + 1, 1e-12), (10, 0.0)] {
            let opts = FkOptions {
                max_iterations,
                tolerance,
                ..Default::default()
            };
            let e = r.forward_kinematics(&alpha, None, &opts).unwrap_err();
            assert!(
                matches!(
                    e,
                    Error::TooLarge { .. }
                        | Error::InvalidArgument { .. }
                        | Error::NonPositive { .. }
                ),
                "{e}"
            );
        }
    }

    #[test]
    fn fk_is_interrupted() {
        let r = Robot::paper();
        let stop = || true;
        let e = crate::interrupt::with_hook(&stop, || {
            r.forward_kinematics(&Vector4::zeros(), None, &FkOptions::default())
        });
        assert_eq!(
            e,
            Err(Error::Interrupted {
                what: "forward_kinematics"
            })
        );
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
