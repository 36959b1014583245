//! Rule `taut`: the shortest time law whose closed-loop tensions stay above
//! `tension_min`.
//!
//! The time-optimal law ([`super::optimal`]) puts the reference tensions on
//! their bound, and the tracking loop turns each jump of `s''` into a
//! tension transient below it. Rule `taut` removes the transients with two
//! knobs, chosen per segment:
//! - a **tension floor** that follows the static tension: pair `i` keeps
//!   `T_i >= max(tension_min, min(T_static_i - TAUT_OFFSET, tension_min + cap))`
//!   for `cap` in [`TAUT_CAPS`], so the reference keeps a margin where the
//!   static tension allows it;
//! - a **smoothing window** `w` in [`TAUT_WINDOWS`]: `s(t)` is the moving
//!   average of the optimal law over `w`, which bounds the jerk (`s''` is
//!   continuous and changes by at most its jump over `w`).
//!
//! Every pair `(cap, w)` has a known duration (the optimal duration under
//! the floor, plus `w`). The candidates are tried shortest first; each is
//! simulated in closed loop with the given controller on the rigid plant,
//! from rest at the segment's start, over the segment and
//! [`TAUT_SETTLE`] s of holding after it. The first whose lowest pair
//! tension exceeds `tension_min + TAUT_CLEARANCE` is the segment's law.
//! A whole plan is then simulated; a segment that dips to `tension_min` or
//! below there moves on to its next passing candidate, until the whole
//! plan passes ([`verify_plan`]).

use crate::control::CascadePd;
use crate::error::{Error, Result};
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, DOF};
use crate::reference::{RefSample, Reference};
use crate::sim::{simulate, SimOptions};

use super::optimal::{optimal_profile, OptimalBounds, Profile};
use super::{Plan, PlannerOptions, Segment};

/// Floor caps above `tension_min`, N.
pub const TAUT_CAPS: [f64; 9] = [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0];

/// How far the floor stays below the static tension, N.
pub const TAUT_OFFSET: f64 = 0.25;

/// Smoothing windows, s.
pub const TAUT_WINDOWS: [f64; 10] = [0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.13, 0.16, 0.2, 0.25];

/// Holding time simulated after a segment in its own check, s.
pub const TAUT_SETTLE: f64 = 0.3;

/// Margin a segment's own check asks above `tension_min`, N, so that the
/// joined plan (which starts each segment with the previous one's residual
/// error) keeps the bound too.
pub const TAUT_CLEARANCE: f64 = 0.05;

/// Rounds of the whole-plan check before rule `taut` gives up.
pub const TAUT_PLAN_ROUNDS: usize = 12;

/// What rule `taut` chose for a segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TautChoice {
    /// Floor cap above `tension_min`, N.
    pub floor_cap: f64,
    /// Smoothing window, s.
    pub window: f64,
    /// Lowest closed-loop pair tension of the segment alone, from rest, N.
    pub closed_loop_min: f64,
    /// Duration of the pure optimum (no floor, no smoothing), s.
    pub optimal_duration: f64,
    /// Rank of the choice among the candidates, shortest first.
    pub(crate) rank: usize,
}

/// A reference held at its end pose for `pad` s more.
struct Padded<'a> {
    inner: &'a Plan,
    pad: f64,
}

impl Reference for Padded<'_> {
    fn duration(&self) -> f64 {
        self.inner.duration() + self.pad
    }
    fn sample(&self, t: f64) -> RefSample {
        self.inner.sample(t)
    }
    fn segments(&self) -> usize {
        Reference::segments(self.inner)
    }
}

/// The simulation options of every closed-loop check: the defaults, no log.
fn check_options() -> SimOptions {
    SimOptions {
        keep_log: false,
        ..Default::default()
    }
}

/// The lowest closed-loop pair tension of `seg` alone, from rest, N.
fn closed_loop_min(robot: &Robot, seg: &Segment, controller: &CascadePd) -> Result<f64> {
    let plan = Plan::new(vec![seg.clone()], None)?;
    let padded = Padded {
        inner: &plan,
        pad: TAUT_SETTLE,
    };
    let run = simulate(robot, &padded, controller, &check_options(), None)?;
    Ok(run.summary.overall.min_tension.unwrap_or(f64::INFINITY))
}

