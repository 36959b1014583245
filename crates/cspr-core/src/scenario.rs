//! A pick-and-place scenario: a start pose, a list of moves with payloads,
//! planner options and controller options. [`Scenario::paper`] is Table 3
//! of the paper; [`Scenario::from_toml_str`] / [`Scenario::load`] read the
//! TOML format of `docs/trajectory.md` (angles in degrees as `delta_deg`,
//! SI otherwise).
//!
//! ```
//! let robot = cspr_core::Robot::paper();
//! let plan = cspr_core::Scenario::paper().plan(&robot).unwrap();
//! assert_eq!(cspr_core::Reference::segments(&plan), 11);
//! ```

use serde::{Deserialize, Serialize};
use toml::de::{DeTable, DeValue};

use crate::control::{CascadePd, ControllerConfig};
use crate::dynamics::Payload;
use crate::error::{check_finite, check_non_negative, Error, Result};
use crate::model::io::text::{line_at, read_text, span_of, toml_error};
use crate::model::robot::Robot;
use crate::model::sizes::{PoseVector, DOF};
use crate::trajectory::{DurationRule, Plan, PlannerOptions, Segment};

/// A named pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Name, e.g. `Q0` or `1a`.
    pub name: String,
    /// Pose `[x, y, z, delta]`, m and rad.
    pub q: PoseVector,
}

impl Waypoint {
    /// A waypoint at `[x, y, z]` (m) with yaw `delta_deg` (degrees).
    pub fn new(name: impl Into<String>, x: f64, y: f64, z: f64, delta_deg: f64) -> Self {
        Waypoint {
            name: name.into(),
            q: PoseVector::new(x, y, z, delta_deg.to_radians()),
        }
    }
}

/// One move of a scenario: a planned segment from `from` to `to` carrying `payload`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Move {
    /// Start waypoint (the previous move's `to`).
    pub from: Waypoint,
    /// End waypoint.
    pub to: Waypoint,
    /// What the end-effector carries along the move (picked at its start,
    /// released at its end).
    pub payload: Payload,
}

/// An object to pick at `pick` and place at `place`.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Name; its waypoints are called `<name>a` (pick) and `<name>b` (place).
    pub name: String,
    /// Pick pose.
    pub pick: PoseVector,
    /// Place pose.
    pub place: PoseVector,
    /// The object.
    pub payload: Payload,
}

/// A pick-and-place scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Where the end-effector starts, at rest.
    pub start: Waypoint,
    /// The moves, each starting where the previous one ends.
    pub moves: Vec<Move>,
    /// Planner options.
    pub planner: PlannerOptions,
    /// Controller options.
    pub controller: ControllerConfig,
}

impl Scenario {
    /// The pick-and-place scenario of `objects`: from `start` to each
    /// object's pick pose (empty), to its place pose (carrying it), and
    /// finally from the last place pose to `end` (empty).
    pub fn from_objects(start: Waypoint, objects: &[Object], end: Waypoint) -> Self {
        let mut moves = Vec::with_capacity(2 * objects.len() + 1);
        let mut at = start.clone();
        for o in objects {
            let pick = Waypoint {
                name: format!("{}a", o.name),
                q: o.pick,
            };
            let place = Waypoint {
                name: format!("{}b", o.name),
                q: o.place,
            };
            moves.push(Move {
                from: at,
                to: pick.clone(),
                payload: Payload::NONE,
            });
            moves.push(Move {
                from: pick,
                to: place.clone(),
                payload: o.payload,
            });
            at = place;
        }
        moves.push(Move {
            from: at,
            to: end,
            payload: Payload::NONE,
        });
        Scenario {
            start,
            moves,
            planner: PlannerOptions::default(),
            controller: ControllerConfig::default(),
        }
    }

