//! Rigid-body dynamics of the platform of any [`CableRobot`], every
//! platform kind (docs/robots.md, "Dynamics").
//!
//! The state is the pose and the twist `ẋ` (n entries): `(v ; ω)` for a
//! spatial platform, `v` the velocity of the reference point (m/s) and
//! `ω` the angular velocity (rad/s), both in world axes; `v` for a point;
//! `(v_x, v_z)` for a planar platform. The acceleration `ẍ` is its time
//! derivative, `(a ; α)` in world axes. The payload (kg) is carried at the
//! centre of mass: it adds to the mass and the weight, not to the inertia
//! tensor.
//!
//! Newton-Euler about the reference point, with `m` the mass (platform +
//! payload), `c = R com` the centre of mass in world axes about the
//! reference point and `I_c = R I Rᵀ` the inertia tensor at the centre of
//! mass in world axes:
//!
//! ```text
//! M ẍ + C + G = W f + w_ext
//! M = [ m 1      -m [c]x              ]
//!     [ m [c]x    I_c - m [c]x [c]x   ]
//! C = ( m ω x (ω x c) ;  ω x (I_c ω) + m c x (ω x (ω x c)) )
//! G = -gravity_wrench = ( m g e_z ; c x m g e_z )
//! ```
//!
//! `[c]x` the cross-product matrix. A point platform has `M = m 1₃`,
//! `C = 0`; a planar one `M = m 1₂`, `C = 0`. `W` is the wrench matrix of
//! [`CableRobot::wrench_matrix`] (the cables hold the platform at rest
//! when `W f + w = 0`), so `W f` is the wrench the cables apply. The
//! kinetic energy is `T = ½ ẋᵀ M ẋ` and `dT/dt = ẋ · (W f + w_ext - G)`.

use nalgebra::{DMatrix, Matrix3, Matrix6, Quaternion, SVector, UnitQuaternion, Vector3, Vector6};

use crate::error::{check_all_finite, check_non_negative, check_positive, Error, Result};
use crate::integrate::rk4_step;
use crate::model::cable_robot::check_cable_length;
use crate::model::platform::{SPATIAL_DOF, SPATIAL_POSE_SIZE};
use crate::model::{CableRobot, PlatformKind, Pose};

/// Entries of the packed state of [`CableRobot::platform_step`]: position
/// (3), quaternion (4) and a twist of up to [`SPATIAL_DOF`] entries.
const PACKED: usize = SPATIAL_POSE_SIZE + SPATIAL_DOF;

/// What acts on the platform besides the cables and its own weight.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExternalLoad<'a> {
    /// An external wrench on the platform (n entries, N and N m about the
    /// reference point, world axes), added to the cables' `W f`. Default
    /// `None`: none.
    pub wrench: Option<&'a [f64]>,
    /// Payload carried at the centre of mass, kg (>= 0). Default 0.
    pub payload: f64,
}

/// The mass data of the platform at a pose, in world axes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Body {
    /// Mass with the payload, kg.
    pub mass: f64,
    /// Centre of mass about the reference point, world axes, m (zero for
    /// a point or planar platform).
    pub com: Vector3<f64>,
    /// Inertia tensor at the centre of mass, world axes, kg m^2.
    pub inertia: Matrix3<f64>,
}

/// Checks that `values` has `expected` finite entries; errors name `field`.
pub(crate) fn check_vector(field: &str, values: &[f64], expected: usize) -> Result<()> {
    if values.len() != expected {
        return Err(Error::WrongSize {
            field: field.to_string(),
            expected,
            got: values.len(),
        });
    }
    check_all_finite(field, values)
}

impl CableRobot {
    /// The mass data at `pose` carrying `payload` (kg).
    pub(crate) fn body(&self, pose: &Pose, payload: f64) -> Result<Body> {
        self.check_pose_kind("pose", pose)?;
        check_non_negative("payload", payload)?;
        let p = self.platform();
        let mass = p.mass + payload;
        if !mass.is_finite() {
            return Err(Error::invalid("payload", payload, "the mass overflows f64"));
        }
        Ok(match self.kind() {
            PlatformKind::Spatial => {
                let rot = pose.rotation().to_rotation_matrix().into_inner();
                let ic = rot * p.inertia_matrix() * rot.transpose();
                Body {
                    mass,
                    com: rot * Vector3::from(p.com),
                    inertia: (ic + ic.transpose()) * 0.5,
                }
            }
            PlatformKind::Point | PlatformKind::Planar => Body {
                mass,
                com: Vector3::zeros(),
                inertia: Matrix3::zeros(),
            },
        })
    }

