//! The feasibility report of a plan: static tensions at the waypoints and
//! the lowest reference tension per segment.

use std::fmt;

use crate::dynamics::Payload;
use crate::error::Result;
use crate::model::robot::Robot;

use super::{DurationRule, Plan, PlannerOptions, Segment};
use crate::control::CascadePd;
use crate::model::sizes::{PairVector, PoseVector};

impl Plan {
    /// Static tensions at every waypoint, the lowest reference tension of
    /// every segment (inverse dynamics at the segment's check times) and
    /// the lowest level margin of the poses the segment passes through
    /// (the drum-given level split at rest, with the segment's payload, at
    /// the reference pose of each check time).
    ///
    /// The payload at a waypoint is the one held there at rest: the heavier
    /// of the payloads of the segments that arrive and leave (an object is
    /// held from the start of its segment to its end).
    pub fn feasibility(&self, robot: &Robot) -> Result<Feasibility> {
        let n = self.segments.len();
        let mut waypoints = Vec::with_capacity(n + 1);
        for (i, q) in self.waypoints().into_iter().enumerate() {
            let adjacent = [i.checked_sub(1), (i < n).then_some(i)];
            let payload = adjacent
                .iter()
                .flatten()
                .map(|&k| self.segments[k].payload)
                .fold(Payload::NONE, |m, p| if p.mass > m.mass { p } else { m });
            let (_, tension) = robot.inverse_dynamics_with_tension(
                &q,
                &PoseVector::zeros(),
                &PoseVector::zeros(),
                payload,
            )?;
            waypoints.push(WaypointReport {
                index: i,
                name: self.names[i].clone(),
                q,
                payload,
                tension,
                level_margin: robot.level_margin(&q, payload)?,
            });
        }
        let mut segments = Vec::with_capacity(n);
        for (k, s) in self.segments.iter().enumerate() {
            let (t, pair, min_tension) = s.min_tension(robot)?;
            let (t_az, min_az) = s.min_az();
            let (t_level, q_level, level_margin) = s.min_level_margin(robot)?;
            segments.push(SegmentReport {
                index: k,
                from: self.names[k].clone(),
                to: self.names[k + 1].clone(),
                duration: s.duration,
                payload: s.payload,
                min_tension,
                min_pair: pair,
                min_time: self.starts[k] + t,
                min_az,
                min_az_time: self.starts[k] + t_az,
                level_margin,
                level_margin_q: q_level,
                level_margin_time: self.starts[k] + t_level,
            });
        }
        Ok(Feasibility {
            waypoints,
            segments,
            rule_durations: Vec::new(),
            verified_min_tension: self.verified_min,
            verified_min_cable_tension: self.verified_cable_min,
            verified_plant: self.verified_plant,
        })
    }

    /// [`Plan::feasibility`] plus each segment's duration under rules `az`,
    /// `tension`, `optimal` and (with `controller`) `taut`, each planned
    /// with `opts` on the segment's start, end and payload.
    pub fn feasibility_with_rules(
        &self,
        robot: &Robot,
        opts: &PlannerOptions,
        controller: Option<&CascadePd>,
    ) -> Result<Feasibility> {
        let mut rep = self.feasibility(robot)?;
        for s in &self.segments {
            let with = |rule: DurationRule| {
                let o = PlannerOptions { rule, ..*opts };
                Segment::plan_with(robot, &s.path.a, &s.path.b, s.payload, &o, controller)
                    .ok()
                    .map(|seg| seg.duration)
            };
            rep.rule_durations.push(RuleDurations {
                az: with(DurationRule::Az),
                tension: with(DurationRule::Tension),
                optimal: with(DurationRule::Optimal),
                taut: controller.and_then(|_| with(DurationRule::Taut)),
            });
        }
        Ok(rep)
    }
}

/// Static tensions at one waypoint.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointReport {
    /// Waypoint index.
    pub index: usize,
    /// Waypoint name.
    pub name: String,
    /// Pose, m and rad.
    pub q: PoseVector,
    /// Payload held there.
    pub payload: Payload,
    /// Static pair tensions, N.
    pub tension: PairVector,
    /// The smallest of the eight cable tensions of the drum-given split
    /// that holds the pose level ([`Robot::level_margin`]), N.
    pub level_margin: f64,
}

