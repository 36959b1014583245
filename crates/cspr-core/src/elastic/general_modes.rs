//! Natural frequencies, the stable RK4 step and the settled start of the
//! elastic plant of any [`CableRobot`] ([`super::general`]).
//!
//! The frequencies are those of the plant linearised at a state of rest:
//! with the configuration `z = (dx, dα)` (the platform's n DOF as in
//! [`Pose::moved`], then the k winch angles unless the winches are held)
//! and the torques that hold the winches there kept constant, the
//! accelerations are `z'' = −A z` to first order, and `ω² = eig(A)`. `A`
//! is taken by central differences of the plant's own derivative, so it
//! includes the geometric stiffness of the tensions (the pendulum modes of
//! a suspended robot), not only the cables' axial stiffness. At an
//! equilibrium `A = M⁻¹ K` with `K` symmetric: the eigenvalues are real.

use nalgebra::{DMatrix, DVector};

use super::general::{GeneralElasticModel, GeneralElasticPlant};
use super::modes::check_stable_step;
use crate::error::{check_positive, Result};
use crate::model::cable_robot::CableRobot;
use crate::model::platform::Pose;

/// Step of the central differences of [`GeneralElasticModel::natural_frequencies`],
/// m, rad.
const MODE_DIFFERENCE_STEP: f64 = 1e-7;

impl GeneralElasticModel {
    /// The natural frequencies (Hz, ascending; n entries with the winches
    /// held, n + k with them free) of the plant at rest at `pose` with
    /// winch angles `angles` (k entries, rad) carrying `payload` (kg),
    /// linearised there (module docs). A mode that is unstable there (a
    /// negative eigenvalue `ω²`, e.g. the platform resting on slack
    /// cables away from its equilibrium) is given as `−sqrt(−ω²) / 2π`.
    /// Allocates (not a hot path).
    ///
    /// Errors: those of [`GeneralElasticModel::state_at_rest`] and of the
    /// plant's derivative (a free winch needs a positive inertia).
    ///
    /// ```
    /// use cspr_core::elastic::GeneralElasticPlant;
    /// use cspr_core::model::CableRobot;
    /// let r = CableRobot::builtin("point4").unwrap().with_cable_elasticity(1e4, 0.0).unwrap();
    /// let plant = GeneralElasticPlant::settled(&r, &r.home(), 0.0).unwrap();
    /// let f = plant.natural_frequencies(true).unwrap();
    /// assert_eq!(f.len(), 3);
    /// assert!(f[0] > 0.0 && f[0] <= f[2]);
    /// ```
    pub fn natural_frequencies(
        &self,
        pose: &Pose,
        angles: &[f64],
        payload: f64,
        hold_winches: bool,
    ) -> Result<DVector<f64>> {
        let l = self.layout();
        let x0 = self.state_at_rest(pose, angles)?;
        let m = self.robot().cable_count();
        let mut tensions = vec![0.0; m];
        self.tensions_into(x0.as_slice(), &mut tensions)?;
        let tau = self.holding_torques(&tensions);
        let size = l.dof + if hold_winches { 0 } else { l.winches };
        let mut a = DMatrix::zeros(size, size);
        let (mut plus, mut minus) = (vec![0.0; l.len()], vec![0.0; l.len()]);
        let mut accel = |dz: &[f64], out: &mut [f64]| -> Result<()> {
            let mut angles = angles.to_vec();
            if !hold_winches {
                angles
                    .iter_mut()
                    .zip(&dz[l.dof..])
                    .for_each(|(a, d)| *a += d);
            }
            let x = self.state_at_rest(&pose.moved(&dz[..l.dof]), &angles)?;
            self.derivative_into(
                x.as_slice(),
                tau.as_slice(),
                payload,
                hold_winches,
                out,
                &mut tensions,
            )
        };
        let h = MODE_DIFFERENCE_STEP;
        for c in 0..size {
            let mut dz = vec![0.0; size];
            dz[c] = h;
            accel(&dz, &mut plus)?;
            dz[c] = -h;
            accel(&dz, &mut minus)?;
            let rows = (l.twist()..l.angles()).chain(if hold_winches {
                0..0
            } else {
                l.rates()..l.len()
            });
            for (r, i) in rows.enumerate() {
                a[(r, c)] = -(plus[i] - minus[i]) / (2.0 * h);
            }
        }
        let mut f: Vec<f64> = a
            .complex_eigenvalues()
            .iter()
            .map(|w2| w2.re.signum() * w2.re.abs().sqrt() / std::f64::consts::TAU)
            .collect();
        f.sort_by(f64::total_cmp);
        Ok(DVector::from_vec(f))
    }