    /// Table 3 of the paper: start and end at Q0 = (0.6, 0.6, 0.6, 0), five
    /// objects, 11 segments, default planner and controller options.
    pub fn paper() -> Self {
        // (x_a, y_a, z_a, delta_a deg), (x_b, y_b, z_b, delta_b deg), mass kg
        const TABLE3: [([f64; DOF], [f64; DOF], f64); 5] = [
            ([0.16, 0.86, 0.25, -9.0], [0.80, 0.80, 0.35, 0.0], 0.150),
            ([0.38, 0.63, 0.25, 8.0], [0.80, 0.65, 0.35, 0.0], 0.200),
            ([0.23, 0.43, 0.25, -4.0], [0.80, 0.50, 0.35, 0.0], 0.100),
            ([0.34, 0.32, 0.25, 6.0], [0.80, 0.35, 0.35, 0.0], 0.250),
            ([0.21, 0.18, 0.25, -7.0], [0.80, 0.20, 0.35, 0.0], 0.050),
        ];
        let pose = |p: [f64; DOF]| Waypoint::new("", p[0], p[1], p[2], p[3]).q;
        let objects: Vec<Object> = TABLE3
            .iter()
            .enumerate()
            .map(|(k, (a, b, m))| Object {
                name: (k + 1).to_string(),
                pick: pose(*a),
                place: pose(*b),
                payload: Payload::point(*m),
            })
            .collect();
        let q0 = Waypoint::new("Q0", 0.6, 0.6, 0.6, 0.0);
        Scenario::from_objects(q0.clone(), &objects, q0)
    }

    /// Checks the structure: at least one move, the first starting at
    /// `start` and each starting where the previous ends (within 1e-9),
    /// finite poses, payloads finite and >= 0 (named `moves[k].payload.mass`),
    /// the planner and controller options. The poses against the frame are
    /// checked by [`Scenario::plan`].
    pub fn validate(&self) -> Result<()> {
        self.planner.validate()?;
        self.controller.validate()?;
        crate::error::check_all_finite("start.q", self.start.q.as_slice())?;
        for (k, m) in self.moves.iter().enumerate() {
            crate::error::check_all_finite(&format!("moves[{k}].to.q"), m.to.q.as_slice())?;
            m.payload.validate().map_err(|e| match e {
                Error::NonFinite { field, value } => Error::NonFinite {
                    field: format!("moves[{k}].{field}"),
                    value,
                },
                Error::Negative { field, value } => Error::Negative {
                    field: format!("moves[{k}].{field}"),
                    value,
                },
                e => e,
            })?;
        }
        if self.moves.is_empty() {
            return Err(Error::invalid(
                "moves",
                "[]",
                "a scenario needs at least one move",
            ));
        }
        let mut at = &self.start;
        for (k, m) in self.moves.iter().enumerate() {
            let gap = (m.from.q - at.q).amax();
            if gap.is_nan() || gap > 1e-9 {
                return Err(Error::invalid(
                    format!("moves[{k}].from"),
                    format!("{} {:?}", m.from.name, <[f64; DOF]>::from(m.from.q)),
                    format!(
                        "must equal the previous waypoint {} {:?}",
                        at.name,
                        <[f64; DOF]>::from(at.q)
                    ),
                ));
            }
            at = &m.to;
        }
        Ok(())
    }

    /// Plans every move with [`Segment::plan`] and the scenario's planner
    /// options. Errors name the move and waypoint, e.g. `moves[2].to (2a)`.
    pub fn plan(&self, robot: &Robot) -> Result<Plan> {
        self.plan_with(robot, None)
    }