impl WaypointReport {
    /// `true` when every pair tension is > 0.
    pub fn feasible(&self) -> bool {
        self.tension.iter().all(|&t| t > 0.0)
    }

    /// `true` when the drum-given split keeps all eight cables taut
    /// (`level_margin > 0`); `false`: a cable goes slack at rest and the
    /// end-effector tilts.
    pub fn level(&self) -> bool {
        self.level_margin > 0.0
    }
}

/// The lowest reference tension and Z acceleration of one segment.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentReport {
    /// Segment index.
    pub index: usize,
    /// Name of the start waypoint.
    pub from: String,
    /// Name of the end waypoint.
    pub to: String,
    /// Duration, s.
    pub duration: f64,
    /// Payload carried.
    pub payload: Payload,
    /// Lowest pair tension of the reference motion, N.
    pub min_tension: f64,
    /// Pair (0-based) where it occurs.
    pub min_pair: usize,
    /// Plan time where it occurs, s.
    pub min_time: f64,
    /// Lowest reference Z acceleration, m/s^2.
    pub min_az: f64,
    /// Plan time where it occurs, s.
    pub min_az_time: f64,
    /// The lowest [`Robot::level_margin`] (the weakest of the eight cables
    /// of the drum-given split holding the pose level at rest, with the
    /// segment's payload) over the reference poses at the check times, N.
    /// `<= 0`: the segment passes through a pose that cannot be held level.
    pub level_margin: f64,
    /// The reference pose where it occurs, m and rad.
    pub level_margin_q: PoseVector,
    /// Plan time where it occurs, s.
    pub level_margin_time: f64,
}

impl SegmentReport {
    /// `true` when every pose along the segment can be held level with all
    /// eight cables taut (`level_margin > 0`).
    pub fn level(&self) -> bool {
        self.level_margin > 0.0
    }
}

/// Feasibility of a plan: static tensions at the waypoints and the lowest
/// reference tension per segment. Printed by its `Display`.
#[derive(Debug, Clone, PartialEq)]
pub struct Feasibility {
    /// One per waypoint.
    pub waypoints: Vec<WaypointReport>,
    /// One per segment.
    pub segments: Vec<SegmentReport>,
    /// Per segment, its duration under each rule, when asked for
    /// ([`Plan::feasibility_with_rules`]); empty otherwise.
    pub rule_durations: Vec<RuleDurations>,
    /// The plan's closed-loop minimum pair tension verified on the rigid
    /// plant (rule `taut`, or rule `level` with `verify = "rigid"`), N.
    pub verified_min_tension: Option<f64>,
    /// The plan's closed-loop minimum cable tension verified on the
    /// elastic plant (rule `level` with `verify = "elastic"`), N.
    pub verified_min_cable_tension: Option<f64>,
    /// The plant the plan was verified on, if any.
    pub verified_plant: Option<super::Verify>,
}

/// The duration of one segment under each rule, s (`None`: the rule
/// refuses the segment, e.g. a static tension below `tension_min`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RuleDurations {
    /// Rule `az`.
    pub az: Option<f64>,
    /// Rule `tension`.
    pub tension: Option<f64>,
    /// Rule `optimal`.
    pub optimal: Option<f64>,
    /// Rule `taut` (only with a controller).
    pub taut: Option<f64>,
}

impl Feasibility {
    /// `true` when every waypoint tension and every segment's lowest
    /// reference tension is > 0.
    pub fn feasible(&self) -> bool {
        self.waypoints.iter().all(WaypointReport::feasible)
            && self.segments.iter().all(|s| s.min_tension > 0.0)
    }

    /// The waypoints with a pair tension <= 0.
    pub fn infeasible_waypoints(&self) -> impl Iterator<Item = &WaypointReport> {
        self.waypoints.iter().filter(|w| !w.feasible())
    }

    /// The waypoints where a cable goes slack at rest (level margin <= 0).
    pub fn slack_waypoints(&self) -> impl Iterator<Item = &WaypointReport> {
        self.waypoints.iter().filter(|w| !w.level())
    }

