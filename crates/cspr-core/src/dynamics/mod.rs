//! Rigid-cable dynamics of the end-effector and the drums (docs/model.md).
//!
//! End-effector: `M Q'' = A T + w_g`, `M = diag(m, m, m, I_z)`,
//! `w_g = (0, 0, -m g, 0)`, `T_i` the tension of pair `i` (upper + lower).
//! Drum: `J alpha'' + nu alpha' = r T - tau`, `tau > 0` reels in.
//! With `alpha' = -A^T Q' / r`, `alpha'' = -(A^T Q'' + A'^T Q') / r`:
//!
//! `(M + A J A^T / r^2) Q'' = A tau / r - A (J A'^T + nu A^T) Q' / r^2 + w_g`.
//!
//! The model holds only while every `T_i > 0`; tensions are returned with
//! every evaluation so that slack is always visible ([`slack_mask`]).
//!
//! The dynamics of any [`CableRobot`](crate::model::CableRobot) (every
//! platform kind, m cables, k winches) are in [`platform`] (the rigid
//! platform: mass matrix, velocity terms, gravity, forward dynamics and
//! an RK4 step), [`winch`] (the winch law) and [`inverse`] (the wrench,
//! cable forces and winch torques along a motion); docs/robots.md,
//! "Dynamics".

pub mod inverse;
pub mod platform;
pub mod rigid_cables;
pub mod winch;

use serde::{Deserialize, Serialize};

use crate::error::{check_all_finite, check_non_negative, check_result, Error, Result};
use crate::kinematics::{check_rcond_from, structure_dot_tr_mul_from, structure_from, Cables};
use crate::limits::MIN_CABLE_LENGTH;
use crate::math::linalg::{ldlt_solve, mul, mul_tr, solve4_columns, tr_mul, IDENTITY_ROWS};
use crate::math::Lane;
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PoseMatrix, PoseVector, StructureMatrix, DOF, PAIRS};

/// An object carried by the end-effector: a point mass at the EE centre
/// unless `inertia_z` is given.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// Mass, kg. Default 0.
    pub mass: f64,
    /// Inertia about the vertical axis through the EE centre, kg m^2. Default 0 (point mass).
    #[serde(default)]
    pub inertia_z: f64,
}

impl Payload {
    /// No payload.
    pub const NONE: Payload = Payload {
        mass: 0.0,
        inertia_z: 0.0,
    };

    /// A point mass of `mass` kg at the end-effector centre.
    pub const fn point(mass: f64) -> Self {
        Payload {
            mass,
            inertia_z: 0.0,
        }
    }

    /// Checks that mass and inertia are finite and >= 0.
    pub fn validate(&self) -> Result<()> {
        check_non_negative("payload.mass", self.mass)?;
        check_non_negative("payload.inertia_z", self.inertia_z)?;
        Ok(())
    }
}

impl From<f64> for Payload {
    fn from(mass: f64) -> Self {
        Payload::point(mass)
    }
}

/// Everything one forward-dynamics evaluation computes (of one run, or of
/// four runs in the lanes of [`crate::math::F64x4`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accel<T: Lane = f64> {
    /// Q'', m/s^2 and rad/s^2.
    pub qdd: PoseVector<T>,
    /// Pair tensions T_i, N.
    pub tension: PairVector<T>,
    /// Drum rates alpha', rad/s.
    pub alpha_d: PairVector<T>,
    /// Drum accelerations alpha'', rad/s^2.
    pub alpha_dd: PairVector<T>,
}

/// `true` for each pair whose tension is at or below `min` (N).
#[inline]
pub fn slack_mask(tension: &PairVector, min: f64) -> [bool; PAIRS] {
    std::array::from_fn(|i| tension[i] <= min)
}

/// Index and value of the lowest pair tension, N.
#[inline]
pub fn min_tension(tension: &PairVector) -> (usize, f64) {
    let i = tension.imin();
    (i, tension[i])
}

