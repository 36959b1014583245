//! What the controllers of any [`CableRobot`] share: the reference of one
//! step ([`Target`]), the trait the closed loop drives
//! ([`TorqueController`]), the winch gains ([`WinchGains`]) and the winch
//! law both controllers end with:
//!
//! ```text
//! s*_i = L_i(q*) / (1 + f_i / EA_i)                  rest length for tension f_i at q*
//! α*_w = mean over the cables of w of (s*_i − L0_i) / r_w
//! τ_w  = r_w Σ f_i − J_w α*_w'' − ν_w α*_w' + kp_w (α_w − α*_w) + kd_w (α_w' − α*_w')
//! ```
//!
//! `α > 0` pays cable out and `τ > 0` reels in (docs/model.md): the
//! winch law `J α'' + ν α' = r Σ f − τ` is met by the first three terms,
//! so the feedforward is `r Σ f − J α''* − ν α'*` (the drum's inertia and
//! friction are carried by the motor, hence the minus signs). The PD on
//! the winch angle makes each cable's tension track `f` on the elastic
//! plant: without it, on cables without damping (CA = 0) and winches
//! without friction, nothing damps the winch-cable modes nor the internal
//! tensions of a redundant robot, which the platform does not see.

use nalgebra::DMatrix;

use crate::dynamics::inverse::Motion;
use crate::dynamics::platform::ExternalLoad;
use crate::error::{
    check_all_finite, check_len, check_non_negative, check_positive, Error, Result,
};
use crate::model::platform::SPATIAL_DOF;
use crate::model::{CableRobot, Pose};
use crate::statics::distribution::{Method, Problem, TensionSolver};

/// Default natural frequency of the winch loop, rad/s.
pub const DEFAULT_WINCH_FREQUENCY: f64 = 50.0;

/// Default damping ratio of the winch loop.
pub const DEFAULT_WINCH_DAMPING: f64 = 1.0;

/// The reference of one control step: pose, twist and twist rate in the
/// layout of the platform (pose size P; n entries each for the twist and
/// its rate, `(v, ω)` world axes for spatial).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target<'a> {
    /// Pose (P entries, m and a unit quaternion `(w, x, y, z)`).
    pub pose: &'a [f64],
    /// Twist (n entries, m/s and rad/s).
    pub twist: &'a [f64],
    /// Twist rate (n entries, m/s^2 and rad/s^2).
    pub accel: &'a [f64],
}

/// A controller of a [`CableRobot`] that gives winch torques from what it
/// reads of the plant's state.
pub trait TorqueController {
    /// The robot.
    fn robot(&self) -> &CableRobot;

    /// The winch torques `tau` (k entries, N m, > 0 reels in) for the
    /// plant state `state` (the layout of
    /// [`crate::elastic::general`]: pose, twist, winch angles, winch
    /// rates; a controller reads only the parts its measure allows) and
    /// the reference `target`. Allocation-free.
    fn torques_into(&mut self, state: &[f64], target: &Target<'_>, tau: &mut [f64]) -> Result<()>;

    /// The cable forces (m entries, N) of the last step.
    fn forces(&self) -> &[f64];

    /// The payload the controller's model carries, kg (>= 0).
    fn set_payload(&mut self, payload: f64) -> Result<()>;

    /// Forgets the past (warm starts, estimates) before a new run.
    fn reset(&mut self);
}

/// Gains of the winch loop (module docs), per winch.
#[derive(Debug, Clone, PartialEq)]
pub struct WinchGains {
    /// Proportional gain per winch, N m/rad (>= 0).
    pub kp: Vec<f64>,
    /// Derivative gain per winch, N m s/rad (>= 0).
    pub kd: Vec<f64>,
}

impl WinchGains {
    /// Gains of natural frequency `frequency` (rad/s, > 0) and damping
    /// ratio `damping` (> 0) on the inertia each winch moves,
    /// `J_w + r_w² (m + payload) / k`: its drum plus its share of the
    /// platform's mass seen through the drum. `kp = J ω²`, `kd = 2 ζ J ω`.
    pub fn tuned(robot: &CableRobot, frequency: f64, damping: f64, payload: f64) -> Result<Self> {
        check_positive("winch_frequency", frequency)?;
        check_positive("winch_damping", damping)?;
        check_non_negative("payload", payload)?;
        let share = (robot.platform().mass + payload) / robot.winch_count() as f64;
        let inertia = |w: &crate::model::Winch| w.inertia + w.radius * w.radius * share;
        Ok(WinchGains {
            kp: robot
                .winches()
                .iter()
                .map(|w| inertia(w) * frequency * frequency)
                .collect(),
            kd: robot
                .winches()
                .iter()
                .map(|w| 2.0 * damping * inertia(w) * frequency)
                .collect(),
        })
    }

