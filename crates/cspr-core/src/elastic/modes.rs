//! Natural frequencies of the elastic plant: the generalised eigenproblem
//! K x = w^2 M x of the linearised cable wrench (symmetrised) and the mass
//! matrix, solved as a symmetric eigenproblem after a Cholesky transform;
//! and the RK4 step limit that the highest frequency sets.

use nalgebra::{Cholesky, DMatrix, Matrix3, SMatrix, SymmetricEigen, Vector3, Vector6};

use super::plant::{Body, ElasticModel, ElasticPlant};
use super::stiffness::stiffness;
use crate::dynamics::Payload;
use crate::error::{Error, Result};
use crate::model::robot::Robot;
use crate::model::sizes::{PoseVector, DOF, PAIRS};

/// RK4's stability limit on the imaginary axis, |h w| <= 2 sqrt(2).
pub const RK4_LIMIT: f64 = 2.0 * std::f64::consts::SQRT_2;

/// Iteration cap of the symmetric eigensolver (a 10 x 10 matrix converges
/// in a few dozen; the cap only bounds the loop).
const MAX_EIGEN_ITERATIONS: usize = 10_000;

/// Angular frequencies^2 (ascending) of K x = w^2 M x, K symmetrised
/// (not a hot path: dynamic matrices). Errors: K or M not finite
/// ([`Error::NonFiniteResult`] at pose `q`, where the eigensolver would
/// never converge), M not positive definite.
fn eigen<const N: usize>(
    q: &[f64; DOF],
    k: &SMatrix<f64, N, N>,
    m: &SMatrix<f64, N, N>,
) -> Result<Vec<f64>> {
    if !k.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "stiffness matrix",
            q: *q,
        });
    }
    if !m.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "mass matrix",
            q: *q,
        });
    }
    let ks = DMatrix::from_fn(N, N, |i, j| 0.5 * (k[(i, j)] + k[(j, i)]));
    let l = Cholesky::new(DMatrix::from_fn(N, N, |i, j| m[(i, j)]))
        .ok_or_else(|| {
            Error::invalid("mass matrix", "not positive definite", "check the inertias")
        })?
        .unpack();
    let li = l
        .try_inverse()
        .ok_or_else(|| Error::invalid("mass matrix", "singular", "check the inertias"))?;
    let a = &li * ks * li.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::try_new(a, f64::EPSILON, MAX_EIGEN_ITERATIONS).ok_or(
        Error::NonFiniteResult {
            what: "natural frequencies (the eigensolver did not converge)",
            q: *q,
        },
    )?;
    let mut w2: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    if !w2.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "natural frequencies",
            q: *q,
        });
    }
    w2.sort_by(f64::total_cmp);
    Ok(w2)
}

/// Mass matrix of the EE coordinates (dp, dtheta): diag(m I_3, R I_b R^T).
fn ee_mass(model: &ElasticModel, r: &Matrix3<f64>, payload: Payload) -> SMatrix<f64, 6, 6> {
    let ib = model.inertia + Vector3::new(0.0, 0.0, payload.inertia_z);
    let iw = r * Matrix3::from_diagonal(&ib) * r.transpose();
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * (model.mass + payload.mass)));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&iw);
    m
}

impl Robot {
    /// The six natural frequencies (Hz, ascending) of the end-effector at
    /// the elastic equilibrium of pose `q` with `payload`, drums locked.
    ///
    /// At home with the default cables: about 17, 25, 26, 27 Hz
    /// (translations and yaw) and 50, 52 Hz (roll and pitch).
    ///
    /// Errors: those of [`Robot::elastic_equilibrium`]; a stiffness that is
    /// not positive semi-definite there (an unstable equilibrium).
    ///
    /// ```
    /// use cspr_core::{Payload, Robot};
    /// let robot = Robot::paper();
    /// let f = robot.natural_frequencies(&robot.home(), Payload::NONE).unwrap();
    /// assert!(f[0] > 15.0 && f[0] < 19.0 && f[5] > 48.0 && f[5] < 55.0, "{f}");
    /// ```
    pub fn natural_frequencies(&self, q: &PoseVector, payload: Payload) -> Result<Vector6<f64>> {
        let eq = self.elastic_equilibrium(q, payload)?;
        let model = ElasticModel::new(self);
        let k: SMatrix<f64, 6, 6> =
            stiffness(&model, &eq.position, &eq.rotation, &eq.alpha, false)?
                .fixed_view::<6, 6>(0, 0)
                .into_owned();
        let w2 = eigen(&(*q).into(), &k, &ee_mass(&model, &eq.rotation, payload))?;
        if w2[0] < -1e-9 * w2[5].abs() {
            return Err(Error::invalid(
                "natural_frequencies",
                format!("{q:?}"),
                format!(
                    "the elastic equilibrium is unstable (stiffness eigenvalue {:.3e})",
                    w2[0]
                ),
            ));
        }
        Ok(Vector6::from_fn(|i, _| {
            w2[i].max(0.0).sqrt() / std::f64::consts::TAU
        }))
    }
}