/// `m diag(s)`: column `i` of `m` scaled by `s[i]`, without a matrix product.
#[inline(always)]
fn scale_columns<T: Lane>(mut m: StructureMatrix<T>, s: &PairVector<T>) -> StructureMatrix<T> {
    for j in 0..PAIRS {
        for i in 0..DOF {
            m[(i, j)] *= s[j];
        }
    }
    m
}

/// Inverse dynamics terms at one reference state: [`Robot::inverse_dynamics_from`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct InverseDynamics {
    /// Drum torques, N m.
    pub tau: PairVector,
    /// Pair tensions, N.
    pub tension: PairVector,
    /// Drum rates alpha' = -A^T Q' / r, rad/s.
    pub alpha_d: PairVector,
}

impl Robot {
    /// Diagonal of M = diag(m, m, m, I_z) with the payload, kg and kg m^2.
    #[inline]
    pub fn mass_diagonal(&self, payload: Payload) -> PoseVector {
        self.mass_diagonal_in(payload.mass, payload.inertia_z)
    }

    /// [`Robot::mass_diagonal`] for a payload of `mass` (kg) and
    /// `inertia_z` (kg m^2) in each lane.
    #[inline(always)]
    fn mass_diagonal_in<T: Lane>(&self, mass: T, inertia_z: T) -> PoseVector<T> {
        let m = T::splat(self.mass()) + mass;
        PoseVector::new(m, m, m, T::splat(self.inertia_z()) + inertia_z)
    }

    /// Gravity wrench w_g = (0, 0, -m g, 0) with the payload, N.
    #[inline]
    pub fn gravity_wrench(&self, payload: Payload) -> PoseVector {
        self.gravity_wrench_in(payload.mass)
    }

    /// [`Robot::gravity_wrench`] for a payload of `mass` (kg) in each lane.
    #[inline(always)]
    fn gravity_wrench_in<T: Lane>(&self, mass: T) -> PoseVector<T> {
        let z = T::zero();
        PoseVector::new(
            z,
            z,
            -(T::splat(self.mass()) + mass) * T::splat(self.gravity()),
            z,
        )
    }

    /// Drum rates alpha' = -A^T Q' / r at pose `q`, rad/s.
    pub fn motor_rates(&self, q: &PoseVector, qd: &PoseVector) -> PairVector {
        self.motor_rates_from(&self.cables(q), qd)
    }

    /// [`Robot::motor_rates`] from the cable geometry `c` of the pose.
    #[inline(always)]
    pub(crate) fn motor_rates_from<T: Lane>(
        &self,
        c: &Cables<T>,
        qd: &PoseVector<T>,
    ) -> PairVector<T> {
        let at_qd = tr_mul(&structure_from(c), qd);
        let rate = |i: usize| -at_qd[i] / T::splat(self.radius[i]);
        PairVector::new(rate(0), rate(1), rate(2), rate(3))
    }

    /// Forward dynamics with all intermediate terms: Q'', pair tensions,
    /// drum rates and accelerations, for drum torques `tau` (N m, > 0 reels in).
    ///
    /// Does not allocate. Errors only when the effective mass is not
    /// positive definite (a degenerate pose).
    #[inline]
    pub fn accel(
        &self,
        q: &PoseVector,
        qd: &PoseVector,
        tau: &PairVector,
        payload: Payload,
    ) -> Result<Accel> {
        crate::math::simd::dispatch! {{
        let (a, failed) = self.accel_in(q, qd, tau, payload.mass, payload.inertia_z);
        if failed {
            return Err(self.accel_error(q));
        }
        Ok(a)
        }}
    }

