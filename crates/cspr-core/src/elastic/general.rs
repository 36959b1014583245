//! The elastic, tension-only plant of any [`CableRobot`]: a rigid
//! platform (spatial, point or planar) on m elastic cables wound on k
//! winches (docs/model.md, "Elastic plant of any robot").
//!
//! It is the law of [`super::plant`] (the paper's robot) for every robot
//! of [`crate::model`]:
//!
//! ```text
//! s_i  = L0_i + r_w α_w                  rest length, winch w of cable i
//! e_i  = len_i − s_i,   e_i' = len_i' − r_w α_w'
//! k_i  = EA_i / s_i,    c_i  = CA_i / s_i
//! T_i  = k_i e_i + clamp(c_i e_i', −k_i e_i, k_i e_i)   if e_i > 0, else 0
//! M ẍ + C + G = W T                       (crate::dynamics::platform)
//! J_w α_w'' + ν_w α_w' = r_w Σ_{i on w} T_i − τ_w     (crate::dynamics::winch)
//! ```
//!
//! `L0_i` is the length of cable `i` at the robot's home pose, where every
//! winch angle is zero; `α > 0` pays cable out and `τ > 0` reels in, as
//! in the rigid model. The payload (kg) is carried at the centre of mass.
//!
//! The state is one vector, in this order (`P` the pose size, `n` the
//! DOF, `k` the winches):
//!
//! | entries | spatial | point | planar | unit |
//! |---|---|---|---|---|
//! | `0..P` | `p (3), q = (w, x, y, z) (4)` | `p (3)` | `(x, z)` | m, - |
//! | `P..P+n` | `v (3), ω (3)`, world axes | `v (3)` | `(v_x, v_z)` | m/s, rad/s |
//! | `P+n..P+n+k` | `α` | `α` | `α` | rad |
//! | `P+n+k..P+n+2k` | `α'` | `α'` | `α'` | rad/s |
//!
//! For the paper's robot (`P = 7`, `n = 6`, `k = 4`) this is the 21-entry
//! state of [`super::plant`], entry for entry.

use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};

use super::cables::tension;
use crate::dynamics::platform::ExternalLoad;
use crate::error::{check_all_finite, check_len, check_non_negative, check_positive, Error};
use crate::error::{Num, Result};
use crate::limits::MAX_CABLE_EA;
use crate::model::cable_robot::{check_cable_length, CableRobot};
use crate::model::platform::{PlatformKind, Pose, QUATERNION_TOLERANCE};

/// Largest |‖q‖ − 1| of the quaternion of a state given to
/// [`GeneralElasticModel::derivative_into`] (the stages of an RK4 step
/// carry a quaternion that is unit only to O(h²)); it is normalised for
/// the rotation, and used as it is in `q' = ½ [0, ω] ⊗ q`.
pub const STAGE_QUATERNION_TOLERANCE: f64 = 1e-3;

/// Iteration cap of [`GeneralElasticModel::equilibrium`].
pub const EQUILIBRIUM_MAX_ITERATIONS: usize = 100;

/// Step of the central differences of the equilibrium's Jacobian, m and
/// rad.
const EQUILIBRIUM_DIFFERENCE_STEP: f64 = 1e-7;

/// Where each part of the state vector lies (module docs), as ranges of
/// entries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateLayout {
    /// Pose size P (7, 3 or 2).
    pub pose: usize,
    /// DOF n (6, 3 or 2): the twist's entries.
    pub dof: usize,
    /// Winches k.
    pub winches: usize,
}

impl StateLayout {
    /// Checks the size and the entries of a state `x`; errors name `state`.
    pub(crate) fn check(&self, x: &[f64]) -> Result<()> {
        check_len("state", x.len(), self.len())?;
        check_all_finite("state", x)
    }

    /// The pose of state `x` of a platform of `kind` (its quaternion
    /// normalised). Errors: a quaternion further than `tolerance` from unit
    /// norm ([`Error::NonUnitQuaternion`] naming `state[3..7]`).
    pub(crate) fn pose_of(kind: PlatformKind, x: &[f64], tolerance: f64) -> Result<Pose> {
        Ok(match kind {
            PlatformKind::Spatial => {
                let q = Quaternion::new(x[3], x[4], x[5], x[6]);
                let norm = q.norm();
                if norm.is_nan() || (norm - 1.0).abs() > tolerance {
                    return Err(Error::NonUnitQuaternion {
                        field: "state[3..7]".into(),
                        norm,
                        tolerance,
                    });
                }
                Pose::spatial(
                    Vector3::new(x[0], x[1], x[2]),
                    UnitQuaternion::new_normalize(q),
                )
            }
            PlatformKind::Point => Pose::point(Vector3::new(x[0], x[1], x[2])),
            PlatformKind::Planar => Pose::planar(x[0], x[1]),
        })
    }

