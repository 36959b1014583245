//! The options of a run: control period, substeps, slack policy.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::error::{check_all_finite, check_non_negative, check_positive, Error, Result};
use crate::integrate::State;

/// Default control period, s (the paper's 1 kHz).
pub const DEFAULT_DT: f64 = 1e-3;

/// Default number of RK4 substeps per control period, from the convergence
/// study in `examples/substeps.rs` (docs/substeps.md).
pub const DEFAULT_SUBSTEPS: usize = 1;

/// What a run does when a pair goes slack.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum OnSlack {
    /// Go on, recording every slack interval.
    #[default]
    Flag,
    /// Stop at the first slack substep, returning its time and pair.
    Stop,
}

/// Options of [`simulate`](crate::sim::simulate). The serde form (the options a user sets by
/// name) leaves out `initial` and `keep_log`, which the caller sets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SimOptions {
    /// Control period, s (> 0). Default 1e-3 ([`DEFAULT_DT`]).
    pub dt: f64,
    /// RK4 substeps per control period (>= 1). Default 1 ([`DEFAULT_SUBSTEPS`],
    /// from the convergence study).
    pub substeps: usize,
    /// What a run does when a pair goes slack: `flag` (record every slack
    /// interval and go on) or `stop` (at the first slack substep). Default `flag`.
    pub on_slack: OnSlack,
    /// A pair is slack when its tension is at or below this, N (>= 0). Default 0.
    pub slack_threshold: f64,
    /// Initial plant state (m, rad, m/s, rad/s). Default `None`: at rest on
    /// the first reference pose.
    #[serde(skip)]
    pub initial: Option<State>,
    /// Whether to keep the per-step [`Log`](crate::sim::Log). Default `true`.
    #[serde(skip)]
    pub keep_log: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            dt: DEFAULT_DT,
            substeps: DEFAULT_SUBSTEPS,
            on_slack: OnSlack::Flag,
            slack_threshold: 0.0,
            initial: None,
            keep_log: true,
        }
    }
}

impl SimOptions {
    /// Checks the options: `dt` finite and > 0, `substeps` >= 1,
    /// `slack_threshold` finite and >= 0, a finite initial state.
    pub fn validate(&self) -> Result<()> {
        check_positive("dt", self.dt)?;
        if self.substeps == 0 {
            return Err(Error::invalid("substeps", 0, "must be >= 1"));
        }
        crate::error::check_at_most(
            "substeps",
            self.substeps,
            crate::limits::MAX_SUBSTEPS,
            "substeps per control period",
        )?;
        check_non_negative("slack_threshold", self.slack_threshold)?;
        if let Some(x) = &self.initial {
            check_all_finite("initial.q", x.q.as_slice())?;
            check_all_finite("initial.qd", x.qd.as_slice())?;
        }
        Ok(())
    }
}
