//! Inverse dynamics of any [`CableRobot`] (docs/robots.md, "Dynamics"):
//! the wrench the cables must supply for a motion, the cable forces of a
//! tension distribution that supply it, and the winch torques.
//!
//! ```text
//! W f = M ẍ + C + G - w_ext                (the required wrench)
//! f   = TensionSolver(W, -(M ẍ + C + G - w_ext), f_min, f_max)
//! τ_j = r_j Σ f_i - J_j α_j'' - ν_j α_j'    (super::winch)
//! ```

use super::platform::{check_len, check_vector, ExternalLoad};
use crate::error::Result;
use crate::model::platform::SPATIAL_DOF;
use crate::model::{CableRobot, Pose};
use crate::statics::distribution::{Problem, TensionSolver};

/// A motion of the platform at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion<'a> {
    /// The pose.
    pub pose: Pose,
    /// The twist (n entries, m/s and rad/s; [`super::platform`]).
    pub twist: &'a [f64],
    /// The acceleration, the twist's time derivative (n entries, m/s^2
    /// and rad/s^2).
    pub accel: &'a [f64],
}

/// What [`CableRobot::inverse_dynamics`] finds.
#[derive(Debug, Clone, PartialEq)]
pub struct InverseDynamics {
    /// The wrench the cables must supply, `W f = M ẍ + C + G - w_ext`
    /// (n entries, N and N m about the reference point).
    pub wrench: Vec<f64>,
    /// The cable forces (m entries, N) of the solver's method.
    pub forces: Vec<f64>,
    /// The solver's margin of `forces` (N; see
    /// [`TensionSolver::solve_into`]).
    pub margin: f64,
    /// The winch rates `α'` (k entries, rad/s) of the motion.
    pub winch_rates: Vec<f64>,
    /// The winch accelerations `α''` (k entries, rad/s^2) of the motion.
    pub winch_accels: Vec<f64>,
    /// The winch torques `τ` (k entries, N m, > 0 reels in).
    pub winch_torques: Vec<f64>,
}

impl CableRobot {
    /// The wrench the cables must supply (n entries, N and N m) for the
    /// platform to move with `motion` under `load`:
    /// `M ẍ + C + G - w_ext`, into `out`. Allocation-free.
    ///
    /// Errors: as [`CableRobot::forward_dynamics`], naming `twist`,
    /// `accel` and `wrench`.
    ///
    /// ```
    /// use cspr_core::dynamics::{inverse::Motion, platform::ExternalLoad};
    /// use cspr_core::model::CableRobot;
    /// let r = CableRobot::builtin("point4").unwrap();
    /// let motion = Motion { pose: r.home(), twist: &[0.0; 3], accel: &[1.0, 0.0, 0.0] };
    /// let mut w = [0.0; 3];
    /// r.required_wrench_into(&motion, &ExternalLoad::default(), &mut w).unwrap();
    /// let m = r.platform().mass;
    /// assert_eq!(w, [m, 0.0, m * r.gravity()]);
    /// ```
    pub fn required_wrench_into(
        &self,
        motion: &Motion<'_>,
        load: &ExternalLoad<'_>,
        out: &mut [f64],
    ) -> Result<()> {
        let n = self.dof();
        check_vector("twist", motion.twist, n)?;
        check_vector("accel", motion.accel, n)?;
        check_len("wrench", out.len(), n)?;
        self.mass_times_into(&motion.pose, load.payload, motion.accel, out)?;
        let mut c = [0.0; SPATIAL_DOF];
        self.velocity_terms_into(&motion.pose, motion.twist, load.payload, &mut c[..n])?;
        let mut g = [0.0; SPATIAL_DOF];
        self.gravity_terms_into(&motion.pose, load.payload, &mut g[..n])?;
        for i in 0..n {
            out[i] += c[i] + g[i];
        }
        if let Some(w) = load.wrench {
            check_vector("wrench", w, n)?;
            out.iter_mut().zip(w).for_each(|(o, w)| *o -= w);
        }
        Ok(())
    }

    /// Inverse dynamics: the wrench the cables must supply for `motion`
    /// under `load`, the cable forces of `solver` that supply it within
    /// `f_min` and `f_max` (m entries each, N; `None`: the cables' own
    /// limits), and the winch motion and torques
    /// ([`CableRobot::winch_torques_into`]). The solver keeps its warm
    /// start from call to call.
    ///
    /// Errors: as [`CableRobot::required_wrench_into`], bounds of the
    /// wrong size, and the solver's ([`TensionSolver::solve_into`]: an
    /// infeasible wrench, a rank-deficient W, ...).
    pub fn inverse_dynamics(
        &self,
        solver: &mut TensionSolver,
        motion: &Motion<'_>,
        load: &ExternalLoad<'_>,
        f_min: Option<&[f64]>,
        f_max: Option<&[f64]>,
    ) -> Result<InverseDynamics> {
        let (n, m, k) = (self.dof(), self.cable_count(), self.winch_count());
        let mut wrench = vec![0.0; n];
        self.required_wrench_into(motion, load, &mut wrench)?;
        let default_min = self.f_min();
        let default_max = self.f_max();
        let f_min = f_min.unwrap_or(default_min.as_slice());
        let f_max = f_max.unwrap_or(default_max.as_slice());
        check_len("f_min", f_min.len(), m)?;
        check_len("f_max", f_max.len(), m)?;
        let w = self.wrench_matrix(&motion.pose)?;
        let held: Vec<f64> = wrench.iter().map(|v| -v).collect();
        let problem = Problem::new(w.as_view(), &held, f_min, f_max)?;
        let mut forces = vec![0.0; m];
        let margin = solver.solve_into(&problem, &mut forces)?;
        let (mut winch_rates, mut winch_accels) = (vec![0.0; k], vec![0.0; k]);
        self.winch_motion_into(
            &motion.pose,
            motion.twist,
            motion.accel,
            &mut winch_rates,
            &mut winch_accels,
        )?;
        let mut winch_torques = vec![0.0; k];
        self.winch_torques_into(&forces, &winch_rates, &winch_accels, &mut winch_torques)?;
        Ok(InverseDynamics {
            wrench,
            forces,
            margin,
            winch_rates,
            winch_accels,
            winch_torques,
        })
    }
}
