//! Feedforward + cascade PD control (section 3 of the paper, signs corrected
//! as in docs/model.md).
//!
//! - [`ControllerConfig`] and its modes ([`Feedforward`], [`Damping`],
//!   [`MassModel`]): the options as written in a scenario file.
//! - [`tune_cascade_pd`] and [`Gains`]: gains by eq (26), or given.
//! - [`CascadePd`]: one evaluation, feedforward and feedback parts apart.
//! - [`ControlLoop`]: the controller at its control period with zero-order
//!   hold on a [`Reference`].
//!
//! For any [`CableRobot`](crate::model::CableRobot) (docs/robots.md):
//! [`computed_torque`] (task-space PD, feedforward and tension
//! distribution), [`winch_pd`] (joint-space PD with the statics
//! feedforward), both ending in the winch law of [`general`], and
//! [`measure`] (what they read: the pose, or only the winches).

pub(crate) mod cascade_lanes;
pub mod computed_torque;
pub mod general;
pub mod measure;
pub mod winch_pd;

pub use computed_torque::{ComputedTorque, ComputedTorqueOptions, TaskGains};
pub use general::{Target, TorqueController, WinchGains};
pub use measure::Measure;
pub use winch_pd::{WinchPd, WinchPdOptions};

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::error::{
    check_all_finite, check_finite, check_non_negative, check_positive, Error, Result,
};
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PAIRS};
use crate::reference::{RefSample, Reference};

/// Which feedforward term the controller adds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Feedforward {
    /// The paper's Xi (eq 19): end-effector inertia and gravity,
    /// `tau_ff = r A(Q*)^-1 (M_hat Q*'' - w_g_hat)`.
    #[default]
    Paper,
    /// Adds drum inertia and friction: `- J alpha*'' - nu alpha*'`.
    Full,
}

/// Where the derivative action acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Damping {
    /// On the measured drum rate, `+ Kd alpha'` (the paper's cascade PD).
    #[default]
    Measured,
    /// On the rate error, `- Kd (alpha*' - alpha')`.
    Error,
}

/// The controller's model of the moving mass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum MassModel {
    /// Uses the true payload of the reference at each time.
    #[default]
    Known,
    /// End-effector mass only, whatever is carried.
    Nominal,
}

/// Controller options as written in a scenario file or passed from Python.
///
/// Gains are either given (`kp`, `kd`, both) or tuned by eq (26) from
/// `crossover` and `phase_margin_deg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Proportional gain Kp for every motor, N m/rad. Default: none (tuned).
    pub kp: Option<f64>,
    /// Derivative gain Kd for every motor, N m s/rad. Default: none (tuned).
    pub kd: Option<f64>,
    /// Gain crossover w_c for tuning, rad/s. Default 260.
    pub crossover: f64,
    /// Phase margin phi_m for tuning, degrees. Default 72.
    pub phase_margin_deg: f64,
    /// Feedforward term. Default `paper`.
    pub feedforward: Feedforward,
    /// Damping mode. Default `measured`.
    pub damping: Damping,
    /// Mass model. Default `known`.
    pub mass: MassModel,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            kp: None,
            kd: None,
            crossover: 260.0,
            phase_margin_deg: 72.0,
            feedforward: Feedforward::Paper,
            damping: Damping::Measured,
            mass: MassModel::Known,
        }
    }
}

impl ControllerConfig {
    /// Checks the options: `kp` finite and > 0 and `kd` finite and >= 0
    /// when given, both or neither given, `crossover` finite and > 0,
    /// `phase_margin_deg` in (0, 90).
    ///
    /// ```
    /// use cspr_core::ControllerConfig;
    /// assert!(ControllerConfig::default().validate().is_ok());
    /// let bad = ControllerConfig { kp: Some(50.0), ..Default::default() };
    /// assert!(bad.validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<()> {
        match (self.kp, self.kd) {
            (Some(kp), Some(kd)) => {
                check_positive("kp", kp)?;
                check_non_negative("kd", kd)?;
            }
            (None, None) => {}
            (kp, _) => return Err(Error::invalid(
                if kp.is_some() { "kd" } else { "kp" },
                "none",
                "give both kp and kd, or neither to tune them from crossover and phase_margin_deg",
            )),
        }
        check_positive("crossover", self.crossover)?;
        check_finite("phase_margin_deg", self.phase_margin_deg)?;
        if !(self.phase_margin_deg > 0.0 && self.phase_margin_deg < 90.0) {
            return Err(Error::invalid(
                "phase_margin_deg",
                self.phase_margin_deg,
                "must lie in (0, 90) degrees",
            ));
        }
        Ok(())
    }
}

