//! Rigid cables on their winches, for a [`CableRobot`] with as many cables
//! as degrees of freedom, each on its own winch (m = n = k; NIST's
//! RoboCrane and FAST have six cables on a 6-DOF platform; docs/robots.md,
//! "Rigid cables, m = n"). It is the limit of the elastic plant
//! ([`crate::elastic::general`]) as EA grows, and a check of it.
//!
//! Cable `i` on winch `w` is rigid and taut: its length is the rest length
//! the winch sets,
//!
//! ```text
//! L_i(x) = L0_i + r_w α_w                        (constraint)
//! L_i''  = −w_iᵀ ẍ + κ_i = r_w α_w''             (twice differentiated)
//! M ẍ + C + G = W f                              (crate::dynamics::platform)
//! J_w α_w'' + ν_w α_w' = r_w f_i − τ_w           (crate::dynamics::winch)
//! ```
//!
//! with `w_i` the column `i` of the wrench matrix W and
//! `κ_i = u_i · (−ω × (ω × R b_i)) + (|l_i'|² − L_i'²) / L_i` the part of
//! `L_i''` that does not depend on the acceleration
//! ([`CableRobot::winch_motion_into`] at `ẍ = 0`). `α > 0` pays cable out
//! and `τ > 0` reels in, as everywhere in cspr. These are `3n` linear
//! equations for `(ẍ, f, α'')`. Eliminating `α''` and `f`,
//!
//! ```text
//! f_i = (τ_w + ν_w α_w' + J_w α_w'') / r_w
//! (M + Σ_i (J_w / r_w²) w_i w_iᵀ) ẍ = Σ_i w_i (τ_w + ν_w α_w' + J_w κ_i / r_w) / r_w − C − G
//! ```
//!
//! The matrix is M plus a positive semi-definite term, so it is symmetric
//! positive definite whenever M is, even where W is singular; it is solved
//! by Cholesky. Then `α_w'' = (κ_i − w_iᵀ ẍ) / r_w` and `f` follow. The
//! forces are never clipped: a negative force is the push a rigid cable
//! would need, where an elastic one goes slack, and the plant reports it
//! ([`RigidCablePlant::negative_force_steps`],
//! [`RigidCablePlant::lowest_force`]).
//!
//! The state has the layout of the elastic plant
//! ([`crate::elastic::general::StateLayout`]): pose, twist, winch angles,
//! winch rates. The constraint is imposed on the accelerations only, so
//! the integrated winch angles and rates drift from `(L − L0) / r` and
//! `L' / r` at the integrator's error; [`RigidCableModel::constraint_drift`]
//! measures it.
//!
//! The energy `½ ẋᵀ M ẋ + m g z_c + ½ Σ J_w α_w'²` changes at the power of
//! the motors and the friction, `E' = −τ · α' − Σ ν_w α_w'²` (the cable
//! forces do no net work: `ẋ · W f = −Σ f_i L_i' = −Σ f_i r_w α_w'`).

use nalgebra::{DMatrix, DVector, Matrix6, Quaternion, Vector6};

use crate::elastic::general::{StateLayout, STAGE_QUATERNION_TOLERANCE};
use crate::error::{check_all_finite, check_len, check_non_negative, check_positive, Error};
use crate::error::{Nums, Result};
use crate::limits::MIN_RCOND;
use crate::model::platform::{PlatformKind, Pose, QUATERNION_TOLERANCE, SPATIAL_DOF};
use crate::model::CableRobot;

/// The fixed data of the rigid-cable plant of a [`CableRobot`] with
/// m = n = k (module docs). Built once; evaluating it does not allocate
/// (the `_into` methods, with a [`RigidCableBuffers`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RigidCableModel {
    robot: CableRobot,
    layout: StateLayout,
    /// The winch of each cable.
    winch_of: Vec<usize>,
    /// The cable of each winch.
    cable_of: Vec<usize>,
}

