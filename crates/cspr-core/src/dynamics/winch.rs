//! The winches of any [`CableRobot`] (docs/robots.md, "Dynamics").
//!
//! Winch `j` of radius `r_j`, inertia `J_j` and viscous friction `ν_j`
//! (at the drum) carries the cables `i` with `winch = j`:
//!
//! ```text
//! J_j α_j'' + ν_j α_j' = r_j Σ_{i on j} f_i - τ_j
//! ```
//!
//! `α_j > 0` pays cable out (docs/model.md: `ΔL = r α`), `τ_j > 0` reels
//! in, and the cables pull the drum towards paying out. The torque that
//! realises a winch motion is `τ_j = r_j Σ f_i - J_j α_j'' - ν_j α_j'`.
//! A winch follows its cables: `α_j' = L_i' / r_j` for each cable on it;
//! [`CableRobot::winch_motion_into`] takes the mean over the cables of the
//! winch (they agree when the cables move together, as the paper's pairs
//! do), and a winch without a cable stands still.

use nalgebra::Vector3;

use super::platform::{check_len, check_vector};
use crate::error::{Error, Result};
use crate::model::cable_robot::check_cable_length;
use crate::model::{CableRobot, Pose};

impl CableRobot {
    /// `r_j Σ f_i` of every winch into `out` (k entries, N m).
    fn winch_pull_into(&self, forces: &[f64], out: &mut [f64]) -> Result<()> {
        check_vector("forces", forces, self.cable_count())?;
        check_len("winch torques", out.len(), self.winch_count())?;
        out.iter_mut().for_each(|o| *o = 0.0);
        for (c, f) in self.cables().iter().zip(forces) {
            out[c.winch] += f;
        }
        for (o, w) in out.iter_mut().zip(self.winches()) {
            *o *= w.radius;
        }
        Ok(())
    }

    /// The winch torques (k entries, N m, > 0 reels in) that hold the
    /// cable forces `forces` (m entries, N) while the winches turn at
    /// `rates` (k entries, rad/s) and accelerate at `accels` (k entries,
    /// rad/s^2): `τ = r Σ f - J α'' - ν α'` (module docs), into `out`.
    ///
    /// Errors: wrong sizes ([`Error::WrongSize`]) and non-finite entries
    /// ([`Error::NonFinite`]), each naming `forces`, `rates` or `accels`.
    pub fn winch_torques_into(
        &self,
        forces: &[f64],
        rates: &[f64],
        accels: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        check_vector("rates", rates, self.winch_count())?;
        check_vector("accels", accels, self.winch_count())?;
        self.winch_pull_into(forces, out)?;
        for (j, w) in self.winches().iter().enumerate() {
            out[j] -= w.inertia * accels[j] + w.friction * rates[j];
        }
        Ok(())
    }

    /// The winch accelerations `α'' = (r Σ f - τ - ν α') / J` (k entries,
    /// rad/s^2) under the cable forces `forces` (m entries, N), the rates
    /// `rates` (k entries, rad/s) and the torques `torques` (k entries,
    /// N m), into `out`.
    ///
    /// Errors: as [`CableRobot::winch_torques_into`] (naming `torques`
    /// for the torques), and a winch of zero inertia
    /// ([`Error::InvalidArgument`] naming `winches[j].inertia`), whose
    /// acceleration the law leaves undefined.
    pub fn winch_accelerations_into(
        &self,
        forces: &[f64],
        rates: &[f64],
        torques: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        check_vector("rates", rates, self.winch_count())?;
        check_vector("torques", torques, self.winch_count())?;
        self.winch_pull_into(forces, out)?;
        for (j, w) in self.winches().iter().enumerate() {
            if w.inertia <= 0.0 {
                return Err(Error::invalid(
                    format!("winches[{j}].inertia"),
                    w.inertia,
                    "a winch of zero inertia has no acceleration of its own",
                ));
            }
            out[j] = (out[j] - torques[j] - w.friction * rates[j]) / w.inertia;
        }
        Ok(())
    }

    /// The winch rates `α'` (rad/s) and accelerations `α''` (rad/s^2),
    /// k entries each, that follow the platform at `pose` moving with
    /// `twist` and accelerating at `accel` (n entries each, as in
    /// [`super::platform`]): per cable `L' = u · l'` and
    /// `L'' = u · l'' + (|l'|² - (u · l')²) / L` with `l = e - p - R b`,
    /// then the mean over the cables of each winch divided by its radius
    /// (module docs). Allocation-free.
    ///
    /// Errors: a pose of another kind, `twist` or `accel` of the wrong
    /// size or not finite, `rates` or `accels` of the wrong size, a cable
    /// too short.
    pub fn winch_motion_into(
        &self,
        pose: &Pose,
        twist: &[f64],
        accel: &[f64],
        rates: &mut [f64],
        accels: &mut [f64],
    ) -> Result<()> {
        self.check_pose_kind("pose", pose)?;
        check_vector("twist", twist, self.dof())?;
        check_vector("accel", accel, self.dof())?;
        check_len("rates", rates.len(), self.winch_count())?;
        check_len("accels", accels.len(), self.winch_count())?;
        let (v, w) = self.twist_vectors(twist);
        let (a, alpha) = self.twist_vectors(accel);
        let rot = pose.rotation().to_rotation_matrix().into_inner();
        rates.iter_mut().for_each(|r| *r = 0.0);
        accels.iter_mut().for_each(|r| *r = 0.0);
        for (i, c) in self.cables().iter().enumerate() {
            let l = self.cable_vector(&rot, &pose.position(), i);
            let len = check_cable_length(i, l.norm(), pose)?;
            let u = l / len;
            let lever: Vector3<f64> = rot * self.attachments[i];
            let ld = -v - w.cross(&lever);
            let ldd = -a - alpha.cross(&lever) - w.cross(&w.cross(&lever));
            let rate = u.dot(&ld);
            rates[c.winch] += rate;
            accels[c.winch] += u.dot(&ldd) + (ld.norm_squared() - rate * rate) / len;
        }
        for (j, winch) in self.winches().iter().enumerate() {
            let count = self.cables().iter().filter(|c| c.winch == j).count();
            if count > 0 {
                let scale = 1.0 / (count as f64 * winch.radius);
                rates[j] *= scale;
                accels[j] *= scale;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
#[path = "winch_tests.rs"]
mod tests;