    /// The twist (n entries) as linear and angular velocity in space.
    pub(crate) fn twist_vectors(&self, twist: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let v = twist;
        match self.kind() {
            PlatformKind::Spatial => (
                Vector3::new(v[0], v[1], v[2]),
                Vector3::new(v[3], v[4], v[5]),
            ),
            PlatformKind::Point => (Vector3::new(v[0], v[1], v[2]), Vector3::zeros()),
            PlatformKind::Planar => (Vector3::new(v[0], 0.0, v[1]), Vector3::zeros()),
        }
    }

    /// The mass matrix of `body`, padded to 6 x 6 with the identity below
    /// and right of the n x n block, so that it is always invertible there.
    fn mass6(&self, b: &Body) -> Matrix6<f64> {
        let mut m6 = Matrix6::identity();
        match self.kind() {
            PlatformKind::Spatial => {
                let cx = b.com.cross_matrix();
                let ip = b.inertia - cx * cx * b.mass;
                m6.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&(Matrix3::identity() * b.mass));
                m6.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx * b.mass));
                m6.fixed_view_mut::<3, 3>(3, 0).copy_from(&(cx * b.mass));
                m6.fixed_view_mut::<3, 3>(3, 3)
                    .copy_from(&((ip + ip.transpose()) * 0.5));
            }
            PlatformKind::Point | PlatformKind::Planar => {
                for i in 0..self.dof() {
                    m6[(i, i)] = b.mass;
                }
            }
        }
        m6
    }

    /// The velocity terms of `body` moving with `twist`, padded with zeros.
    fn velocity6(&self, b: &Body, twist: &[f64]) -> Vector6<f64> {
        let mut out = Vector6::zeros();
        if self.kind() == PlatformKind::Spatial {
            let (_, w) = self.twist_vectors(twist);
            let centripetal = w.cross(&w.cross(&b.com));
            let lin = centripetal * b.mass;
            let ang = w.cross(&(b.inertia * w)) + b.com.cross(&centripetal) * b.mass;
            out.copy_from_slice(&[lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
        }
        out
    }

    /// The mass matrix M (n x n, kg and kg m and kg m^2) at `pose`
    /// carrying `payload` (kg, at the centre of mass): symmetric,
    /// positive definite when the inertia tensor is (module docs).
    ///
    /// ```
    /// use cspr_core::model::CableRobot;
    /// let r = CableRobot::builtin("paper").unwrap();
    /// let m = r.mass_matrix(&r.home(), 0.0).unwrap();
    /// assert_eq!(m.shape(), (r.dof(), r.dof()));
    /// assert!((m[(0, 0)] - r.platform().mass).abs() < 1e-12);
    /// ```
    pub fn mass_matrix(&self, pose: &Pose, payload: f64) -> Result<DMatrix<f64>> {
        let mut out = DMatrix::zeros(self.dof(), self.dof());
        self.mass_matrix_into(pose, payload, &mut out)?;
        Ok(out)
    }

    /// [`CableRobot::mass_matrix`] into `out` (n x n), without allocating.
    pub fn mass_matrix_into(
        &self,
        pose: &Pose,
        payload: f64,
        out: &mut DMatrix<f64>,
    ) -> Result<()> {
        let n = self.dof();
        if out.shape() != (n, n) {
            return Err(Error::WrongSize {
                field: "mass_matrix".into(),
                expected: n * n,
                got: out.len(),
            });
        }
        let m6 = self.mass6(&self.body(pose, payload)?);
        out.copy_from(&m6.view((0, 0), (n, n)));
        Ok(())
    }

    /// `M ẍ` (n entries, N and N m) at `pose` carrying `payload` (kg) for
    /// the acceleration `accel` (n entries), into `out`. Allocation-free.
    pub fn mass_times_into(
        &self,
        pose: &Pose,
        payload: f64,
        accel: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let n = self.dof();
        check_vector("accel", accel, n)?;
        check_len("out", out.len(), n)?;
        let m6 = self.mass6(&self.body(pose, payload)?);
        let mut x = Vector6::zeros();
        x.as_mut_slice()[..n].copy_from_slice(accel);
        out.copy_from_slice(&(m6 * x).as_slice()[..n]);
        Ok(())
    }

    /// The velocity terms C (n entries, N and N m) at `pose` moving with
    /// `twist` (n entries, module docs) carrying `payload` (kg): zero for
    /// a point or planar platform.
    pub fn velocity_terms_into(
        &self,
        pose: &Pose,
        twist: &[f64],
        payload: f64,
        out: &mut [f64],
    ) -> Result<()> {
        check_vector("twist", twist, self.dof())?;
        check_len("velocity_terms", out.len(), self.dof())?;
        let c6 = self.velocity6(&self.body(pose, payload)?, twist);
        out.copy_from_slice(&c6.as_slice()[..self.dof()]);
        Ok(())
    }

    /// The gravity terms G = -[`CableRobot::gravity_wrench`] (n entries,
    /// N and N m) at `pose` carrying `payload` (kg), into `out`.
    pub fn gravity_terms_into(&self, pose: &Pose, payload: f64, out: &mut [f64]) -> Result<()> {
        self.gravity_wrench_into(pose, payload, out)?;
        out.iter_mut().for_each(|v| *v = -*v);
        Ok(())
    }

    /// The wrench `W f` (n entries, N and N m about the reference point)
    /// that cable forces `forces` (m entries, N) apply at `pose`, into
    /// `out`, without allocating or forming W.
    pub fn cable_wrench_into(&self, pose: &Pose, forces: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_pose_kind("pose", pose)?;
        check_vector("forces", forces, self.cable_count())?;
        check_len("wrench", out.len(), self.dof())?;
        let rot = pose.rotation().to_rotation_matrix().into_inner();
        let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
        for (i, &f) in forces.iter().enumerate() {
            let l = self.cable_vector(&rot, &pose.position(), i);
            let u = l / check_cable_length(i, l.norm(), pose)?;
            force += u * f;
            moment += (rot * self.attachments[i]).cross(&u) * f;
        }
        match self.kind() {
            PlatformKind::Spatial => {
                out.copy_from_slice(&[force.x, force.y, force.z, moment.x, moment.y, moment.z])
            }
            PlatformKind::Point => out.copy_from_slice(force.as_slice()),
            PlatformKind::Planar => out.copy_from_slice(&[force.x, force.z]),
        }
        Ok(())
    }

    /// The generalised force `W f + w_ext - C - G` padded to 6 entries,
    /// and the padded mass matrix.
    fn dynamics6(
        &self,
        pose: &Pose,
        twist: &[f64],
        forces: &[f64],
        load: &ExternalLoad<'_>,
    ) -> Result<(Matrix6<f64>, Vector6<f64>)> {
        let n = self.dof();
        check_vector("twist", twist, n)?;
        let body = self.body(pose, load.payload)?;
        let mut rhs = Vector6::zeros();
        self.cable_wrench_into(pose, forces, &mut rhs.as_mut_slice()[..n])?;
        if let Some(w) = load.wrench {
            check_vector("wrench", w, n)?;
            rhs.as_mut_slice()[..n]
                .iter_mut()
                .zip(w)
                .for_each(|(r, w)| *r += w);
        }
        let mut g = Vector6::zeros();
        self.gravity_terms_into(pose, load.payload, &mut g.as_mut_slice()[..n])?;
        rhs -= self.velocity6(&body, twist) + g;
        Ok((self.mass6(&body), rhs))
    }

    /// Forward dynamics (CASPR's `ForwardDynamics` for force control): the
    /// acceleration `ẍ` (n entries, m/s^2 and rad/s^2, module docs) of the
    /// platform at `pose` moving with `twist` when the cables pull with
    /// `forces` (m entries, N) and `load` acts: `M ẍ + C + G = W f + w_ext`.
    ///
    /// Errors: a pose of another kind, a twist, forces or wrench of the
    /// wrong size ([`Error::WrongSize`]) or not finite
    /// ([`Error::NonFinite`], named `twist[i]`, `forces[i]`,
    /// `wrench[i]`), a bad payload, a cable too short, and a spatial
    /// platform whose inertia leaves M singular
    /// ([`Error::InvalidArgument`] naming `platform.inertia`).
    ///
    /// ```
    /// use cspr_core::dynamics::platform::ExternalLoad;
    /// use cspr_core::model::CableRobot;
    /// let r = CableRobot::builtin("paper").unwrap();
    /// // No cable force: the platform falls at g.
    /// let a = r.forward_dynamics(&r.home(), &[0.0; 6], &[0.0; 8], &ExternalLoad::default()).unwrap();
    /// assert!((a[2] + r.gravity()).abs() < 1e-12);
    /// ```
    pub fn forward_dynamics(
        &self,
        pose: &Pose,
        twist: &[f64],
        forces: &[f64],
        load: &ExternalLoad<'_>,
    ) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.dof()];
        self.forward_dynamics_into(pose, twist, forces, load, &mut out)?;
        Ok(out)
    }

    /// [`CableRobot::forward_dynamics`] into `out` (n entries), without
    /// allocating.
    pub fn forward_dynamics_into(
        &self,
        pose: &Pose,
        twist: &[f64],
        forces: &[f64],
        load: &ExternalLoad<'_>,
        out: &mut [f64],
    ) -> Result<()> {
        check_len("acceleration", out.len(), self.dof())?;
        let (m6, rhs) = self.dynamics6(pose, twist, forces, load)?;
        let chol = m6.cholesky().ok_or_else(|| {
            Error::invalid(
                "platform.inertia",
                format!("{:?}", self.platform().inertia),
                "the mass matrix is not positive definite: a spatial platform needs \
                 a positive definite inertia for forward dynamics",
            )
        })?;
        let acc = chol.solve(&rhs);
        if acc.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "forces",
                format!("{forces:?}"),
                "the acceleration overflows f64",
            ));
        }
        out.copy_from_slice(&acc.as_slice()[..self.dof()]);
        Ok(())
    }

    /// The kinetic energy `½ ẋᵀ M ẋ` at `pose` moving with `twist`
    /// carrying `payload` (kg), J.
    pub fn kinetic_energy(&self, pose: &Pose, twist: &[f64], payload: f64) -> Result<f64> {
        let n = self.dof();
        check_vector("twist", twist, n)?;
        let m6 = self.mass6(&self.body(pose, payload)?);
        let mut x = Vector6::zeros();
        x.as_mut_slice()[..n].copy_from_slice(twist);
        Ok(0.5 * x.dot(&(m6 * x)))
    }

    /// The potential energy of gravity `m g z_c` at `pose` carrying
    /// `payload` (kg), J, zero at `z_c = 0` (`z_c` the height of the
    /// centre of mass, m).
    pub fn potential_energy(&self, pose: &Pose, payload: f64) -> Result<f64> {
        let b = self.body(pose, payload)?;
        Ok(b.mass * self.gravity() * (pose.position().z + b.com.z))
    }

    /// One classical RK4 step of size `h` (s, > 0) of the platform at
    /// `pose` moving with `twist`, the cable forces `forces` (N) and
    /// `load` held over the step: the pose at its end, with the twist
    /// written into `twist_out` (n entries). The quaternion is integrated
    /// as `q' = ½ (0, ω) q` and normalised at every stage and at the end,
    /// so the returned pose is a unit quaternion. Allocation-free.
    ///
    /// Errors: those of [`CableRobot::forward_dynamics`] at any stage, a
    /// non-positive step `h` (named `h`).
    pub fn platform_step(
        &self,
        pose: &Pose,
        twist: &[f64],
        forces: &[f64],
        load: &ExternalLoad<'_>,
        h: f64,
        twist_out: &mut [f64],
    ) -> Result<Pose> {
        let n = self.dof();
        check_positive("h", h)?;
        self.check_pose_kind("pose", pose)?;
        check_vector("twist", twist, n)?;
        check_len("twist_out", twist_out.len(), n)?;
        let mut x = SVector::<f64, PACKED>::zeros();
        let (p, q) = (pose.position(), pose.rotation().into_inner());
        x.as_mut_slice()[..SPATIAL_POSE_SIZE].copy_from_slice(&[p.x, p.y, p.z, q.w, q.i, q.j, q.k]);
        x.as_mut_slice()[SPATIAL_POSE_SIZE..SPATIAL_POSE_SIZE + n].copy_from_slice(twist);
        let next = rk4_step(
            |_t, x: &SVector<f64, PACKED>| {
                let pose = self.unpack(x);
                let twist = &x.as_slice()[SPATIAL_POSE_SIZE..SPATIAL_POSE_SIZE + n];
                let (v, w) = self.twist_vectors(twist);
                let q = pose.rotation().into_inner();
                let qd = Quaternion::from_imag(w) * q * 0.5;
                let mut dx = SVector::<f64, PACKED>::zeros();
                dx.as_mut_slice()[..SPATIAL_POSE_SIZE]
                    .copy_from_slice(&[v.x, v.y, v.z, qd.w, qd.i, qd.j, qd.k]);
                self.forward_dynamics_into(
                    &pose,
                    twist,
                    forces,
                    load,
                    &mut dx.as_mut_slice()[SPATIAL_POSE_SIZE..SPATIAL_POSE_SIZE + n],
                )?;
                Ok::<_, Error>(dx)
            },
            0.0,
            &x,
            h,
        )?;
        twist_out.copy_from_slice(&next.as_slice()[SPATIAL_POSE_SIZE..SPATIAL_POSE_SIZE + n]);
        Ok(self.unpack(&next))
    }

    /// The pose of a packed state, its quaternion normalised.
    fn unpack(&self, x: &SVector<f64, PACKED>) -> Pose {
        let p = Vector3::new(x[0], x[1], x[2]);
        match self.kind() {
            PlatformKind::Spatial => Pose::spatial(
                p,
                UnitQuaternion::new_normalize(Quaternion::new(x[3], x[4], x[5], x[6])),
            ),
            PlatformKind::Point => Pose::point(p),
            PlatformKind::Planar => Pose::planar(p.x, p.z),
        }
    }
}

pub(crate) use crate::error::check_len;

#[cfg(test)]
#[path = "platform_tests.rs"]
mod tests;