/// Cascade PD gains of one motor from eq (26), read as in docs/model.md:
/// `Kp = w_c^2 J / cos(phi_m)`, `Kd = w_c J tan(phi_m) - nu`.
///
/// They place the gain crossover of the open loop (24),
/// `H(s) = A Kp / (s (s + B + A Kd))` with `A = 1/J`, `B = nu/J`, at
/// `crossover` (rad/s) with phase margin `phase_margin_deg` (degrees).
/// Returns `(Kp, Kd)` in N m/rad and N m s/rad.
///
/// Errors: `inertia` (J, kg m^2) not > 0, `friction` (nu, N m s/rad)
/// negative, `crossover` not > 0, `phase_margin_deg` outside (0, 90), any of
/// them non-finite, a crossover too low for the drum friction (Kd < 0), or
/// gains out of the floating-point range (Kp or Kd overflowing, or
/// underflowing to a subnormal or zero Kp).
///
/// ```
/// // Table 2, w_c = 260 rad/s, phi_m = 72 deg.
/// let (kp, kd) = cspr_core::control::tune_cascade_pd(2.6e-4, 2.1e-2, 260.0, 72.0).unwrap();
/// assert!((kp - 56.877).abs() < 1e-3 && (kd - 0.18705).abs() < 1e-5);
/// ```
pub fn tune_cascade_pd(
    inertia: f64,
    friction: f64,
    crossover: f64,
    phase_margin_deg: f64,
) -> Result<(f64, f64)> {
    check_positive("inertia", inertia)?;
    check_non_negative("friction", friction)?;
    check_positive("crossover", crossover)?;
    check_finite("phase_margin_deg", phase_margin_deg)?;
    if !(phase_margin_deg > 0.0 && phase_margin_deg < 90.0) {
        return Err(Error::invalid(
            "phase_margin_deg",
            phase_margin_deg,
            "must lie in (0, 90) degrees",
        ));
    }
    let phi = phase_margin_deg.to_radians();
    let kp = crossover * crossover * inertia / phi.cos();
    let kd = crossover * inertia * phi.tan() - friction;
    // Normal numbers only: a subnormal gain has lost its digits.
    if !(kp.is_normal() && kp > 0.0 && (kd == 0.0 || kd.is_normal())) {
        return Err(Error::invalid(
            "crossover",
            crossover,
            format!(
                "eq (26) leaves the floating-point range: kp = {kp} N m/rad, kd = {kd} N m s/rad \
                 (J = {inertia} kg m^2)"
            ),
        ));
    }
    if kd < 0.0 {
        return Err(Error::invalid(
            "kd",
            kd,
            format!(
                "eq (26) gives a negative derivative gain: crossover {crossover} rad/s and phase margin \
                 {phase_margin_deg} deg need w_c J tan(phi_m) >= nu = {friction} N m s/rad"
            ),
        ));
    }
    Ok((kp, kd))
}

/// Per-motor cascade PD gains, N m/rad and N m s/rad.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    /// Proportional gains Kp_i, N m/rad.
    pub kp: PairVector,
    /// Derivative gains Kd_i, N m s/rad.
    pub kd: PairVector,
}

impl Gains {
    /// The same gains on every motor. Errors: `kp` not > 0 or `kd` negative
    /// (or non-finite).
    pub fn uniform(kp: f64, kd: f64) -> Result<Self> {
        check_positive("kp", kp)?;
        check_non_negative("kd", kd)?;
        Ok(Gains {
            kp: PairVector::repeat(kp),
            kd: PairVector::repeat(kd),
        })
    }

    /// Checks every `kp[i]` finite and > 0 and every `kd[i]` finite and >= 0.
    pub fn validate(&self) -> Result<()> {
        for i in 0..PAIRS {
            check_positive(&format!("kp[{i}]"), self.kp[i])?;
            check_non_negative(&format!("kd[{i}]"), self.kd[i])?;
        }
        Ok(())
    }