    /// Entries of the state, `P + n + 2 k`.
    pub fn len(&self) -> usize {
        self.pose + self.dof + 2 * self.winches
    }

    /// Always false: a state has at least the pose.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// First entry of the twist, `P`.
    pub fn twist(&self) -> usize {
        self.pose
    }

    /// First winch angle, `P + n`.
    pub fn angles(&self) -> usize {
        self.pose + self.dof
    }

    /// First winch rate, `P + n + k`.
    pub fn rates(&self) -> usize {
        self.pose + self.dof + self.winches
    }
}

/// The fixed data of the elastic plant of a [`CableRobot`]: the robot,
/// and per cable its EA (N), CA (N s), rest length at winch angle zero
/// (m) and winch radius (m). Built once; evaluating it does not allocate
/// (the `_into` methods).
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralElasticModel {
    robot: CableRobot,
    layout: StateLayout,
    ea: Vec<f64>,
    ca: Vec<f64>,
    rest0: Vec<f64>,
    radius: Vec<f64>,
}

/// The elastic equilibrium of [`GeneralElasticModel::equilibrium`].
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralElasticEquilibrium {
    /// The pose where the cables hold the platform, winches held.
    pub pose: Pose,
    /// The cable tensions there, N (m entries).
    pub tensions: DVector<f64>,
    /// The winch torques that hold the winches there, `τ_w = r_w Σ T_i`,
    /// N m (k entries).
    pub torques: DVector<f64>,
    /// Max |net wrench| left, N and N m.
    pub residual: f64,
    /// Newton iterations done.
    pub iterations: usize,
}

impl CableRobot {
    /// This robot with every cable's axial stiffness `ea` (N, > 0, at most
    /// [`MAX_CABLE_EA`]) and axial damping `ca` (N s, >= 0): the data the
    /// elastic plant ([`GeneralElasticModel`]) needs, for robots whose
    /// files carry none (CASPR's).
    ///
    /// ```
    /// use cspr_core::model::CableRobot;
    /// let r = CableRobot::builtin("ipanema1").unwrap().with_cable_elasticity(2e5, 50.0).unwrap();
    /// assert_eq!(r.cables()[3].ea, Some(2e5));
    /// ```
    pub fn with_cable_elasticity(&self, ea: f64, ca: f64) -> Result<CableRobot> {
        check_ea("ea", ea)?;
        check_non_negative("ca", ca)?;
        let mut spec = self.spec().clone();
        for c in &mut spec.cables {
            c.ea = Some(ea);
            c.ca = Some(ca);
        }
        CableRobot::new(spec)
    }
}

impl CableRobot {
    /// This robot with every winch given drum radius `radius` (m, > 0),
    /// rotational inertia at the drum `inertia` (kg m^2, >= 0; the elastic
    /// plant's free winches need it > 0) and viscous friction at the drum
    /// `friction` (N m s/rad, >= 0). The home lengths do not change: a
    /// winch angle is measured from the home pose.
    ///
    /// Errors: a value that is not finite ([`Error::NonFinite`]), a radius
    /// that is not positive ([`Error::NonPositive`]), a negative inertia or
    /// friction ([`Error::Negative`]), each naming `radius`, `inertia` or
    /// `friction` and the value.
    ///
    /// ```
    /// use cspr_core::model::CableRobot;
    /// let r = CableRobot::builtin("point4").unwrap().with_winches(0.0675, 0.27, 0.0).unwrap();
    /// assert_eq!(r.winches()[2].radius, 0.0675);
    /// assert!(CableRobot::builtin("point4").unwrap().with_winches(0.0, 0.27, 0.0).is_err());
    /// ```
    pub fn with_winches(&self, radius: f64, inertia: f64, friction: f64) -> Result<CableRobot> {
        check_positive("radius", radius)?;
        check_non_negative("inertia", inertia)?;
        check_non_negative("friction", friction)?;
        let mut spec = self.spec().clone();
        for w in &mut spec.winches {
            w.radius = radius;
            w.inertia = inertia;
            w.friction = friction;
        }
        CableRobot::new(spec)
    }
}