/// The six natural frequencies (Hz, ascending, as
/// [`Robot::natural_frequencies`]) of the end-effector at the elastic
/// equilibrium of `q` with `payload`, drums locked, and each mode's
/// coupling to the drums: `|K_de phi|`, the norm of the drum forces
/// `r_i (T_iu + T_il)` (N) that the mass-normalised mode shape `phi`
/// (`phi^T M phi = 1`) produces, with `K_de` the drum rows of the
/// stiffness. A mode with a small coupling is one the drums can neither
/// see nor excite.
pub fn mode_coupling(
    robot: &Robot,
    q: &PoseVector,
    payload: Payload,
) -> Result<(Vector6<f64>, Vector6<f64>)> {
    let eq = robot.elastic_equilibrium(q, payload)?;
    let model = ElasticModel::new(robot);
    let k = stiffness(&model, &eq.position, &eq.rotation, &eq.alpha, false)?;
    let qa: [f64; DOF] = (*q).into();
    if !k.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "stiffness matrix",
            q: qa,
        });
    }
    let k6: SMatrix<f64, 6, 6> = k.fixed_view::<6, 6>(0, 0).into_owned();
    let ks = (k6 + k6.transpose()) * 0.5;
    let m = ee_mass(&model, &eq.rotation, payload);
    let l = Cholesky::new(m)
        .ok_or_else(|| {
            Error::invalid("mass matrix", "not positive definite", "check the inertias")
        })?
        .unpack();
    let li = l
        .try_inverse()
        .ok_or_else(|| Error::invalid("mass matrix", "singular", "check the inertias"))?;
    let a = li * ks * li.transpose();
    let eig = SymmetricEigen::try_new(
        (a + a.transpose()) * 0.5,
        f64::EPSILON,
        MAX_EIGEN_ITERATIONS,
    )
    .ok_or(Error::NonFiniteResult {
        what: "natural modes (the eigensolver did not converge)",
        q: qa,
    })?;
    let mut order: [usize; 6] = [0, 1, 2, 3, 4, 5];
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let kde = k.fixed_view::<PAIRS, 6>(6, 0);
    let mut f = Vector6::zeros();
    let mut c = Vector6::zeros();
    for (n, &i) in order.iter().enumerate() {
        f[n] = eig.eigenvalues[i].max(0.0).sqrt() / std::f64::consts::TAU;
        // phi = L^-T y: mass-normalised in the EE coordinates.
        let phi = li.transpose() * eig.eigenvectors.column(i);
        c[n] = (kde * phi).norm();
    }
    Ok((f, c))
}

impl ElasticPlant {
    /// The highest natural frequency (Hz) of the linearisation at the
    /// current state: end-effector and, unless the drums are held,
    /// drum-cable modes (drum coordinates with inertia J).
    pub fn highest_frequency(&self, hold_drums: bool) -> Result<f64> {
        let model = self.model();
        let x = self.state_vector();
        let b = Body::of(&x);
        let q: [f64; DOF] = self.pose().0.into();
        let k = stiffness(model, &b.p, &b.r, &b.alpha, false)?;
        let m6 = ee_mass(model, &b.r, self.payload());
        let w2max = if hold_drums {
            let k6: SMatrix<f64, 6, 6> = k.fixed_view::<6, 6>(0, 0).into_owned();
            eigen(&q, &k6, &m6)?[5]
        } else {
            let mut m = SMatrix::<f64, 10, 10>::zeros();
            m.fixed_view_mut::<6, 6>(0, 0).copy_from(&m6);
            for i in 0..PAIRS {
                m[(6 + i, 6 + i)] = model.drum_inertia[i];
            }
            eigen(&q, &k, &m)?[9]
        };
        Ok(w2max.max(0.0).sqrt() / std::f64::consts::TAU)
    }

