//! What the controllers of any robot read ([`Measure`]), and the pose
//! estimate from the winches.
//!
//! With [`Measure::Winches`] the pose is estimated by forward kinematics
//! from the cable lengths the winches give, `L_i = L0_i + r_w α_w`
//! (`L0_i` the length at home, where every angle is zero), by
//! Gauss-Newton on the length residual (least squares: for m > n the
//! lengths of stretched cables are not those of any pose), warm-started
//! from the last estimate; the twist solves `W Wᵀ ẋ = −W L'` with
//! `L'_i = r_w α_w'`. Cable stretch is then a pose error (the rest length
//! is shorter than the cable). Stretch compensation multiplies each rest
//! length by `1 + f_i / EA_i`, `f_i` the tensions the controller
//! commanded at its last step. What it leaves is the difference between
//! those and the true tensions (the dynamic part of the tension, and the
//! first step, which has no command yet), times `L / EA`.

use std::fmt;
use std::str::FromStr;

use nalgebra::{DMatrix, Matrix6, Vector6};

use crate::error::{Error, Result};
use crate::model::platform::SPATIAL_DOF;
use crate::model::{CableRobot, Pose};

/// Gauss-Newton iterations of the winch-based pose estimate, at most.
pub const ESTIMATE_MAX_ITERATIONS: usize = 30;

/// The estimate has converged when a Gauss-Newton step is below this, m
/// and rad.
pub const ESTIMATE_STEP_TOLERANCE: f64 = 1e-12;

/// What a controller reads from the robot at each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Measure {
    /// The platform pose and twist (a tracker) and the winch angles and
    /// rates.
    #[default]
    Pose,
    /// Only the winch angles and rates; the pose and twist are estimated
    /// (module docs).
    Winches,
}

impl Measure {
    /// Every reading.
    pub const ALL: [Measure; 2] = [Measure::Pose, Measure::Winches];

    /// `"pose"` or `"winches"`.
    pub const fn name(self) -> &'static str {
        match self {
            Measure::Pose => "pose",
            Measure::Winches => "winches",
        }
    }
}

impl fmt::Display for Measure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Measure {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Measure::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| Error::invalid("measure", s, "one of \"pose\", \"winches\""))
    }
}

/// The pose estimate from the winches, with its buffers (allocation-free
/// once built).
#[derive(Debug, Clone)]
pub(crate) struct WinchEstimator {
    /// Measured lengths (m).
    lengths: Vec<f64>,
    /// Lengths at the iterate, then the residual (m).
    residual: Vec<f64>,
    /// Length rates (m).
    rates: Vec<f64>,
    /// W at the iterate (n x m).
    w: DMatrix<f64>,
    /// The last estimate.
    last: Option<Pose>,
}

impl WinchEstimator {
    pub(crate) fn new(robot: &CableRobot) -> Self {
        let m = robot.cable_count();
        WinchEstimator {
            lengths: vec![0.0; m],
            residual: vec![0.0; m],
            rates: vec![0.0; m],
            w: DMatrix::zeros(robot.dof(), m),
            last: None,
        }
    }

    pub(crate) fn reset(&mut self) {
        self.last = None;
    }

    /// `W Wᵀ` padded to 6 x 6 with the identity, and its Cholesky solve of
    /// `W v` into `out`.
    fn solve_normal(&self, n: usize, v: &[f64], out: &mut [f64]) -> Result<()> {
        let mut a = Matrix6::identity();
        let mut b = Vector6::zeros();
        let m = v.len();
        for r in 0..n {
            for c in 0..n {
                let mut s = 0.0;
                for i in 0..m {
                    s += self.w[(r, i)] * self.w[(c, i)];
                }
                a[(r, c)] = s;
            }
            b[r] = v.iter().enumerate().map(|(i, x)| self.w[(r, i)] * x).sum();
        }
        let Some(ch) = a.cholesky() else {
            return Err(Error::RankDeficient {
                what: "the pose estimate from the winches",
                rows: n,
                cols: m,
            });
        };
        let x = ch.solve(&b);
        out[..n].copy_from_slice(&x.as_slice()[..n]);
        Ok(())
    }

    /// The pose and twist (into `twist`, n entries) of cable lengths
    /// `rest0 + radius α` (times `1 + f / EA` per cable where `stretch` is
    /// given as `f / EA`), and length rates `radius α'` likewise.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn estimate(
        &mut self,
        robot: &CableRobot,
        rest0: &[f64],
        radius: &[f64],
        angles: &[f64],
        rates: &[f64],
        stretch: Option<&[f64]>,
        twist: &mut [f64],
    ) -> Result<Pose> {
        let (n, m) = (robot.dof(), robot.cable_count());
        for (i, c) in robot.cables().iter().enumerate() {
            let scale = stretch.map_or(1.0, |s| 1.0 + s[i]);
            self.lengths[i] = (rest0[i] + radius[i] * angles[c.winch]) * scale;
            self.rates[i] = radius[i] * rates[c.winch] * scale;
        }
        let mut pose = self.last.unwrap_or_else(|| robot.home());
        let mut step = [0.0; SPATIAL_DOF];
        let mut converged = false;
        let mut iterations = 0;
        while iterations < ESTIMATE_MAX_ITERATIONS {
            iterations += 1;
            robot.cable_lengths_into(&pose, &mut self.residual)?;
            for i in 0..m {
                self.residual[i] -= self.lengths[i];
            }
            robot.wrench_matrix_into(&pose, &mut self.w)?;
            // dL = −Wᵀ dx: the least-squares step solves W Wᵀ dx = W r.
            let r = std::mem::take(&mut self.residual);
            let solved = self.solve_normal(n, &r, &mut step);
            self.residual = r;
            solved?;
            pose = pose.moved(&step[..n]);
            let size = step[..n].iter().fold(0.0f64, |a, s| a.max(s.abs()));
            if !size.is_finite() {
                break;
            }
            if size < ESTIMATE_STEP_TOLERANCE {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(Error::PoseNoConvergence {
                iterations,
                residual: self.residual.iter().fold(0.0f64, |a, r| a.max(r.abs())),
                tolerance: ESTIMATE_STEP_TOLERANCE,
                pose: pose.to_vec(),
            });
        }
        robot.wrench_matrix_into(&pose, &mut self.w)?;
        let r = std::mem::take(&mut self.rates);
        let solved = self.solve_normal(n, &r, twist);
        self.rates = r;
        solved?;
        twist[..n].iter_mut().for_each(|v| *v = -*v);
        self.last = Some(pose);
        Ok(pose)
    }
}
