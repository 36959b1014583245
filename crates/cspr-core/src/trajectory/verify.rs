//! Closed-loop verification of rule `level` (`planner.verify`).
//!
//! Rule `level` bounds the eight cable tensions of the rigid level motion
//! along the reference; the closed loop on the elastic plant (the cables
//! stretch, the platform rolls and pitches, the payload step rings the
//! cables) can still dip below. With `verify = "elastic"` (or `"rigid"`)
//! each segment is given the shortest candidate law whose closed-loop run
//! keeps every cable (every pair on the rigid plant) at or above
//! `verify_min`, and then the whole plan is run and checked.
//!
//! **Candidates.** The time-optimal law of rule `level` (TOPP-RA under the
//! cable floor `tension_min`), slowed down uniformly by each factor of
//! [`STRETCHES`] and then shaped by `planner.shaper`
//! ([`super::shaper`], at the lowest drum-visible frequency of the
//! segment): duration `c T_opt + shaper length`, tried in that (ascending)
//! order. Slowing down keeps the rigid bounds (each tension moves toward
//! the static one, `T_static + T_dyn / c^2`).
//!
//! **Segment check.** The segment alone, in closed loop with the given
//! controller, from rest at the elastic equilibrium of its start holding
//! the *previous* payload (the one carried before; empty for a segment
//! planned alone, [`super::Segment::plan_with`]), so that a pick-up (or a
//! release) is a step at the segment's start, as in the paper; then
//! [`VERIFY_SETTLE`] s of holding. It passes when the lowest tension is
//! `>= verify_min + VERIFY_CLEARANCE`. A run in which an attachment
//! leaves the frame fails.
//!
//! **Plan check.** The whole plan plus [`VERIFY_SETTLE`] s. A segment whose
//! lowest tension there is below `verify_min` moves on to its next passing
//! candidate, until the whole plan passes ([`VERIFY_ROUNDS`] rounds at
//! most). A segment without a passing candidate, or a plan that does not
//! pass, is an error ([`Error::InvalidArgument`] on `planner.verify_min`)
//! that names the segment and the lowest tension measured, never a plan
//! that goes slack.
//!
//! Runs: [`SimOptions`] defaults (1 ms period) with [`ELASTIC_SUBSTEPS`]
//! RK4 substeps on the elastic plant, one on the rigid plant.

use crate::control::CascadePd;
use crate::dynamics::Payload;
use crate::error::{Error, Result};
use crate::model::robot::Robot;
use crate::model::sizes::{CABLES, DOF};
use crate::reference::{RefSample, Reference};
use crate::sim::elastic::simulate_elastic;
use crate::sim::{simulate, SimOptions};

use super::optimal::Profile;
use super::options::Verify;
use super::{Plan, PlannerOptions, Segment};

/// Uniform slow-down factors of the candidates, ascending.
pub const STRETCHES: [f64; 16] = [
    1.0, 1.05, 1.1, 1.15, 1.2, 1.25, 1.3, 1.4, 1.5, 1.6, 1.75, 2.0, 2.25, 2.5, 3.0, 4.0,
];

/// Holding time simulated after a segment (and after the plan), s.
pub const VERIFY_SETTLE: f64 = 0.3;

/// Margin a segment's own check asks above `verify_min`, N, so that the
/// joined plan (each segment starting with the previous one's residual
/// vibration) keeps the bound too.
pub const VERIFY_CLEARANCE: f64 = 0.02;

/// Rounds of the whole-plan check before the verification gives up.
pub const VERIFY_ROUNDS: usize = 12;

/// RK4 substeps per control period of the elastic runs.
pub const ELASTIC_SUBSTEPS: usize = 10;

/// What the verification chose for a segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelChoice {
    /// The plant it was verified on.
    pub plant: Verify,
    /// Uniform slow-down factor of the time-optimal law.
    pub stretch: f64,
    /// Lowest closed-loop tension of the segment alone (with the payload
    /// step at its start), N: a cable on the elastic plant, a pair on the
    /// rigid one.
    pub closed_loop_min: f64,
    /// Duration of the unverified law (slow-down 1, shaped), s.
    pub unverified_duration: f64,
    /// Rank of the choice among the candidates.
    pub(crate) rank: usize,
}

/// A plan with the rest pose of its start held with `before` for `pre`
/// s, then the plan, then its end held for `pad` s.
struct Framed<'a> {
    inner: &'a Plan,
    before: Payload,
    pre: f64,
    pad: f64,
}

impl Reference for Framed<'_> {
    fn duration(&self) -> f64 {
        self.pre + self.inner.duration() + self.pad
    }
    fn sample(&self, t: f64) -> RefSample {
        if t < self.pre {
            let mut r = self.inner.sample(0.0);
            r.payload = self.before;
            return r;
        }
        self.inner.sample(t - self.pre)
    }
    fn segments(&self) -> usize {
        Reference::segments(self.inner)
    }
}

