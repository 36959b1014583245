//! The options of the pick-and-place planner: one schema (serde) for
//! files, Python keywords and the CLI.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_non_negative, check_positive, Error, Result};

use super::shaper::ShaperKind;
use super::TimeLaw;

/// Where a plan is verified in closed loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Verify {
    /// Not verified (rule `taut` always verifies on the rigid plant).
    #[default]
    None,
    /// Rule `level`: each candidate segment, then the whole plan, in closed
    /// loop on the rigid plant; every pair tension stays `>= verify_min`.
    Rigid,
    /// Rule `level`: each candidate segment, then the whole plan, in closed
    /// loop on the elastic plant of the robot (its cables); every one of
    /// the eight cable tensions stays `>= verify_min` (`trajectory::verify`).
    Elastic,
}

/// How a segment's duration is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum DurationRule {
    /// The paper's: the shortest time for which the reference Z
    /// acceleration stays `>= az_min`.
    #[default]
    Az,
    /// The shortest time for which every pair tension of the planned
    /// motion (inverse dynamics with the payload) stays `>= tension_min`.
    Tension,
    /// The time-optimal time law along the path (TOPP-RA): every reference
    /// pair tension stays in `[tension_min, tension_max]` (and every drum
    /// torque within `torque_max`) at the `samples + 1` grid points of `s`.
    /// `time_law` is not used.
    Optimal,
    /// The shortest plan whose closed-loop tensions, simulated with the
    /// given controller on the rigid plant, stay above `tension_min`: the
    /// optimal law with a tension floor and a smoothing window chosen per
    /// segment (see `trajectory::taut`).
    Taut,
    /// The time-optimal law of rule `optimal` (TOPP-RA) under the eight
    /// cable tensions of the rigid 6-DOF level motion instead of the four
    /// pair tensions: the drum-given split `S(Q) w` of the wrench `w = (m
    /// (a + g e_z); I_z delta'' e_z)` stays in `[tension_min,
    /// tension_max]` at the `samples + 1` grid points of `s`, and every
    /// drum torque within `torque_max`. `time_law` is not used.
    Level,
}

/// Options of the pick-and-place planner.
///
/// ```
/// let o: cspr_core::trajectory::PlannerOptions = toml::from_str("h0 = 0.05\ntime_law = \"quintic\"").unwrap();
/// assert_eq!(o.h0, 0.05);
/// assert_eq!(o.b1, 0.1);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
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
    /// Lowest pair tension allowed by rules `tension`, `optimal` and
    /// `taut`, and lowest cable tension of the level motion allowed by
    /// rule `level`, N. Default 0.
    pub tension_min: f64,
    /// Durations are multiples of this, s. Default 1e-3.
    pub grid: f64,
    /// A candidate duration is checked at `samples + 1` equally spaced
    /// times of the segment (the same fractions `t / T` for every
    /// candidate), and so is the feasibility report. Default 1000.
    pub samples: usize,
    /// Longest duration tried, s; planning fails beyond. Default 60, at
    /// most [`MAX_DURATION`].
    pub max_duration: f64,
    /// Highest pair tension allowed by rules `optimal` and `taut` (highest
    /// cable tension of the level motion for rule `level`), N.
    /// Default [`DEFAULT_TENSION_MAX`]. Rules `optimal`, `taut` and `level`
    /// need it or `torque_max`: with neither, stopping at the end of a downward
    /// move takes no time (an unbounded upward pull), and the optimum
    /// depends on the grid.
    pub tension_max: Option<f64>,
    /// Highest drum torque magnitude `|tau_i|` allowed by rules `optimal`,
    /// `taut` and `level`, N m, with the drum inertia and friction terms included.
    /// Default none (unbounded).
    pub torque_max: Option<f64>,
    /// Input shaper of the time law of rules `optimal` and `level`
    /// (`none`, `zv`, `zvd`, `ei`), at the lowest drum-visible natural
    /// frequency along each segment (`trajectory::shaper`). Default `none`.
    pub shaper: ShaperKind,
    /// Closed-loop verification of rule `level` (`none`, `rigid`,
    /// `elastic`; `trajectory::verify`). Default `none`.
    pub verify: Verify,
    /// Lowest closed-loop tension the verification accepts, N (a cable on
    /// the elastic plant, a pair on the rigid one; >= 0). Default 0.05.
    pub verify_min: f64,
}

/// Default `tension_max` of the time-optimal rules, N (the paper gives
/// none; about twice the highest static tension of its scenario).
pub const DEFAULT_TENSION_MAX: f64 = 20.0;

/// Default `verify_min`, N.
pub const DEFAULT_VERIFY_MIN: f64 = 0.05;

/// Smallest `grid`, s: below it the duration count `max_duration / grid`
/// loses integer precision and the search its bound.
pub const MIN_GRID: f64 = 1e-9;

/// Largest `samples`: each candidate duration is checked at `samples + 1` times.
pub const MAX_SAMPLES: usize = 100_000;

