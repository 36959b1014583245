//! Kinematics of any cable robot ([`CableRobot`]; docs/robots.md,
//! "Conventions"): cable vectors, lengths and unit vectors, the wrench
//! matrix W (n x m) and its time derivative, the gravity wrench, and
//! forward kinematics from cable lengths.
//!
//! Cable `i` pulls the platform with tension `f_i` along the unit vector
//! `u_i = l_i / |l_i|`, `l_i = e_i - p - R b_i` (attachment to exit).
//! Column `i` of W is `(u_i ; (R b_i) x u_i)` for a spatial platform,
//! `u_i` for a point and `(u_x, u_z)` for a planar one, so that
//! `W f + w = 0` at equilibrium, `w` the external wrench about the
//! reference point. Duality: `dL/dt = -Wᵀ ẋ` with `ẋ = (v ; ω)` (world
//! frame), `v` for a point, `(v_x, v_z)` in the plane.

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};

use crate::error::{check_all_finite, check_len, check_non_negative, Error, Result};
use crate::kinematics::FkOptions;
use crate::model::cable_robot::{check_cable_length, CableRobot};
use crate::model::platform::{PlatformKind, Pose};

/// The geometry of one cable at a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableState {
    /// Unit vector u_i from the attachment to the exit.
    pub unit: Vector3<f64>,
    /// Length L_i, m.
    pub length: f64,
    /// The attachment in world axes about the reference point, R b_i, m.
    pub lever: Vector3<f64>,
}

/// The turns (scaled axes, rad) of the seed's orientation from which
/// [`CableRobot::forward_kinematics`] restarts where the first
/// Levenberg-Marquardt run stalls: 0.4 rad about each axis both ways, and
/// 0.25 rad about each axis of the eight diagonals.
pub const FK_RESTART_TURNS: [[f64; 3]; 14] = [
    [0.4, 0.0, 0.0],
    [-0.4, 0.0, 0.0],
    [0.0, 0.4, 0.0],
    [0.0, -0.4, 0.0],
    [0.0, 0.0, 0.4],
    [0.0, 0.0, -0.4],
    [0.25, 0.25, 0.25],
    [0.25, 0.25, -0.25],
    [0.25, -0.25, 0.25],
    [0.25, -0.25, -0.25],
    [-0.25, 0.25, 0.25],
    [-0.25, 0.25, -0.25],
    [-0.25, -0.25, 0.25],
    [-0.25, -0.25, -0.25],
];

impl CableRobot {
    /// [`Error::InvalidArgument`] naming `field` when `pose` is not of
    /// this robot's kind.
    pub fn check_pose_kind(&self, field: &str, pose: &Pose) -> Result<()> {
        if pose.kind() == self.kind() {
            Ok(())
        } else {
            Err(Error::invalid(
                field,
                pose.kind(),
                format!("this robot takes a {} pose", self.kind()),
            ))
        }
    }

    fn rotation_of(pose: &Pose) -> Matrix3<f64> {
        pose.rotation().to_rotation_matrix().into_inner()
    }

    /// The geometry of cable `i` at position `p` and rotation `rot`;
    /// [`Error::CableTooShort`] below
    /// [`MIN_CABLE_LENGTH`](crate::limits::MIN_CABLE_LENGTH).
    #[inline(always)]
    fn cable_state(&self, pose: &Pose, rot: &Matrix3<f64>, i: usize) -> Result<CableState> {
        let l = self.cable_vector(rot, &pose.position(), i);
        let length = check_cable_length(i, l.norm(), pose)?;
        Ok(CableState {
            unit: l / length,
            length,
            lever: rot * self.attachments[i],
        })
    }

    /// Cable vectors `l_i` (attachment to exit, world frame, m) at `pose`.
    pub fn cable_vectors(&self, pose: &Pose) -> Result<Vec<Vector3<f64>>> {
        self.check_pose_kind("pose", pose)?;
        let rot = Self::rotation_of(pose);
        Ok((0..self.cable_count())
            .map(|i| self.cable_vector(&rot, &pose.position(), i))
            .collect())
    }

    /// Cable lengths at `pose`, m (inverse kinematics); a cable shorter
    /// than [`MIN_CABLE_LENGTH`](crate::limits::MIN_CABLE_LENGTH) or a
    /// pose so far away that a length overflows is a typed error.
    pub fn cable_lengths(&self, pose: &Pose) -> Result<DVector<f64>> {
        let mut out = DVector::zeros(self.cable_count());
        self.cable_lengths_into(pose, out.as_mut_slice())?;
        Ok(out)
    }