/// `ea` if it is finite, > 0 and at most [`MAX_CABLE_EA`]; errors name
/// `field`.
fn check_ea(field: &str, ea: f64) -> Result<f64> {
    check_positive(field, ea)?;
    if ea > MAX_CABLE_EA {
        return Err(Error::invalid(
            field,
            Num(ea),
            format!(
                "must be at most {} N (stiffer cables make the elastic equilibrium a \
                 difference of forces lost to rounding)",
                Num(MAX_CABLE_EA)
            ),
        ));
    }
    Ok(ea)
}

/// The error of a rest length `rest` (m) of cable `i` on winch `w` that
/// is not positive.
#[cold]
fn wound_past_exit(i: usize, w: usize, rest: f64) -> Error {
    Error::invalid(
        format!("rest length of cable {i} (winch {w})"),
        Num(rest),
        "must be > 0: the winch has wound the cable past its exit",
    )
}

impl GeneralElasticModel {
    /// The elastic model of `robot`.
    ///
    /// Errors: a cable without EA ([`Error::InvalidArgument`] naming
    /// `cables[i].ea`; set it in the robot file or with
    /// [`CableRobot::with_cable_elasticity`]), an EA above
    /// [`MAX_CABLE_EA`]. A cable without CA has no damping.
    pub fn new(robot: &CableRobot) -> Result<Self> {
        let mut ea = Vec::with_capacity(robot.cable_count());
        for (i, c) in robot.cables().iter().enumerate() {
            let field = format!("cables[{i}].ea");
            match c.ea {
                Some(v) => ea.push(check_ea(&field, v)?),
                None => {
                    return Err(Error::invalid(
                        field,
                        "none",
                        "the elastic plant needs every cable's axial stiffness EA (N): \
                         give it in the robot file or with CableRobot::with_cable_elasticity",
                    ))
                }
            }
        }
        let ca = robot.cables().iter().map(|c| c.ca.unwrap_or(0.0)).collect();
        let radius = robot
            .cables()
            .iter()
            .map(|c| robot.winches()[c.winch].radius)
            .collect();
        Ok(GeneralElasticModel {
            layout: StateLayout {
                pose: robot.kind().pose_size(),
                dof: robot.dof(),
                winches: robot.winch_count(),
            },
            ea,
            ca,
            rest0: robot.home_lengths().as_slice().to_vec(),
            radius,
            robot: robot.clone(),
        })
    }

    /// The robot.
    pub fn robot(&self) -> &CableRobot {
        &self.robot
    }

    /// The layout of the state vector (module docs).
    pub fn layout(&self) -> StateLayout {
        self.layout
    }

    /// EA of each cable, N.
    pub fn ea(&self) -> &[f64] {
        &self.ea
    }

    /// CA of each cable, N s (0 where the robot gives none).
    pub fn ca(&self) -> &[f64] {
        &self.ca
    }

    /// Rest length of each cable at winch angle zero, m: its length at
    /// the robot's home pose.
    pub fn rest_lengths_at_zero(&self) -> &[f64] {
        &self.rest0
    }

    /// The state at `pose` with winch angles `angles` (k entries, rad),
    /// everything at rest.
    ///
    /// Errors: a pose of another kind, `angles` of the wrong size or not
    /// finite (named `angles`).
    pub fn state_at_rest(&self, pose: &Pose, angles: &[f64]) -> Result<DVector<f64>> {
        self.robot.check_pose_kind("pose", pose)?;
        check_len("angles", angles.len(), self.layout.winches)?;
        check_all_finite("angles", angles)?;
        let l = self.layout;
        let mut x = DVector::zeros(l.len());
        pose.write_to(&mut x.as_mut_slice()[..l.pose]);
        x.as_mut_slice()[l.angles()..l.rates()].copy_from_slice(angles);
        Ok(x)
    }

    /// The winch angles (k entries, rad) at which every cable is
    /// unstretched with the platform at `pose`, where the cables of each
    /// winch agree: `α_w = (len_i − L0_i) / r_w`, the mean over the cables
    /// of winch `w` (0 for a winch without cable).
    pub fn unstretched_angles(&self, pose: &Pose) -> Result<DVector<f64>> {
        let lengths = self.robot.cable_lengths(pose)?;
        let k = self.layout.winches;
        let (mut sum, mut count) = (DVector::zeros(k), vec![0usize; k]);
        for (i, c) in self.robot.cables().iter().enumerate() {
            sum[c.winch] += (lengths[i] - self.rest0[i]) / self.radius[i];
            count[c.winch] += 1;
        }
        for (s, &c) in sum.iter_mut().zip(&count) {
            if c > 0 {
                *s /= c as f64;
            }
        }
        Ok(sum)
    }

