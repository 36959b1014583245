//! Elastic equilibrium at a rigid pose Q: drums locked at alpha = IK(Q),
//! the end-effector position and rotation at which the net force and moment
//! vanish (Newton on the six equations).

use nalgebra::{Matrix3, Matrix6, SVector, Vector3};

use super::body::{exp_rotation, rotation_z};
use super::plant::{by_pair, CableTensions, ElasticModel};
use super::stiffness::{generalised_forces, stiffness};
use crate::dynamics::Payload;
use crate::error::{Error, Num, Nums, Result};
use crate::model::elasticity::CableElasticity;
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PoseVector, CABLES, DOF};

/// Iteration cap of the Newton solve.
const MAX_ITERATIONS: usize = 200;

/// The elastic equilibrium at a rigid pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticEquilibrium {
    /// EE centre, world frame, m.
    pub position: Vector3<f64>,
    /// Rotation EE to world.
    pub rotation: Matrix3<f64>,
    /// Per-cable tensions: pair i, [upper, lower], N.
    pub tensions: CableTensions,
    /// Holding torques tau_i = r_i (T_iu + T_il), N m.
    pub torques: PairVector,
    /// Drum angles alpha = IK(Q), rad.
    pub alpha: PairVector,
    /// Newton iterations done.
    pub iterations: usize,
}

/// Net wrench (cable force and moment plus gravity) at (p, R).
fn residual(
    model: &ElasticModel,
    m: f64,
    p: &Vector3<f64>,
    r: &Matrix3<f64>,
    alpha: &PairVector,
) -> Result<(SVector<f64, 6>, [f64; CABLES])> {
    let (w, t) = generalised_forces(model, p, r, alpha)?;
    let mut res: SVector<f64, 6> = w.fixed_rows::<6>(0).into_owned();
    res[2] -= m * model.gravity;
    Ok((res, t))
}

/// Potential energy m g z + sum k_j e_j^2 / 2 (taut cables) at (p, R), J.
fn potential(
    model: &ElasticModel,
    m: f64,
    p: &Vector3<f64>,
    r: &Matrix3<f64>,
    alpha: &PairVector,
) -> Result<f64> {
    let z = Vector3::zeros();
    let mut v = m * model.gravity * p.z;
    for j in 0..CABLES {
        let c = model.cables.cable(j, p, r, &z, &z, alpha[j / 2], 0.0)?;
        if c.stretch > 0.0 {
            v += 0.5 * c.stiffness * c.stretch * c.stretch;
        }
    }
    Ok(v)
}

/// Largest rounding floor of the cable forces, relative to the weight m g,
/// at which the equilibrium is still resolved: stiffer cables (about
/// EA > 1e13 N on the paper robot) make the net force a difference of
/// forces whose rounding exceeds it.
pub const MAX_FORCE_ROUNDING: f64 = 1e-3;

impl ElasticEquilibrium {
    /// `[roll, pitch]` of the equilibrium rotation, rad (`R = R_z(yaw)
    /// R_y(pitch) R_x(roll)`): how far the end-effector tilts. Near zero
    /// where the pose can be held level with every cable taut; where
    /// [`Robot::level_margin`] is negative a cable goes slack and the
    /// end-effector tilts until it hangs on the others (docs/workspace.md).
    pub fn roll_pitch(&self) -> [f64; 2] {
        let rpy = super::body::roll_pitch_yaw(&self.rotation);
        [rpy.x, rpy.y]
    }
}

impl Robot {
    /// The elastic equilibrium at pose `q` with `payload`: drums locked at
    /// IK(q), Newton from q (every cable unstretched there) on the net
    /// force and moment, with a backtracking line search on the potential
    /// energy (of which the net wrench is minus the gradient). Converged when
    /// the net force is below 1e-11 m g (and the moment below that times
    /// 1 m), or below the rounding floor of the cable forces when that is
    /// larger (stiff cables; refused above [`MAX_FORCE_ROUNDING`] m g).
    ///
    /// The equilibrium is finite and every cable attachment lies in the
    /// frame box (the plant's frame check), or it is refused with
    /// [`Error::InvalidArgument`] naming what to change: `payload` when
    /// there is an equilibrium without it, `cables.ea` when there is one
    /// with the default cables, else `q`.
    ///
    /// Errors: a pose outside the frame, a bad payload, no convergence
    /// ([`Error::NoEquilibrium`]), an equilibrium out of bounds (above).
    ///
    /// ```
    /// use cspr_core::{Payload, Robot};
    /// let robot = Robot::paper();
    /// let eq = robot.elastic_equilibrium(&robot.home(), Payload::NONE).unwrap();
    /// let sag = robot.home().z - eq.position.z;
    /// assert!(sag > 3.4e-4 && sag < 3.6e-4, "{sag}");
    /// ```
    pub fn elastic_equilibrium(
        &self,
        q: &PoseVector,
        payload: Payload,
    ) -> Result<ElasticEquilibrium> {
        self.elastic_equilibrium_named("q", q, payload)
    }