    /// [`CableRobot::cable_lengths`] into `out` (m entries), without
    /// allocating.
    pub fn cable_lengths_into(&self, pose: &Pose, out: &mut [f64]) -> Result<()> {
        self.check_pose_kind("pose", pose)?;
        check_len("lengths", out.len(), self.cable_count())?;
        let rot = Self::rotation_of(pose);
        for (i, o) in out.iter_mut().enumerate() {
            *o = check_cable_length(i, self.cable_vector(&rot, &pose.position(), i).norm(), pose)?;
        }
        Ok(())
    }

    /// Unit vectors, lengths and levers of every cable at `pose`;
    /// [`Error::CableTooShort`] for a cable shorter than
    /// [`MIN_CABLE_LENGTH`](crate::limits::MIN_CABLE_LENGTH).
    pub fn cable_states(&self, pose: &Pose) -> Result<Vec<CableState>> {
        self.check_pose_kind("pose", pose)?;
        let rot = Self::rotation_of(pose);
        (0..self.cable_count())
            .map(|i| self.cable_state(pose, &rot, i))
            .collect()
    }

    /// The wrench matrix W (n x m) at `pose` (module docs).
    ///
    /// ```
    /// use cspr_core::model::{CableRobot, Pose};
    /// let r = CableRobot::builtin("ipanema1").unwrap();
    /// let w = r.wrench_matrix(&r.home()).unwrap();
    /// assert_eq!(w.shape(), (6, 8));
    /// ```
    pub fn wrench_matrix(&self, pose: &Pose) -> Result<DMatrix<f64>> {
        let mut w = DMatrix::zeros(self.dof(), self.cable_count());
        self.wrench_matrix_into(pose, &mut w)?;
        Ok(w)
    }

    /// [`CableRobot::wrench_matrix`] into `w`, which must be n x m:
    /// allocation-free, for batches.
    pub fn wrench_matrix_into(&self, pose: &Pose, w: &mut DMatrix<f64>) -> Result<()> {
        self.check_pose_kind("pose", pose)?;
        check_len("wrench_matrix rows", w.nrows(), self.dof())?;
        check_len("wrench_matrix columns", w.ncols(), self.cable_count())?;
        let rot = Self::rotation_of(pose);
        for i in 0..self.cable_count() {
            let c = self.cable_state(pose, &rot, i)?;
            let u = c.unit;
            match self.kind() {
                PlatformKind::Spatial => {
                    let m = c.lever.cross(&u);
                    w.column_mut(i)
                        .copy_from_slice(&[u.x, u.y, u.z, m.x, m.y, m.z]);
                }
                PlatformKind::Point => w.column_mut(i).copy_from_slice(&[u.x, u.y, u.z]),
                PlatformKind::Planar => w.column_mut(i).copy_from_slice(&[u.x, u.z]),
            }
        }
        Ok(())
    }

    /// The platform velocity `ẋ` (n entries: `(v ; ω)` in the world frame
    /// for spatial, `v` for point, `(v_x, v_z)` for planar) as linear and
    /// angular velocity in space.
    fn twist(&self, velocity: &[f64]) -> Result<(Vector3<f64>, Vector3<f64>)> {
        check_len("velocity", velocity.len(), self.dof())?;
        check_all_finite("velocity", velocity)?;
        let v = velocity;
        Ok(match self.kind() {
            PlatformKind::Spatial => (
                Vector3::new(v[0], v[1], v[2]),
                Vector3::new(v[3], v[4], v[5]),
            ),
            PlatformKind::Point => (Vector3::new(v[0], v[1], v[2]), Vector3::zeros()),
            PlatformKind::Planar => (Vector3::new(v[0], 0.0, v[1]), Vector3::zeros()),
        })
    }

    /// Cable length rates dL/dt = -Wᵀ ẋ at `pose` and platform velocity
    /// `velocity` (n entries, as for [`CableRobot::wrench_matrix_dot`]),
    /// m/s.
    pub fn cable_length_rates(&self, pose: &Pose, velocity: &[f64]) -> Result<DVector<f64>> {
        let w = self.wrench_matrix(pose)?;
        self.twist(velocity)?;
        Ok(-(w.transpose() * DVector::from_column_slice(velocity)))
    }

