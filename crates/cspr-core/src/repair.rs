//! Waypoint repair: move each waypoint that cannot be held at rest to the
//! nearest pose that can ([`Scenario::repaired`]).

use std::fmt;

use crate::dynamics::Payload;
use crate::error::{check_finite, Error, Num, Result};
use crate::model::robot::Robot;
use crate::model::sizes::PoseVector;
use crate::scenario::Scenario;
use crate::statics::level::level_yaw_range;
use crate::statics::workspace::{intersect, nearest_in, static_tensions, yaw_range, StaticBounds};

/// What a repaired waypoint must hold at rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    /// Every static pair tension `>= tension_min` (the 4-DOF pair model).
    Pairs,
    /// Every cable of the drum-given level split `>= tension_min`
    /// ([`Robot::level_margin`]): the pose is held level, no cable slack.
    Level,
}

/// Step of the upward search for a height that works, m.
pub const REPAIR_Z_STEP: f64 = 1e-3;

/// Resolution of the height found by the upward search, m.
pub const REPAIR_Z_TOLERANCE: f64 = 1e-6;

/// Largest static pair tension of a raised waypoint, in weights (m g with
/// the payload held): the upward search stops below the plane where the
/// cables turn horizontal (the structure matrix singular), where any
/// `tension_min` is met by tensions that grow without bound.
pub const REPAIR_MAX_TENSION_RATIO: f64 = 10.0;

/// Whether the upward search may go on at `q`: every static pair tension
/// with each payload below [`REPAIR_MAX_TENSION_RATIO`] weights (and the
/// pose not singular).
fn below_singular_plane(robot: &Robot, q: &PoseVector, payloads: &[Payload]) -> bool {
    payloads.iter().all(|p| {
        let weight = (robot.mass() + p.mass) * robot.gravity();
        static_tensions(robot, q, *p).is_ok_and(|t| t.amax() <= REPAIR_MAX_TENSION_RATIO * weight)
    })
}

/// One change made by [`Scenario::repaired`].
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointChange {
    /// Waypoint index (0 = start, `k + 1` = end of move `k`).
    pub index: usize,
    /// Waypoint name.
    pub name: String,
    /// The field changed: `"delta"` (rad) or `"z"` (m).
    pub field: &'static str,
    /// Old value (rad or m).
    pub old: f64,
    /// New value (rad or m).
    pub new: f64,
    /// Why: the pair, its static tension and the payload that broke the bound.
    pub reason: String,
}

impl fmt::Display for WaypointChange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (old, new, unit) = if self.field == "delta" {
            (self.old.to_degrees(), self.new.to_degrees(), "deg")
        } else {
            (self.old, self.new, "m")
        };
        write!(
            f,
            "waypoint {} ({}): {} {old:.3} -> {new:.3} {unit} ({})",
            self.index, self.name, self.field, self.reason
        )
    }
}

/// The payloads held at rest at each waypoint: those of the moves that
/// arrive and leave (before and after a pick-up or a release).
fn held_payloads(s: &Scenario) -> Vec<Vec<Payload>> {
    let n = s.moves.len();
    (0..=n)
        .map(|i| {
            let mut p: Vec<Payload> = [i.checked_sub(1), (i < n).then_some(i)]
                .iter()
                .flatten()
                .map(|&k| s.moves[k].payload)
                .collect();
            p.dedup();
            p
        })
        .collect()
}

/// Why `q` breaks `tension_min` with one of `payloads`, if it does.
fn violation(
    robot: &Robot,
    q: &PoseVector,
    payloads: &[Payload],
    tension_min: f64,
    hold: Hold,
) -> Result<Option<String>> {
    if hold == Hold::Level {
        for p in payloads {
            let m = robot.level_margin(q, *p)?;
            if m < tension_min {
                return Ok(Some(format!(
                    "weakest cable held level is {m:.3} N < {tension_min} N holding {} kg",
                    p.mass
                )));
            }
        }
        return Ok(None);
    }
    for p in payloads {
        let t = static_tensions(robot, q, *p)?;
        let (pair, v) = crate::dynamics::min_tension(&t);
        if v < tension_min {
            return Ok(Some(format!(
                "static tension of pair {} is {v:.3} N < {tension_min} N holding {} kg",
                pair + 1,
                p.mass
            )));
        }
    }
    Ok(None)
}