    /// [`Robot::accel`] on one run (`T = f64`) or on four runs in lanes,
    /// each lane with its own state, torques and payload (`mass`, kg, and
    /// `inertia_z`, kg m^2). Returns the lanes where the evaluation failed
    /// (a cable shorter than [`MIN_CABLE_LENGTH`], or an effective mass
    /// not positive definite); their terms are meaningless and
    /// [`Robot::accel_error`] names the error.
    #[inline(always)]
    pub(crate) fn accel_in<T: Lane>(
        &self,
        q: &PoseVector<T>,
        qd: &PoseVector<T>,
        tau: &PairVector<T>,
        mass: T,
        inertia_z: T,
    ) -> (Accel<T>, T::Mask) {
        let c = self.cables(q);
        let min_length = T::splat(MIN_CABLE_LENGTH);
        let l = &c.length;
        let short =
            l[0].lt(min_length) | l[1].lt(min_length) | l[2].lt(min_length) | l[3].lt(min_length);
        // Entry by entry, written out (a hot path at `F64x4` must be one
        // function, and nalgebra's element-wise operators are iterators).
        let v = |f: &dyn Fn(usize) -> T| PairVector::new(f(0), f(1), f(2), f(3));
        let pose = |f: &dyn Fn(usize) -> T| PoseVector::new(f(0), f(1), f(2), f(3));
        let (inertia, friction) = (&self.inertia, &self.friction);
        let (j, nu) = (v(&|i| T::splat(inertia[i])), v(&|i| T::splat(friction[i])));
        let inv_r = v(&|i| T::splat(1.0 / self.radius[i]));
        // B = A / r (columns scaled), B' = A' / r.
        let b = scale_columns(structure_from(&c), &inv_r);
        let bt_qd = tr_mul(&b, qd);
        let alpha_d = v(&|i| -bt_qd[i]);
        // alpha'' = -(B^T Q'' + bias), bias = B'^T Q' = (A'^T Q') / r.
        let bias_a = structure_dot_tr_mul_from(&c, qd);
        let bias = v(&|i| bias_a[i] * inv_r[i]);
        // M_eff = M + B J B^T = M + sum_i J_i b_i b_i^T.
        let mut meff: PoseMatrix<T> = mul_tr(&scale_columns(b, &j), &b);
        let md = self.mass_diagonal_in(mass, inertia_z);
        for i in 0..DOF {
            meff[(i, i)] += md[i];
        }
        let drive = v(&|i| tau[i] - j[i] * bias[i] + nu[i] * alpha_d[i]);
        let (b_drive, g) = (mul(&b, &drive), self.gravity_wrench_in(mass));
        let rhs = pose(&|i| b_drive[i] + g[i]);
        let (qdd, singular) = ldlt_solve(&meff, &rhs);
        let bt_qdd = tr_mul(&b, &qdd);
        let alpha_dd = v(&|i| -(bt_qdd[i] + bias[i]));
        let tension = v(&|i| (tau[i] + j[i] * alpha_dd[i] + nu[i] * alpha_d[i]) * inv_r[i]);
        (
            Accel {
                qdd,
                tension,
                alpha_d,
                alpha_dd,
            },
            short | singular,
        )
    }

    /// The error of [`Robot::accel`] at a pose `q` where [`Robot::accel_in`]
    /// failed: a cable too short, else a singular effective mass.
    #[cold]
    #[inline(never)]
    pub(crate) fn accel_error(&self, q: &PoseVector) -> Error {
        // A NaN or infinite pose is a divergence, not a singular matrix.
        if !q.iter().all(|v| v.is_finite()) {
            return Error::NonFiniteResult {
                what: "the state (the integration diverged: a step or a torque too large)",
                q: (*q).into(),
            };
        }
        match self.check_cable_lengths(q, &self.cables(q)) {
            Err(e) => e,
            Ok(()) => Error::Singular {
                what: "effective mass",
                q: (*q).into(),
            },
        }
    }

    /// Forward dynamics: Q''(q, q', tau, payload).
    pub fn forward_dynamics(
        &self,
        q: &PoseVector,
        qd: &PoseVector,
        tau: &PairVector,
        payload: Payload,
    ) -> Result<PoseVector> {
        let qdd = self.accel(q, qd, tau, payload)?.qdd;
        check_result("forward dynamics", &(*q).into(), qdd)
    }

    /// Pair tensions T_i (N) under torques `tau` in state (q, q').
    /// A value <= 0 means the pair is slack and the rigid model does not hold.
    pub fn cable_tensions(
        &self,
        q: &PoseVector,
        qd: &PoseVector,
        tau: &PairVector,
        payload: Payload,
    ) -> Result<PairVector> {
        let tension = self.accel(q, qd, tau, payload)?.tension;
        check_result("cable tensions", &(*q).into(), tension)
    }