/// The matrices one evaluation of [`RigidCableModel::derivative_into`]
/// fills, sized once for its model.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidCableBuffers {
    mass: DMatrix<f64>,
    wrench: DMatrix<f64>,
}

impl RigidCableBuffers {
    /// Buffers for `model`.
    pub fn new(model: &RigidCableModel) -> Self {
        let n = model.layout.dof;
        RigidCableBuffers {
            mass: DMatrix::zeros(n, n),
            wrench: DMatrix::zeros(n, n),
        }
    }
}

/// The statics of the rigid-cable plant at a pose: [`RigidCableModel::holding`].
#[derive(Debug, Clone, PartialEq)]
pub struct RigidHolding {
    /// The cable forces that hold the platform at rest, `W f + w_g = 0`,
    /// N (m entries).
    pub forces: DVector<f64>,
    /// The winch torques that hold those forces at rest, `τ_w = r_w f_i`,
    /// N m (k entries).
    pub torques: DVector<f64>,
}

/// How far a state is from the cable constraint
/// ([`RigidCableModel::constraint_drift`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstraintDrift {
    /// Largest `|L_i − L0_i − r_w α_w|` over the cables, m.
    pub length: f64,
    /// Largest `|L_i' − r_w α_w'|` over the cables, m/s.
    pub rate: f64,
}

/// The lowest cable force a [`RigidCablePlant`] met at the start of its
/// steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowestForce {
    /// The cable, 0-based.
    pub cable: usize,
    /// Its force, N (negative: the rigid cable pushed).
    pub force: f64,
    /// The time, s, at the start of the step.
    pub time: f64,
}

impl RigidCableModel {
    /// The rigid-cable model of `robot`.
    ///
    /// Errors: a robot whose cable count m, DOF n and winch count k are not
    /// all equal, or with a winch that carries no cable or more than one
    /// ([`Error::RigidCablesNotSquare`], with the counts).
    pub fn new(robot: &CableRobot) -> Result<Self> {
        let (n, m, k) = (robot.dof(), robot.cable_count(), robot.winch_count());
        let mut cable_of = vec![usize::MAX; k];
        let mut shared = false;
        for (i, c) in robot.cables().iter().enumerate() {
            shared |= cable_of[c.winch] != usize::MAX;
            cable_of[c.winch] = i;
        }
        let used = cable_of.iter().filter(|&&c| c != usize::MAX).count();
        if m != n || k != m || used != k || shared {
            return Err(Error::RigidCablesNotSquare {
                dof: n,
                cables: m,
                winches: k,
                winches_used: used,
            });
        }
        Ok(RigidCableModel {
            layout: StateLayout {
                pose: robot.kind().pose_size(),
                dof: n,
                winches: k,
            },
            winch_of: robot.cables().iter().map(|c| c.winch).collect(),
            cable_of,
            robot: robot.clone(),
        })
    }

    /// The robot.
    pub fn robot(&self) -> &CableRobot {
        &self.robot
    }

    /// The layout of the state vector, that of the elastic plant.
    pub fn layout(&self) -> StateLayout {
        self.layout
    }

    /// The state at `pose` moving with `twist` (n entries, as in
    /// [`crate::dynamics::platform`]) with the winches where the cables
    /// put them: `α_w = (L_i − L0_i) / r_w`, `α_w' = L_i' / r_w`.
    ///
    /// Errors: a pose of another kind, a twist of the wrong size or not
    /// finite, a cable too short.
    pub fn state(&self, pose: &Pose, twist: &[f64]) -> Result<DVector<f64>> {
        self.robot.check_pose_kind("pose", pose)?;
        let l = self.layout;
        check_len("twist", twist.len(), l.dof)?;
        check_all_finite("twist", twist)?;
        let mut x = DVector::zeros(l.len());
        pose.write_to(&mut x.as_mut_slice()[..l.pose]);
        x.as_mut_slice()[l.twist()..l.angles()].copy_from_slice(twist);
        let mut lengths = [0.0; SPATIAL_DOF];
        self.robot
            .cable_lengths_into(pose, &mut lengths[..l.winches])?;
        let zero = [0.0; SPATIAL_DOF];
        let mut accels = [0.0; SPATIAL_DOF];
        let (angles, rates) = x.as_mut_slice()[l.angles()..].split_at_mut(l.winches);
        self.robot.winch_motion_into(
            pose,
            twist,
            &zero[..l.dof],
            rates,
            &mut accels[..l.winches],
        )?;
        for (w, a) in angles.iter_mut().enumerate() {
            let i = self.cable_of[w];
            *a = (lengths[i] - self.robot.home_lengths()[i]) / self.robot.winches()[w].radius;
        }
        Ok(x)
    }