/// The lowest closed-loop tension of `reference`, overall and per segment
/// (`segments` entries), N: cables on the elastic plant, pairs on the rigid
/// one. An attachment leaving the frame gives `-inf` (a failed check).
fn measure(
    robot: &Robot,
    reference: &Framed<'_>,
    controller: &CascadePd,
    plant: Verify,
    segments: usize,
) -> Result<(f64, Vec<f64>)> {
    let mut per = vec![f64::INFINITY; segments];
    match plant {
        Verify::Elastic => {
            let o = SimOptions {
                substeps: ELASTIC_SUBSTEPS,
                keep_log: true,
                ..Default::default()
            };
            let run = match simulate_elastic(robot, reference, controller, &o, None) {
                Ok(run) => run,
                Err(Error::CableLeftFrame { .. }) => {
                    return Ok((f64::NEG_INFINITY, vec![f64::NEG_INFINITY; segments]))
                }
                Err(e) => return Err(e),
            };
            let (log, el) = match (run.result.log.as_ref(), run.log.as_ref()) {
                (Some(l), Some(e)) => (l, e),
                _ => unreachable!("the log is kept"),
            };
            for (k, &seg) in log.segment.iter().enumerate() {
                let row = &el.cable_tension[CABLES * k..CABLES * (k + 1)];
                let low = row.iter().copied().fold(f64::INFINITY, f64::min);
                let p = &mut per[seg.min(segments - 1)];
                *p = p.min(low);
            }
        }
        Verify::Rigid | Verify::None => {
            let o = SimOptions {
                keep_log: false,
                ..Default::default()
            };
            let run = simulate(robot, reference, controller, &o, None)?;
            for (p, s) in per.iter_mut().zip(&run.summary.segments) {
                *p = s.min_tension.unwrap_or(f64::INFINITY);
            }
        }
    }
    let min = per.iter().copied().fold(f64::INFINITY, f64::min);
    Ok((min, per))
}

/// The lowest closed-loop tension of `seg` alone, N, after a step from
/// `before` to its payload at its start.
fn segment_min(
    robot: &Robot,
    seg: &Segment,
    before: Payload,
    controller: &CascadePd,
    plant: Verify,
) -> Result<f64> {
    let plan = Plan::new(vec![seg.clone()], None)?;
    let framed = Framed {
        inner: &plan,
        before,
        // One control period with the previous payload: the plant settles
        // on it, and the step comes at the segment's start.
        pre: SimOptions::default().dt,
        pad: VERIFY_SETTLE,
    };
    Ok(measure(robot, &framed, controller, plant, 1)?.0)
}

/// The candidate of rank `rank` of the time-optimal law `base`.
fn candidate(base: &Profile, shaped: &Profile, rank: usize) -> Profile {
    base.stretched(STRETCHES[rank]).shaped(*shaped.shaper())
}

/// The first candidate from rank `from` on whose own check passes: the
/// segment timed by it. `seg` carries the unverified (shaped) law of
/// rule `level`.
pub(super) fn search(
    robot: &Robot,
    seg: &Segment,
    before: Payload,
    opts: &PlannerOptions,
    controller: &CascadePd,
    from: usize,
) -> Result<Segment> {
    let shaped = seg
        .profile()
        .ok_or_else(|| Error::invalid("planner.rule", "level", "the segment has no profile"))?;
    let base = shaped.shaped(super::shaper::Shaper::NONE).stretched(1.0);
    let unverified_duration = base.shaped(*shaped.shaper()).duration();
    let mut best = (f64::NEG_INFINITY, 1.0);
    for (rank, &c) in STRETCHES.iter().enumerate().skip(from) {
        crate::interrupt::check("planning")?;
        let prof = candidate(&base, shaped, rank);
        if prof.duration() > opts.max_duration {
            break;
        }
        let trial = seg.clone().with_profile(prof, opts)?;
        let m = segment_min(robot, &trial, before, controller, opts.verify)?;
        if m >= opts.verify_min + VERIFY_CLEARANCE {
            let mut out = trial;
            out.level = Some(LevelChoice {
                plant: opts.verify,
                stretch: c,
                closed_loop_min: m,
                unverified_duration,
                rank,
            });
            return Ok(out);
        }
        if m > best.0 {
            best = (m, c);
        }
    }
    Err(Error::invalid(
        "planner.verify_min",
        opts.verify_min,
        format!(
            "rule `level` cannot keep every {} at or above it in closed loop on the {} plant on the segment from {:?} to {:?} (payload {} kg): the lowest tension measured is {:.4} N at best (slow-down {})",
            what(opts.verify),
            plant_name(opts.verify),
            <[f64; DOF]>::from(seg.path.a),
            <[f64; DOF]>::from(seg.path.b),
            seg.payload.mass,
            best.0,
            best.1
        ),
    ))
}