    /// Eq (26) on each motor of `robot` (its own J_i and nu_i).
    pub fn tuned(robot: &Robot, crossover: f64, phase_margin_deg: f64) -> Result<Self> {
        let (j, nu) = (robot.drum_inertia(), robot.drum_friction());
        let mut g = Gains {
            kp: PairVector::zeros(),
            kd: PairVector::zeros(),
        };
        for i in 0..PAIRS {
            (g.kp[i], g.kd[i]) = tune_cascade_pd(j[i], nu[i], crossover, phase_margin_deg)?;
        }
        Ok(g)
    }

    /// The gains `config` asks for: `kp` and `kd` when both are given,
    /// otherwise eq (26) from `crossover` and `phase_margin_deg` on `robot`.
    /// Giving only one of `kp`, `kd` is an error.
    pub fn from_config(robot: &Robot, config: &ControllerConfig) -> Result<Self> {
        match (config.kp, config.kd) {
            (Some(kp), Some(kd)) => Gains::uniform(kp, kd),
            (None, None) => Gains::tuned(robot, config.crossover, config.phase_margin_deg),
            (kp, _) => Err(Error::invalid(
                if kp.is_some() { "kd" } else { "kp" },
                "none",
                "give both kp and kd, or neither to tune them from crossover and phase_margin_deg",
            )),
        }
    }
}

/// One controller evaluation, with its parts.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// Drum torques tau = tau_ff + tau_fb, N m (> 0 reels in).
    pub tau: PairVector,
    /// Feedforward part, N m.
    pub tau_ff: PairVector,
    /// Feedback (PD) part, N m.
    pub tau_fb: PairVector,
    /// Reference motor angles alpha* = IK(Q*), rad.
    pub alpha_ref: PairVector,
    /// The reference sample the output was computed from.
    pub reference: RefSample,
}

/// Feedforward + cascade PD per motor (section 3 of the paper, signs as in
/// docs/model.md):
///
/// `tau = tau_ff - Kp (alpha* - alpha) + Kd alpha'` (damping `measured`), or
/// `tau = tau_ff - Kp (alpha* - alpha) - Kd (alpha*' - alpha')` (damping `error`),
///
/// with `tau_ff = r A(Q*)^-1 (M_hat Q*'' - w_g_hat)` (feedforward `paper`),
/// plus `- J alpha*'' - nu alpha*'` (feedforward `full`). With feedforward
/// `full` the feedforward is [`Robot::inverse_dynamics`] of the controller's
/// model at the reference.
///
/// The controller holds its own model of the robot, which may differ from
/// the plant's (mass, J, nu); `mass` chooses whether it adds the reference's
/// payload (`known`) or uses the end-effector mass alone (`nominal`).
/// [`CascadePd::compute`] does not allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct CascadePd {
    model: Robot,
    gains: Gains,
    feedforward: Feedforward,
    damping: Damping,
    mass: MassModel,
}

impl CascadePd {
    /// The controller `config` describes, with `model` as the controller's
    /// robot model (gains tuned on it unless given).
    ///
    /// ```
    /// use cspr_core::{control::CascadePd, ControllerConfig, Robot};
    /// let c = CascadePd::new(&Robot::paper(), &ControllerConfig::default()).unwrap();
    /// assert!((c.gains().kp[0] - 56.877).abs() < 1e-3);
    /// ```
    pub fn new(model: &Robot, config: &ControllerConfig) -> Result<Self> {
        let gains = Gains::from_config(model, config)?;
        CascadePd::with_gains(
            model,
            gains,
            config.feedforward,
            config.damping,
            config.mass,
        )
    }