/// The feasible yaw intervals at `xyz` with every payload of `payloads`.
fn common_yaw(
    robot: &Robot,
    xyz: [f64; 3],
    payloads: &[Payload],
    tension_min: f64,
    hold: Hold,
) -> Result<Vec<(f64, f64)>> {
    if hold == Hold::Level {
        let search = StaticBounds::default().search;
        return level_yaw_range(robot, xyz, payloads, tension_min, search);
    }
    let mut ranges: Option<Vec<(f64, f64)>> = None;
    for p in payloads {
        let b = StaticBounds {
            payload: p.mass,
            tension_min,
            ..Default::default()
        };
        let r = yaw_range(robot, xyz, &b)?;
        ranges = Some(match ranges {
            None => r,
            Some(prev) => intersect(&prev, &r),
        });
    }
    Ok(ranges.unwrap_or_default())
}

impl Scenario {
    /// A copy of the scenario in which every waypoint can be held at rest
    /// with static pair tensions `>= tension_min` (N), and the changes made.
    ///
    /// A waypoint is checked with each payload held there (those of the
    /// moves that arrive and leave, so before and after a pick-up). One
    /// that breaks the bound is turned to the nearest feasible yaw in
    /// `(-pi/4, pi/4)` (an edge of [`yaw_range`], exact to 1e-9 rad). When
    /// no yaw works it is raised by the smallest height step that works
    /// (upward search in [`REPAIR_Z_STEP`] steps, refined to
    /// [`REPAIR_Z_TOLERANCE`]), then turned to the nearest feasible yaw.
    ///
    /// Errors: a non-finite `tension_min`, a waypoint outside the frame, no
    /// height up to the frame's top that works (naming the waypoint).
    ///
    /// ```
    /// let robot = cspr_core::Robot::paper();
    /// let (fixed, changes) = cspr_core::Scenario::paper().repaired(&robot, 0.5).unwrap();
    /// assert_eq!(changes[0].name, "1a");
    /// assert!((fixed.moves[0].to.q.w.to_degrees() - 0.7).abs() < 0.1);
    /// ```
    pub fn repaired(
        &self,
        robot: &Robot,
        tension_min: f64,
    ) -> Result<(Scenario, Vec<WaypointChange>)> {
        self.repaired_to(robot, tension_min, Hold::Pairs)
    }