    /// Given gains: one value for every winch or one per winch (N m/rad
    /// and N m s/rad, finite and >= 0), named `winch_kp` and `winch_kd`.
    pub fn new(robot: &CableRobot, kp: &[f64], kd: &[f64]) -> Result<Self> {
        let k = robot.winch_count();
        Ok(WinchGains {
            kp: per_entry("winch_kp", kp, k, false)?,
            kd: per_entry("winch_kd", kd, k, false)?,
        })
    }
}

/// `values` as `count` entries: one value repeated or `count` values,
/// finite and >= 0 (> 0 with `positive`); errors name `field`.
pub(crate) fn per_entry(
    field: &str,
    values: &[f64],
    count: usize,
    positive: bool,
) -> Result<Vec<f64>> {
    if values.len() != 1 && values.len() != count {
        return Err(Error::WrongSize {
            field: field.to_string(),
            expected: count,
            got: values.len(),
        });
    }
    for (i, &v) in values.iter().enumerate() {
        let name = format!("{field}[{i}]");
        if positive {
            check_positive(&name, v)?;
        } else {
            check_non_negative(&name, v)?;
        }
    }
    Ok(if values.len() == 1 {
        vec![values[0]; count]
    } else {
        values.to_vec()
    })
}

/// The buffers and data the controllers share (allocation-free steps).
#[derive(Debug)]
pub(crate) struct Core {
    pub robot: CableRobot,
    pub solver: TensionSolver,
    pub winch_gains: WinchGains,
    pub payload: f64,
    /// 1 / EA per cable (0 for a cable without EA: no stretch), 1/N.
    pub compliance: Vec<f64>,
    pub rest0: Vec<f64>,
    pub radius: Vec<f64>,
    pub f_min: Vec<f64>,
    pub f_max: Vec<f64>,
    /// W at the pose of the last distribution (n x m).
    pub w: DMatrix<f64>,
    /// Cable forces of the last step (m), N.
    pub forces: Vec<f64>,
    /// Cable lengths (m), m.
    pub lengths: Vec<f64>,
    /// Reference winch angles, rates and accelerations (k each).
    pub ref_angles: Vec<f64>,
    pub ref_rates: Vec<f64>,
    pub ref_accels: Vec<f64>,
    /// Cables per winch (k).
    pub per_winch: Vec<usize>,
}

impl Core {
    pub(crate) fn new(robot: &CableRobot, method: Method, winch_gains: WinchGains) -> Result<Self> {
        let (n, m, k) = (robot.dof(), robot.cable_count(), robot.winch_count());
        check_len("winch_gains.kp", winch_gains.kp.len(), k)?;
        check_len("winch_gains.kd", winch_gains.kd.len(), k)?;
        check_all_finite("winch_gains.kp", &winch_gains.kp)?;
        check_all_finite("winch_gains.kd", &winch_gains.kd)?;
        if m < n {
            return Err(Error::invalid(
                "robot",
                format!("{m} cables, {n} DOF"),
                "a controller needs at least as many cables as degrees of freedom",
            ));
        }
        let mut per_winch = vec![0; k];
        robot.cables().iter().for_each(|c| per_winch[c.winch] += 1);
        Ok(Core {
            solver: TensionSolver::new(method),
            winch_gains,
            payload: 0.0,
            compliance: robot
                .cables()
                .iter()
                .map(|c| c.ea.map_or(0.0, |ea| 1.0 / ea))
                .collect(),
            rest0: robot.home_lengths().as_slice().to_vec(),
            radius: robot
                .cables()
                .iter()
                .map(|c| robot.winches()[c.winch].radius)
                .collect(),
            f_min: robot.f_min().as_slice().to_vec(),
            f_max: robot.f_max().as_slice().to_vec(),
            w: DMatrix::zeros(n, m),
            forces: vec![0.0; m],
            lengths: vec![0.0; m],
            ref_angles: vec![0.0; k],
            ref_rates: vec![0.0; k],
            ref_accels: vec![0.0; k],
            per_winch,
            robot: robot.clone(),
        })
    }