    /// The pose of state `x` ([`StateLayout::pose_of`]).
    fn pose_of(&self, x: &[f64], tolerance: f64) -> Result<Pose> {
        StateLayout::pose_of(self.robot.kind(), x, tolerance)
    }

    /// Checks the size and the entries of a state; errors name `state`.
    fn check_state(&self, x: &[f64]) -> Result<()> {
        self.layout.check(x)
    }

    /// The pose of state `x` (its quaternion normalised).
    ///
    /// Errors: a state of the wrong size ([`Error::WrongSize`]) or with a
    /// non-finite entry ([`Error::NonFinite`] naming `state[i]`), a
    /// quaternion further than [`QUATERNION_TOLERANCE`] from unit norm.
    pub fn pose(&self, x: &[f64]) -> Result<Pose> {
        self.check_state(x)?;
        self.pose_of(x, QUATERNION_TOLERANCE)
    }

    /// The tension of every cable into `out` (m entries, N) at `pose`
    /// moving with linear and angular velocity `v`, `w` (world, m/s and
    /// rad/s) with winch angles `angles` and rates `rates`.
    fn tensions_at(
        &self,
        pose: &Pose,
        v: &Vector3<f64>,
        w: &Vector3<f64>,
        angles: &[f64],
        rates: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let rot = pose.rotation().to_rotation_matrix().into_inner();
        let p = pose.position();
        for (i, c) in self.robot.cables().iter().enumerate() {
            let r = self.radius[i];
            let rest = self.rest0[i] + r * angles[c.winch];
            if rest.is_nan() || rest <= 0.0 {
                return Err(wound_past_exit(i, c.winch, rest));
            }
            let lever = rot * self.robot.attachments()[i];
            let l = self.robot.exits()[i] - p - lever;
            let length = check_cable_length(i, l.norm(), pose)?;
            let length_d = -l.dot(&(v + w.cross(&lever))) / length;
            let inv_rest = 1.0 / rest;
            out[i] = tension(
                self.ea[i] * inv_rest,
                self.ca[i] * inv_rest,
                length - rest,
                length_d - r * rates[c.winch],
            );
        }
        Ok(())
    }

    /// The tension of every cable at state `x` into `out` (m entries, N):
    /// 0 for a slack cable, else `k e + clamp(c e', −k e, k e)` (module
    /// docs). Allocation-free.
    ///
    /// Errors: a bad state (as [`GeneralElasticModel::pose`]), `out` of
    /// the wrong size, a cable shorter than
    /// [`MIN_CABLE_LENGTH`](crate::limits::MIN_CABLE_LENGTH), a rest
    /// length that is not positive (named `rest length of cable i`).
    pub fn tensions_into(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_state(x)?;
        check_len("tensions", out.len(), self.robot.cable_count())?;
        let pose = self.pose_of(x, QUATERNION_TOLERANCE)?;
        self.tensions_of(&pose, x, out)
    }

    /// [`GeneralElasticModel::tensions_into`] into a new vector.
    pub fn tensions(&self, x: &[f64]) -> Result<DVector<f64>> {
        let mut out = DVector::zeros(self.robot.cable_count());
        self.tensions_into(x, out.as_mut_slice())?;
        Ok(out)
    }

    /// The tensions at the pose `pose` of state `x`.
    fn tensions_of(&self, pose: &Pose, x: &[f64], out: &mut [f64]) -> Result<()> {
        let l = self.layout;
        let (v, w) = self.robot.twist_vectors(&x[l.twist()..l.angles()]);
        self.tensions_at(
            pose,
            &v,
            &w,
            &x[l.angles()..l.rates()],
            &x[l.rates()..],
            out,
        )
    }