    /// [`Scenario::repaired`] with what each waypoint must hold: with
    /// [`Hold::Level`], every cable of the drum-given level split
    /// ([`Robot::level_margin`]) `>= tension_min` with each payload held
    /// there, found by yaw, then by height, as above. A waypoint that no
    /// yaw and no height below the frame's top makes level is an error that
    /// names it.
    pub fn repaired_to(
        &self,
        robot: &Robot,
        tension_min: f64,
        hold: Hold,
    ) -> Result<(Scenario, Vec<WaypointChange>)> {
        check_finite("tension_min", tension_min)?;
        self.validate()?;
        let mut out = self.clone();
        let mut changes = Vec::new();
        let held = held_payloads(self);
        for (i, payloads) in held.iter().enumerate() {
            crate::interrupt::check("repair")?;
            let w = if i == 0 {
                &self.start
            } else {
                &self.moves[i - 1].to
            };
            robot.check_pose(&format!("waypoint {i} ({})", w.name), &w.q)?;
            let Some(reason) = violation(robot, &w.q, payloads, tension_min, hold)? else {
                continue;
            };
            let mut q = w.q;
            let mut ranges = common_yaw(robot, [q.x, q.y, q.z], payloads, tension_min, hold)?;
            if ranges.is_empty() {
                let top = robot.params().frame.height;
                let works = |z: f64| -> Result<bool> {
                    Ok(!common_yaw(robot, [q.x, q.y, z], payloads, tension_min, hold)?.is_empty())
                };
                let mut k = 1;
                let (mut lo, mut hi) = loop {
                    let z = w.q.z + k as f64 * REPAIR_Z_STEP;
                    let raised = PoseVector::new(q.x, q.y, z, q.w);
                    if z > top || !below_singular_plane(robot, &raised, payloads) {
                        return Err(Error::invalid(
                            "tension_min",
                            Num(tension_min),
                            format!(
                                "no yaw and no height holds waypoint {i} ({}) with it below the \
                                 frame's top {top} m and the plane where the cables turn \
                                 horizontal (static tensions above {REPAIR_MAX_TENSION_RATIO} \
                                 times the weight from z = {} m)",
                                w.name,
                                Num(z)
                            ),
                        ));
                    }
                    if works(z)? {
                        break (z - REPAIR_Z_STEP, z);
                    }
                    k += 1;
                };
                while hi - lo > REPAIR_Z_TOLERANCE {
                    let mid = 0.5 * (lo + hi);
                    if works(mid)? {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                changes.push(WaypointChange {
                    index: i,
                    name: w.name.clone(),
                    field: "z",
                    old: q.z,
                    new: hi,
                    reason: format!("{reason}; no yaw works at this height"),
                });
                q.z = hi;
                ranges = common_yaw(robot, [q.x, q.y, q.z], payloads, tension_min, hold)?;
            }
            let delta = nearest_in(&ranges, q.w).expect("a non-empty range");
            if delta != q.w {
                changes.push(WaypointChange {
                    index: i,
                    name: w.name.clone(),
                    field: "delta",
                    old: q.w,
                    new: delta,
                    reason: reason.clone(),
                });
                q.w = delta;
            }
            if i == 0 {
                out.start.q = q;
            } else {
                out.moves[i - 1].to.q = q;
            }
            if let Some(m) = out.moves.get_mut(i) {
                m.from.q = q;
            }
        }
        Ok((out, changes))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Object, Waypoint};
    use nalgebra::Vector4;

    #[test]
    fn an_absurd_tension_min_stops_below_the_singular_plane() {
        let robot = Robot::paper();
        for tension_min in [200.0, 1e3, 1e12] {
            let e = Scenario::paper().repaired(&robot, tension_min).unwrap_err();
            assert!(
                matches!(e, Error::InvalidArgument { ref field, .. } if field == "tension_min"),
                "{tension_min}: {e:?}"
            );
            assert!(e.to_string().contains("horizontal"), "{e}");
        }
    }

    #[test]
    fn paper_repair_matches_the_issue_figures() {
        let robot = Robot::paper();
        let (fixed, changes) = Scenario::paper().repaired(&robot, 0.5).unwrap();
        let names: Vec<_> = changes.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["1a", "4a"], "{changes:?}");
        // The issue's figures, 1a: -9 deg -> about 0.7 deg, 4a: 6 deg -> about
        // 2.9 deg, are those of a 0.1 deg search from the old yaw; the exact
        // edges are 0.601 and 2.939 deg.
        let d1 = changes[0].new.to_degrees();
        let d4 = changes[1].new.to_degrees();
        assert!((d1 - 0.6014).abs() < 1e-3, "{d1}");
        assert!((d4 - 2.9389).abs() < 1e-3, "{d4}");
        assert_eq!(changes[0].old, (-9f64).to_radians());
        let first_step = |from: f64, step: f64, edge: f64| {
            let k = ((edge - from) / step - 1e-12).ceil();
            from + k * step
        };
        assert!((first_step(-9.0, 0.1, d1) - 0.7).abs() < 1e-9);
        assert!((first_step(6.0, -0.1, d4) - 2.9).abs() < 1e-9);
        // Every waypoint of the result holds with each payload, and the moves join.
        fixed.validate().unwrap();
        for (i, p) in held_payloads(&fixed).iter().enumerate() {
            let q = if i == 0 {
                fixed.start.q
            } else {
                fixed.moves[i - 1].to.q
            };
            assert!(
                violation(&robot, &q, p, 0.5, Hold::Pairs)
                    .unwrap()
                    .is_none(),
                "{i}"
            );
        }
        // The repaired yaw is on the edge: a little further back breaks the bound.
        let q = fixed.moves[0].to.q;
        let back = Vector4::new(q.x, q.y, q.z, q.w - 1e-9);
        assert!(violation(
            &robot,
            &back,
            &[Payload::NONE, Payload::point(0.15)],
            0.5,
            Hold::Pairs
        )
        .unwrap()
        .is_some());
        // Nothing to repair: no change, equal scenario.
        let (again, none) = fixed.repaired(&robot, 0.5).unwrap();
        assert!(none.is_empty());
        assert_eq!(again, fixed);
    }

    #[test]
    fn a_waypoint_no_yaw_can_hold_is_raised() {
        let robot = Robot::paper();
        // Low in a corner, heavy: no yaw works at z = 0.05.
        let pick = Vector4::new(0.12, 0.12, 0.05, 0.0);
        let s = Scenario::from_objects(
            Waypoint::new("Q0", 0.6, 0.6, 0.6, 0.0),
            &[Object {
                name: "1".into(),
                pick,
                place: Vector4::new(0.6, 0.6, 0.3, 0.0),
                payload: Payload::point(0.3),
            }],
            Waypoint::new("Q0", 0.6, 0.6, 0.6, 0.0),
        );
        let tmin = 1.5;
        let p = [Payload::NONE, Payload::point(0.3)];
        assert!(
            common_yaw(&robot, [0.12, 0.12, 0.05], &p, tmin, Hold::Pairs)
                .unwrap()
                .is_empty()
        );
        let (fixed, changes) = s.repaired(&robot, tmin).unwrap();
        let z = changes.iter().find(|c| c.field == "z").expect("raised");
        assert_eq!(z.name, "1a");
        let q = fixed.moves[0].to.q;
        assert_eq!(q.z, z.new);
        assert!(violation(&robot, &q, &p, tmin, Hold::Pairs)
            .unwrap()
            .is_none());
        // The smallest step: REPAIR_Z_TOLERANCE lower, no yaw works.
        assert!(common_yaw(
            &robot,
            [q.x, q.y, q.z - REPAIR_Z_TOLERANCE],
            &p,
            tmin,
            Hold::Pairs
        )
        .unwrap()
        .is_empty());
        // An impossible bound names the waypoint.
        let high = Scenario::from_objects(
            Waypoint::new("top", 0.6, 0.6, 1.15, 0.0),
            &[],
            Waypoint::new("top", 0.6, 0.6, 1.15, 0.0),
        );
        let e = high.repaired(&robot, 1e4).unwrap_err().to_string();
        assert!(e.contains("waypoint 0 (top)"), "{e}");
        assert!(s.repaired(&robot, f64::NAN).is_err());
    }

    #[test]
    fn level_repair_raises_a_pick_until_every_cable_is_taut() {
        let robot = Robot::paper();
        // Pick 4a of Table 3: no yaw holds it level at its height.
        let s = Scenario::from_objects(
            Waypoint::new("Q0", 0.6, 0.6, 0.6, 0.0),
            &[Object {
                name: "4".into(),
                pick: Vector4::new(0.34, 0.32, 0.25, 6f64.to_radians()),
                place: Vector4::new(0.6, 0.6, 0.5, 0.0),
                payload: Payload::point(0.25),
            }],
            Waypoint::new("Q0", 0.6, 0.6, 0.6, 0.0),
        );
        let tmin = 0.2;
        let p = [Payload::NONE, Payload::point(0.25)];
        assert!(violation(&robot, &s.moves[0].to.q, &p, tmin, Hold::Level)
            .unwrap()
            .is_some());
        // The pair model calls it fine at a nearby yaw.
        let (_, pair_changes) = s.repaired(&robot, tmin).unwrap();
        assert!(pair_changes.iter().all(|c| c.field == "delta"));
        let (fixed, changes) = s.repaired_to(&robot, tmin, Hold::Level).unwrap();
        let z = changes.iter().find(|c| c.field == "z").expect("raised");
        assert_eq!(z.name, "4a");
        let q = fixed.moves[0].to.q;
        assert_eq!(fixed.moves[1].from.q, q);
        assert!(q.z > 0.6, "{q}");
        assert!(violation(&robot, &q, &p, tmin, Hold::Level)
            .unwrap()
            .is_none());
        for pl in p {
            assert!(robot.level_margin(&q, pl).unwrap() >= tmin);
        }
        // The smallest height: REPAIR_Z_TOLERANCE lower, no yaw is level.
        let below = [q.x, q.y, q.z - REPAIR_Z_TOLERANCE];
        assert!(common_yaw(&robot, below, &p, tmin, Hold::Level)
            .unwrap()
            .is_empty());
        // No height below the singular plane makes 100 N level: the error
        // names the waypoint.
        let e = s
            .repaired_to(&robot, 100.0, Hold::Level)
            .unwrap_err()
            .to_string();
        assert!(e.contains("waypoint 0 (Q0)"), "{e}");
    }
}