    /// [`Robot::elastic_equilibrium`] with the pose named `field` in errors
    /// (`q0` for a plant's start).
    pub(crate) fn elastic_equilibrium_named(
        &self,
        field: &str,
        q: &PoseVector,
        payload: Payload,
    ) -> Result<ElasticEquilibrium> {
        self.check_pose(field, q)?;
        payload.validate()?;
        let model = ElasticModel::new(self);
        match solve(self, &model, q, payload) {
            Ok(eq) => Ok(eq),
            Err(Error::InvalidArgument {
                field: f,
                value,
                reason,
            }) if f == "cables.ea" => Err(Error::InvalidArgument {
                field: f,
                value,
                reason,
            }),
            Err(e) => Err(self.blame(field, q, payload, e)),
        }
    }

    /// The error of an equilibrium that is not finite, leaves the frame or
    /// is not found (`why`), naming the input to change (see
    /// [`Robot::elastic_equilibrium`]); Newton's own failure stays
    /// [`Error::NoEquilibrium`] when neither the payload nor the cables
    /// are to blame.
    #[cold]
    fn blame(&self, field: &str, q: &PoseVector, payload: Payload, why: Error) -> Error {
        let newton = matches!(why, Error::NoEquilibrium { .. });
        let original = why.clone();
        let why = match why {
            Error::CableLeftFrame { cable, point, .. } => format!(
                "it puts the attachment of cable {cable} at {} m, outside the frame",
                Nums(&point)
            ),
            Error::NonFiniteResult { what, .. } => format!("its {what} is not finite"),
            e => e.to_string(),
        };
        let at = format!("the elastic equilibrium at q = {}", Nums(q.as_slice()));
        let exists =
            |robot: &Robot, payload| solve(robot, &ElasticModel::new(robot), q, payload).is_ok();
        if payload.mass > 0.0 && exists(self, Payload::NONE) {
            return Error::invalid(
                "payload",
                Num(payload.mass),
                format!("{at} with this payload is not found or out of bounds ({why}); there is one without it"),
            );
        }
        let cables = self.cable_elasticity();
        if cables != CableElasticity::default() {
            if let Ok(default) = self.with_cable_elasticity(CableElasticity::default()) {
                if exists(&default, payload) {
                    return Error::invalid(
                        "cables.ea",
                        Nums(&cables.ea.values()),
                        format!(
                            "{at} with these cables is not found or out of bounds ({why}); there is one with the default EA = {} N",
                            Num(super::DEFAULT_EA)
                        ),
                    );
                }
            }
        }
        if newton {
            return original;
        }
        Error::invalid(
            field,
            Nums(q.as_slice()),
            format!("{at} is out of bounds ({why})"),
        )
    }
}