    /// A controller with explicit per-motor gains. Errors as
    /// [`Gains::validate`].
    pub fn with_gains(
        model: &Robot,
        gains: Gains,
        feedforward: Feedforward,
        damping: Damping,
        mass: MassModel,
    ) -> Result<Self> {
        gains.validate()?;
        Ok(CascadePd {
            model: model.clone(),
            gains,
            feedforward,
            damping,
            mass,
        })
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The controller's robot model.
    pub fn model(&self) -> &Robot {
        &self.model
    }

    /// Feedforward mode.
    pub fn feedforward_mode(&self) -> Feedforward {
        self.feedforward
    }

    /// Damping mode.
    pub fn damping(&self) -> Damping {
        self.damping
    }

    /// Mass model.
    pub fn mass_model(&self) -> MassModel {
        self.mass
    }

    /// The feedforward torque at reference sample `r`, N m.
    ///
    /// Errors when A(Q*) is singular.
    #[inline]
    pub fn feedforward(&self, r: &RefSample) -> Result<PairVector> {
        let z = PairVector::zeros();
        Ok(self.compute_scalar(r, &z, &z)?.tau_ff)
    }

    /// The torques for reference sample `r` and measured drum angles
    /// `alpha` (rad) and rates `alpha_d` (rad/s). Does not allocate.
    ///
    /// The cable geometry of Q* is computed once and shared by the
    /// feedforward, alpha* = IK(Q*) and alpha*'. The step is the code that
    /// the batch driver runs on four controllers at once, one per SIMD
    /// lane, here on one.
    ///
    /// Errors when A(Q*) is singular.
    #[inline]
    pub fn compute(
        &self,
        r: &RefSample,
        alpha: &PairVector,
        alpha_d: &PairVector,
    ) -> Result<ControlOutput> {
        crate::math::simd::dispatch! {{
            self.compute_scalar(r, alpha, alpha_d)
        }}
    }
}

/// A controller running at a fixed control period with zero-order hold on
/// a reference.
///
/// [`ControlLoop::update`] takes the time and the measured drum angles and
/// rates. At the first call in each control period (at or after `k * period`)
/// it samples the reference and computes new torques; at any other call it
/// returns the held ones. It does not allocate, so the same object can drive
/// a real loop.
///
/// ```
/// use cspr_core::model::{PairVector, PoseVector};
/// use cspr_core::{control::{CascadePd, ControlLoop}, ControllerConfig, RefSample, Robot, SampledReference};
/// let robot = Robot::paper();
/// let q = PoseVector::new(0.6, 0.6, 0.6, 0.0);
/// let reference = SampledReference::new(1e-3, vec![RefSample { q, ..Default::default() }]).unwrap();
/// let pd = CascadePd::new(&robot, &ControllerConfig::default()).unwrap();
/// let mut ctrl = ControlLoop::new(&pd, &reference, 1e-3).unwrap();
/// // On the reference pose at rest the torque is the holding torque.
/// let out = ctrl.update(0.0, &robot.motor_angles(&q), &PairVector::zeros()).unwrap();
/// let hold = robot.holding_torques(&q, 0.0.into()).unwrap();
/// assert!((out.tau - hold).amax() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct ControlLoop<'a, R: Reference + ?Sized> {
    controller: &'a CascadePd,
    reference: &'a R,
    period: f64,
    next_tick: u64,
    held: ControlOutput,
}

impl<'a, R: Reference + ?Sized> ControlLoop<'a, R> {
    /// A loop of `controller` on `reference` at `period` (s, > 0; 1e-3 for
    /// the paper's 1 kHz).
    pub fn new(controller: &'a CascadePd, reference: &'a R, period: f64) -> Result<Self> {
        check_positive("dt", period)?;
        Ok(ControlLoop {
            controller,
            reference,
            period,
            next_tick: 0,
            held: ControlOutput::default(),
        })
    }

    /// Control period, s.
    pub fn period(&self) -> f64 {
        self.period
    }

    /// The controller.
    pub fn controller(&self) -> &CascadePd {
        self.controller
    }

    /// The output held since the last control instant.
    pub fn held(&self) -> &ControlOutput {
        &self.held
    }

    /// Forgets the held output: the next call computes anew.
    pub fn reset(&mut self) {
        self.next_tick = 0;
        self.held = ControlOutput::default();
    }