    /// The derivative `x'` of state `x` into `out` (both of
    /// [`StateLayout::len`] entries) with winch torques `tau` (k entries,
    /// N m, > 0 reels in) and `payload` (kg, at the centre of mass) held,
    /// and the cable tensions into `tensions` (m entries, N). With
    /// `hold_winches` the winches do not turn (`α'' = 0`; `α'` is left as
    /// it is in `x`). Allocation-free.
    ///
    /// Errors: a state, `tau` or `out`/`tensions` of the wrong size
    /// ([`Error::WrongSize`]), a non-finite entry ([`Error::NonFinite`]
    /// naming `state[i]` or `tau[i]`), a quaternion further than
    /// [`STAGE_QUATERNION_TOLERANCE`] from unit norm, a negative payload,
    /// those of [`GeneralElasticModel::tensions_into`] and of
    /// [`CableRobot::forward_dynamics`], and, with free winches, a winch
    /// of zero inertia (naming `winches[j].inertia`).
    #[allow(clippy::too_many_arguments)]
    pub fn derivative_into(
        &self,
        x: &[f64],
        tau: &[f64],
        payload: f64,
        hold_winches: bool,
        out: &mut [f64],
        tensions: &mut [f64],
    ) -> Result<()> {
        let l = self.layout;
        self.check_state(x)?;
        check_len("tau", tau.len(), l.winches)?;
        check_all_finite("tau", tau)?;
        check_non_negative("payload", payload)?;
        check_len("derivative", out.len(), l.len())?;
        check_len("tensions", tensions.len(), self.robot.cable_count())?;
        let pose = self.pose_of(x, STAGE_QUATERNION_TOLERANCE)?;
        self.tensions_of(&pose, x, tensions)?;
        let twist = &x[l.twist()..l.angles()];
        let (v, w) = self.robot.twist_vectors(twist);
        match self.robot.kind() {
            PlatformKind::Spatial => {
                let q = Quaternion::new(x[3], x[4], x[5], x[6]);
                let qd = Quaternion::from_imag(w) * q * 0.5;
                out[..7].copy_from_slice(&[v.x, v.y, v.z, qd.w, qd.i, qd.j, qd.k]);
            }
            PlatformKind::Point | PlatformKind::Planar => {
                out[..l.pose].copy_from_slice(twist);
            }
        }
        let load = ExternalLoad {
            wrench: None,
            payload,
        };
        self.robot.forward_dynamics_into(
            &pose,
            twist,
            tensions,
            &load,
            &mut out[l.twist()..l.angles()],
        )?;
        out[l.angles()..l.rates()].copy_from_slice(&x[l.rates()..]);
        let accels = &mut out[l.rates()..];
        if hold_winches {
            accels.iter_mut().for_each(|a| *a = 0.0);
        } else {
            self.robot
                .winch_accelerations_into(tensions, &x[l.rates()..], tau, accels)?;
        }
        Ok(())
    }

    /// [`GeneralElasticModel::derivative_into`] into new vectors: `(x',
    /// tensions)`.
    pub fn derivative(
        &self,
        x: &[f64],
        tau: &[f64],
        payload: f64,
        hold_winches: bool,
    ) -> Result<(DVector<f64>, DVector<f64>)> {
        let mut d = DVector::zeros(self.layout.len());
        let mut t = DVector::zeros(self.robot.cable_count());
        self.derivative_into(
            x,
            tau,
            payload,
            hold_winches,
            d.as_mut_slice(),
            t.as_mut_slice(),
        )?;
        Ok((d, t))
    }

    /// Total energy at state `x` carrying `payload` (kg), J: the kinetic
    /// energy of the platform `½ ẋᵀ M ẋ` and of the winches `½ J α'²`,
    /// gravity `m g z_c` (zero at `z_c = 0`), and the energy
    /// `½ k_i e_i²` of each taut cable (`k_i` at its current rest length).
    /// With CA = 0, no friction, no torque and the winches held it is
    /// conserved; with turning winches the law moves energy
    /// `−½ T_i e_i s_i' / s_i` per cable and second out of this sum.
    /// Allocation-free.
    ///
    /// Errors: as [`GeneralElasticModel::tensions_into`], a negative
    /// payload.
    pub fn energy(&self, x: &[f64], payload: f64) -> Result<f64> {
        self.check_state(x)?;
        let l = self.layout;
        let pose = self.pose_of(x, QUATERNION_TOLERANCE)?;
        let twist = &x[l.twist()..l.angles()];
        let mut e = self.robot.kinetic_energy(&pose, twist, payload)?
            + self.robot.potential_energy(&pose, payload)?;
        for (j, w) in self.robot.winches().iter().enumerate() {
            let rate = x[l.rates() + j];
            e += 0.5 * w.inertia * rate * rate;
        }
        let rot = pose.rotation().to_rotation_matrix().into_inner();
        for (i, c) in self.robot.cables().iter().enumerate() {
            let rest = self.rest0[i] + self.radius[i] * x[l.angles() + c.winch];
            if rest.is_nan() || rest <= 0.0 {
                return Err(wound_past_exit(i, c.winch, rest));
            }
            let length = check_cable_length(
                i,
                self.robot.cable_vector(&rot, &pose.position(), i).norm(),
                &pose,
            )?;
            let stretch = length - rest;
            if stretch > 0.0 {
                e += 0.5 * self.ea[i] / rest * stretch * stretch;
            }
        }
        Ok(e)
    }