    /// [`Scenario::plan`] with the controller that rule `taut` verifies in
    /// closed loop (default: the scenario's controller on `robot`); rule
    /// `taut` then checks the whole plan ([`crate::trajectory::taut::verify_plan`]).
    pub fn plan_with(&self, robot: &Robot, controller: Option<&CascadePd>) -> Result<Plan> {
        self.validate()?;
        let own;
        let controller = match controller {
            Some(c) => c,
            None if self.planner.rule == DurationRule::Taut
                || self.planner.verify != crate::trajectory::Verify::None =>
            {
                own = CascadePd::new(robot, &self.controller)?;
                &own
            }
            None => &Self::unused_controller(robot)?,
        };
        robot.check_pose(&format!("start ({})", self.start.name), &self.start.q)?;
        let mut segments = Vec::with_capacity(self.moves.len());
        for (k, m) in self.moves.iter().enumerate() {
            robot.check_pose(&format!("moves[{k}].to ({})", m.to.name), &m.to.q)?;
            let seg = Segment::plan_with(
                robot,
                &m.from.q,
                &m.to.q,
                m.payload,
                // Rule level's verification runs on the joined plan below.
                &PlannerOptions {
                    verify: crate::trajectory::Verify::None,
                    ..self.planner
                },
                Some(controller),
            );
            // Name the move in the planner's refusals (duration bound, tension).
            segments.push(seg.map_err(|e| {
                e.explained(|reason| {
                    format!("{reason} (moves[{k}]: {} -> {})", m.from.name, m.to.name)
                })
            })?);
        }
        let names = std::iter::once(&self.start)
            .chain(self.moves.iter().map(|m| &m.to))
            .map(|w| w.name.clone())
            .collect();
        let plan = Plan::new(segments, Some(names))?;
        if self.planner.rule == DurationRule::Taut {
            return crate::trajectory::taut::verify_plan(robot, plan, &self.planner, controller);
        }
        if self.planner.verify != crate::trajectory::Verify::None {
            return crate::trajectory::verify::verify_plan(robot, plan, &self.planner, controller);
        }
        Ok(plan)
    }

    /// A controller for rules that do not simulate (never run).
    fn unused_controller(robot: &Robot) -> Result<CascadePd> {
        CascadePd::new(robot, &ControllerConfig::default())
    }

    /// Parses a scenario from TOML (format in `docs/trajectory.md`). A bad
    /// file gives [`Error::Parse`] with the 1-based line and a message that
    /// names the key.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| toml_error(text, &e))?;
        file.into_scenario().map_err(|e| {
            let line = DeTable::parse(text).ok().and_then(|doc| {
                let root = DeValue::Table(doc.into_inner());
                let span = span_of(&root, error_field(&e)?)?;
                Some(line_at(text, span.start))
            });
            Error::Parse {
                format: "TOML",
                line,
                message: e.to_string(),
            }
        })
    }

    /// Reads a scenario from a TOML file.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self> {
        Scenario::from_toml_str(&read_text(path.as_ref())?)
    }
}

/// The field an error names, if any.
fn error_field(e: &Error) -> Option<&str> {
    match e {
        Error::NonFinite { field, .. }
        | Error::NonPositive { field, .. }
        | Error::Negative { field, .. }
        | Error::InvalidArgument { field, .. } => Some(field),
        _ => None,
    }
}

/// A pose as written in a file: position in m, yaw in degrees.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseFile {
    name: Option<String>,
    x: f64,
    y: f64,
    z: f64,
    delta_deg: f64,
}

impl PoseFile {
    fn waypoint(&self, field: &str, default_name: String) -> Result<Waypoint> {
        for (k, v) in [
            ("x", self.x),
            ("y", self.y),
            ("z", self.z),
            ("delta_deg", self.delta_deg),
        ] {
            check_finite(&format!("{field}.{k}"), v)?;
        }
        Ok(Waypoint::new(
            self.name.clone().unwrap_or(default_name),
            self.x,
            self.y,
            self.z,
            self.delta_deg,
        ))
    }
}