    /// [`RigidCableModel::state`] at rest.
    pub fn state_at_rest(&self, pose: &Pose) -> Result<DVector<f64>> {
        self.state(pose, &[0.0; SPATIAL_DOF][..self.layout.dof])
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
    /// Errors: a state of the wrong size or with a non-finite entry, a
    /// quaternion further than [`QUATERNION_TOLERANCE`] from unit norm.
    pub fn pose(&self, x: &[f64]) -> Result<Pose> {
        self.check_state(x)?;
        self.pose_of(x, QUATERNION_TOLERANCE)
    }

    /// The derivative `x'` of state `x` into `out` (both of
    /// [`StateLayout::len`] entries) with winch torques `tau` (k entries,
    /// N m, > 0 reels in) and `payload` (kg, at the centre of mass), and
    /// the cable forces into `forces` (m entries, N, never clipped:
    /// negative where the rigid cable would push). Allocation-free.
    ///
    /// Errors: a state, `tau`, `out` or `forces` of the wrong size
    /// ([`Error::WrongSize`]), a non-finite entry ([`Error::NonFinite`]
    /// naming `state[i]` or `tau[i]`), a quaternion further than
    /// [`STAGE_QUATERNION_TOLERANCE`] from unit norm, a negative payload,
    /// a cable too short, buffers of another model, a spatial platform
    /// without a positive definite inertia (naming `platform.inertia`),
    /// an acceleration that overflows.
    #[allow(clippy::too_many_arguments)]
    pub fn derivative_into(
        &self,
        x: &[f64],
        tau: &[f64],
        payload: f64,
        buffers: &mut RigidCableBuffers,
        out: &mut [f64],
        forces: &mut [f64],
    ) -> Result<()> {
        let l = self.layout;
        let n = l.dof;
        self.check_state(x)?;
        check_len("tau", tau.len(), n)?;
        check_all_finite("tau", tau)?;
        check_non_negative("payload", payload)?;
        check_len("derivative", out.len(), l.len())?;
        check_len("forces", forces.len(), n)?;
        check_len("buffers", buffers.mass.nrows(), n)?;
        let pose = self.pose_of(x, STAGE_QUATERNION_TOLERANCE)?;
        let twist = &x[l.twist()..l.angles()];
        let rates = &x[l.rates()..];
        // κ_i / r_w: the winch accelerations that follow ẍ = 0.
        let zero = [0.0; SPATIAL_DOF];
        let (mut follow, mut kappa) = ([0.0; SPATIAL_DOF], [0.0; SPATIAL_DOF]);
        self.robot.winch_motion_into(
            &pose,
            twist,
            &zero[..n],
            &mut follow[..n],
            &mut kappa[..n],
        )?;
        let RigidCableBuffers { mass, wrench } = buffers;
        self.robot.wrench_matrix_into(&pose, wrench)?;
        self.robot.mass_matrix_into(&pose, payload, mass)?;
        let (mut c, mut g) = ([0.0; SPATIAL_DOF], [0.0; SPATIAL_DOF]);
        self.robot
            .velocity_terms_into(&pose, twist, payload, &mut c[..n])?;
        self.robot.gravity_terms_into(&pose, payload, &mut g[..n])?;
        // Padded to 6 x 6 with the identity, as the platform's dynamics do.
        let mut a = Matrix6::identity();
        let mut rhs = Vector6::zeros();
        for r in 0..n {
            for s in 0..n {
                a[(r, s)] = mass[(r, s)];
            }
            rhs[r] = -c[r] - g[r];
        }
        for (i, &w) in self.winch_of.iter().enumerate() {
            let winch = &self.robot.winches()[w];
            let radius = winch.radius;
            let drive = (tau[w] + winch.friction * rates[w] + winch.inertia * kappa[w]) / radius;
            let b = winch.inertia / (radius * radius);
            for r in 0..n {
                let wr = wrench[(r, i)];
                rhs[r] += wr * drive;
                for s in 0..n {
                    a[(r, s)] += b * wr * wrench[(s, i)];
                }
            }
        }
        let chol = a.cholesky().ok_or_else(|| {
            Error::invalid(
                "platform.inertia",
                format!("{:?}", self.robot.platform().inertia),
                "the mass matrix is not positive definite: a spatial platform needs \
                 a positive definite inertia for forward dynamics",
            )
        })?;
        let acc = chol.solve(&rhs);
        if acc.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "tau",
                Nums(tau),
                "the acceleration overflows f64",
            ));
        }
        let (v, omega) = self.robot.twist_vectors(twist);
        match self.robot.kind() {
            PlatformKind::Spatial => {
                let q = Quaternion::new(x[3], x[4], x[5], x[6]);
                let qd = Quaternion::from_imag(omega) * q * 0.5;
                out[..7].copy_from_slice(&[v.x, v.y, v.z, qd.w, qd.i, qd.j, qd.k]);
            }
            PlatformKind::Point | PlatformKind::Planar => {
                out[..l.pose].copy_from_slice(twist);
            }
        }
        out[l.twist()..l.angles()].copy_from_slice(&acc.as_slice()[..n]);
        out[l.angles()..l.rates()].copy_from_slice(rates);
        for (i, &w) in self.winch_of.iter().enumerate() {
            let winch = &self.robot.winches()[w];
            let wx: f64 = (0..n).map(|r| wrench[(r, i)] * acc[r]).sum();
            let alpha_dd = kappa[w] - wx / winch.radius;
            out[l.rates() + w] = alpha_dd;
            forces[i] =
                (tau[w] + winch.friction * rates[w] + winch.inertia * alpha_dd) / winch.radius;
        }
        Ok(())
    }

    /// [`RigidCableModel::derivative_into`] into new vectors: `(x',
    /// forces)`.
    pub fn derivative(
        &self,
        x: &[f64],
        tau: &[f64],
        payload: f64,
    ) -> Result<(DVector<f64>, DVector<f64>)> {
        let mut d = DVector::zeros(self.layout.len());
        let mut f = DVector::zeros(self.layout.dof);
        let mut b = RigidCableBuffers::new(self);
        self.derivative_into(x, tau, payload, &mut b, d.as_mut_slice(), f.as_mut_slice())?;
        Ok((d, f))
    }

    /// Total energy at state `x` carrying `payload` (kg), J: the kinetic
    /// energy of the platform `½ ẋᵀ M ẋ` and of the winches `½ J α'²`,
    /// and gravity `m g z_c` (zero at `z_c = 0`). It changes at
    /// `E' = −τ · α' − Σ ν α'²` (module docs).
    ///
    /// Errors: as [`RigidCableModel::pose`], a negative payload.
    pub fn energy(&self, x: &[f64], payload: f64) -> Result<f64> {
        let pose = self.pose(x)?;
        let l = self.layout;
        let twist = &x[l.twist()..l.angles()];
        let mut e = self.robot.kinetic_energy(&pose, twist, payload)?
            + self.robot.potential_energy(&pose, payload)?;
        for (w, winch) in self.robot.winches().iter().enumerate() {
            let rate = x[l.rates() + w];
            e += 0.5 * winch.inertia * rate * rate;
        }
        Ok(e)
    }

    /// How far state `x` is from the cable constraint: the largest
    /// `|L_i − L0_i − r_w α_w|` (m) and `|L_i' − r_w α_w'|` (m/s) over
    /// the cables. Allocation-free.
    ///
    /// Errors: as [`RigidCableModel::pose`], a cable too short.
    pub fn constraint_drift(&self, x: &[f64]) -> Result<ConstraintDrift> {
        let pose = self.pose(x)?;
        let l = self.layout;
        let twist = &x[l.twist()..l.angles()];
        let mut lengths = [0.0; SPATIAL_DOF];
        self.robot
            .cable_lengths_into(&pose, &mut lengths[..l.winches])?;
        let zero = [0.0; SPATIAL_DOF];
        let (mut follow, mut accels) = ([0.0; SPATIAL_DOF], [0.0; SPATIAL_DOF]);
        self.robot.winch_motion_into(
            &pose,
            twist,
            &zero[..l.dof],
            &mut follow[..l.winches],
            &mut accels[..l.winches],
        )?;
        let mut drift = ConstraintDrift {
            length: 0.0,
            rate: 0.0,
        };
        for (i, &w) in self.winch_of.iter().enumerate() {
            let r = self.robot.winches()[w].radius;
            let rest = self.robot.home_lengths()[i] + r * x[l.angles() + w];
            drift.length = drift.length.max((lengths[i] - rest).abs());
            drift.rate = drift.rate.max((r * (follow[w] - x[l.rates() + w])).abs());
        }
        Ok(drift)
    }

    /// The statics at `pose` carrying `payload` (kg): the cable forces
    /// `f = −W⁻¹ w_g` and the winch torques `τ_w = r_w f_i` that hold the
    /// platform at rest there. Allocates (not a hot path).
    ///
    /// Errors: a pose of another kind, a bad payload, a cable too short,
    /// and a wrench matrix whose reciprocal condition number (smallest
    /// over largest singular value) is below [`MIN_RCOND`]
    /// ([`Error::RankDeficient`]): no forces hold every wrench there.
    pub fn holding(&self, pose: &Pose, payload: f64) -> Result<RigidHolding> {
        let n = self.layout.dof;
        let w = self.robot.wrench_matrix(pose)?;
        let g = self.robot.gravity_wrench(pose, payload)?;
        let sv = w.clone().svd(false, false).singular_values;
        let rank_deficient = Error::RankDeficient {
            what: "rigid-cable statics",
            rows: n,
            cols: n,
        };
        let rcond = sv.min() / sv.max();
        if rcond.is_nan() || rcond < MIN_RCOND {
            return Err(rank_deficient);
        }
        let forces = w.lu().solve(&(-g)).ok_or(rank_deficient)?;
        let zero = vec![0.0; n];
        let mut torques = DVector::zeros(n);
        self.robot
            .winch_torques_into(forces.as_slice(), &zero, &zero, torques.as_mut_slice())?;
        Ok(RigidHolding { forces, torques })
    }
}