/// Newton on the net wrench (see [`Robot::elastic_equilibrium`]); the
/// result is finite and in the frame, or an error.
fn solve(
    robot: &Robot,
    model: &ElasticModel,
    q: &PoseVector,
    payload: Payload,
) -> Result<ElasticEquilibrium> {
    let m = robot.mass() + payload.mass;
    let weight = m * model.gravity;
    let pose: [f64; DOF] = (*q).into();
    let alpha = robot.motor_angles(q);
    let mut p = q.xyz();
    let mut r = rotation_z(q.w);
    // 1e-11 m g, or the rounding floor of the cable forces (stiff cables).
    let floor: f64 = (0..CABLES)
        .map(|j| model.cables.ea[j] / model.cables.home_length[j] * model.cables.exit[j].norm())
        .sum::<f64>()
        * 8.0
        * f64::EPSILON;
    // NaN (a NaN EA cannot pass validation, but be safe) is refused too.
    if floor.is_nan() || floor > MAX_FORCE_ROUNDING * weight {
        return Err(Error::invalid(
            "cables.ea",
            Nums(&model.cables.ea),
            format!(
                "the cables are too stiff for an equilibrium resolved to {} of the weight \
                 {} N: their forces round to {} N",
                Num(MAX_FORCE_ROUNDING),
                Num(weight),
                Num(floor)
            ),
        ));
    }
    let tol = (1e-11 * weight).max(floor);
    let no_equilibrium = |res: &SVector<f64, 6>, iterations| Error::NoEquilibrium {
        q: pose,
        payload: payload.mass,
        residual: res.norm(),
        iterations,
    };
    let (mut res, mut t) = residual(model, m, &p, &r, &alpha)?;
    let mut iterations = 0;
    // A non-finite residual is not below the tolerance (amax skips NaN).
    while !res.iter().all(|v| v.is_finite()) || res.amax() > tol {
        if iterations == MAX_ITERATIONS || !res.iter().all(|v| v.is_finite()) {
            if !p.iter().chain(r.iter()).all(|v| v.is_finite())
                || !res.iter().all(|v| v.is_finite())
            {
                return Err(Error::NonFiniteResult {
                    what: "net wrench",
                    q: pose,
                });
            }
            return Err(no_equilibrium(&res, iterations));
        }
        iterations += 1;
        // The tangent of the taut cables; from unstretched cables (the
        // start), or where it is singular, every cable counts as taut.
        let tangent = |as_if_taut| -> Result<Matrix6<f64>> {
            Ok(stiffness(model, &p, &r, &alpha, as_if_taut)?
                .fixed_view::<6, 6>(0, 0)
                .into_owned())
        };
        // A descent direction of the potential V (the taut tangent when
        // it gives one, else the as-if-taut one, positive definite).
        let finite_descent =
            |dx: &SVector<f64, 6>| dx.iter().all(|v| v.is_finite()) && dx.dot(&res) > 0.0;
        let descent = |k: Matrix6<f64>| {
            if !k.iter().all(|v| v.is_finite()) {
                return None;
            }
            let ks = (k + k.transpose()) * 0.5;
            ks.cholesky().map(|c| c.solve(&res)).filter(finite_descent)
        };
        let taut = tangent(false)?;
        let newton = taut
            .iter()
            .all(|v| v.is_finite())
            .then(|| taut.lu().solve(&res))
            .flatten()
            .filter(finite_descent);
        let candidates = [newton, descent(taut), descent(tangent(true)?)];
        // Backtracking on V (Armijo), of which the residual is minus the
        // gradient; near the solution V is flat to rounding, so a smaller
        // residual also counts. The next direction is tried when one stalls.
        let v0 = potential(model, m, &p, &r, &alpha)?;
        let mut moved = false;
        for dx in candidates.into_iter().flatten() {
            let slope = dx.dot(&res);
            let mut s = 1.0;
            while s > 1e-10 {
                let pn = p + dx.fixed_rows::<3>(0) * s;
                let rn = exp_rotation(&(dx.fixed_rows::<3>(3) * s).into_owned()) * r;
                let vn = potential(model, m, &pn, &rn, &alpha)?;
                let (rn_res, tn) = residual(model, m, &pn, &rn, &alpha)?;
                if rn_res.norm() < res.norm() || vn <= v0 - 1e-4 * s * slope {
                    (p, r, res, t) = (pn, rn, rn_res, tn);
                    moved = true;
                    break;
                }
                s *= 0.5;
            }
            if moved {
                break;
            }
        }
        if !moved {
            return Err(no_equilibrium(&res, iterations));
        }
    }
    let tensions = by_pair(&t);
    let torques =
        PairVector::from_fn(|i, _| model.cables.radius[i] * (tensions[i][0] + tensions[i][1]));
    let eq = ElasticEquilibrium {
        position: p,
        rotation: r,
        tensions,
        torques,
        alpha,
        iterations,
    };
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if !finite(p.as_slice()) || !finite(r.as_slice()) {
        return Err(Error::NonFiniteResult {
            what: "pose",
            q: pose,
        });
    }
    if !finite(&t) || !finite(torques.as_slice()) {
        return Err(Error::NonFiniteResult {
            what: "cable tensions",
            q: pose,
        });
    }
    // The plant's frame check, on the state the plant would start in.
    model.check_in_frame(&super::plant::state_at(&pose, &p, &r, &alpha)?, 0.0)?;
    Ok(eq)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elastic::body::roll_pitch_yaw;
    use crate::elastic::CableElasticity;
    use nalgebra::Vector4;

    #[test]
    fn home_sag_matches_the_closed_form() {
        // Symmetric: every cable carries m g / (8 u_z); its stretch e = T s / EA
        // with s = L0; the EE drops by d with the new length L0 + e:
        // (L0 + e)^2 = L0^2 - 2 d l_z + d^2, l_z = L0 u_z, solved exactly below.
        for (ea, payload) in [(1e4, 0.0), (2e4, 0.3), (1e6, 0.0)] {
            let robot = Robot::paper()
                .with_cable_elasticity(CableElasticity::uniform(ea, 2.5))
                .unwrap();
            let m = robot.mass() + payload;
            let eq = robot
                .elastic_equilibrium(&robot.home(), Payload::point(payload))
                .unwrap();
            let l0 = robot.home_lengths()[0];
            let lz0 = robot.params().pairs[0].exit_upper[2] - robot.home().z - 0.1;
            // Fixed point for d: u_z = (lz0 + d) / len, T = m g / (8 u_z), len = L0 (1 + T / EA).
            let mut d = 0.0;
            for _ in 0..100 {
                let hxy2 = l0 * l0 - lz0 * lz0;
                let len = (hxy2 + (lz0 + d) * (lz0 + d)).sqrt();
                let t = m * 9.81 * len / (8.0 * (lz0 + d));
                let len_new = l0 * (1.0 + t / ea);
                d = (len_new * len_new - hxy2).sqrt() - lz0;
            }
            let sag = robot.home().z - eq.position.z;
            assert!(
                (sag - d).abs() < 1e-12 + 1e-9 * d,
                "EA {ea}: sag {sag} vs {d}"
            );
            let rpy = roll_pitch_yaw(&eq.rotation);
            assert!(rpy.amax() < 1e-12, "{rpy}");
            let t0 = eq.tensions[0][0];
            for pair in &eq.tensions {
                for &t in pair {
                    assert!((t - t0).abs() < 1e-9 * t0);
                }
            }
            if ea == 1e4 && payload == 0.0 {
                assert!((sag - 3.5e-4).abs() < 0.05e-4, "MODEL's 0.35 mm: {sag}");
            }
        }
    }

    #[test]
    fn off_centre_equilibrium_balances_and_matches_rigid_statics() {
        let robot = Robot::paper();
        let q = Vector4::new(0.3, 0.8, 0.35, 0.15);
        let p = Payload::point(0.2);
        let eq = robot.elastic_equilibrium(&q, p).unwrap();
        let model = ElasticModel::new(&robot);
        let (res, _) = residual(&model, 1.2, &eq.position, &eq.rotation, &eq.alpha).unwrap();
        assert!(res.amax() < 1e-9, "{res}");
        // The stiff-cable limit of the holding torques is the rigid statics.
        let rigid = robot.holding_torques(&q, p).unwrap();
        let gap = (eq.torques - rigid).amax();
        assert!(gap < 2e-2 * rigid.amax(), "{} vs {}", eq.torques, rigid);
        let stiff = Robot::paper()
            .with_cable_elasticity(CableElasticity::uniform(1e8, 0.0))
            .unwrap()
            .elastic_equilibrium(&q, p)
            .unwrap();
        assert!((stiff.torques - rigid).amax() < 1e-5 * rigid.amax());
    }
}