    /// The net wrench `W T + w_g` (n entries) at rest at `pose` with winch
    /// angles `angles`, and the tensions into `tensions`.
    fn net_wrench(
        &self,
        pose: &Pose,
        angles: &[f64],
        payload: f64,
        tensions: &mut [f64],
        out: &mut [f64],
    ) -> Result<()> {
        let zero = Vector3::zeros();
        let rates = vec![0.0; self.layout.winches];
        self.tensions_at(pose, &zero, &zero, angles, &rates, tensions)?;
        let n = self.layout.dof;
        let mut g = vec![0.0; n];
        self.robot.gravity_wrench_into(pose, payload, &mut g)?;
        self.robot.cable_wrench_into(pose, tensions, out)?;
        out.iter_mut().zip(&g).for_each(|(o, g)| *o += g);
        Ok(())
    }

    /// The elastic equilibrium with the winches held at `angles` (k
    /// entries, rad) carrying `payload` (kg): the pose near `start` where
    /// the cables' wrench balances the weight, `W T + w_g = 0`, by Newton
    /// on the platform's n equations (central-difference Jacobian, step
    /// halving), with the holding torques there. Converged when the
    /// largest net force or moment is below `1e-9 (m + payload) g` (N, N
    /// m; at least 1e-12). Allocates (not a hot path).
    ///
    /// Errors: a pose of another kind, bad `angles` or `payload`, those of
    /// [`GeneralElasticModel::tensions_into`], and no convergence within
    /// [`EQUILIBRIUM_MAX_ITERATIONS`] ([`Error::InvalidArgument`] naming
    /// `start`, with the residual left).
    pub fn equilibrium(
        &self,
        start: &Pose,
        angles: &[f64],
        payload: f64,
    ) -> Result<GeneralElasticEquilibrium> {
        self.robot.check_pose_kind("start", start)?;
        check_len("angles", angles.len(), self.layout.winches)?;
        check_all_finite("angles", angles)?;
        check_non_negative("payload", payload)?;
        let (n, m) = (self.layout.dof, self.robot.cable_count());
        let tol = (1e-9 * (self.robot.platform().mass + payload) * self.robot.gravity()).max(1e-12);
        let mut t = vec![0.0; m];
        let mut r = DVector::zeros(n);
        let mut pose = *start;
        self.net_wrench(&pose, angles, payload, &mut t, r.as_mut_slice())?;
        let mut jac = DMatrix::zeros(n, n);
        let (mut rp, mut rm) = (DVector::zeros(n), DVector::zeros(n));
        let mut iterations = 0;
        while r.amax() > tol {
            if iterations == EQUILIBRIUM_MAX_ITERATIONS {
                return Err(self.no_equilibrium(start, r.amax(), iterations));
            }
            iterations += 1;
            let h = EQUILIBRIUM_DIFFERENCE_STEP;
            for c in 0..n {
                let mut dx = vec![0.0; n];
                dx[c] = h;
                self.net_wrench(&pose.moved(&dx), angles, payload, &mut t, rp.as_mut_slice())?;
                dx[c] = -h;
                self.net_wrench(&pose.moved(&dx), angles, payload, &mut t, rm.as_mut_slice())?;
                jac.set_column(c, &((&rp - &rm) / (2.0 * h)));
            }
            let Some(step) = jac.clone().lu().solve(&(-&r)) else {
                return Err(self.no_equilibrium(start, r.amax(), iterations));
            };
            // Step halving on the residual.
            let mut scale = 1.0;
            loop {
                let trial = pose.moved((&step * scale).as_slice());
                let ok = self
                    .net_wrench(&trial, angles, payload, &mut t, rp.as_mut_slice())
                    .is_ok();
                if ok && rp.amax() < r.amax() {
                    pose = trial;
                    r.copy_from(&rp);
                    break;
                }
                scale *= 0.5;
                if scale < 1e-6 {
                    return Err(self.no_equilibrium(start, r.amax(), iterations));
                }
            }
        }
        self.net_wrench(&pose, angles, payload, &mut t, r.as_mut_slice())?;
        let mut torques = DVector::zeros(self.layout.winches);
        for (i, c) in self.robot.cables().iter().enumerate() {
            torques[c.winch] += self.radius[i] * t[i];
        }
        Ok(GeneralElasticEquilibrium {
            pose,
            tensions: DVector::from_vec(t),
            torques,
            residual: r.amax(),
            iterations,
        })
    }