/// The candidates of a segment, shortest first: `(duration, cap index, window)`.
struct Candidates {
    profiles: Vec<Profile>,
    order: Vec<(f64, usize, f64)>,
}

fn candidates(robot: &Robot, seg: &Segment, opts: &PlannerOptions) -> Result<Candidates> {
    let tmin = opts.tension_min;
    let mut profiles = Vec::with_capacity(TAUT_CAPS.len());
    for cap in TAUT_CAPS {
        let floor = move |_: usize, c: &PairVector| {
            c.map(|ci| (ci - TAUT_OFFSET).min(tmin + cap).max(tmin))
        };
        profiles.push(optimal_profile(
            robot,
            &seg.path,
            seg.payload,
            opts.samples,
            &OptimalBounds::of(opts, &floor),
        )?);
    }
    let mut order: Vec<(f64, usize, f64)> = profiles
        .iter()
        .enumerate()
        .flat_map(|(k, p)| TAUT_WINDOWS.map(|w| (p.duration() + w, k, w)))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    Ok(Candidates { profiles, order })
}

/// The first candidate from rank `from` on whose own closed-loop check
/// passes: its law and choice. Errors with the best minimum reached.
fn search(
    robot: &Robot,
    seg: &Segment,
    opts: &PlannerOptions,
    controller: &CascadePd,
    from: usize,
) -> Result<(Profile, TautChoice)> {
    let c = candidates(robot, seg, opts)?;
    let mut best = (f64::NEG_INFINITY, 0.0, 0.0);
    for (rank, &(duration, k, w)) in c.order.iter().enumerate().skip(from) {
        if duration > opts.max_duration {
            break;
        }
        let prof = c.profiles[k].smoothed(w);
        let mut trial = seg.clone();
        trial.duration = prof.duration();
        trial.profile = Some(std::sync::Arc::new(prof.clone()));
        let m = closed_loop_min(robot, &trial, controller)?;
        if m > opts.tension_min + TAUT_CLEARANCE {
            return Ok((
                prof,
                TautChoice {
                    floor_cap: TAUT_CAPS[k],
                    window: w,
                    closed_loop_min: m,
                    optimal_duration: c.profiles[0].duration(),
                    rank,
                },
            ));
        }
        if m > best.0 {
            best = (m, TAUT_CAPS[k], w);
        }
    }
    Err(Error::invalid(
        "planner.tension_min",
        opts.tension_min,
        format!(
            "rule `taut` cannot keep the closed-loop tensions above it on the segment from {:?} to {:?}: the best minimum reached is {:.4} N (floor cap {} N, window {} s)",
            <[f64; DOF]>::from(seg.path.a),
            <[f64; DOF]>::from(seg.path.b),
            best.0,
            best.1,
            best.2
        ),
    ))
}

/// Rule `taut` on one segment: its law and what was chosen.
pub(super) fn taut_profile(
    robot: &Robot,
    seg: &Segment,
    opts: &PlannerOptions,
    controller: &CascadePd,
) -> Result<(Profile, TautChoice)> {
    search(robot, seg, opts, controller, 0)
}

/// The lowest closed-loop pair tension of the whole plan and per segment, N.
fn plan_minimum(robot: &Robot, plan: &Plan, controller: &CascadePd) -> Result<(f64, Vec<f64>)> {
    let padded = Padded {
        inner: plan,
        pad: TAUT_SETTLE,
    };
    let run = simulate(robot, &padded, controller, &check_options(), None)?;
    let per: Vec<f64> = run
        .summary
        .segments
        .iter()
        .map(|s| s.min_tension.unwrap_or(f64::INFINITY))
        .collect();
    Ok((
        run.summary.overall.min_tension.unwrap_or(f64::INFINITY),
        per,
    ))
}

