//! The options of the pick-and-place planner: one schema (serde) for
//! files, Python keywords and the CLI.

use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_non_negative, check_positive, Error, Result};

use super::TimeLaw;

/// How a segment's duration is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DurationRule {
    /// The paper's: the shortest time for which the reference Z
    /// acceleration stays `>= az_min`.
    #[default]
    Az,
    /// The shortest time for which every pair tension of the planned
    /// motion (inverse dynamics with the payload) stays `>= tension_min`.
    Tension,
}

/// Options of the pick-and-place planner.
///
/// ```
/// let o: cspr_core::trajectory::PlannerOptions = toml::from_str("h0 = 0.05\ntime_law = \"quintic\"").unwrap();
/// assert_eq!(o.h0, 0.05);
/// assert_eq!(o.b1, 0.1);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerOptions {
    /// Minimum vertical rise above `a` before the first blend, m. Default 0.1.
    pub h0: f64,
    /// Minimum vertical descent to `b` after the second blend, m. Default 0.1.
    pub h1: f64,
    /// Horizontal extent of the first blend, m. Default 0.1.
    pub b0: f64,
    /// Height of both blends, m. Default 0.1.
    pub b1: f64,
    /// Horizontal extent of the second blend, m. Default 0.1.
    pub b2: f64,
    /// Time law. Default `cubic`.
    pub time_law: TimeLaw,
    /// Duration rule. Default `az`.
    pub rule: DurationRule,
    /// Lowest reference Z acceleration allowed by rule `az`, m/s^2 (< 0). Default -0.8 * 9.81.
    pub az_min: f64,
    /// Lowest pair tension allowed by rule `tension`, N. Default 0.
    pub tension_min: f64,
    /// Durations are multiples of this, s. Default 1e-3.
    pub grid: f64,
    /// A candidate duration is checked at `samples + 1` equally spaced
    /// times of the segment (the same fractions `t / T` for every
    /// candidate), and so is the feasibility report. Default 1000.
    pub samples: usize,
    /// Longest duration tried, s; planning fails beyond. Default 60.
    pub max_duration: f64,
}

impl Default for PlannerOptions {
    fn default() -> Self {
        PlannerOptions {
            h0: 0.1,
            h1: 0.1,
            b0: 0.1,
            b1: 0.1,
            b2: 0.1,
            time_law: TimeLaw::Cubic,
            rule: DurationRule::Az,
            az_min: -0.8 * 9.81,
            tension_min: 0.0,
            grid: 1e-3,
            samples: 1000,
            max_duration: 60.0,
        }
    }
}

impl PlannerOptions {
    /// Checks every option; errors name the option as `planner.<name>`.
    pub fn validate(&self) -> Result<()> {
        check_non_negative("planner.h0", self.h0)?;
        check_non_negative("planner.h1", self.h1)?;
        check_positive("planner.b0", self.b0)?;
        check_positive("planner.b1", self.b1)?;
        check_positive("planner.b2", self.b2)?;
        if check_finite("planner.az_min", self.az_min)? >= 0.0 {
            return Err(Error::invalid(
                "planner.az_min",
                self.az_min,
                "must be < 0 (a motion that starts and ends at rest decelerates)",
            ));
        }
        check_finite("planner.tension_min", self.tension_min)?;
        check_positive("planner.grid", self.grid)?;
        if self.samples < 2 {
            return Err(Error::invalid(
                "planner.samples",
                self.samples,
                "must be >= 2",
            ));
        }
        if check_positive("planner.max_duration", self.max_duration)? < self.grid {
            return Err(Error::invalid(
                "planner.max_duration",
                self.max_duration,
                format!("must be >= planner.grid = {}", self.grid),
            ));
        }
        Ok(())
    }
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_parse_with_defaults_and_reject_unknown_keys() {
        let o: PlannerOptions = toml::from_str("rule = \"tension\"\ntension_min = 0.5").unwrap();
        assert_eq!(o.rule, DurationRule::Tension);
        assert_eq!(o.az_min, -0.8 * 9.81);
        assert!(toml::from_str::<PlannerOptions>("h3 = 0.1").is_err());
        assert!(toml::from_str::<PlannerOptions>("time_law = \"linear\"").is_err());
    }
}
