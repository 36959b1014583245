//! Feedforward + cascade PD control (section 3 of the paper, signs corrected
//! as in MODEL.md).
//!
//! This file starts with the controller's configuration, shared by the
//! scenario files and the simulator.

use serde::{Deserialize, Serialize};

/// Which feedforward term the controller adds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Damping {
    /// On the measured drum rate, `+ Kd alpha'` (the paper's cascade PD).
    #[default]
    Measured,
    /// On the rate error, `- Kd (alpha*' - alpha')`.
    Error,
}

/// The controller's model of the moving mass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