    /// Checks that an RK4 step `h` (s) is stable at the current state:
    /// `h w_max <= 2 sqrt(2)` with w_max of [`ElasticPlant::highest_frequency`].
    /// The error ([`Error::TimestepTooLarge`], naming `field`) says the limit
    /// and a step with a margin of two. Errors also for `h` not finite or <= 0.
    pub fn check_timestep(&self, field: &str, h: f64, hold_drums: bool) -> Result<()> {
        crate::error::check_positive(field, h)?;
        check_stable_step(field, h, self.highest_frequency(hold_drums)?)
    }
}

/// `Ok` when an RK4 step `h` (s) is stable for the highest natural
/// frequency `f` (Hz), `h 2 pi f <= 2 sqrt(2)`; else
/// [`Error::TimestepTooLarge`] naming `field`, with the limit and a step
/// with a margin of two.
pub fn check_stable_step(field: &str, h: f64, f: f64) -> Result<()> {
    let limit = RK4_LIMIT / (std::f64::consts::TAU * f);
    if h > limit {
        return Err(Error::TimestepTooLarge {
            field: field.to_string(),
            timestep: h,
            highest_frequency: f,
            stable_below: limit,
            suggested: 0.5 * limit,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elastic::CableElasticity;

    #[test]
    fn home_frequencies_are_model_values() {
        let robot = Robot::paper();
        let f = robot
            .natural_frequencies(&robot.home(), Payload::NONE)
            .unwrap();
        eprintln!("home natural frequencies {f}");
        for (got, want) in f.iter().zip([17.0, 25.0, 26.0, 27.0, 50.0, 52.0]) {
            assert!((got / want - 1.0).abs() < 0.06, "{f}");
        }
    }

    #[test]
    fn mode_coupling_matches_the_frequencies_and_sees_every_mode_at_home() {
        let robot = Robot::paper();
        for (q, m) in [
            (robot.home(), Payload::NONE),
            (PoseVector::new(0.45, 0.7, 0.3, 0.0), Payload::point(0.15)),
        ] {
            let f = robot.natural_frequencies(&q, m).unwrap();
            let (g, c) = mode_coupling(&robot, &q, m).unwrap();
            eprintln!("frequencies {g} couplings {c}");
            assert!((f - g).amax() < 1e-9 * f[5], "{f} {g}");
            // Every mode of a pose held level with all cables taut moves the drums.
            assert!(c.min() > 0.01 * c.max(), "{c}");
        }
    }

    #[test]
    fn frequencies_scale_like_sqrt_ea() {
        let robot = Robot::paper();
        let f1 = robot
            .natural_frequencies(&robot.home(), Payload::NONE)
            .unwrap();
        let stiff = robot
            .with_cable_elasticity(CableElasticity::uniform(4e4, 2.5))
            .unwrap();
        let f4 = stiff
            .natural_frequencies(&robot.home(), Payload::NONE)
            .unwrap();
        // The geometric (tension) part does not scale: a small departure from 2.
        for i in 0..6 {
            assert!((f4[i] / f1[i] - 2.0).abs() < 0.02, "{f1} {f4}");
        }
    }

    #[test]
    fn unstable_step_is_refused_with_a_stable_one() {
        let robot = Robot::paper();
        let plant = ElasticPlant::new(&robot, &robot.home(), Payload::NONE, true).unwrap();
        let f = plant.highest_frequency(false).unwrap();
        let f6 = plant.highest_frequency(true).unwrap();
        assert!(f > f6, "drum-cable modes are the stiffest: {f} vs {f6}");
        assert!(plant.check_timestep("timestep", 1e-4, false).is_ok());
        match plant.check_timestep("timestep", 1e-2, false).unwrap_err() {
            Error::TimestepTooLarge {
                stable_below,
                suggested,
                ..
            } => {
                assert!(stable_below < 1e-2 && suggested < stable_below);
                assert!(plant.check_timestep("timestep", suggested, false).is_ok());
            }
            e => panic!("{e:?}"),
        }
        assert!(matches!(
            plant.check_timestep("timestep", 0.0, false),
            Err(Error::NonPositive { .. })
        ));
        assert!(matches!(
            plant.check_timestep("timestep", f64::NAN, false),
            Err(Error::NonFinite { .. })
        ));
    }
}