#[cfg(test)]
mod bounds_tests {
    use super::*;
    use crate::elastic::{CableElasticity, ElasticPlant};
    use nalgebra::Vector4;

    fn field_of(e: &Error) -> &str {
        match e {
            Error::InvalidArgument { field, .. } => field,
            e => panic!("not an InvalidArgument: {e:?}"),
        }
    }

    /// Equilibria that would be NaN or out of the frame are refused, naming
    /// the input to change; they never hang (a NaN rotation once looped
    /// forever in the quaternion conversion and the eigensolver).
    #[test]
    fn out_of_bounds_equilibria_name_q_payload_or_cables_ea() {
        let robot = Robot::paper();
        let home = robot.home();
        for yaw in [1e200, -3e250, 7e17] {
            let q = Vector4::new(0.55, 0.62, 0.5, yaw);
            if let Err(e) = robot.elastic_equilibrium(&q, Payload::NONE) {
                assert_eq!(field_of(&e), "q", "{e}");
                assert!(e.to_string().len() < 400, "{e}");
            }
            match ElasticPlant::new(&robot, &q, Payload::NONE, true) {
                Err(e) => assert_eq!(field_of(&e), "q0", "{e}"),
                Ok(p) => assert!(p.state_vector().iter().all(|v| v.is_finite())),
            }
        }
        for mass in [1e250, 1e30, 1e6] {
            let e = robot
                .elastic_equilibrium(&home, Payload::point(mass))
                .unwrap_err();
            assert_eq!(field_of(&e), "payload", "{e}");
            let e = robot
                .natural_frequencies(&home, Payload::point(mass))
                .unwrap_err();
            assert_eq!(field_of(&e), "payload", "{e}");
            let e = ElasticPlant::new(&robot, &home, Payload::point(mass), true).unwrap_err();
            assert_eq!(field_of(&e), "payload", "{e}");
        }
        for ea in [1e-200, 1e-3, 0.5] {
            let soft = robot
                .with_cable_elasticity(CableElasticity::uniform(ea, 0.0))
                .unwrap();
            let e = soft.elastic_equilibrium(&home, Payload::NONE).unwrap_err();
            assert_eq!(field_of(&e), "cables.ea", "{e}");
            let e = soft.natural_frequencies(&home, Payload::NONE).unwrap_err();
            assert_eq!(field_of(&e), "cables.ea", "{e}");
        }
    }