    /// The torques at time `t` (s) for measured drum angles `alpha` (rad)
    /// and rates `alpha_d` (rad/s): recomputed at the first call at or after
    /// each control instant `k * period`, held otherwise.
    ///
    /// Errors: a negative or non-finite time, non-finite measurements, or a
    /// singular A(Q*).
    #[inline]
    pub fn update(
        &mut self,
        t: f64,
        alpha: &PairVector,
        alpha_d: &PairVector,
    ) -> Result<&ControlOutput> {
        if let Some((r, next)) = self.due(t, alpha, alpha_d)? {
            let out = self.controller.compute(&r, alpha, alpha_d)?;
            self.hold(next, out);
        }
        Ok(&self.held)
    }

    /// The first half of [`ControlLoop::update`]: the checks, and when `t`
    /// begins a new control instant, the reference sample there and the
    /// next instant's index (for [`ControlLoop::hold`]); `None` when the
    /// held output stands.
    #[inline]
    pub(crate) fn due(
        &self,
        t: f64,
        alpha: &PairVector,
        alpha_d: &PairVector,
    ) -> Result<Option<(RefSample, u64)>> {
        check_non_negative("t", t)?;
        // Control instant index of t. The tolerance, a millionth of a period,
        // lets t = k * period computed in floating point land on instant k
        // (the rounding of t / period grows with k: about 2e-7 at k = 1e9).
        let k = (t / self.period + 1e-6).floor();
        if k >= self.next_tick as f64 {
            check_all_finite("alpha", alpha.as_slice())?;
            check_all_finite("alpha_d", alpha_d.as_slice())?;
            return Ok(Some((self.reference.sample(t), k as u64 + 1)));
        }
        Ok(None)
    }