/// `"elastic"` or `"rigid"`.
pub fn plant_name(v: Verify) -> &'static str {
    match v {
        Verify::Elastic => "elastic",
        _ => "rigid",
    }
}

fn what(v: Verify) -> &'static str {
    match v {
        Verify::Elastic => "cable",
        _ => "pair",
    }
}

/// Verifies a plan of rule-`level` segments: each segment's own check
/// (with the previous segment's payload before it), then the whole plan,
/// as the module docs say. Returns the plan with its verified minimum
/// ([`Plan::verified_min_cable_tension`] on the elastic plant,
/// [`Plan::verified_min_tension`] on the rigid one).
pub fn verify_plan(
    robot: &Robot,
    plan: Plan,
    opts: &PlannerOptions,
    controller: &CascadePd,
) -> Result<Plan> {
    let names = plan.names.clone();
    let name = |k: usize| format!("segment {k} ({} -> {})", names[k], names[k + 1]);
    let first_payload = plan.segments[0].payload;
    let mut segments = Vec::with_capacity(plan.segments.len());
    for (k, seg) in plan.segments.iter().enumerate() {
        let before = if k == 0 {
            first_payload
        } else {
            plan.segments[k - 1].payload
        };
        let s = search(robot, seg, before, opts, controller, 0)
            .map_err(|e| e.explained(|r| format!("{}: {r}", name(k))))?;
        segments.push(s);
    }
    let mut plan = Plan::new(segments, Some(names.clone()))?;
    let mut best = (f64::NEG_INFINITY, 0);
    for _ in 0..VERIFY_ROUNDS {
        let framed = Framed {
            inner: &plan,
            before: first_payload,
            pre: 0.0,
            pad: VERIFY_SETTLE,
        };
        let n = plan.segments.len();
        let (min, per) = measure(robot, &framed, controller, opts.verify, n)?;
        if min >= opts.verify_min {
            match opts.verify {
                Verify::Elastic => plan.verified_cable_min = Some(min),
                _ => plan.verified_min = Some(min),
            }
            plan.verified_plant = Some(opts.verify);
            return Ok(plan);
        }
        let worst = (0..n)
            .min_by(|&a, &b| per[a].total_cmp(&per[b]))
            .unwrap_or(0);
        if min > best.0 || best.0 == f64::NEG_INFINITY {
            best = (min, worst);
        }
        let mut next = plan.segments.clone();
        for (k, &m) in per.iter().enumerate() {
            if m >= opts.verify_min {
                continue;
            }
            let seg = &next[k];
            let from = seg.level.map_or(0, |c| c.rank + 1);
            let before = if k == 0 {
                first_payload
            } else {
                next[k - 1].payload
            };
            next[k] = search(robot, seg, before, opts, controller, from).map_err(|e| {
                e.explained(|r| {
                    format!(
                        "{}: in the whole plan it dips to {m:.4} N and no slower candidate passes: {r}",
                        name(k)
                    )
                })
            })?;
        }
        plan = Plan::new(next, Some(names.clone()))?;
    }
    Err(Error::invalid(
        "planner.verify_min",
        opts.verify_min,
        format!(
            "rule `level` found no plan whose closed-loop {} tensions stay at or above it on the {} plant in {VERIFY_ROUNDS} rounds: the lowest tension measured is {:.4} N at best, lowest in {}",
            what(opts.verify),
            plant_name(opts.verify),
            best.0,
            name(best.1)
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ControllerConfig, Damping};
    use crate::sim::elastic::simulate_elastic;
    use crate::trajectory::testing::*;
    use crate::trajectory::ShaperKind;
    use crate::Scenario;

    /// Two 0.1 kg objects near the frame centre: every waypoint holds
    /// level with every cable of the drum-given split >= 0.2 N.
    pub(crate) const CENTRAL2: &str = r#"
start = { name = "Q0", x = 0.6, y = 0.6, z = 0.6, delta_deg = 0.0 }
[[objects]]
mass = 0.1
pick = { x = 0.5, y = 0.55, z = 0.5, delta_deg = 0.0 }
place = { x = 0.7, y = 0.65, z = 0.55, delta_deg = 0.0 }
[[objects]]
mass = 0.1
pick = { x = 0.65, y = 0.5, z = 0.5, delta_deg = 0.0 }
place = { x = 0.55, y = 0.7, z = 0.5, delta_deg = 0.0 }
"#;

    fn controller(robot: &Robot) -> CascadePd {
        let config = ControllerConfig {
            damping: Damping::Error,
            ..Default::default()
        };
        CascadePd::new(robot, &config).unwrap()
    }

    /// The lowest cable tension of `plan` in an independent closed-loop run
    /// on the elastic plant (its own end, no holding after it), N.
    fn rerun_min(robot: &Robot, plan: &Plan, c: &CascadePd) -> f64 {
        let o = SimOptions {
            substeps: ELASTIC_SUBSTEPS,
            ..Default::default()
        };
        let run = simulate_elastic(robot, plan, c, &o, None).unwrap();
        assert!(
            run.summary.cable_slack.is_empty(),
            "{:?}",
            run.summary.cable_slack
        );
        run.log
            .unwrap()
            .cable_tension
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn level_verified_on_the_elastic_plant_keeps_every_cable_taut() {
        let robot = Robot::paper();
        let mut scenario = Scenario::from_toml_str(CENTRAL2).unwrap();
        for w in scenario.moves.iter().map(|m| (&m.to, m.payload)) {
            let margin = robot.level_margin(&w.0.q, w.1).unwrap();
            assert!(margin >= 0.2, "{} {margin}", w.0.name);
        }
        scenario.planner = PlannerOptions {
            rule: DurationRule::Level,
            tension_min: 0.2,
            shaper: ShaperKind::Zvd,
            verify: Verify::Elastic,
            ..opts()
        };
        let c = controller(&robot);
        let t0 = std::time::Instant::now();
        let plan = scenario.plan_with(&robot, Some(&c)).unwrap();
        let verified = plan.verified_min_cable_tension().unwrap();
        eprintln!(
            "verified level plan: {:.3} s, lowest cable {verified:.4} N, planned in {:.2} s",
            plan.duration(),
            t0.elapsed().as_secs_f64()
        );
        assert_eq!(plan.verified_plant(), Some(Verify::Elastic));
        assert_eq!(plan.verified_min_tension(), None);
        assert!(verified >= 0.05);
        // The unverified plan of the same options goes lower, or is slower.
        let mut plain = scenario.clone();
        plain.planner.verify = Verify::None;
        let unverified = plain.plan_with(&robot, Some(&c)).unwrap();
        assert!(plan.duration() >= unverified.duration() - 1e-12);
        for (s, u) in plan.segments().iter().zip(unverified.segments()) {
            let choice = s.level_choice().unwrap();
            eprintln!(
                "  stretch {} alone {:.4} N, {:.3} s",
                choice.stretch,
                choice.closed_loop_min,
                s.duration()
            );
            assert_eq!(choice.plant, Verify::Elastic);
            assert!((choice.unverified_duration - u.duration()).abs() < 1e-12);
            let sh = s.profile().unwrap().shaper();
            assert_eq!(sh.kind, ShaperKind::Zvd);
            let want = choice.stretch * s.profile().unwrap().base_duration() + sh.length();
            assert!((s.duration() - want).abs() < 1e-12);
        }
        // Brute force: the plan run again on the elastic plant stays taut.
        let again = rerun_min(&robot, &plan, &c);
        eprintln!("re-run lowest cable {again:.4} N");
        assert!(again >= 0.05, "{again}");
        // The feasibility report names the plant.
        let text = plan.feasibility(&robot).unwrap().to_string();
        assert!(text.contains("elastic plant"), "{text}");
    }

    #[test]
    fn a_segment_that_cannot_be_verified_names_it_and_the_tension_measured() {
        let robot = Robot::paper();
        let c = controller(&robot);
        let o = PlannerOptions {
            rule: DurationRule::Level,
            tension_min: 0.2,
            shaper: ShaperKind::Zvd,
            verify: Verify::Elastic,
            verify_min: 3.0,
            max_duration: 1.0,
            ..opts()
        };
        let (a, b) = (v(0.5, 0.55, 0.5, 0.0), v(0.7, 0.65, 0.55, 0.0));
        let e = Segment::plan_with(&robot, &a, &b, Payload::point(0.1), &o, Some(&c))
            .unwrap_err()
            .to_string();
        eprintln!("{e}");
        assert!(
            e.contains("planner.verify_min")
                && e.contains("[0.5, 0.55, 0.5, 0.0]")
                && e.contains("lowest tension measured is 0.")
                && e.contains("elastic plant"),
            "{e}"
        );
        // In a scenario the refusal names the move.
        let mut scenario = Scenario::from_toml_str(CENTRAL2).unwrap();
        scenario.planner = o;
        let e = scenario
            .plan_with(&robot, Some(&c))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("segment 0 (Q0 -> 1a)") && e.contains("planner.verify_min"),
            "{e}"
        );
    }
}