    /// The time derivative dW/dt at `pose` moving with `velocity`
    /// (n entries: `(v ; ω)`, m/s and rad/s in the world frame, for
    /// spatial; `v` for point; `(v_x, v_z)` for planar).
    pub fn wrench_matrix_dot(&self, pose: &Pose, velocity: &[f64]) -> Result<DMatrix<f64>> {
        self.check_pose_kind("pose", pose)?;
        let (v, omega) = self.twist(velocity)?;
        let rot = Self::rotation_of(pose);
        let mut wd = DMatrix::zeros(self.dof(), self.cable_count());
        for i in 0..self.cable_count() {
            let c = self.cable_state(pose, &rot, i)?;
            let lever_dot = omega.cross(&c.lever);
            let l_dot = -v - lever_dot;
            let u_dot = (l_dot - c.unit * c.unit.dot(&l_dot)) / c.length;
            match self.kind() {
                PlatformKind::Spatial => {
                    let m = lever_dot.cross(&c.unit) + c.lever.cross(&u_dot);
                    wd.column_mut(i)
                        .copy_from_slice(&[u_dot.x, u_dot.y, u_dot.z, m.x, m.y, m.z]);
                }
                PlatformKind::Point => wd.column_mut(i).copy_from_slice(u_dot.as_slice()),
                PlatformKind::Planar => wd.column_mut(i).copy_from_slice(&[u_dot.x, u_dot.z]),
            }
        }
        Ok(wd)
    }

    /// The gravity wrench on the platform at `pose` (n entries, N and
    /// N m about the reference point): the weight of the platform and of
    /// `payload` (kg, >= 0, carried at the centre of mass), acting at the
    /// centre of mass: `((m + m_p) g ; (R c) x (m + m_p) g)`. The cables
    /// hold it when `W f + w = 0`.
    pub fn gravity_wrench(&self, pose: &Pose, payload: f64) -> Result<DVector<f64>> {
        let mut out = DVector::zeros(self.dof());
        self.gravity_wrench_into(pose, payload, out.as_mut_slice())?;
        Ok(out)
    }