/// The rigid-cable plant of a [`CableRobot`] with m = n = k (module docs),
/// integrated by the classical RK4 with the winch torques and the payload
/// held over each step and the quaternion normalised after each full
/// step. Its buffers are sized at construction: a step does not allocate.
///
/// ```
/// use cspr_core::dynamics::rigid_cables::RigidCablePlant;
/// use cspr_core::model::CableRobot;
/// let robot = CableRobot::builtin("robocrane").unwrap();
/// let mut plant = RigidCablePlant::new(&robot, &robot.home(), 0.0).unwrap();
/// let hold = plant.model().holding(&robot.home(), 0.0).unwrap();
/// for _ in 0..100 {
///     plant.step(hold.torques.as_slice(), 1e-3).unwrap();
/// }
/// assert!((plant.step_forces() - &hold.forces).amax() < 1e-9);
/// assert!(plant.lowest_force().unwrap().force > 0.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RigidCablePlant {
    model: RigidCableModel,
    x: DVector<f64>,
    t: f64,
    payload: f64,
    k: [DVector<f64>; 4],
    stage: DVector<f64>,
    buffers: RigidCableBuffers,
    forces: DVector<f64>,
    start_forces: DVector<f64>,
    step_forces: DVector<f64>,
    negative_steps: Vec<usize>,
    lowest: Option<LowestForce>,
}