    /// The second half of [`ControlLoop::update`]: holds `out`, the
    /// controller's output at the instant [`ControlLoop::due`] reported,
    /// until instant `next`.
    #[inline]
    pub(crate) fn hold(&mut self, next: u64, out: ControlOutput) {
        self.held = out;
        self.next_tick = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::testing::{pd as controller, Wave};
    use crate::Payload;
    use nalgebra::Vector4;
    use nalgebra::{Complex, Matrix4};

    #[test]
    fn config_checks_name_the_field() {
        let field = |c: ControllerConfig| match c.validate().unwrap_err() {
            Error::NonFinite { field, .. }
            | Error::NonPositive { field, .. }
            | Error::Negative { field, .. }
            | Error::InvalidArgument { field, .. } => field,
            e => panic!("{e}"),
        };
        let d = ControllerConfig::default();
        assert_eq!(field(ControllerConfig { kd: Some(0.1), ..d }), "kp");
        let both = |kp, kd| ControllerConfig {
            kp: Some(kp),
            kd: Some(kd),
            ..d
        };
        assert_eq!(field(both(0.0, 0.1)), "kp");
        assert_eq!(field(both(50.0, -0.1)), "kd");
        assert_eq!(field(both(f64::NAN, 0.1)), "kp");
        assert_eq!(
            field(ControllerConfig {
                crossover: f64::INFINITY,
                ..d
            }),
            "crossover"
        );
        assert_eq!(
            field(ControllerConfig {
                phase_margin_deg: 90.0,
                ..d
            }),
            "phase_margin_deg"
        );
        assert!(both(50.0, 0.0).validate().is_ok());
        // Every config that validates builds a controller (gains by eq (26)
        // or given) on the paper robot.
        assert!(CascadePd::new(&Robot::paper(), &d).is_ok());
    }

    /// Open loop (24) of one motor, H(s) = A Kp / (s (s + B + A Kd)).
    fn open_loop(j: f64, nu: f64, kp: f64, kd: f64, w: f64) -> Complex<f64> {
        let (a, b) = (1.0 / j, nu / j);
        let s = Complex::new(0.0, w);
        Complex::new(a * kp, 0.0) / (s * (s + b + a * kd))
    }

    #[test]
    fn table2_gains() {
        let (kp, kd) = tune_cascade_pd(2.6e-4, 2.1e-2, 260.0, 72.0).unwrap();
        assert!((kp - 56.877).abs() < 5e-4, "{kp}");
        assert!((kd - 0.18705).abs() < 5e-6, "{kd}");
        let g = Gains::from_config(&Robot::paper(), &ControllerConfig::default()).unwrap();
        assert_eq!(g.kp, Vector4::repeat(kp));
        assert_eq!(g.kd, Vector4::repeat(kd));
    }

    #[test]
    fn tuned_loop_has_crossover_and_phase_margin() {
        for (j, nu) in [(2.6e-4, 2.1e-2), (1e-3, 0.0), (5e-5, 1e-3)] {
            for (wc, pm) in [(260.0, 72.0), (100.0, 45.0), (500.0, 30.0), (300.0, 85.0)] {
                let Ok((kp, kd)) = tune_cascade_pd(j, nu, wc, pm) else {
                    continue;
                };
                let h = open_loop(j, nu, kp, kd, wc);
                assert!((h.norm() - 1.0).abs() < 1e-12, "|H(j w_c)| = {}", h.norm());
                let pm_measured = std::f64::consts::PI + h.arg();
                assert!(
                    (pm_measured - pm.to_radians()).abs() < 1e-12,
                    "arg {}",
                    h.arg()
                );
                // |H| falls through 1 at w_c: the crossover is unique.
                assert!(open_loop(j, nu, kp, kd, 0.9 * wc).norm() > 1.0);
                assert!(open_loop(j, nu, kp, kd, 1.1 * wc).norm() < 1.0);
            }
        }
        // The Table 2 case must have been among those checked.
        assert!(tune_cascade_pd(2.6e-4, 2.1e-2, 260.0, 72.0).is_ok());
    }

    proptest::proptest! {
        #[test]
        fn tuning_places_crossover_or_reports_negative_kd(
            j in 1e-5f64..1e-2,
            nu in 0.0f64..0.1,
            wc in 10.0f64..3000.0,
            pm in 1.0f64..89.0,
        ) {
            match tune_cascade_pd(j, nu, wc, pm) {
                Ok((kp, kd)) => {
                    proptest::prop_assert!(kp > 0.0 && kd >= 0.0);
                    let h = open_loop(j, nu, kp, kd, wc);
                    proptest::prop_assert!((h.norm() - 1.0).abs() < 1e-9, "|H| = {}", h.norm());
                    let margin = std::f64::consts::PI + h.arg();
                    proptest::prop_assert!((margin - pm.to_radians()).abs() < 1e-9, "margin {}", margin);
                }
                Err(Error::InvalidArgument { field, .. }) => {
                    proptest::prop_assert_eq!(field, "kd");
                    proptest::prop_assert!(wc * j * pm.to_radians().tan() < nu);
                }
                Err(e) => proptest::prop_assert!(false, "unexpected {e:?}"),
            }
        }
    }

    #[test]
    fn tuning_rejects_bad_input() {
        let field = |r: Result<(f64, f64)>| match r {
            Err(Error::InvalidArgument { field, .. })
            | Err(Error::NonPositive { field, .. })
            | Err(Error::NonFinite { field, .. })
            | Err(Error::Negative { field, .. }) => field,
            other => panic!("expected an error, got {other:?}"),
        };
        assert_eq!(
            field(tune_cascade_pd(2.6e-4, 2.1e-2, 260.0, 0.0)),
            "phase_margin_deg"
        );
        assert_eq!(
            field(tune_cascade_pd(2.6e-4, 2.1e-2, 260.0, 90.0)),
            "phase_margin_deg"
        );
        assert_eq!(
            field(tune_cascade_pd(2.6e-4, 2.1e-2, 260.0, f64::NAN)),
            "phase_margin_deg"
        );
        assert_eq!(
            field(tune_cascade_pd(2.6e-4, 2.1e-2, 0.0, 72.0)),
            "crossover"
        );
        assert_eq!(
            field(tune_cascade_pd(2.6e-4, 2.1e-2, f64::INFINITY, 72.0)),
            "crossover"
        );
        assert_eq!(field(tune_cascade_pd(0.0, 2.1e-2, 260.0, 72.0)), "inertia");
        assert_eq!(
            field(tune_cascade_pd(2.6e-4, -1.0, 260.0, 72.0)),
            "friction"
        );
        // w_c J tan(phi_m) = 10 * 2.6e-4 * tan(10 deg) < nu: Kd would be negative.
        assert_eq!(field(tune_cascade_pd(2.6e-4, 2.1e-2, 10.0, 10.0)), "kd");
    }

    #[test]
    fn given_gains() {
        let robot = Robot::paper();
        let cfg = ControllerConfig {
            kp: Some(crate::model::paper::EQ30_KP),
            kd: Some(crate::model::paper::EQ30_KD),
            ..Default::default()
        };
        let c = CascadePd::new(&robot, &cfg).unwrap();
        assert_eq!(c.gains().kp, Vector4::repeat(crate::model::paper::EQ30_KP));
        assert_eq!(c.gains().kd, Vector4::repeat(crate::model::paper::EQ30_KD));
        let only_kp = ControllerConfig { kd: None, ..cfg };
        assert!(matches!(
            CascadePd::new(&robot, &only_kp),
            Err(Error::InvalidArgument { ref field, .. }) if field == "kd"
        ));
        let neg = ControllerConfig {
            kp: Some(-1.0),
            ..cfg
        };
        assert!(matches!(
            CascadePd::new(&robot, &neg),
            Err(Error::NonPositive { ref field, .. }) if field == "kp"
        ));
    }

    #[test]
    fn per_motor_gains_are_checked() {
        let robot = Robot::paper();
        let mut g = Gains::tuned(&robot, 260.0, 72.0).unwrap();
        g.kd[2] = -0.1;
        assert!(matches!(
            CascadePd::with_gains(&robot, g, Feedforward::Paper, Damping::Measured, MassModel::Known),
            Err(Error::Negative { ref field, .. }) if field == "kd[2]"
        ));
        g.kd[2] = 0.0;
        g.kp[0] = f64::NAN;
        assert!(matches!(
            CascadePd::with_gains(&robot, g, Feedforward::Paper, Damping::Measured, MassModel::Known),
            Err(Error::NonFinite { ref field, .. }) if field == "kp[0]"
        ));
    }

    #[test]
    fn paper_feedforward_is_eq_19() {
        // r A(Q*)^-1 (M Q*'' - w_g) with M and w_g written out.
        let robot = Robot::paper();
        let wave = Wave::demo(Payload::point(0.2));
        let c = controller(Feedforward::Paper, Damping::Measured, MassModel::Known);
        for t in [0.0, 0.13, 0.4, 0.77] {
            let r = wave.sample(t);
            let m = robot.mass() + 0.2;
            let mm = Matrix4::from_diagonal(&Vector4::new(m, m, m, robot.inertia_z()));
            let wg = Vector4::new(0.0, 0.0, -m * robot.gravity(), 0.0);
            let tension = robot.structure_matrix(&r.q).try_inverse().unwrap() * (mm * r.qdd - wg);
            let expected = tension * robot.drum_radius()[0];
            assert!((c.feedforward(&r).unwrap() - expected).amax() < 1e-12);
        }
    }

    #[test]
    fn full_feedforward_adds_drum_terms_and_is_inverse_dynamics() {
        let robot = Robot::paper();
        let p = Payload::point(0.15);
        let wave = Wave::demo(p);
        let paper = controller(Feedforward::Paper, Damping::Error, MassModel::Known);
        let full = controller(Feedforward::Full, Damping::Error, MassModel::Known);
        let alpha = |t: f64| robot.motor_angles(&wave.sample(t).q);
        let h = 1e-4;
        for t in [0.1, 0.35, 0.6] {
            let r = wave.sample(t);
            // alpha*' and alpha*'' by central differences of eq (6) along the reference.
            let ad = (alpha(t + h) - alpha(t - h)) / (2.0 * h);
            let add = (alpha(t + h) - alpha(t) * 2.0 + alpha(t - h)) / (h * h);
            let drum = -robot.drum_inertia().component_mul(&add)
                - robot.drum_friction().component_mul(&ad);
            let diff = full.feedforward(&r).unwrap() - paper.feedforward(&r).unwrap();
            assert!(
                drum.amax() > 1e-3,
                "the drum terms must matter here: {drum:?}"
            );
            assert!((diff - drum).amax() < 1e-7, "{diff:?} vs {drum:?}");
            let id = robot.inverse_dynamics(&r.q, &r.qd, &r.qdd, p).unwrap();
            assert!((full.feedforward(&r).unwrap() - id).amax() < 1e-12);
        }
    }

    #[test]
    fn nominal_mass_ignores_the_payload() {
        let wave = Wave::demo(Payload::point(0.25));
        let empty = Wave::demo(Payload::NONE);
        let nominal = controller(Feedforward::Full, Damping::Measured, MassModel::Nominal);
        let known = controller(Feedforward::Full, Damping::Measured, MassModel::Known);
        let r = wave.sample(0.3);
        assert_eq!(
            nominal.feedforward(&r).unwrap(),
            known.feedforward(&empty.sample(0.3)).unwrap()
        );
        assert!((known.feedforward(&r).unwrap() - nominal.feedforward(&r).unwrap()).amin() > 0.01);
    }

    #[test]
    fn pd_signs_and_damping_modes() {
        let robot = Robot::paper();
        let wave = Wave::demo(Payload::NONE);
        let r = wave.sample(0.2);
        let alpha_ref = robot.motor_angles(&r.q);
        let rate_ref = robot.motor_rates(&r.q, &r.qd);
        let measured = controller(Feedforward::Paper, Damping::Measured, MassModel::Known);
        let error = controller(Feedforward::Paper, Damping::Error, MassModel::Known);
        let g = *measured.gains();
        let da = Vector4::new(0.01, -0.02, 0.0, 0.03);
        let rate = rate_ref + Vector4::new(0.5, 0.0, -0.3, 0.1);
        let m = measured.compute(&r, &(alpha_ref + da), &rate).unwrap();
        let e = error.compute(&r, &(alpha_ref + da), &rate).unwrap();
        // Cable paid out beyond the reference (alpha > alpha*) calls for more reel-in torque.
        assert!((m.tau_fb - (g.kp.component_mul(&da) + g.kd.component_mul(&rate))).amax() < 1e-12);
        assert!(
            (e.tau_fb - (g.kp.component_mul(&da) + g.kd.component_mul(&(rate - rate_ref)))).amax()
                < 1e-12
        );
        assert_eq!(m.tau, m.tau_ff + m.tau_fb);
        assert_eq!(m.tau_ff, e.tau_ff);
        assert_eq!(m.alpha_ref, alpha_ref);
        // On the reference, the error-damped controller gives the feedforward alone.
        let on = error.compute(&r, &alpha_ref, &rate_ref).unwrap();
        assert!(on.tau_fb.amax() < 1e-12);
    }

    #[test]
    fn control_loop_holds_between_instants() {
        let robot = Robot::paper();
        let wave = Wave::demo(Payload::NONE);
        let c = controller(Feedforward::Paper, Damping::Measured, MassModel::Known);
        let mut lp = ControlLoop::new(&c, &wave, 1e-3).unwrap();
        let a0 = robot.motor_angles(&wave.sample(0.0).q);
        let z = Vector4::zeros();
        let first = *lp.update(0.0, &a0, &z).unwrap();
        // Within the period: held, whatever the measurement.
        let held = *lp
            .update(0.6e-3, &(a0 * 2.0), &Vector4::repeat(1.0))
            .unwrap();
        assert_eq!(first, held);
        // At the next instant (in floating point, 3 * 1e-3 / 3): recomputed.
        let next = *lp.update(3e-3 / 3.0, &a0, &z).unwrap();
        assert_eq!(next.reference, wave.sample(1e-3));
        assert_ne!(next.tau, first.tau);
        assert!(matches!(
            lp.update(-1.0, &a0, &z),
            Err(Error::Negative { .. })
        ));
        let nan = Vector4::new(0.0, f64::NAN, 0.0, 0.0);
        assert!(matches!(
            lp.update(2e-3, &nan, &z),
            Err(Error::NonFinite { ref field, .. }) if field == "alpha[1]"
        ));
        assert!(ControlLoop::new(&c, &wave, 0.0).is_err());
        // Far into a run the instants k * period still trigger each update
        // (with period 0.7 ms, (k * period) / period rounds below k = 100000002).
        let period = 7e-4;
        let mut late = ControlLoop::new(&c, &wave, period).unwrap();
        for k in [100_000_000u64, 100_000_001, 100_000_002, 100_000_003] {
            let a = a0 * (k % 7) as f64;
            let tau = late.update(k as f64 * period, &a, &z).unwrap().tau;
            assert_eq!(
                tau,
                c.compute(&wave.sample(k as f64 * period), &a, &z)
                    .unwrap()
                    .tau
            );
        }
    }
}