    /// [`CableRobot::gravity_wrench`] into `out` (n entries), without
    /// allocating.
    pub fn gravity_wrench_into(&self, pose: &Pose, payload: f64, out: &mut [f64]) -> Result<()> {
        self.check_pose_kind("pose", pose)?;
        check_non_negative("payload", payload)?;
        check_len("wrench", out.len(), self.dof())?;
        let p = self.platform();
        let g = Vector3::new(0.0, 0.0, -self.gravity());
        let force = g * (p.mass + payload);
        if !force.z.is_finite() {
            return Err(Error::invalid(
                "payload",
                crate::error::Num(payload),
                "its weight overflows f64",
            ));
        }
        match self.kind() {
            PlatformKind::Spatial => {
                let moment = (pose.rotation() * Vector3::from(p.com)).cross(&force);
                out.copy_from_slice(&[force.x, force.y, force.z, moment.x, moment.y, moment.z]);
            }
            PlatformKind::Point => out.copy_from_slice(force.as_slice()),
            PlatformKind::Planar => out.copy_from_slice(&[force.x, force.z]),
        }
        if out.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(Error::invalid(
                "payload",
                payload,
                "the gravity wrench (mass + payload) g overflows",
            ))
        }
    }

    /// Forward kinematics: the pose whose cable lengths are `lengths`
    /// (m entries, m), for m >= n.
    ///
    /// Levenberg-Marquardt on the length residual `L(x) - lengths` with
    /// the Jacobian `-Wᵀ`, seeded by `guess` (default: home), each step
    /// limited to `max_step_position` (m) and `max_step_yaw` (rad, any
    /// rotation) of `opts`. Converged when every |residual| is below
    /// `opts.tolerance` (m). A spatial platform whose run stalls in a
    /// local minimum of the residual is solved again from the seed turned
    /// by each of [`FK_RESTART_TURNS`] (each run up to
    /// `opts.max_iterations`). Lengths that no pose has (inconsistent, for
    /// m > n) end with [`Error::PoseNoConvergence`] and the smallest
    /// residual met, never a pose.
    ///
    /// Errors: [`Error::WrongSize`], non-finite or negative lengths,
    /// fewer cables than DOF ([`Error::InvalidArgument`]), a guess of
    /// another kind, [`Error::PoseNoConvergence`].
    pub fn forward_kinematics(
        &self,
        lengths: &[f64],
        guess: Option<&Pose>,
        opts: &FkOptions,
    ) -> Result<Pose> {
        let (n, m) = (self.dof(), self.cable_count());
        check_len("lengths", lengths.len(), m)?;
        for (i, &l) in lengths.iter().enumerate() {
            check_non_negative(&format!("lengths[{i}]"), l)?;
        }
        if m < n {
            return Err(Error::invalid(
                "lengths",
                m,
                format!("forward kinematics needs at least {n} cables (the DOF)"),
            ));
        }
        opts.validate()?;
        let seed = match guess {
            Some(g) => {
                self.check_pose_kind("guess", g)?;
                *g
            }
            None => self.home(),
        };
        let target = DVector::from_column_slice(lengths);
        // Levenberg-Marquardt from the seed; where it stalls in a local
        // minimum of the residual (the length map of a rotating platform
        // has them), again from the seed's position turned by each of
        // FK_RESTART_TURNS, keeping the smallest residual for the error.
        let mut best = match self.fk_from(seed, &target, opts)? {
            Ok(pose) => return Ok(pose),
            Err(stalled) => stalled,
        };
        let residual = |e: &Error| match e {
            Error::PoseNoConvergence { residual, .. } => *residual,
            _ => f64::INFINITY,
        };
        if self.kind() == PlatformKind::Spatial {
            for turn in FK_RESTART_TURNS {
                let rotation = UnitQuaternion::from_scaled_axis(Vector3::from(turn));
                let start = Pose::spatial(seed.position(), rotation * seed.rotation());
                match self.fk_from(start, &target, opts)? {
                    Ok(pose) => return Ok(pose),
                    Err(stalled) if residual(&stalled) < residual(&best) => best = stalled,
                    Err(_) => {}
                }
            }
        }
        Err(best)
    }

    /// Levenberg-Marquardt on the length residual from `pose`: the pose
    /// where every residual is below the tolerance, or (inner) the
    /// [`Error::PoseNoConvergence`] where it stalls or runs out of
    /// iterations. The outer error is an interrupt or a kinematics error.
    fn fk_from(
        &self,
        mut pose: Pose,
        target: &DVector<f64>,
        opts: &FkOptions,
    ) -> Result<std::result::Result<Pose, Error>> {
        let n = self.dof();
        let residual_at =
            |p: &Pose| -> Result<DVector<f64>> { Ok(self.cable_lengths(p)? - target) };
        let mut r = residual_at(&pose)?;
        let mut lambda = 1e-3;
        let translation = match self.kind() {
            PlatformKind::Planar => 2,
            _ => 3,
        };
        for k in 0..opts.max_iterations {
            crate::interrupt::poll(k, "forward_kinematics")?;
            if r.amax() < opts.tolerance {
                return Ok(Ok(pose));
            }
            let jac = -self.wrench_matrix(&pose)?.transpose();
            let jtj = jac.transpose() * &jac;
            let grad = jac.transpose() * &r;
            let mut improved = false;
            for _ in 0..32 {
                let mut a = jtj.clone();
                for d in 0..n {
                    a[(d, d)] += lambda * (1.0 + jtj[(d, d)]);
                }
                let Some(mut step) = a.cholesky().map(|c| -c.solve(&grad)) else {
                    lambda *= 10.0;
                    continue;
                };
                let dp = step.rows(0, translation).norm();
                let dr = step.rows(translation, n - translation).norm();
                let scale = (opts.max_step_position / dp.max(f64::MIN_POSITIVE))
                    .min(opts.max_step_yaw / dr.max(f64::MIN_POSITIVE))
                    .min(1.0);
                step *= scale;
                let trial = pose.moved(step.as_slice());
                let rt = residual_at(&trial)?;
                if rt.norm_squared() < r.norm_squared() {
                    pose = trial;
                    r = rt;
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = true;
                    break;
                }
                lambda *= 4.0;
            }
            if !improved {
                return Ok(Err(self.unconverged(k + 1, &r, opts, &pose)));
            }
        }
        if r.amax() < opts.tolerance {
            return Ok(Ok(pose));
        }
        Ok(Err(self.unconverged(opts.max_iterations, &r, opts, &pose)))
    }

    fn unconverged(
        &self,
        iterations: usize,
        r: &DVector<f64>,
        opts: &FkOptions,
        pose: &Pose,
    ) -> Error {
        Error::PoseNoConvergence {
            iterations,
            residual: r.amax(),
            tolerance: opts.tolerance,
            pose: pose.to_vec(),
        }
    }
}

#[cfg(test)]
#[path = "general_tests.rs"]
mod tests;