impl RigidCablePlant {
    /// The plant of `robot` carrying `payload` (kg), at rest at `pose`
    /// with the winches where the cables put them
    /// ([`RigidCableModel::state_at_rest`]).
    ///
    /// Errors: those of [`RigidCableModel::new`] and
    /// [`RigidCableModel::state_at_rest`], a negative payload.
    pub fn new(robot: &CableRobot, pose: &Pose, payload: f64) -> Result<Self> {
        let model = RigidCableModel::new(robot)?;
        let x = model.state_at_rest(pose)?;
        Self::from_state(model, x.as_slice(), payload)
    }

    /// The plant of `model` at state `x` carrying `payload` (kg). A state
    /// off the constraint is taken as it is
    /// ([`RigidCableModel::constraint_drift`] measures it).
    pub fn from_state(model: RigidCableModel, x: &[f64], payload: f64) -> Result<Self> {
        check_non_negative("payload", payload)?;
        let (len, m) = (model.layout.len(), model.layout.dof);
        let zeros = || DVector::zeros(len);
        let mut plant = RigidCablePlant {
            buffers: RigidCableBuffers::new(&model),
            model,
            x: zeros(),
            t: 0.0,
            payload,
            k: [zeros(), zeros(), zeros(), zeros()],
            stage: zeros(),
            forces: DVector::zeros(m),
            start_forces: DVector::zeros(m),
            step_forces: DVector::zeros(m),
            negative_steps: vec![0; m],
            lowest: None,
        };
        plant.set_state(x)?;
        Ok(plant)
    }