fn payload_from(field: &str, mass: f64, inertia_z: f64) -> Result<Payload> {
    check_non_negative(&format!("{field}.mass"), mass)?;
    check_non_negative(&format!("{field}.inertia_z"), inertia_z)?;
    Ok(Payload { mass, inertia_z })
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    name: Option<String>,
    mass: f64,
    #[serde(default)]
    inertia_z: f64,
    pick: PoseFile,
    place: PoseFile,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MoveFile {
    to: PoseFile,
    #[serde(default)]
    mass: f64,
    #[serde(default)]
    inertia_z: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    start: PoseFile,
    end: Option<PoseFile>,
    #[serde(default)]
    objects: Vec<ObjectFile>,
    #[serde(default)]
    moves: Vec<MoveFile>,
    #[serde(default)]
    planner: PlannerOptions,
    #[serde(default)]
    controller: ControllerConfig,
}

impl ScenarioFile {
    fn into_scenario(self) -> Result<Scenario> {
        let start = self.start.waypoint("start", "start".into())?;
        let mut scenario = match (self.objects.is_empty(), self.moves.is_empty()) {
            (false, true) => {
                let mut objects = Vec::with_capacity(self.objects.len());
                for (k, o) in self.objects.iter().enumerate() {
                    let f = format!("objects[{k}]");
                    let name = o.name.clone().unwrap_or_else(|| (k + 1).to_string());
                    objects.push(Object {
                        pick: o.pick.waypoint(&format!("{f}.pick"), String::new())?.q,
                        place: o.place.waypoint(&format!("{f}.place"), String::new())?.q,
                        payload: payload_from(&f, o.mass, o.inertia_z)?,
                        name,
                    });
                }
                let end = match &self.end {
                    Some(p) => p.waypoint("end", "end".into())?,
                    None => start.clone(),
                };
                Scenario::from_objects(start, &objects, end)
            }
            (true, false) => {
                if self.end.is_some() {
                    return Err(Error::invalid(
                        "end",
                        "table",
                        "only used with `objects`; with `moves` the last move's `to` is the end",
                    ));
                }
                let mut moves: Vec<Move> = Vec::with_capacity(self.moves.len());
                for (k, m) in self.moves.iter().enumerate() {
                    let f = format!("moves[{k}]");
                    let from = moves.last().map_or_else(|| start.clone(), |p| p.to.clone());
                    moves.push(Move {
                        from,
                        to: m.to.waypoint(&format!("{f}.to"), format!("w{}", k + 1))?,
                        payload: payload_from(&f, m.mass, m.inertia_z)?,
                    });
                }
                Scenario {
                    start,
                    moves,
                    planner: PlannerOptions::default(),
                    controller: ControllerConfig::default(),
                }
            }
            (empty, _) => {
                return Err(Error::invalid(
                    if empty { "objects" } else { "moves" },
                    if empty { "none" } else { "both" },
                    "give exactly one of `[[objects]]` (pick and place) or `[[moves]]`",
                ))
            }
        };
        scenario.planner = self.planner;
        scenario.controller = self.controller;
        scenario.planner.validate()?;
        Ok(scenario)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::Reference;
    use nalgebra::Vector4;

    const PAPER_TOML: &str = include_str!("../../../scenarios/paper.toml");

    fn parse_err(text: &str) -> (Option<usize>, String) {
        match Scenario::from_toml_str(text).unwrap_err() {
            Error::Parse { line, message, .. } => (line, message),
            e => panic!("not a parse error: {e:?}"),
        }
    }

    fn line_of(text: &str, needle: &str) -> usize {
        text.lines().position(|l| l.contains(needle)).unwrap() + 1
    }

    #[test]
    fn paper_file_is_table3() {
        assert_eq!(
            Scenario::from_toml_str(PAPER_TOML).unwrap(),
            Scenario::paper()
        );
        let s = Scenario::paper();
        assert_eq!(s.moves.len(), 11);
        let names: Vec<_> = std::iter::once(&s.start)
            .chain(s.moves.iter().map(|m| &m.to))
            .map(|w| w.name.as_str())
            .collect();
        assert_eq!(
            names,
            ["Q0", "1a", "1b", "2a", "2b", "3a", "3b", "4a", "4b", "5a", "5b", "Q0"]
        );
        let masses: Vec<_> = s.moves.iter().map(|m| m.payload.mass).collect();
        assert_eq!(
            masses,
            [0.0, 0.15, 0.0, 0.2, 0.0, 0.1, 0.0, 0.25, 0.0, 0.05, 0.0]
        );
        assert_eq!(
            s.moves[2].to.q,
            Vector4::new(0.38, 0.63, 0.25, 8f64.to_radians())
        );
        assert_eq!(s.start.q, Vector4::new(0.6, 0.6, 0.6, 0.0));
    }

    #[test]
    fn paper_plan_and_feasibility() {
        let robot = Robot::paper();
        let s = Scenario::paper();
        let plan = s.plan(&robot).unwrap();
        assert_eq!(plan.segments(), plan.segments());
        assert_eq!(Reference::segments(&plan), 11);
        for (k, seg) in plan.segments().iter().enumerate() {
            assert_eq!(seg.payload(), s.moves[k].payload);
            assert!(seg.min_az().1 >= s.planner.az_min);
        }
        // Object 2 rides from 2a to 2b.
        let t = plan.start_times()[3] + 0.5 * plan.segments()[3].duration();
        assert_eq!(plan.sample(t).payload.mass, 0.2);
        let rep = plan.feasibility(&robot).unwrap();
        // Statics at every waypoint agree with the holding torques.
        for w in &rep.waypoints {
            let tau = robot.holding_torques(&w.q, w.payload).unwrap();
            assert!((tau.component_div(&robot.drum_radius()) - w.tension).amax() < 1e-12);
        }
        // With the same-side geometry of docs/model.md, pair 2 is slack in statics
        // at 1a (yaw -9 deg); every other waypoint is feasible.
        let bad: Vec<_> = rep
            .infeasible_waypoints()
            .map(|w| (w.name.as_str(), w.tension))
            .collect();
        assert_eq!(bad.len(), 1, "{rep}");
        assert_eq!(bad[0].0, "1a");
        assert!(bad[0].1[1] < 0.0 && bad[0].1[0] > 0.0 && bad[0].1[2] > 0.0 && bad[0].1[3] > 0.0);
        assert!(
            rep.to_string().contains("waypoint 1 (1a) tensions ["),
            "{rep}"
        );
        // The tension rule therefore refuses this scenario, naming the pair.
        let mut strict = s.clone();
        strict.planner.rule = crate::trajectory::DurationRule::Tension;
        let e = strict.plan(&robot).unwrap_err();
        assert!(e.to_string().contains("static tension of pair 2"), "{e}");
        assert!(e.to_string().contains("(moves[0]: Q0 -> 1a)"), "{e}");
    }

    #[test]
    fn moves_form_equals_objects_form() {
        let text = r#"
start = { name = "Q0", x = 0.6, y = 0.6, z = 0.6, delta_deg = 0.0 }
[[moves]]
to = { name = "1a", x = 0.16, y = 0.86, z = 0.25, delta_deg = -9.0 }
[[moves]]
to = { name = "1b", x = 0.80, y = 0.80, z = 0.35, delta_deg = 0.0 }
mass = 0.15
[[moves]]
to = { name = "Q0", x = 0.6, y = 0.6, z = 0.6, delta_deg = 0.0 }
"#;
        let a = Scenario::from_toml_str(text).unwrap();
        let objects = [Object {
            name: "1".into(),
            pick: Vector4::new(0.16, 0.86, 0.25, (-9f64).to_radians()),
            place: Vector4::new(0.8, 0.8, 0.35, 0.0),
            payload: Payload::point(0.15),
        }];
        let q0 = Waypoint::new("Q0", 0.6, 0.6, 0.6, 0.0);
        assert_eq!(a, Scenario::from_objects(q0.clone(), &objects, q0));
        assert!(a.plan(&Robot::paper()).is_ok());
    }

    #[test]
    fn bad_files_name_key_and_line() {
        // Type error inside an inline table.
        let text = PAPER_TOML.replacen("y = 0.63", "y = \"near\"", 1);
        let (line, msg) = parse_err(&text);
        assert_eq!(line, Some(line_of(&text, "\"near\"")));
        assert!(msg.contains("objects[1].pick.y"), "{msg}");
        // Unknown key.
        let text = PAPER_TOML.replacen("b1 = 0.1", "b7 = 0.1", 1);
        let (line, msg) = parse_err(&text);
        assert_eq!(line, Some(line_of(&text, "b7 = 0.1")));
        assert!(msg.contains("b7"), "{msg}");
        // Bad enum value.
        let text = PAPER_TOML.replacen("\"cubic\"", "\"linear\"", 1);
        let (line, msg) = parse_err(&text);
        assert_eq!(line, Some(line_of(&text, "\"linear\"")));
        assert!(msg.contains("time_law"), "{msg}");
        // Values that parse but are invalid: the line of the key.
        let text = PAPER_TOML.replacen("b0 = 0.1", "b0 = -0.1", 1);
        let (line, msg) = parse_err(&text);
        assert_eq!(line, Some(line_of(&text, "b0 = -0.1")));
        assert!(msg.contains("planner.b0") && msg.contains("-0.1"), "{msg}");
        let text = PAPER_TOML.replacen("mass = 0.250", "mass = -0.25", 1);
        let (line, msg) = parse_err(&text);
        assert_eq!(line, Some(line_of(&text, "mass = -0.25")));
        assert!(msg.contains("objects[3].mass"), "{msg}");
        let text = PAPER_TOML.replacen(
            "z = 0.35, delta_deg = 0.0 }",
            "z = nan, delta_deg = 0.0 }",
            1,
        );
        let (line, msg) = parse_err(&text);
        assert_eq!(line, Some(line_of(&text, "z = nan")));
        assert!(msg.contains("objects[0].place.z"), "{msg}");
        // Missing key.
        let text = PAPER_TOML.replacen("mass = 0.100\n", "", 1);
        let (_, msg) = parse_err(&text);
        assert!(msg.contains("mass"), "{msg}");
        // Controller table checked too.
        let text = PAPER_TOML.replacen("\"measured\"", "\"sometimes\"", 1);
        let (line, msg) = parse_err(&text);
        assert_eq!(line, Some(line_of(&text, "\"sometimes\"")));
        assert!(msg.contains("damping"), "{msg}");
        // Neither or both of objects and moves.
        let start = "start = { x = 0.6, y = 0.6, z = 0.6, delta_deg = 0.0 }\n";
        let (_, msg) = parse_err(start);
        assert!(msg.contains("objects"), "{msg}");
        let both = format!(
            "{start}[[moves]]\nto = {{ x = 0.5, y = 0.5, z = 0.3, delta_deg = 0.0 }}\n{}",
            &PAPER_TOML[PAPER_TOML.find("[[objects]]").unwrap()..]
        );
        let (_, msg) = parse_err(&both);
        assert!(msg.contains("exactly one"), "{msg}");
        // Syntax error.
        let (line, _) = parse_err("start = { x = 0.6,\n");
        assert_eq!(line, Some(1));
    }

    #[test]
    fn plan_errors_name_the_waypoint() {
        let robot = Robot::paper();
        let mut s = Scenario::paper();
        s.moves[3].to.q.x = 1.5;
        s.moves[4].from.q.x = 1.5;
        let e = s.plan(&robot).unwrap_err();
        assert!(
            matches!(e, Error::OutsideFrame { ref field, .. } if field == "moves[3].to (2b)"),
            "{e}"
        );
        let mut s = Scenario::paper();
        s.moves[5].from.q.y += 0.01;
        let e = s.validate().unwrap_err();
        assert!(e.to_string().contains("moves[5].from"), "{e}");
        let mut s = Scenario::paper();
        s.moves.clear();
        assert!(s.plan(&robot).is_err());
    }

    #[test]
    fn load_reads_the_file_and_names_a_missing_one() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.toml");
        assert_eq!(Scenario::load(path).unwrap(), Scenario::paper());
        assert!(matches!(
            Scenario::load("/nonexistent/x.toml"),
            Err(Error::Io { .. })
        ));
    }
}