    /// Inverse dynamics: the drum torques (N m) that produce Q'' in state
    /// (q, q'), and the pair tensions they imply (N).
    pub fn inverse_dynamics_with_tension(
        &self,
        q: &PoseVector,
        qd: &PoseVector,
        qdd: &PoseVector,
        payload: Payload,
    ) -> Result<(PairVector, PairVector)> {
        let id = self.inverse_dynamics_from(&self.cables(q), q, qd, qdd, payload)?;
        let qa: [f64; DOF] = (*q).into();
        Ok((
            check_result("inverse dynamics", &qa, id.tau)?,
            check_result("inverse dynamics tensions", &qa, id.tension)?,
        ))
    }

    /// Inverse dynamics at pose `q` from its cable geometry `c`
    /// (`self.cables(q)`), so that a caller that needs the geometry for
    /// other terms computes it once.
    #[inline(always)]
    pub(crate) fn inverse_dynamics_from(
        &self,
        c: &Cables,
        q: &PoseVector,
        qd: &PoseVector,
        qdd: &PoseVector,
        payload: Payload,
    ) -> Result<InverseDynamics> {
        self.check_cable_lengths(q, c)?;
        let a = structure_from(c);
        let wrench = self.mass_diagonal(payload).component_mul(qdd) - self.gravity_wrench(payload);
        // One elimination gives the tensions and A^-1 for the condition
        // check: the rows of [wrench | I].
        let rhs: [[f64; 1 + DOF]; DOF] = std::array::from_fn(|i| {
            let e = IDENTITY_ROWS[i];
            [wrench[i], e[0], e[1], e[2], e[3]]
        });
        let solved = solve4_columns(&a, &rhs);
        let inv = solved.map(|x| x.fixed_columns::<DOF>(1).into_owned());
        check_rcond_from("structure matrix", q, &a, inv.as_ref())?;
        let tension: PairVector = solved
            .ok_or(Error::Singular {
                what: "structure matrix",
                q: (*q).into(),
            })?
            .column(0)
            .into();
        let alpha_d = -a.tr_mul(qd).component_div(&self.radius);
        let alpha_dd =
            -(a.tr_mul(qdd) + structure_dot_tr_mul_from(c, qd)).component_div(&self.radius);
        let tau = self.radius.component_mul(&tension)
            - self.inertia.component_mul(&alpha_dd)
            - self.friction.component_mul(&alpha_d);
        Ok(InverseDynamics {
            tau,
            tension,
            alpha_d,
        })
    }

    /// Inverse dynamics: tau(q, q', q'', payload), N m.
    pub fn inverse_dynamics(
        &self,
        q: &PoseVector,
        qd: &PoseVector,
        qdd: &PoseVector,
        payload: Payload,
    ) -> Result<PairVector> {
        Ok(self.inverse_dynamics_with_tension(q, qd, qdd, payload)?.0)
    }

    /// Holding torques (statics): tau = r A^-1 (-w_g), N m.
    ///
    /// ```
    /// use cspr_core::model::PoseVector;
    /// let robot = cspr_core::Robot::paper();
    /// let tau = robot.holding_torques(&PoseVector::new(0.6, 0.6, 0.2, 0.0), 0.0.into()).unwrap();
    /// assert!((tau[0] - 0.238559).abs() < 1e-6);
    /// ```
    pub fn holding_torques(&self, q: &PoseVector, payload: Payload) -> Result<PairVector> {
        let z = PoseVector::zeros();
        self.inverse_dynamics(q, &z, &z, payload)
    }

    /// Mechanical energy: 1/2 Q'^T M Q' + 1/2 sum J alpha'^2 + m g z, J.
    pub fn energy(&self, q: &PoseVector, qd: &PoseVector, payload: Payload) -> f64 {
        let md = self.mass_diagonal(payload);
        let ad = self.motor_rates(q, qd);
        0.5 * qd.component_mul(qd).dot(&md)
            + 0.5 * ad.component_mul(&ad).dot(&self.inertia)
            + (self.mass() + payload.mass) * self.gravity() * q.z
    }