    /// Near the floor the equilibrium (or the start) leaves the frame: an
    /// InvalidArgument naming the pose, not the plant's run-time error.
    #[test]
    fn a_start_near_the_floor_names_q0() {
        let robot = Robot::paper();
        for z in [1e-9, 1e-5] {
            let q = Vector4::new(0.5, 0.7, z, 0.1);
            for settle in [true, false] {
                match ElasticPlant::new(&robot, &q, Payload::point(0.1), settle) {
                    Err(e) => assert_eq!(field_of(&e), "q0", "{e}"),
                    Ok(p) => assert!(p.state_vector()[2] >= 0.0),
                }
            }
        }
    }

    /// Stiff cables: the equilibrium is resolved relative to the weight or
    /// refused (it once "converged" at once with every cable slack).
    #[test]
    fn stiff_cables_carry_the_weight() {
        let robot = Robot::paper();
        let q = Vector4::new(0.45, 0.7, 0.4, -0.1);
        let weight = (robot.mass() + 0.2) * robot.gravity();
        for ea in [1e9, 5e9, crate::limits::MAX_CABLE_EA] {
            let stiff = robot
                .with_cable_elasticity(CableElasticity::uniform(ea, 0.0))
                .unwrap();
            let eq = stiff.elastic_equilibrium(&q, Payload::point(0.2)).unwrap();
            let lifted: f64 = (0..4).map(|i| eq.tensions[i][0] + eq.tensions[i][1]).sum();
            assert!(lifted > weight, "EA {ea}: tensions sum {lifted} N");
            let f = stiff.natural_frequencies(&q, Payload::point(0.2)).unwrap();
            assert!(f[0] > 100.0, "EA {ea}: {f}");
        }
    }
}

#[cfg(test)]
mod scenario_tests {
    use super::*;

    #[test]
    fn every_paper_waypoint_has_an_equilibrium() {
        let robot = Robot::paper();
        let s = crate::Scenario::paper();
        let mut poses = vec![s.start.q];
        for m in &s.moves {
            poses.push(m.to.q);
        }
        for (k, q) in poses.iter().enumerate() {
            for payload in [0.0, 0.25] {
                let eq = robot.elastic_equilibrium(q, Payload::point(payload));
                assert!(eq.is_ok(), "pose {k} {q:?}: {eq:?}");
            }
        }
    }
}
