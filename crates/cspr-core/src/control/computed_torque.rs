//! Computed-torque control with tension distribution for any
//! [`CableRobot`] (CASPR's standard), ending in the winch law of
//! [`super::general`]:
//!
//! ```text
//! e   = (p* − p ; log(R* Rᵀ))        position and rotation-vector error, world axes
//! ė   = ẋ* − ẋ                        twist error, (v, ω) world axes
//! w   = M(q) (ẍ* + Kd ė + Kp e) + C(q, ẋ) + G(q)     the wrench the cables must apply
//! f   = TensionSolver(W(q), −w, f_min, f_max)         (method, warm-started)
//! τ   = r Σ f − J α''* − ν α'* + kp_w (α − α*) + kd_w (α' − α'*)
//! ```
//!
//! `Kp` (1/s^2) and `Kd` (1/s) act on accelerations, so the mass matrix
//! scales them into forces and moments: each DOF is a second-order loop
//! of natural frequency `ω_n = √Kp` and damping ratio `Kd / (2 √Kp)`. The
//! default is [`DEFAULT_NATURAL_FREQUENCY`] and
//! [`DEFAULT_DAMPING_RATIO`] on every DOF. `q` and `ẋ` are what
//! [`Measure`] reads.

use crate::control::general::{per_entry, Core, Target, TorqueController, WinchGains};
use crate::control::general::{DEFAULT_WINCH_DAMPING, DEFAULT_WINCH_FREQUENCY};
use crate::control::measure::{Measure, WinchEstimator};
use crate::dynamics::inverse::Motion;
use crate::error::{check_non_negative, check_positive, Result};
use crate::model::platform::SPATIAL_DOF;
use crate::model::{CableRobot, PlatformKind, Pose};
use crate::statics::distribution::Method;

/// Default natural frequency of the task-space PD, rad/s.
pub const DEFAULT_NATURAL_FREQUENCY: f64 = 10.0;

/// Default damping ratio of the task-space PD.
pub const DEFAULT_DAMPING_RATIO: f64 = 1.0;

/// Task-space gains per DOF, on accelerations (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct TaskGains {
    /// Proportional gain per DOF, 1/s^2 (> 0).
    pub kp: Vec<f64>,
    /// Derivative gain per DOF, 1/s (>= 0).
    pub kd: Vec<f64>,
}

impl TaskGains {
    /// `Kp = ω_n²`, `Kd = 2 ζ ω_n` on every DOF, for `natural_frequency`
    /// ω_n (rad/s, > 0) and `damping_ratio` ζ (>= 0).
    pub fn tuned(robot: &CableRobot, natural_frequency: f64, damping_ratio: f64) -> Result<Self> {
        check_positive("natural_frequency", natural_frequency)?;
        check_non_negative("damping_ratio", damping_ratio)?;
        let n = robot.dof();
        Ok(TaskGains {
            kp: vec![natural_frequency * natural_frequency; n],
            kd: vec![2.0 * damping_ratio * natural_frequency; n],
        })
    }

    /// Given gains, one value for every DOF or one per DOF (`kp` 1/s^2,
    /// > 0; `kd` 1/s, >= 0); errors name `kp[i]` or `kd[i]`.
    pub fn new(robot: &CableRobot, kp: &[f64], kd: &[f64]) -> Result<Self> {
        let n = robot.dof();
        Ok(TaskGains {
            kp: per_entry("kp", kp, n, true)?,
            kd: per_entry("kd", kd, n, false)?,
        })
    }
}

/// The options of a [`ComputedTorque`].
#[derive(Debug, Clone, PartialEq)]
pub struct ComputedTorqueOptions {
    /// Task-space gains. Default `None`: [`TaskGains::tuned`] at
    /// [`DEFAULT_NATURAL_FREQUENCY`] and [`DEFAULT_DAMPING_RATIO`].
    pub gains: Option<TaskGains>,
    /// Winch-loop gains. Default `None`: [`WinchGains::tuned`] at
    /// [`DEFAULT_WINCH_FREQUENCY`] and [`DEFAULT_WINCH_DAMPING`].
    pub winch_gains: Option<WinchGains>,
    /// Tension distribution. Default [`Method::MinNorm`].
    pub method: Method,
    /// What the controller reads. Default [`Measure::Pose`].
    pub measure: Measure,
    /// With [`Measure::Winches`], correct the cable lengths for the
    /// stretch of the commanded tensions ([`super::measure`]). Default
    /// true.
    pub stretch_compensation: bool,
}

impl Default for ComputedTorqueOptions {
    fn default() -> Self {
        ComputedTorqueOptions {
            gains: None,
            winch_gains: None,
            method: Method::MinNorm,
            measure: Measure::Pose,
            stretch_compensation: true,
        }
    }
}

/// Computed-torque control with tension distribution (module docs).
///
/// ```
/// use cspr_core::control::{ComputedTorque, ComputedTorqueOptions, Target, TorqueController};
/// use cspr_core::elastic::GeneralElasticModel;
/// use cspr_core::model::CableRobot;
/// let r = CableRobot::builtin("point4").unwrap()
///     .with_cable_elasticity(1e4, 0.0).unwrap()
///     .with_winches(0.02, 1e-3, 0.0).unwrap();
/// let mut ctl = ComputedTorque::new(&r, &ComputedTorqueOptions::default()).unwrap();
/// let model = GeneralElasticModel::new(&r).unwrap();
/// let x = model.state_at_rest(&r.home(), &[0.0; 4]).unwrap();
/// let home = r.home().to_vec();
/// let mut tau = [0.0; 4];
/// let target = Target { pose: &home, twist: &[0.0; 3], accel: &[0.0; 3] };
/// ctl.torques_into(x.as_slice(), &target, &mut tau).unwrap();
/// // The cables hold the platform: every winch reels in.
/// assert!(tau.iter().all(|&t| t > 0.0));
/// ```
#[derive(Debug)]
pub struct ComputedTorque {
    core: Core,
    gains: TaskGains,
    measure: Measure,
    stretch_compensation: bool,
    estimator: WinchEstimator,
    stretch: Vec<f64>,
}