    /// The winch torques that balance cable tensions `tensions` (m
    /// entries, N): `τ_w = r_w Σ_{i on w} T_i`, N m (k entries).
    pub fn holding_torques(&self, tensions: &[f64]) -> DVector<f64> {
        let mut tau = DVector::zeros(self.layout().winches);
        for (c, t) in self.robot().cables().iter().zip(tensions) {
            tau[c.winch] += self.robot().winches()[c.winch].radius * t;
        }
        tau
    }
}

impl GeneralElasticPlant {
    /// The plant of `robot` carrying `payload` (kg) at rest at its elastic
    /// equilibrium near `pose`, with the winches at the angles whose rest
    /// lengths equal the cable lengths at `pose`
    /// ([`GeneralElasticModel::unstretched_angles`]): the platform sags
    /// from `pose` by the cables' stretch under its weight. Winches free.
    ///
    /// Errors: those of [`GeneralElasticModel::new`] and of
    /// [`GeneralElasticModel::equilibrium`].
    pub fn settled(robot: &CableRobot, pose: &Pose, payload: f64) -> Result<Self> {
        let model = GeneralElasticModel::new(robot)?;
        let angles = model.unstretched_angles(pose)?;
        let eq = model.equilibrium(pose, angles.as_slice(), payload)?;
        let x = model.state_at_rest(&eq.pose, angles.as_slice())?;
        Self::from_state(model, x.as_slice(), payload)
    }

    /// The natural frequencies (Hz) of the plant linearised at its current
    /// configuration, at rest, with the winches held or free
    /// ([`GeneralElasticModel::natural_frequencies`]).
    pub fn natural_frequencies(&self, hold_winches: bool) -> Result<DVector<f64>> {
        let l = self.model().layout();
        let x = self.state().as_slice();
        self.model().natural_frequencies(
            &self.pose()?,
            &x[l.angles()..l.rates()],
            self.payload(),
            hold_winches,
        )
    }