    /// The fixed data.
    pub fn model(&self) -> &RigidCableModel {
        &self.model
    }

    /// The state vector (the layout of the elastic plant).
    pub fn state(&self) -> &DVector<f64> {
        &self.x
    }

    /// Sets the state: [`StateLayout::len`] finite entries, a quaternion
    /// of unit norm within [`QUATERNION_TOLERANCE`] (then normalised),
    /// cables not too short and a finite energy. The record of forces
    /// ([`RigidCablePlant::lowest_force`]) is kept.
    pub fn set_state(&mut self, x: &[f64]) -> Result<()> {
        let pose = self.model.pose(x)?;
        let mut next = DVector::from_column_slice(x);
        pose.write_to(&mut next.as_mut_slice()[..self.model.layout.pose]);
        self.model.constraint_drift(next.as_slice())?;
        let e = self.model.energy(next.as_slice(), self.payload)?;
        if !e.is_finite() {
            return Err(Error::invalid(
                "state",
                "the given value",
                format!("the plant's energy there is {e} J (it overflows f64)"),
            ));
        }
        self.x = next;
        Ok(())
    }

    /// Simulated time since construction, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The payload, kg, at the centre of mass.
    pub fn payload(&self) -> f64 {
        self.payload
    }

    /// The platform's pose.
    pub fn pose(&self) -> Result<Pose> {
        self.model.pose(self.x.as_slice())
    }

    /// Total energy, J ([`RigidCableModel::energy`]).
    pub fn energy(&self) -> Result<f64> {
        self.model.energy(self.x.as_slice(), self.payload)
    }