impl ComputedTorque {
    /// The controller of `robot` with `options`.
    ///
    /// Errors: gains of the wrong size or sign (named), fewer cables than
    /// DOF, winch gains that [`WinchGains::tuned`] refuses.
    pub fn new(robot: &CableRobot, options: &ComputedTorqueOptions) -> Result<Self> {
        let n = robot.dof();
        let gains = match &options.gains {
            Some(g) => TaskGains::new(robot, &g.kp, &g.kd)?,
            None => TaskGains::tuned(robot, DEFAULT_NATURAL_FREQUENCY, DEFAULT_DAMPING_RATIO)?,
        };
        debug_assert_eq!(gains.kp.len(), n);
        let winch_gains = match &options.winch_gains {
            Some(g) => WinchGains::new(robot, &g.kp, &g.kd)?,
            None => WinchGains::tuned(robot, DEFAULT_WINCH_FREQUENCY, DEFAULT_WINCH_DAMPING, 0.0)?,
        };
        Ok(ComputedTorque {
            core: Core::new(robot, options.method, winch_gains)?,
            gains,
            measure: options.measure,
            stretch_compensation: options.stretch_compensation,
            estimator: WinchEstimator::new(robot),
            stretch: vec![0.0; robot.cable_count()],
        })
    }

    /// The task-space gains.
    pub fn gains(&self) -> &TaskGains {
        &self.gains
    }

    /// The winch-loop gains.
    pub fn winch_gains(&self) -> &WinchGains {
        &self.core.winch_gains
    }

    /// What the controller reads.
    pub fn measure(&self) -> Measure {
        self.measure
    }

    /// The tension-distribution method.
    pub fn method(&self) -> Method {
        self.core.solver.method()
    }
}

/// The pose and twist the controller reads from `state` into `twist`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn read_pose(
    core: &Core,
    measure: Measure,
    compensate: bool,
    estimator: &mut WinchEstimator,
    stretch: &mut [f64],
    state: &[f64],
    twist: &mut [f64],
) -> Result<Pose> {
    let r = &core.robot;
    let (p, n, k) = (r.kind().pose_size(), r.dof(), r.winch_count());
    match measure {
        Measure::Pose => {
            twist[..n].copy_from_slice(&state[p..p + n]);
            Pose::from_slice_named("state", r.kind(), &state[..p])
        }
        Measure::Winches => {
            for (s, (f, c)) in stretch
                .iter_mut()
                .zip(core.forces.iter().zip(&core.compliance))
            {
                *s = f * c;
            }
            estimator.estimate(
                r,
                &core.rest0,
                &core.radius,
                &state[p + n..p + n + k],
                &state[p + n + k..],
                compensate.then_some(&*stretch),
                twist,
            )
        }
    }
}

/// The pose error `(p* − p ; log(R* Rᵀ))` (n entries) into `out`.
pub(crate) fn pose_error(kind: PlatformKind, reference: &Pose, pose: &Pose, out: &mut [f64]) {
    let dp = reference.position() - pose.position();
    match kind {
        PlatformKind::Spatial => {
            let dr = (reference.rotation() * pose.rotation().inverse()).scaled_axis();
            out[..6].copy_from_slice(&[dp.x, dp.y, dp.z, dr.x, dr.y, dr.z]);
        }
        PlatformKind::Point => out[..3].copy_from_slice(dp.as_slice()),
        PlatformKind::Planar => out[..2].copy_from_slice(&[dp.x, dp.z]),
    }
}

impl TorqueController for ComputedTorque {
    fn robot(&self) -> &CableRobot {
        &self.core.robot
    }

    fn torques_into(&mut self, state: &[f64], target: &Target<'_>, tau: &mut [f64]) -> Result<()> {
        let reference = self.core.check(state, target, tau)?;
        let n = self.core.robot.dof();
        let mut twist = [0.0; SPATIAL_DOF];
        let pose = read_pose(
            &self.core,
            self.measure,
            self.stretch_compensation,
            &mut self.estimator,
            &mut self.stretch,
            state,
            &mut twist,
        )?;
        let mut e = [0.0; SPATIAL_DOF];
        pose_error(self.core.robot.kind(), &reference, &pose, &mut e);
        let mut accel = [0.0; SPATIAL_DOF];
        for i in 0..n {
            accel[i] = target.accel[i]
                + self.gains.kd[i] * (target.twist[i] - twist[i])
                + self.gains.kp[i] * e[i];
        }
        let motion = Motion {
            pose,
            twist: &twist[..n],
            accel: &accel[..n],
        };
        self.core
            .distribute(&motion, "the computed-torque command")?;
        self.core.winch_law(&reference, target, state, tau)
    }

    fn forces(&self) -> &[f64] {
        &self.core.forces
    }

    fn set_payload(&mut self, payload: f64) -> Result<()> {
        self.core.payload = check_non_negative("payload", payload)?;
        Ok(())
    }

    fn reset(&mut self) {
        self.core.solver.forget();
        self.estimator.reset();
        self.core.forces.iter_mut().for_each(|f| *f = 0.0);
    }
}