    /// Checks that an RK4 step `h` (s) is stable at the current
    /// configuration: `h ω_max <= 2 sqrt(2)` with the highest natural
    /// frequency, winches as the plant has them. The error
    /// ([`Error::TimestepTooLarge`](crate::Error::TimestepTooLarge), naming `field`) says the limit and a
    /// step with a margin of two. Errors also for `h` not finite or <= 0.
    pub fn check_timestep(&self, field: &str, h: f64) -> Result<()> {
        check_positive(field, h)?;
        let f = self.natural_frequencies(self.hold_winches())?;
        check_stable_step(field, h, f.iter().fold(0.0_f64, |a, v| a.max(v.abs())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elastic::ElasticPlant;
    use crate::error::Error;
    use crate::{Payload, Robot};

    /// The paper's robot through the general plant has the frequencies of
    /// the specialised one ([`Robot::natural_frequencies`], drums locked)
    /// at the same settled state.
    #[test]
    fn paper_frequencies_match_the_specialised_plant() {
        let robot = Robot::paper();
        let q = robot.home();
        let paper = ElasticPlant::new(&robot, &q, Payload::NONE, true).unwrap();
        let want = robot.natural_frequencies(&q, Payload::NONE).unwrap();
        let general = CableRobot::from_robot(&robot).unwrap();
        let model = GeneralElasticModel::new(&general).unwrap();
        let x = paper.state_vector();
        let pose = model.pose(x.as_slice()).unwrap();
        let got = model
            .natural_frequencies(&pose, &x.as_slice()[13..17], 0.0, true)
            .unwrap();
        for (g, w) in got.iter().zip(want.iter()) {
            assert!((g / w - 1.0).abs() < 1e-5, "general {got} paper {want}");
        }
    }

    /// A point mass on four cables of stiffness k each, held winches: the
    /// vertical mode is `sqrt(Σ k_i (e_z·u_i)² / m)` plus the geometric
    /// part; checked against the plant's own free oscillation, whose
    /// period it must predict.
    #[test]
    fn point_mass_frequency_predicts_the_free_oscillation() {
        let r = CableRobot::builtin("point4")
            .unwrap()
            .with_cable_elasticity(2e3, 0.0)
            .unwrap();
        let mut plant = GeneralElasticPlant::settled(&r, &r.home(), 0.0).unwrap();
        plant.set_hold_winches(true);
        let f = plant.natural_frequencies(true).unwrap();
        assert!(f.iter().all(|&v| v > 0.0), "{f}");
        // Push along z and count the zero crossings of z - z_eq.
        let l = plant.model().layout();
        let z0 = plant.state()[2];
        let mut x = plant.state().clone();
        x[l.twist() + 2] = 1e-4;
        plant.set_state(x.as_slice()).unwrap();
        let tau = plant
            .model()
            .holding_torques(plant.tensions().unwrap().as_slice());
        let (h, steps) = (1e-5, 200_000);
        let (mut crossings, mut first, mut last) = (0, 0.0, 0.0);
        let mut prev = 0.0;
        for k in 0..steps {
            plant.step(tau.as_slice(), h).unwrap();
            let dz = plant.state()[2] - z0;
            if k > 0 && prev < 0.0 && dz >= 0.0 {
                crossings += 1;
                if crossings == 1 {
                    first = plant.time();
                }
                last = plant.time();
            }
            prev = dz;
        }
        assert!(crossings > 3);
        let measured = (crossings - 1) as f64 / (last - first);
        let predicted = f
            .iter()
            .copied()
            .min_by(|a, b| (a - measured).abs().total_cmp(&(b - measured).abs()))
            .unwrap();
        assert!(
            (predicted / measured - 1.0).abs() < 2e-3,
            "measured {measured} Hz, modes {f}"
        );
    }

    #[test]
    fn too_large_a_step_is_refused_with_the_limit() {
        let r = CableRobot::builtin("point4")
            .unwrap()
            .with_cable_elasticity(1e5, 0.0)
            .unwrap();
        let mut plant = GeneralElasticPlant::settled(&r, &r.home(), 0.0).unwrap();
        // Its winches have no inertia: they are held.
        plant.set_hold_winches(true);
        plant.check_timestep("timestep", 1e-4).unwrap();
        match plant.check_timestep("timestep", 0.5) {
            Err(Error::TimestepTooLarge {
                field,
                stable_below,
                ..
            }) => {
                assert_eq!(field, "timestep");
                assert!(stable_below > 1e-4 && stable_below < 0.5);
                plant
                    .check_timestep("timestep", stable_below * 0.99)
                    .unwrap();
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn settled_plant_is_at_rest_in_equilibrium() {
        let r = CableRobot::builtin("ipanema1")
            .unwrap()
            .with_cable_elasticity(2e5, 0.0)
            .unwrap();
        let mut plant = GeneralElasticPlant::settled(&r, &r.home(), 2.0).unwrap();
        let tau = plant
            .model()
            .holding_torques(plant.tensions().unwrap().as_slice());
        let x0 = plant.state().clone();
        plant.set_hold_winches(true);
        for _ in 0..100 {
            plant.step(tau.as_slice(), 1e-5).unwrap();
        }
        let moved = (plant.state() - &x0).amax();
        assert!(moved < 1e-9, "drift {moved}");
    }
}