    /// The segments that pass through a pose that cannot be held level
    /// (level margin <= 0 at a check time).
    pub fn unlevel_segments(&self) -> impl Iterator<Item = &SegmentReport> {
        self.segments.iter().filter(|s| !s.level())
    }
}

impl fmt::Display for Feasibility {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "Feasibility (pairs numbered 1-4, tensions in N)")?;
        writeln!(f, "Waypoints, static, with the payload held there:")?;
        writeln!(
            f,
            "  {:>2} {:<6} {:>7} {:>7} {:>7} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8}  ok  {:>9} level",
            "#",
            "name",
            "x [m]",
            "y [m]",
            "z [m]",
            "delta[deg]",
            "load[kg]",
            "T1",
            "T2",
            "T3",
            "T4",
            "cable min"
        )?;
        for w in &self.waypoints {
            let t = &w.tension;
            writeln!(
                f,
                "  {:>2} {:<6} {:>7.3} {:>7.3} {:>7.3} {:>9.2} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3}  {:<3} {:>9.3} {}",
                w.index,
                w.name,
                w.q.x,
                w.q.y,
                w.q.z,
                w.q.w.to_degrees(),
                w.payload.mass,
                t[0],
                t[1],
                t[2],
                t[3],
                if w.feasible() { "yes" } else { "NO" },
                w.level_margin,
                if w.level() { "yes" } else { "SLACK" }
            )?;
        }
        writeln!(
            f,
            "  (cable min: the weakest of the 8 cables held level, docs/workspace.md)"
        )?;
        writeln!(f, "Segments, reference motion by inverse dynamics:")?;
        writeln!(
            f,
            "  {:>2} {:<14} {:>8} {:>8} {:>9} {:>4} {:>8} {:>12} {:>8}",
            "#",
            "move",
            "T [s]",
            "load[kg]",
            "min T [N]",
            "pair",
            "at t [s]",
            "min az[m/s2]",
            "at t [s]"
        )?;
        for s in &self.segments {
            writeln!(
                f,
                "  {:>2} {:<14} {:>8.3} {:>8.3} {:>9.3} {:>4} {:>8.3} {:>12.3} {:>8.3}",
                s.index,
                format!("{} -> {}", s.from, s.to),
                s.duration,
                s.payload.mass,
                s.min_tension,
                s.min_pair + 1,
                s.min_time,
                s.min_az,
                s.min_az_time
            )?;
        }
        if !self.rule_durations.is_empty() {
            let f3 = |v: Option<f64>| v.map_or("-".to_string(), |d| format!("{d:.3}"));
            writeln!(
                f,
                "Segment durations by rule, s (-: the rule refuses the segment):"
            )?;
            writeln!(
                f,
                "  {:>2} {:<14} {:>8} {:>8} {:>8} {:>8}",
                "#", "move", "az", "tension", "optimal", "taut"
            )?;
            for (s, d) in self.segments.iter().zip(&self.rule_durations) {
                writeln!(
                    f,
                    "  {:>2} {:<14} {:>8} {:>8} {:>8} {:>8}",
                    s.index,
                    format!("{} -> {}", s.from, s.to),
                    f3(d.az),
                    f3(d.tension),
                    f3(d.optimal),
                    f3(d.taut)
                )?;
            }
            let total = |g: fn(&RuleDurations) -> Option<f64>| {
                f3(self.rule_durations.iter().map(g).sum::<Option<f64>>())
            };
            writeln!(
                f,
                "     {:<14} {:>8} {:>8} {:>8} {:>8}",
                "total",
                total(|d| d.az),
                total(|d| d.tension),
                total(|d| d.optimal),
                total(|d| d.taut)
            )?;
        }
        if let Some(m) = self.verified_min_tension {
            writeln!(
                f,
                "Verified closed-loop minimum pair tension (rigid plant): {m:.4} N"
            )?;
        }
        if let Some(m) = self.verified_min_cable_tension {
            writeln!(
                f,
                "Verified closed-loop minimum cable tension (elastic plant of the robot, 8 cables, {} RK4 substeps per 1 ms): {m:.4} N",
                super::verify::ELASTIC_SUBSTEPS
            )?;
        }
        let slack: Vec<&WaypointReport> = self.slack_waypoints().collect();
        if !slack.is_empty() {
            writeln!(
                f,
                "Slack cable at rest: {} of {} waypoints cannot be held level with all 8 cables taut; the end-effector tilts there:",
                slack.len(),
                self.waypoints.len()
            )?;
            for w in slack {
                writeln!(
                    f,
                    "  waypoint {} ({}): weakest cable {:.3} N",
                    w.index, w.name, w.level_margin
                )?;
            }
        }
        let unlevel: Vec<&SegmentReport> = self.unlevel_segments().collect();
        if !unlevel.is_empty() {
            writeln!(
                f,
                "WARNING: {} of {} segments pass through poses that cannot be held level (a cable of the drum-given split at rest is slack); the end-effector tilts there:",
                unlevel.len(),
                self.segments.len()
            )?;
            for s in unlevel {
                let q = &s.level_margin_q;
                writeln!(
                    f,
                    "  segment {} ({} -> {}): at t = {:.3} s, pose ({:.3}, {:.3}, {:.3}) m, {:.2} deg, weakest cable {:.3} N",
                    s.index,
                    s.from,
                    s.to,
                    s.level_margin_time,
                    q.x,
                    q.y,
                    q.z,
                    q.w.to_degrees(),
                    s.level_margin
                )?;
            }
        }
        if self.feasible() {
            write!(f, "Feasible: every pair tension is positive.")
        } else {
            write!(f, "INFEASIBLE:")?;
            for w in self.infeasible_waypoints() {
                let t = &w.tension;
                write!(
                    f,
                    "\n  waypoint {} ({}) tensions [{:.4}, {:.4}, {:.4}, {:.4}] N",
                    w.index, w.name, t[0], t[1], t[2], t[3]
                )?;
            }
            for s in self.segments.iter().filter(|s| s.min_tension <= 0.0) {
                write!(
                    f,
                    "\n  segment {} ({} -> {}): pair {} reaches {:.4} N at t = {:.3} s",
                    s.index,
                    s.from,
                    s.to,
                    s.min_pair + 1,
                    s.min_tension,
                    s.min_time
                )?;
            }
            Ok(())
        }
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::testing::*;

    #[test]
    fn feasibility_reports_static_and_reference_tensions() {
        let robot = Robot::paper();
        // The tension rule makes every segment feasible (the az rule alone
        // does not, see docs/trajectory.md).
        let o = PlannerOptions {
            rule: DurationRule::Tension,
            tension_min: 0.1,
            ..opts()
        };
        let w = [
            v(0.6, 0.6, 0.6, 0.0),
            v(0.5, 0.45, 0.35, 0.05),
            v(0.7, 0.6, 0.4, 0.0),
        ];
        let segs = vec![
            Segment::plan(&robot, &w[0], &w[1], Payload::NONE, &o).unwrap(),
            Segment::plan(&robot, &w[1], &w[2], Payload::point(0.25), &o).unwrap(),
        ];
        let plan = Plan::new(segs, None).unwrap();
        let rep = plan.feasibility(&robot).unwrap();
        assert_eq!(rep.waypoints.len(), 3);
        for (wr, p) in rep.waypoints.iter().zip([0.0, 0.25, 0.25]) {
            assert_eq!(wr.payload.mass, p);
            // Statics through the holding torques: T = tau / r.
            let tau = robot.holding_torques(&wr.q, wr.payload).unwrap();
            assert!((tau.component_div(&robot.drum_radius()) - wr.tension).amax() < 1e-12);
        }
        assert!(rep.feasible(), "{rep}");
        for s in &rep.segments {
            let seg = &plan.segments()[s.index];
            let r = plan.sample(s.min_time);
            let (_, t) = robot
                .inverse_dynamics_with_tension(&r.q, &r.qd, &r.qdd, seg.payload())
                .unwrap();
            assert!((t[s.min_pair] - s.min_tension).abs() < 1e-6, "{s:?}");
        }
        let text = rep.to_string();
        assert!(text.contains("Feasible") && text.contains("w1"), "{text}");
        // A waypoint with a slack pair is named with its tensions.
        let bad = v(0.16, 0.86, 0.25, (-9f64).to_radians());
        let plan = Plan::new(
            vec![Segment::plan(&robot, &w[0], &bad, Payload::NONE, &opts()).unwrap()],
            None,
        )
        .unwrap();
        let rep = plan.feasibility(&robot).unwrap();
        assert!(!rep.feasible());
        let names: Vec<_> = rep
            .infeasible_waypoints()
            .map(|w| w.name.as_str())
            .collect();
        assert_eq!(names, ["w1"]);
        let text = rep.to_string();
        assert!(
            text.contains("INFEASIBLE") && text.contains("waypoint 1 (w1) tensions ["),
            "{text}"
        );
    }

    /// The report's level margin of each segment is the lowest over its
    /// reference poses (checked against a finer sweep of the plan itself),
    /// and a segment through a pose that cannot be held level is warned
    /// about with its pose and margin; a level plan is not.
    #[test]
    fn segments_through_poses_that_cannot_be_held_level_are_warned_about() {
        let robot = Robot::paper();
        let (a, b) = fig5();
        let centre = v(0.6, 0.6, 0.6, 0.0);
        let o = opts();
        let segs = vec![
            Segment::plan(&robot, &centre, &a, Payload::NONE, &o).unwrap(),
            Segment::plan(&robot, &a, &b, Payload::point(0.2), &o).unwrap(),
            Segment::plan(&robot, &b, &centre, Payload::NONE, &o).unwrap(),
        ];
        let plan = Plan::new(segs, None).unwrap();
        let rep = plan.feasibility(&robot).unwrap();
        for (k, s) in rep.segments.iter().enumerate() {
            let seg = &plan.segments()[k];
            let start = plan.starts[k];
            // The pose named is the plan's at that time, with that margin.
            let q = plan.sample(s.level_margin_time).q;
            assert!((q - s.level_margin_q).amax() < 1e-12, "{s:?}");
            let m = robot.level_margin(&q, seg.payload()).unwrap();
            assert!((m - s.level_margin).abs() < 1e-12, "{s:?}");
            // No pose of a sweep four times finer is much lower.
            let n = 4000;
            let swept = (0..=n)
                .map(|i| {
                    let t = start + seg.duration() * i as f64 / n as f64;
                    robot
                        .level_margin(&plan.sample(t).q, seg.payload())
                        .unwrap()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(swept <= s.level_margin + 1e-12, "{s:?}");
            assert!(s.level_margin - swept < 1e-3, "{s:?}: swept {swept}");
        }
        // The move between the corners of Figure 5 cannot be held level
        // along the way, and the report names it.
        let unlevel: Vec<usize> = rep.unlevel_segments().map(|s| s.index).collect();
        assert!(unlevel.contains(&1), "{rep}");
        let text = rep.to_string();
        assert!(text.contains("cannot be held level"), "{text}");
        for s in rep.unlevel_segments() {
            let line = format!(
                "segment {} ({} -> {}): at t = {:.3} s, pose ({:.3}, {:.3}, {:.3}) m",
                s.index,
                s.from,
                s.to,
                s.level_margin_time,
                s.level_margin_q.x,
                s.level_margin_q.y,
                s.level_margin_q.z
            );
            assert!(text.contains(&line), "{line}\n{text}");
            assert!(text.contains(&format!("weakest cable {:.3} N", s.level_margin)));
        }
        // Small moves near the centre hold level all along: no warning.
        let c2 = v(0.55, 0.65, 0.5, 0.0);
        let plan = Plan::new(
            vec![
                Segment::plan(&robot, &centre, &c2, Payload::NONE, &o).unwrap(),
                Segment::plan(&robot, &c2, &centre, Payload::point(0.1), &o).unwrap(),
            ],
            None,
        )
        .unwrap();
        let rep = plan.feasibility(&robot).unwrap();
        assert_eq!(rep.unlevel_segments().count(), 0, "{rep}");
        assert!(rep.segments.iter().all(|s| s.level_margin > 0.2), "{rep}");
        assert!(!rep.to_string().contains("cannot be held level"));
    }
}