    /// Power into the mechanical energy: -tau . alpha' - sum nu alpha'^2, W.
    pub fn power(&self, q: &PoseVector, qd: &PoseVector, tau: &PairVector) -> f64 {
        let ad = self.motor_rates(q, qd);
        -tau.dot(&ad) - ad.component_mul(&ad).dot(&self.friction)
    }

    /// Checks a state and torque for non-finite entries; errors name the argument.
    pub fn check_inputs(
        &self,
        q: &PoseVector,
        qd: &PoseVector,
        tau: &PairVector,
        payload: Payload,
    ) -> Result<()> {
        check_all_finite("q", q.as_slice())?;
        check_all_finite("qd", qd.as_slice())?;
        check_all_finite("tau", tau.as_slice())?;
        payload.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix4, Vector4};

    #[test]
    fn mul_tr_is_nalgebras_product_bit_for_bit() {
        let a = Matrix4::from_fn(|i, j| ((i * 7 + j * 3) as f64).sin() * 1e3);
        let b = Matrix4::from_fn(|i, j| ((i * 5 + j * 11) as f64).cos() / 7.0);
        assert_eq!(mul_tr(&a, &b), a * b.transpose());
    }

    fn r() -> Robot {
        Robot::paper()
    }

    #[test]
    fn singular_poses_are_errors_not_huge_torques() {
        let robot = r();
        let z = Vector4::zeros();
        // Every cable horizontal (z = H - h/2), at several x, y, delta.
        for q in [
            Vector4::new(0.6, 0.6, 1.1, 0.0),
            Vector4::new(0.3, 0.9, 1.1, 0.2),
            Vector4::new(0.8, 0.25, 1.1 - 1e-12, -0.1),
        ] {
            for e in [
                robot.holding_torques(&q, Payload::point(0.3)).unwrap_err(),
                robot
                    .inverse_dynamics(&q, &z, &z, Payload::NONE)
                    .unwrap_err(),
            ] {
                assert!(matches!(e, Error::IllConditioned { .. }), "{q:?}: {e}");
            }
        }
        // A zero-length cable: pair 0's attachment on its exit.
        let q = Vector4::new(0.05, 0.1, 1.1, 0.0);
        let tau = Vector4::repeat(0.3);
        for e in [
            robot
                .forward_dynamics(&q, &z, &tau, Payload::NONE)
                .unwrap_err(),
            robot
                .cable_tensions(&q, &z, &tau, Payload::NONE)
                .unwrap_err(),
            robot.holding_torques(&q, Payload::NONE).unwrap_err(),
        ] {
            assert!(matches!(e, Error::ZeroLengthCable { pair: 0, .. }), "{e}");
        }
    }

    #[test]
    fn equal_tensions_at_centre() {
        let q = Vector4::new(0.6, 0.6, 0.6, 0.0);
        let robot = r();
        let tau = robot.holding_torques(&q, Payload::NONE).unwrap();
        let t = robot
            .cable_tensions(&q, &Vector4::zeros(), &tau, Payload::NONE)
            .unwrap();
        for i in 0..4 {
            assert!((t[i] - 4.394).abs() < 5e-4, "{t:?}");
            assert!((t[i] - t[0]).abs() < 1e-12);
        }
        // Holding at rest: no acceleration.
        let qdd = robot
            .forward_dynamics(&q, &Vector4::zeros(), &tau, Payload::NONE)
            .unwrap();
        assert!(qdd.amax() < 1e-12);
    }

    #[test]
    fn holding_torque_paper_pose() {
        let tau = r()
            .holding_torques(&Vector4::new(0.6, 0.6, 0.2, 0.0), Payload::NONE)
            .unwrap();
        for t in tau.iter() {
            assert!((t - 0.238559).abs() < 5e-7, "{tau:?}");
        }
    }