    #[cold]
    fn no_equilibrium(&self, start: &Pose, residual: f64, iterations: usize) -> Error {
        Error::invalid(
            "start",
            format!("{:?}", start.to_vec()),
            format!(
                "no elastic equilibrium found near it: net wrench residual {residual:.3e} \
                 after {iterations} Newton iterations"
            ),
        )
    }
}

/// The elastic, tension-only plant of any [`CableRobot`] (module docs),
/// integrated by RK4 with the winch torques and the payload held over each
/// step and the quaternion normalised after each full step. Its buffers
/// are sized at construction: a step does not allocate.
///
/// ```
/// use cspr_core::elastic::general::GeneralElasticPlant;
/// use cspr_core::model::CableRobot;
/// let robot = CableRobot::builtin("point4").unwrap().with_cable_elasticity(1e4, 1.0).unwrap();
/// let mut plant = GeneralElasticPlant::new(&robot, &robot.home(), &[-1e-3; 4], 0.0).unwrap();
/// plant.set_hold_winches(true);
/// for _ in 0..100 {
///     plant.step(&[0.0; 4], 1e-4).unwrap();
/// }
/// assert!(plant.tensions().unwrap().iter().all(|&t| t > 0.0));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralElasticPlant {
    model: GeneralElasticModel,
    x: DVector<f64>,
    t: f64,
    payload: f64,
    hold_winches: bool,
    k: [DVector<f64>; 4],
    stage: DVector<f64>,
    tensions: DVector<f64>,
    start_tensions: DVector<f64>,
}

impl GeneralElasticPlant {
    /// The plant of `robot` carrying `payload` (kg), at rest at `pose`
    /// with winch angles `angles` (k entries, rad), the winches free.
    ///
    /// Errors: those of [`GeneralElasticModel::new`],
    /// [`GeneralElasticModel::state_at_rest`] and
    /// [`GeneralElasticPlant::set_state`], a negative payload.
    pub fn new(robot: &CableRobot, pose: &Pose, angles: &[f64], payload: f64) -> Result<Self> {
        let model = GeneralElasticModel::new(robot)?;
        let x = model.state_at_rest(pose, angles)?;
        Self::from_state(model, x.as_slice(), payload)
    }

    /// The plant of `model` at state `x` carrying `payload` (kg).
    pub fn from_state(model: GeneralElasticModel, x: &[f64], payload: f64) -> Result<Self> {
        check_non_negative("payload", payload)?;
        let (len, m) = (model.layout.len(), model.robot.cable_count());
        let zeros = || DVector::zeros(len);
        let mut plant = GeneralElasticPlant {
            model,
            x: zeros(),
            t: 0.0,
            payload,
            hold_winches: false,
            k: [zeros(), zeros(), zeros(), zeros()],
            stage: zeros(),
            tensions: DVector::zeros(m),
            start_tensions: DVector::zeros(m),
        };
        plant.set_state(x)?;
        Ok(plant)
    }

    /// The fixed data.
    pub fn model(&self) -> &GeneralElasticModel {
        &self.model
    }

    /// The state vector (module docs for the order and units).
    pub fn state(&self) -> &DVector<f64> {
        &self.x
    }

    /// Sets the state: [`StateLayout::len`] finite entries (errors name
    /// `state[i]`), a quaternion of unit norm within
    /// [`QUATERNION_TOLERANCE`] (then normalised), positive rest lengths,
    /// cables not too short and a finite energy.
    pub fn set_state(&mut self, x: &[f64]) -> Result<()> {
        let pose = self.model.pose(x)?;
        let mut next = DVector::from_column_slice(x);
        pose.write_to(&mut next.as_mut_slice()[..self.model.layout.pose]);
        self.model
            .tensions_into(next.as_slice(), self.tensions.as_mut_slice())?;
        self.check_energy("state", next.as_slice(), self.payload)?;
        self.x = next;
        Ok(())
    }