    /// The cable forces at the current state under the winch torques
    /// `tau` (k entries, N m), N (m entries, negative where the rigid
    /// cable would push). Allocation-free.
    pub fn forces(&mut self, tau: &[f64]) -> Result<&DVector<f64>> {
        let RigidCablePlant {
            model,
            x,
            payload,
            k,
            buffers,
            forces,
            ..
        } = self;
        model.derivative_into(
            x.as_slice(),
            tau,
            *payload,
            buffers,
            k[0].as_mut_slice(),
            forces.as_mut_slice(),
        )?;
        Ok(&self.forces)
    }

    /// The cable forces at the start of the last step (its first stage),
    /// N (m entries, never clipped); zero before the first step.
    pub fn step_forces(&self) -> &DVector<f64> {
        &self.step_forces
    }

    /// For each cable, the number of steps that started with its force
    /// below zero: where the rigid model needed the cable to push (an
    /// elastic cable goes slack there).
    pub fn negative_force_steps(&self) -> &[usize] {
        &self.negative_steps
    }

    /// The lowest force over the cables at the start of every step so
    /// far, with its cable and time; `None` before the first step.
    pub fn lowest_force(&self) -> Option<LowestForce> {
        self.lowest
    }

    /// One classical RK4 step of `h` (s, > 0) with the winch torques `tau`
    /// (k entries, N m, > 0 reels in) and the payload held; the
    /// quaternion is normalised after the full step. Records the forces at
    /// the start of the step ([`RigidCablePlant::step_forces`], and the
    /// negative ones). Allocation-free. On an error the state and the
    /// record are left as they were.
    ///
    /// Errors: a non-positive `h`, those of
    /// [`RigidCableModel::derivative_into`] at any stage, and a state at
    /// the end that is not finite ([`Error::NonFinite`] naming the entry
    /// and the time).
    pub fn step(&mut self, tau: &[f64], h: f64) -> Result<()> {
        check_positive("h", h)?;
        let RigidCablePlant {
            model,
            x,
            payload,
            k,
            stage,
            buffers,
            forces,
            start_forces,
            ..
        } = self;
        let payload = *payload;
        let [k1, k2, k3, k4] = k;
        let x = x.as_slice();
        let half = 0.5 * h;
        let mut eval = |at: &[f64], out: &mut DVector<f64>, f: &mut DVector<f64>| {
            model.derivative_into(
                at,
                tau,
                payload,
                buffers,
                out.as_mut_slice(),
                f.as_mut_slice(),
            )
        };
        eval(x, k1, start_forces)?;
        let along = |stage: &mut DVector<f64>, k: &DVector<f64>, s: f64| {
            for ((o, &x), &k) in stage.iter_mut().zip(x).zip(k.iter()) {
                *o = x + k * s;
            }
        };
        along(stage, k1, half);
        eval(stage.as_slice(), k2, forces)?;
        along(stage, k2, half);
        eval(stage.as_slice(), k3, forces)?;
        along(stage, k3, h);
        eval(stage.as_slice(), k4, forces)?;
        let sixth = h / 6.0;
        for (i, o) in stage.iter_mut().enumerate() {
            *o = x[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * sixth;
        }
        let t_next = self.t + h;
        if let Some(i) = self.stage.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                field: format!("rigid-cable plant state[{i}] at t = {t_next} s"),
                value: self.stage[i],
            });
        }
        if self.model.robot.kind() == PlatformKind::Spatial {
            let mut q = self.stage.rows_mut(3, 4);
            let n = q.norm();
            q.unscale_mut(n);
        }
        std::mem::swap(&mut self.x, &mut self.stage);
        std::mem::swap(&mut self.step_forces, &mut self.start_forces);
        for (i, &f) in self.step_forces.iter().enumerate() {
            if f < 0.0 {
                self.negative_steps[i] += 1;
            }
            let lower = match self.lowest {
                Some(low) => f < low.force,
                None => true,
            };
            if lower {
                self.lowest = Some(LowestForce {
                    cable: i,
                    force: f,
                    time: self.t,
                });
            }
        }
        self.t = t_next;
        Ok(())
    }
}

#[cfg(test)]
#[path = "rigid_cables_tests.rs"]
mod tests;