/// Checks a plan of rule-`taut` segments in closed loop, as a whole, and
/// moves each segment that dips to `tension_min` or below on to its next
/// passing candidate, until the whole plan passes. Returns the plan with
/// its verified closed-loop minimum ([`Plan::verified_min_tension`]).
///
/// Errors: a segment without candidates left, or [`TAUT_PLAN_ROUNDS`]
/// rounds without a passing plan, naming the best minimum reached.
pub fn verify_plan(
    robot: &Robot,
    mut plan: Plan,
    opts: &PlannerOptions,
    controller: &CascadePd,
) -> Result<Plan> {
    let mut best = f64::NEG_INFINITY;
    for _ in 0..TAUT_PLAN_ROUNDS {
        let (min, per) = plan_minimum(robot, &plan, controller)?;
        best = best.max(min);
        if min > opts.tension_min {
            plan.verified_min = Some(min);
            plan.verified_plant = Some(super::Verify::Rigid);
            return Ok(plan);
        }
        let mut segments = plan.segments.clone();
        for (k, &m) in per.iter().enumerate() {
            if m > opts.tension_min {
                continue;
            }
            let seg = &segments[k];
            let from = seg.taut.map_or(0, |c| c.rank + 1);
            let (prof, choice) = search(robot, seg, opts, controller, from)?;
            let mut next = seg.clone();
            next.taut = Some(choice);
            segments[k] = next.with_profile(prof, opts)?;
        }
        plan = Plan::new(segments, Some(plan.names.clone()))?;
    }
    Err(Error::invalid(
        "planner.tension_min",
        opts.tension_min,
        format!(
            "rule `taut` found no plan whose closed-loop tensions stay above it in {TAUT_PLAN_ROUNDS} rounds: the best minimum reached is {best:.4} N"
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Gains;
    use crate::trajectory::testing::*;
    use crate::{Damping, DurationRule, Feedforward, MassModel};

    #[test]
    fn taut_segment_is_verified_in_closed_loop_and_beats_the_slack_optimum() {
        let robot = Robot::paper();
        let gains = Gains::tuned(&robot, 260.0, 72.0).unwrap();
        let pd = CascadePd::with_gains(
            &robot,
            gains,
            Feedforward::Paper,
            Damping::Error,
            MassModel::Known,
        )
        .unwrap();
        let a = v(0.6, 0.6, 0.6, 0.0);
        let b = v(0.38, 0.63, 0.25, 8f64.to_radians());
        let o = PlannerOptions {
            rule: DurationRule::Taut,
            tension_min: 0.0,
            samples: 300,
            ..opts()
        };
        let seg = Segment::plan_with(&robot, &a, &b, Payload::NONE, &o, Some(&pd)).unwrap();
        let choice = *seg.taut_choice().unwrap();
        // The reported minimum is that of an independent closed-loop run.
        let again = closed_loop_min(&robot, &seg, &pd).unwrap();
        assert_eq!(again, choice.closed_loop_min);
        assert!(again > TAUT_CLEARANCE);
        // Not shorter than the pure optimum, and each shorter candidate fails.
        let opt = Segment::plan(
            &robot,
            &a,
            &b,
            Payload::NONE,
            &PlannerOptions {
                rule: DurationRule::Optimal,
                ..o
            },
        )
        .unwrap();
        assert!((opt.duration() - choice.optimal_duration).abs() < 1e-12);
        assert!(seg.duration() >= opt.duration());
        let c = candidates(&robot, &seg, &o).unwrap();
        for &(d, k, w) in &c.order[..choice.rank] {
            let mut trial = seg.clone();
            let prof = c.profiles[k].smoothed(w);
            trial.duration = d;
            trial.profile = Some(std::sync::Arc::new(prof));
            assert!(closed_loop_min(&robot, &trial, &pd).unwrap() <= TAUT_CLEARANCE);
        }
        // A bound no candidate meets is an error with the best minimum.
        let hard = PlannerOptions {
            tension_min: 0.9,
            ..o
        };
        let text = Segment::plan_with(&robot, &a, &b, Payload::NONE, &hard, Some(&pd))
            .unwrap_err()
            .to_string();
        assert!(
            text.contains("planner.tension_min") && text.contains("best minimum reached"),
            "{text}"
        );
    }
}