    /// The energy at `x`, refused when it overflows (naming `field`).
    fn check_energy(&self, field: &str, x: &[f64], payload: f64) -> Result<f64> {
        let e = self.model.energy(x, payload)?;
        if e.is_finite() {
            Ok(e)
        } else {
            Err(Error::invalid(
                field,
                "the given value",
                format!("the plant's energy there is {e} J (it overflows f64)"),
            ))
        }
    }

    /// Simulated time since construction, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The payload, kg, at the centre of mass.
    pub fn payload(&self) -> f64 {
        self.payload
    }

    /// Sets the payload (kg, >= 0, finite).
    pub fn set_payload(&mut self, payload: f64) -> Result<()> {
        check_non_negative("payload", payload)?;
        self.check_energy("payload", self.x.as_slice(), payload)?;
        self.payload = payload;
        Ok(())
    }

    /// With `hold`, the winches are held still (`α'' = 0`); the default
    /// is free winches, which need a positive inertia each.
    pub fn set_hold_winches(&mut self, hold: bool) {
        self.hold_winches = hold;
    }

    /// Whether the winches are held.
    pub fn hold_winches(&self) -> bool {
        self.hold_winches
    }

    /// The platform's pose.
    pub fn pose(&self) -> Result<Pose> {
        self.model.pose(self.x.as_slice())
    }

    /// The cable tensions at the current state, N (m entries).
    pub fn tensions(&self) -> Result<DVector<f64>> {
        self.model.tensions(self.x.as_slice())
    }

    /// The cable tensions at the start of the last step (its first
    /// stage), N; zero before the first step.
    pub fn step_tensions(&self) -> &DVector<f64> {
        &self.start_tensions
    }

    /// Total energy, J ([`GeneralElasticModel::energy`]).
    pub fn energy(&self) -> Result<f64> {
        self.model.energy(self.x.as_slice(), self.payload)
    }

    /// One classical RK4 step of `h` (s, > 0) with the winch torques `tau`
    /// (k entries, N m, > 0 reels in) and the payload held; the
    /// quaternion is normalised after the full step. Allocation-free. On
    /// an error the state is left as it was.
    ///
    /// Errors: a non-positive `h`, those of
    /// [`GeneralElasticModel::derivative_into`] at any stage, and a state
    /// at the end that is not finite ([`Error::NonFinite`] naming the
    /// entry and the time).
    pub fn step(&mut self, tau: &[f64], h: f64) -> Result<()> {
        check_positive("h", h)?;
        let GeneralElasticPlant {
            model,
            x,
            payload,
            hold_winches,
            k,
            stage,
            tensions,
            start_tensions,
            ..
        } = self;
        let (payload, hold) = (*payload, *hold_winches);
        let [k1, k2, k3, k4] = k;
        let x = x.as_slice();
        let half = 0.5 * h;
        let eval = |at: &[f64], out: &mut DVector<f64>, tensions: &mut DVector<f64>| {
            model.derivative_into(
                at,
                tau,
                payload,
                hold,
                out.as_mut_slice(),
                tensions.as_mut_slice(),
            )
        };
        eval(x, k1, start_tensions)?;
        let along = |stage: &mut DVector<f64>, k: &DVector<f64>, s: f64| {
            for ((o, &x), &k) in stage.iter_mut().zip(x).zip(k.iter()) {
                *o = x + k * s;
            }
        };
        along(stage, k1, half);
        eval(stage.as_slice(), k2, tensions)?;
        along(stage, k2, half);
        eval(stage.as_slice(), k3, tensions)?;
        along(stage, k3, h);
        eval(stage.as_slice(), k4, tensions)?;
        let sixth = h / 6.0;
        for (i, o) in stage.iter_mut().enumerate() {
            *o = x[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * sixth;
        }
        let t_next = self.t + h;
        if let Some(i) = self.stage.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                field: format!("elastic plant state[{i}] at t = {t_next} s"),
                value: self.stage[i],
            });
        }
        if self.model.robot.kind() == PlatformKind::Spatial {
            let mut q = self.stage.rows_mut(3, 4);
            let n = q.norm();
            q.unscale_mut(n);
        }
        std::mem::swap(&mut self.x, &mut self.stage);
        self.t = t_next;
        Ok(())
    }
}

#[cfg(test)]
#[path = "general_tests.rs"]
mod tests;
