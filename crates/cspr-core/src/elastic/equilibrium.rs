//! Elastic equilibrium at a rigid pose Q: drums locked at alpha = IK(Q),
//! the end-effector position and rotation at which the net force and moment
//! vanish (Newton on the six equations).

use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector4};

use super::body::{exp_rotation, rotation_z};
use super::plant::{by_pair, CableTensions, ElasticModel};
use super::stiffness::{generalised_forces, stiffness};
use crate::dynamics::Payload;
use crate::error::{Error, Result};
use crate::robot::Robot;

/// Iteration cap of the Newton solve.
const MAX_ITERATIONS: usize = 60;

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
    pub torques: Vector4<f64>,
    /// Drum angles alpha = IK(Q), rad.
    pub alpha: Vector4<f64>,
    /// Newton iterations done.
    pub iterations: usize,
}

/// Net wrench (cable force and moment plus gravity) at (p, R).
fn residual(
    model: &ElasticModel,
    m: f64,
    p: &Vector3<f64>,
    r: &Matrix3<f64>,
    alpha: &Vector4<f64>,
) -> Result<(SVector<f64, 6>, [f64; 8])> {
    let (w, t) = generalised_forces(model, p, r, alpha)?;
    let mut res: SVector<f64, 6> = w.fixed_rows::<6>(0).into_owned();
    res[2] -= m * model.gravity;
    Ok((res, t))
}

impl Robot {
    /// The elastic equilibrium at pose `q` with `payload`: drums locked at
    /// IK(q), Newton from q (every cable unstretched there) on the net
    /// force and moment, with a backtracking line search. Converged when
    /// the net force is below 1e-11 m g (and the moment below that times
    /// 1 m).
    ///
    /// Errors: a pose outside the frame, a bad payload, no convergence
    /// ([`Error::NoEquilibrium`]).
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
        q: &Vector4<f64>,
        payload: Payload,
    ) -> Result<ElasticEquilibrium> {
        self.check_pose("q", q)?;
        payload.validate()?;
        let model = ElasticModel::new(self);
        let m = self.mass() + payload.mass;
        let alpha = self.motor_angles(q);
        let mut p = q.xyz();
        let mut r = rotation_z(q.w);
        let tol = 1e-11 * m * model.gravity;
        let (mut res, mut t) = residual(&model, m, &p, &r, &alpha)?;
        let mut iterations = 0;
        let mut stuck = false;
        while res.amax() > tol && !stuck {
            if iterations == MAX_ITERATIONS {
                return Err(Error::NoEquilibrium {
                    q: (*q).into(),
                    payload: payload.mass,
                    residual: res.norm(),
                    iterations,
                });
            }
            iterations += 1;
            // The tangent of the taut cables; from unstretched cables (the
            // start), or where it is singular, every cable counts as taut.
            let tangent = |as_if_taut| -> Result<Matrix6<f64>> {
                Ok(stiffness(&model, &p, &r, &alpha, as_if_taut)?
                    .fixed_view::<6, 6>(0, 0)
                    .into_owned())
            };
            let dx = match tangent(false)?.lu().solve(&res) {
                Some(dx) if dx.iter().all(|v| v.is_finite()) => Some(dx),
                _ => tangent(true)?.lu().solve(&res),
            };
            let Some(dx) = dx else {
                return Err(Error::NoEquilibrium {
                    q: (*q).into(),
                    payload: payload.mass,
                    residual: res.norm(),
                    iterations,
                });
            };
            let mut s = 1.0;
            loop {
                let pn = p + dx.fixed_rows::<3>(0) * s;
                let rn = exp_rotation(&(dx.fixed_rows::<3>(3) * s).into_owned()) * r;
                let (rn_res, tn) = residual(&model, m, &pn, &rn, &alpha)?;
                if rn_res.norm() < res.norm() {
                    (p, r, res, t) = (pn, rn, rn_res, tn);
                    break;
                }
                if s < 1e-6 {
                    // No descent left: converged to rounding, or stuck.
                    if res.amax() < 1e-8 * m * model.gravity {
                        stuck = true;
                        break;
                    }
                    return Err(Error::NoEquilibrium {
                        q: (*q).into(),
                        payload: payload.mass,
                        residual: res.norm(),
                        iterations,
                    });
                }
                s *= 0.5;
            }
        }
        let tensions = by_pair(&t);
        let torques =
            Vector4::from_fn(|i, _| model.cables.radius[i] * (tensions[i][0] + tensions[i][1]));
        Ok(ElasticEquilibrium {
            position: p,
            rotation: r,
            tensions,
            torques,
            alpha,
            iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elastic::body::roll_pitch_yaw;
    use crate::elastic::CableElasticity;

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