    #[test]
    fn drum_sign_erratum() {
        // Erratum pin: with tau = 0 the EE falls, the drums pay out
        // (alpha' > 0) and the cables still pull (T > 0), because the drum
        // inertia resists: J alpha'' + nu alpha' = r T - tau.
        let robot = r();
        let q = Vector4::new(0.6, 0.6, 0.6, 0.0);
        let qd = Vector4::new(0.0, 0.0, -0.3, 0.0);
        let a = robot
            .accel(&q, &qd, &Vector4::zeros(), Payload::NONE)
            .unwrap();
        assert!(a.alpha_d.iter().all(|&v| v > 0.0));
        assert!(a.tension.iter().all(|&t| t > 0.0), "{:?}", a.tension);
        assert!(a.qdd.z < 0.0);
        // More torque than holding lifts the EE (tau > 0 reels in).
        let hold = robot.holding_torques(&q, Payload::NONE).unwrap();
        let up = robot
            .forward_dynamics(&q, &Vector4::zeros(), &(hold * 1.5), Payload::NONE)
            .unwrap();
        assert!(up.z > 0.0);
    }

    #[test]
    fn inverse_dynamics_inverts_forward() {
        let robot = r();
        let q = Vector4::new(0.4, 0.7, 0.45, 0.2);
        let qd = Vector4::new(0.3, -0.2, 0.5, 0.7);
        let tau = Vector4::new(0.35, 0.3, 0.4, 0.33);
        let p = Payload::point(0.2);
        let a = robot.accel(&q, &qd, &tau, p).unwrap();
        let (tau2, t2) = robot
            .inverse_dynamics_with_tension(&q, &qd, &a.qdd, p)
            .unwrap();
        assert!((tau2 - tau).amax() < 1e-12, "{tau2:?}");
        assert!((t2 - a.tension).amax() < 1e-10);
        // The tensions balance the EE equation M Q'' = A T + w_g.
        let lhs = robot.mass_diagonal(p).component_mul(&a.qdd);
        let rhs = robot.structure_matrix(&q) * a.tension + robot.gravity_wrench(p);
        assert!((lhs - rhs).amax() < 1e-12);
        // and the drum equation J alpha'' + nu alpha' = r T - tau.
        let drum = robot.drum_inertia().component_mul(&a.alpha_dd)
            + robot.drum_friction().component_mul(&a.alpha_d);
        let rt = robot.drum_radius().component_mul(&a.tension) - tau;
        assert!((drum - rt).amax() < 1e-12);
    }

    #[test]
    fn drum_kinematics_are_consistent() {
        // alpha' equals the time derivative of eq (6) along q + qd t.
        let robot = r();
        let q = Vector4::new(0.4, 0.7, 0.45, 0.2);
        let qd = Vector4::new(0.3, -0.2, 0.5, 0.7);
        let h = 1e-6;
        let fd =
            (robot.motor_angles(&(q + qd * h)) - robot.motor_angles(&(q - qd * h))) / (2.0 * h);
        assert!((fd - robot.motor_rates(&q, &qd)).amax() < 1e-8);
    }

    #[test]
    fn slack_is_reported() {
        let robot = r();
        let q = Vector4::new(0.6, 0.6, 0.6, 0.0);
        let tau = Vector4::new(0.3, 0.3, -0.5, 0.3);
        let t = robot
            .cable_tensions(&q, &Vector4::zeros(), &tau, Payload::NONE)
            .unwrap();
        let mask = slack_mask(&t, 0.0);
        assert!(mask[2], "{t:?}");
        assert_eq!(min_tension(&t).0, 2);
        assert!(slack_mask(&Vector4::repeat(1.0), 1.5).iter().all(|&s| s));
    }

    #[test]
    fn payload_validation() {
        assert!(matches!(
            Payload::point(-1.0).validate(),
            Err(Error::Negative { ref field, .. }) if field == "payload.mass"
        ));
        assert!(matches!(
            Payload::point(f64::NAN).validate(),
            Err(Error::NonFinite { .. })
        ));
    }
}