    /// Checks the sizes of a state and a target; the reference pose.
    pub(crate) fn check(&self, state: &[f64], target: &Target<'_>, tau: &[f64]) -> Result<Pose> {
        let r = &self.robot;
        let (p, n, k) = (r.kind().pose_size(), r.dof(), r.winch_count());
        check_len("state", state.len(), p + n + 2 * k)?;
        check_all_finite("state", state)?;
        check_len("tau", tau.len(), k)?;
        check_len("target.twist", target.twist.len(), n)?;
        check_len("target.accel", target.accel.len(), n)?;
        check_all_finite("target.twist", target.twist)?;
        check_all_finite("target.accel", target.accel)?;
        Pose::from_slice_named("target.pose", r.kind(), target.pose)
    }

    /// The forces of the tension distribution that supply the wrench
    /// `M ẍ + C + G` of `motion` carrying the payload
    /// ([`CableRobot::required_wrench_into`]) into `self.forces`; an
    /// infeasible one is [`Error::WrenchInfeasible`] naming `what`, the
    /// pose and the max-min margin.
    pub(crate) fn distribute(&mut self, motion: &Motion<'_>, what: &str) -> Result<()> {
        let n = self.robot.dof();
        let load = ExternalLoad {
            wrench: None,
            payload: self.payload,
        };
        let mut wrench = [0.0; SPATIAL_DOF];
        self.robot
            .required_wrench_into(motion, &load, &mut wrench[..n])?;
        let pose = &motion.pose;
        self.robot.wrench_matrix_into(pose, &mut self.w)?;
        let mut held = [0.0; SPATIAL_DOF];
        for i in 0..n {
            held[i] = -wrench[i];
        }
        let problem = Problem::new(self.w.as_view(), &held[..n], &self.f_min, &self.f_max)?;
        match self.solver.solve_into(&problem, &mut self.forces) {
            Ok(_) => Ok(()),
            Err(Error::Infeasible { .. }) => {
                let margin = TensionSolver::new(Method::MaxMin).max_min_margin(&problem)?;
                Err(Error::WrenchInfeasible {
                    what: what.to_string(),
                    pose: pose.to_vec(),
                    margin,
                })
            }
            Err(e) => Err(e),
        }
    }

    /// The winch law of the module docs into `tau`, for the forces in
    /// `self.forces`, the reference `target` (pose `reference`) and the
    /// measured winch angles and rates of `state`.
    pub(crate) fn winch_law(
        &mut self,
        reference: &Pose,
        target: &Target<'_>,
        state: &[f64],
        tau: &mut [f64],
    ) -> Result<()> {
        let r = &self.robot;
        let (p, n, k) = (r.kind().pose_size(), r.dof(), r.winch_count());
        let angles = &state[p + n..p + n + k];
        let rates = &state[p + n + k..];
        r.winch_motion_into(
            reference,
            target.twist,
            target.accel,
            &mut self.ref_rates,
            &mut self.ref_accels,
        )?;
        r.cable_lengths_into(reference, &mut self.lengths)?;
        self.ref_angles.iter_mut().for_each(|a| *a = 0.0);
        tau.iter_mut().for_each(|t| *t = 0.0);
        for (i, c) in r.cables().iter().enumerate() {
            let rest = self.lengths[i] / (1.0 + self.forces[i] * self.compliance[i]);
            self.ref_angles[c.winch] += (rest - self.rest0[i]) / self.radius[i];
            tau[c.winch] += self.radius[i] * self.forces[i];
        }
        for (j, w) in r.winches().iter().enumerate() {
            if self.per_winch[j] > 0 {
                self.ref_angles[j] /= self.per_winch[j] as f64;
            }
            tau[j] += -w.inertia * self.ref_accels[j] - w.friction * self.ref_rates[j]
                + self.winch_gains.kp[j] * (angles[j] - self.ref_angles[j])
                + self.winch_gains.kd[j] * (rates[j] - self.ref_rates[j]);
        }
        if let Some(j) = tau.iter().position(|t| !t.is_finite()) {
            return Err(Error::NonFinite {
                field: format!("tau[{j}]"),
                value: tau[j],
            });
        }
        Ok(())
    }
}