/// Largest `max_duration`, s (one day).
pub const MAX_DURATION: f64 = 86_400.0;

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
            tension_max: Some(DEFAULT_TENSION_MAX),
            torque_max: None,
            shaper: ShaperKind::None,
            verify: Verify::None,
            verify_min: DEFAULT_VERIFY_MIN,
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
        if let Some(t) = self.tension_max {
            if check_finite("planner.tension_max", t)? < self.tension_min {
                return Err(Error::invalid(
                    "planner.tension_min",
                    self.tension_min,
                    format!("must be <= planner.tension_max = {t}"),
                ));
            }
        }
        if let Some(t) = self.torque_max {
            check_positive("planner.torque_max", t)?;
        }
        if matches!(
            self.rule,
            DurationRule::Optimal | DurationRule::Taut | DurationRule::Level
        ) && self.tension_max.is_none()
            && self.torque_max.is_none()
        {
            return Err(Error::invalid(
                "planner.tension_max",
                "None",
                "rules `optimal`, `taut` and `level` need tension_max or torque_max: without an upper bound a downward move stops in no time",
            ));
        }
        check_non_negative("planner.verify_min", self.verify_min)?;
        if self.shaper != ShaperKind::None
            && !matches!(self.rule, DurationRule::Optimal | DurationRule::Level)
        {
            return Err(Error::invalid(
                "planner.shaper",
                serde_json::to_string(&self.shaper).unwrap_or_default(),
                format!(
                    "shapes the time-optimal law of rules `optimal` and `level`, not rule `{}`",
                    serde_json::to_string(&self.rule)
                        .unwrap_or_default()
                        .trim_matches('"')
                ),
            ));
        }
        if self.verify != Verify::None && self.rule != DurationRule::Level {
            return Err(Error::invalid(
                "planner.verify",
                serde_json::to_string(&self.verify).unwrap_or_default(),
                format!(
                    "verifies rule `level`, not rule `{}` (rule `taut` always verifies on the rigid plant)",
                    serde_json::to_string(&self.rule).unwrap_or_default().trim_matches('"')
                ),
            ));
        }
        if check_positive("planner.grid", self.grid)? < MIN_GRID {
            return Err(Error::invalid(
                "planner.grid",
                self.grid,
                format!("must be >= {MIN_GRID} s"),
            ));
        }
        if !(2..=MAX_SAMPLES).contains(&self.samples) {
            return Err(Error::invalid(
                "planner.samples",
                self.samples,
                format!("must be in [2, {MAX_SAMPLES}]"),
            ));
        }
        if check_positive("planner.max_duration", self.max_duration)? > MAX_DURATION {
            return Err(Error::invalid(
                "planner.max_duration",
                self.max_duration,
                format!("must be <= {MAX_DURATION} s"),
            ));
        }
        if self.max_duration < self.grid {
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
        let o: PlannerOptions =
            toml::from_str("rule = \"optimal\"\ntension_max = 20.0\ntorque_max = 2.0").unwrap();
        assert_eq!(
            (o.rule, o.tension_max, o.torque_max),
            (DurationRule::Optimal, Some(20.0), Some(2.0))
        );
        // One schema: JSON round trip.
        let back: PlannerOptions =
            serde_json::from_str(&serde_json::to_string(&o).unwrap()).unwrap();
        assert_eq!(back, o);
        let o: PlannerOptions =
            toml::from_str("rule = \"level\"\nshaper = \"zvd\"\nverify = \"elastic\"").unwrap();
        assert_eq!(
            (o.shaper, o.verify, o.verify_min),
            (ShaperKind::Zvd, Verify::Elastic, 0.05)
        );
        o.validate().unwrap();
        for bad in ["shaper = \"zvdd\"", "verify = \"yes\""] {
            let e = toml::from_str::<PlannerOptions>(bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains("unknown variant"), "{e}");
        }
    }

    #[test]
    fn work_bounds_are_documented_errors() {
        let o = PlannerOptions::default();
        for (bad, name) in [
            (PlannerOptions { grid: 1e-200, ..o }, "planner.grid"),
            (PlannerOptions { grid: 1e-20, ..o }, "planner.grid"),
            (
                PlannerOptions {
                    samples: MAX_SAMPLES + 1,
                    ..o
                },
                "planner.samples",
            ),
            (
                PlannerOptions {
                    max_duration: 1e9,
                    ..o
                },
                "planner.max_duration",
            ),
            (
                PlannerOptions {
                    tension_min: 2.0,
                    tension_max: Some(1.0),
                    ..o
                },
                "planner.tension_min",
            ),
            (
                PlannerOptions {
                    tension_max: Some(f64::NAN),
                    ..o
                },
                "planner.tension_max",
            ),
            (
                PlannerOptions {
                    torque_max: Some(0.0),
                    ..o
                },
                "planner.torque_max",
            ),
            (
                PlannerOptions {
                    verify_min: -0.1,
                    ..o
                },
                "planner.verify_min",
            ),
            (
                PlannerOptions {
                    shaper: ShaperKind::Zvd,
                    ..o
                },
                "planner.shaper",
            ),
            (
                PlannerOptions {
                    verify: Verify::Elastic,
                    rule: DurationRule::Taut,
                    ..o
                },
                "planner.verify",
            ),
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
        PlannerOptions {
            grid: MIN_GRID,
            samples: MAX_SAMPLES,
            ..o
        }
        .validate()
        .unwrap();
    }
}
