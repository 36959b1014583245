//! Joint-space PD on the winch angles with the statics feedforward, for
//! any [`CableRobot`]: the analogue of the paper robot's cascade PD
//! ([`crate::control::CascadePd`]). The forces are the tension
//! distribution of the reference alone,
//!
//! ```text
//! w = M(q*) ẍ* + C(q*, ẋ*) + G(q*)
//! f = TensionSolver(W(q*), −w, f_min, f_max)
//! ```
//!
//! and the torques are the winch law of [`super::general`]: feedforward
//! `r Σ f − J α''* − ν α'*` and the PD on `α − α*`, `α*` the angles at
//! which the cables, stretched by `f`, reach the reference pose. It reads
//! only the winch angles and rates.

use crate::control::general::{Core, Target, TorqueController, WinchGains};
use crate::control::general::{DEFAULT_WINCH_DAMPING, DEFAULT_WINCH_FREQUENCY};
use crate::dynamics::inverse::Motion;
use crate::error::{check_non_negative, Result};
use crate::model::CableRobot;
use crate::statics::distribution::Method;

/// Default natural frequency of [`WinchPd`]'s loop, rad/s.
pub const DEFAULT_WINCH_PD_FREQUENCY: f64 = DEFAULT_WINCH_FREQUENCY;

/// The options of a [`WinchPd`].
#[derive(Debug, Clone, PartialEq)]
pub struct WinchPdOptions {
    /// Gains. Default `None`: [`WinchGains::tuned`] at
    /// [`DEFAULT_WINCH_PD_FREQUENCY`] and [`DEFAULT_WINCH_DAMPING`].
    pub gains: Option<WinchGains>,
    /// Tension distribution. Default [`Method::MinNorm`].
    pub method: Method,
}

impl Default for WinchPdOptions {
    fn default() -> Self {
        WinchPdOptions {
            gains: None,
            method: Method::MinNorm,
        }
    }
}

/// Joint-space PD with the statics feedforward (module docs).
///
/// ```
/// use cspr_core::control::{Target, TorqueController, WinchPd, WinchPdOptions};
/// use cspr_core::model::CableRobot;
/// let r = CableRobot::builtin("point4").unwrap()
///     .with_cable_elasticity(1e4, 0.0).unwrap()
///     .with_winches(0.02, 1e-3, 0.0).unwrap();
/// let mut ctl = WinchPd::new(&r, &WinchPdOptions::default()).unwrap();
/// let home = r.home().to_vec();
/// let mut state = home.clone();
/// state.extend([0.0; 3 + 8]);
/// let mut tau = [0.0; 4];
/// let target = Target { pose: &home, twist: &[0.0; 3], accel: &[0.0; 3] };
/// ctl.torques_into(&state, &target, &mut tau).unwrap();
/// assert!(tau.iter().all(|&t| t > 0.0));
/// ```
#[derive(Debug)]
pub struct WinchPd {
    core: Core,
}

impl WinchPd {
    /// The controller of `robot` with `options`.
    ///
    /// Errors: gains of the wrong size or sign (named), fewer cables than
    /// DOF.
    pub fn new(robot: &CableRobot, options: &WinchPdOptions) -> Result<Self> {
        let gains = match &options.gains {
            Some(g) => WinchGains::new(robot, &g.kp, &g.kd)?,
            None => WinchGains::tuned(
                robot,
                DEFAULT_WINCH_PD_FREQUENCY,
                DEFAULT_WINCH_DAMPING,
                0.0,
            )?,
        };
        Ok(WinchPd {
            core: Core::new(robot, options.method, gains)?,
        })
    }

    /// The gains.
    pub fn gains(&self) -> &WinchGains {
        &self.core.winch_gains
    }
}

impl TorqueController for WinchPd {
    fn robot(&self) -> &CableRobot {
        &self.core.robot
    }

    fn torques_into(&mut self, state: &[f64], target: &Target<'_>, tau: &mut [f64]) -> Result<()> {
        let reference = self.core.check(state, target, tau)?;
        let motion = Motion {
            pose: reference,
            twist: target.twist,
            accel: target.accel,
        };
        self.core
            .distribute(&motion, "the reference of the winch PD")?;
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
    }
}
