//! `cspr.plan_pick_place`, `cspr.Segment`, `cspr.Plan` and
//! `cspr.Feasibility`: the pick-and-place planner and its reports.

use cspr_core::error::check_finite;
use cspr_core::model::PoseVector;
use cspr_core::trajectory::{Feasibility, Plan, PlannerOptions, Segment};
use cspr_core::{Payload, RefSample, Reference};
use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::control::{single, Obj, PyCascadePd};
use crate::convert::{scalar, to_numpy, Rows};
use crate::errors::to_py;
use crate::results::Named;
use crate::robot::PyRobot;
use crate::schema::{self, OptionSet};

impl OptionSet for PlannerOptions {
    const GROUP: &'static str = "planner";
    fn check(&self) -> cspr_core::Result<()> {
        self.validate()
    }
}

/// `base` with the keyword options of `kwargs` applied and checked through
/// the planner's schema ([`schema::parse`]; fields `planner.<name>`).
/// Unknown keywords raise TypeError.
pub fn with_planner_options(
    function: &str,
    base: PlannerOptions,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<PlannerOptions> {
    schema::parse(function, &base, kwargs)
}

/// The options as a dict (lengths m, accelerations m/s^2, tensions N,
/// torques N m, times s).
pub fn planner_dict<'py>(py: Python<'py>, o: &PlannerOptions) -> PyResult<Bound<'py, PyDict>> {
    schema::to_dict(py, o)
}

/// The serde name of a choice (`"cubic"`, `"taut"`).
fn serde_name<T: serde::Serialize>(v: T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        _ => String::new(),
    }
}

/// `as_(q, qd, qdd)` of `samples` as numpy arrays, (4,) each for a single
/// time or (N, 4) each.
fn sample_tuple<'py>(
    py: Python<'py>,
    as_: Named,
    rows: Rows,
    sample: impl Fn(usize) -> RefSample + Sync,
) -> PyResult<Obj<'py>> {
    let Some(n) = rows else {
        let s = sample(0);
        return as_.make(
            py,
            vec![
                to_numpy(py, None, &[s.q])?,
                to_numpy(py, None, &[s.qd])?,
                to_numpy(py, None, &[s.qdd])?,
            ],
        );
    };
    // Streamed: each row written into the three arrays as it is evaluated.
    let arrays = [0; 3].map(|_| crate::convert::output::<PoseVector>(py, rows));
    let [q, qd, qdd] = arrays;
    let (q, qd, qdd) = (q?, qd?, qdd?);
    {
        let (mut a, mut b, mut c) = (q.readwrite(), qd.readwrite(), qdd.readwrite());
        let (a, b, c) = (a.as_slice_mut()?, b.as_slice_mut()?, c.as_slice_mut()?);
        crate::guard::detached(py, || {
            for k in 0..n {
                cspr_core::interrupt::poll(k, "sampling")?;
                let s = sample(k);
                a[4 * k..4 * k + 4].copy_from_slice(s.q.as_slice());
                b[4 * k..4 * k + 4].copy_from_slice(s.qd.as_slice());
                c[4 * k..4 * k + 4].copy_from_slice(s.qdd.as_slice());
            }
            Ok::<_, cspr_core::Error>(())
        })?
        .map_err(to_py)?;
    }
    as_.make(py, vec![q.into_any(), qd.into_any(), qdd.into_any()])
}

/// One pick-and-place segment from a to b: vertical rise, quintic blend,
/// horizontal line, blend down, vertical descent, on a time law.
#[pyclass(frozen, module = "cspr", name = "Segment")]
#[derive(Debug, Clone)]
pub struct PySegment {
    inner: Segment,
}

#[pymethods]
impl PySegment {
    /// Duration T, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Payload mass carried, kg.
    #[getter]
    fn payload(&self) -> f64 {
        self.inner.payload().mass
    }

    /// "cubic" or "quintic" (the law of rules az and tension; rules
    /// optimal and taut time the path by their own profile).
    #[getter]
    fn time_law(&self) -> String {
        serde_name(self.inner.time_law())
    }

    /// The rule that chose the duration: "az", "tension", "optimal", "taut"
    /// or "level".
    #[getter]
    fn rule(&self) -> String {
        serde_name(self.inner.rule())
    }

    /// What rule taut chose, as a dict: floor_cap (N), window (s),
    /// closed_loop_min (N, the segment alone from rest), optimal_duration
    /// (s); None for other rules.
    #[getter]
    fn taut<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(c) = self.inner.taut_choice() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("floor_cap", c.floor_cap)?;
        d.set_item("window", c.window)?;
        d.set_item("closed_loop_min", c.closed_loop_min)?;
        d.set_item("optimal_duration", c.optimal_duration)?;
        Ok(Some(d))
    }

    /// What rule level's closed-loop verification chose, as a dict: plant
    /// ("rigid" or "elastic"), stretch (the uniform slow-down factor),
    /// closed_loop_min (N, the segment alone after the payload step),
    /// unverified_duration (s); None when not verified.
    #[getter]
    fn level<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(c) = self.inner.level_choice() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("plant", serde_name(c.plant))?;
        d.set_item("stretch", c.stretch)?;
        d.set_item("closed_loop_min", c.closed_loop_min)?;
        d.set_item("unverified_duration", c.unverified_duration)?;
        Ok(Some(d))
    }

    /// The input shaper of the time law, as a dict: kind ("zv", "zvd",
    /// "ei"), frequency (Hz, the lowest drum-visible natural frequency
    /// along the segment), length (s, what it adds to the duration),
    /// amplitudes and times (s) of its impulses; None without one.
    #[getter]
    fn shaper<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(sh) = self.inner.profile().map(|p| *p.shaper()) else {
            return Ok(None);
        };
        if sh.kind == cspr_core::trajectory::ShaperKind::None {
            return Ok(None);
        }
        let d = PyDict::new(py);
        d.set_item("kind", serde_name(sh.kind))?;
        d.set_item("frequency", sh.frequency)?;
        d.set_item("length", sh.length())?;
        let (a, t): (Vec<f64>, Vec<f64>) = sh.impulses().unzip();
        d.set_item("amplitudes", a)?;
        d.set_item("times", t)?;
        Ok(Some(d))
    }

    /// The geometric path at path variable s (m, in [0, length]; clamped):
    /// (Q, dQ/ds, d2Q/ds2), (4,) each for a float, (N, 4) each for an array
    /// of N values. This is the path that every rule times.
    fn path<'py>(&self, py: Python<'py>, s: &Obj<'py>) -> PyResult<Obj<'py>> {
        let s = scalar("s", s, check_finite)?;
        let rows = s.shape().1;
        sample_tuple(py, Named::PathPoint, rows, |k| {
            let p = self.inner.path_at(s.at(k));
            RefSample {
                q: p.q,
                qd: p.dq,
                qdd: p.ddq,
                ..Default::default()
            }
        })
    }

    /// Start pose a, (4,).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        to_numpy(py, None, &[self.inner.path().start()])
    }

    /// End pose b, (4,).
    #[getter]
    fn end<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        to_numpy(py, None, &[self.inner.path().end()])
    }

    /// Path length S (path variable range), m.
    #[getter]
    fn length(&self) -> f64 {
        self.inner.path().length()
    }

    /// The corner poses P1..P4 (ends of the blends), (4, 4), or None for a
    /// straight vertical move.
    #[getter]
    fn corners<'py>(&self, py: Python<'py>) -> PyResult<Option<Obj<'py>>> {
        match self.inner.path().corners() {
            None => Ok(None),
            Some(c) => Ok(Some(to_numpy(py, Some(4), &c.map(|c| c.q))?)),
        }
    }

    /// The reference at time t (s from the segment start): (q, qd, qdd),
    /// (4,) each for a float, (N, 4) each for an array of N times. Before 0
    /// the start pose is held at rest, after the duration the end pose.
    /// (Plan.sample_every(dt) samples a whole plan on a time step instead.)
    fn at<'py>(&self, py: Python<'py>, t: &Obj<'py>) -> PyResult<Obj<'py>> {
        self.sample(py, t)
    }

    /// The old name of Segment.at(t), kept working.
    fn sample<'py>(&self, py: Python<'py>, t: &Obj<'py>) -> PyResult<Obj<'py>> {
        let t = scalar("t", t, check_finite)?;
        let rows = t.shape().1;
        sample_tuple(py, Named::Sample, rows, |k| self.inner.sample(t.at(k)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Segment(start={:?}, end={:?}, duration={} s, payload={} kg, rule='{}', time_law='{}')",
            self.inner.path().start().as_slice(),
            self.inner.path().end().as_slice(),
            self.inner.duration(),
            self.inner.payload().mass,
            self.rule(),
            self.time_law()
        )
    }
}

/// Plans one pick-and-place segment from pose `qa` to `qb` carrying
/// `payload` (kg). `planner_options`: h0, h1, b0, b1, b2 (m),
/// time_law="cubic"|"quintic", rule="az"|"tension"|"optimal"|"taut"|"level",
/// az_min (m/s^2), tension_min (N), grid (s), samples, max_duration (s),
/// tension_max (N), torque_max (N m). `controller`: the CascadePD that
/// rule taut verifies in closed loop (None: the default controller).
#[pyfunction]
#[pyo3(signature = (robot, qa, qb, payload = None, controller = None, **planner_options),
       text_signature = "(robot, qa, qb, payload=0.0, controller=None, **planner_options)")]
pub fn plan_pick_place(
    py: Python<'_>,
    robot: PyRef<'_, PyRobot>,
    qa: &Obj<'_>,
    qb: &Obj<'_>,
    payload: Option<&Obj<'_>>,
    controller: Option<PyRef<'_, PyCascadePd>>,
    planner_options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PySegment> {
    let (a, b) = (single("qa", qa)?, single("qb", qb)?);
    let payload = crate::convert::real_or("payload", payload, 0.0)?;
    let o = with_planner_options(
        "plan_pick_place",
        PlannerOptions::default(),
        planner_options,
    )?;
    let robot = robot.robot();
    let c = controller.map(|c| c.build(robot)).transpose()?;
    let inner = crate::guard::detached(py, || {
        Segment::plan_with(robot, &a, &b, Payload::point(payload), &o, c.as_ref())
    })?
    .map_err(to_py)?;
    Ok(PySegment { inner })
}

/// A planned sequence of segments (a scenario's plan): the reference of a
/// closed-loop run.
#[pyclass(frozen, module = "cspr", name = "Plan")]
#[derive(Debug, Clone)]
pub struct PyPlan {
    inner: Plan,
}

impl PyPlan {
    /// The core plan.
    pub fn plan(&self) -> &Plan {
        &self.inner
    }
}

impl From<Plan> for PyPlan {
    fn from(inner: Plan) -> Self {
        PyPlan { inner }
    }
}

#[pymethods]
impl PyPlan {
    /// Total duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Waypoint names, one more than the segments.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names().to_vec()
    }

    /// Waypoint poses, (segments + 1, 4).
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        let w = self.inner.waypoints();
        to_numpy(py, Some(w.len()), &w)
    }

    /// Start time of each segment, s.
    #[getter]
    fn start_times<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        Ok(self
            .inner
            .start_times()
            .to_vec()
            .into_pyarray(py)
            .into_any())
    }

    /// The segments.
    #[getter]
    fn segments(&self) -> Vec<PySegment> {
        self.inner
            .segments()
            .iter()
            .map(|s| PySegment { inner: s.clone() })
            .collect()
    }

    fn __len__(&self) -> usize {
        self.inner.segments().len()
    }

    /// The reference sampled every `dt` s from 0 to the end (as a closed
    /// loop at period dt sees it): a dict of arrays t (N,), q, qd, qdd
    /// (N, 4), payload (N,, kg) and segment (N,, int). The size is checked
    /// against the log limit before anything is allocated (TooLargeError).
    /// (Segment.at(t) samples one segment at given times instead.)
    fn sample_every<'py>(&self, py: Python<'py>, dt: &Obj<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dt = crate::convert::Real::parse("dt", dt)?;
        let samples = self.inner.sample_every(dt).map_err(to_py)?;
        let n = samples.len();
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let d = PyDict::new(py);
        let (q, qd, qdd) =
            sample_tuple(py, Named::Sample, Some(n), |k| samples[k])?
                .extract::<(Obj, Obj, Obj)>()?;
        d.set_item("t", t.into_pyarray(py))?;
        d.set_item("q", q)?;
        d.set_item("qd", qd)?;
        d.set_item("qdd", qdd)?;
        let payload: Vec<f64> = samples.iter().map(|s| s.payload.mass).collect();
        d.set_item("payload", payload.into_pyarray(py))?;
        let segment: Vec<i64> = samples.iter().map(|s| s.segment as i64).collect();
        d.set_item("segment", segment.into_pyarray(py))?;
        Ok(d)
    }

    /// The old name of Plan.sample_every(dt), kept working.
    fn sample<'py>(&self, py: Python<'py>, dt: &Obj<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.sample_every(py, dt)
    }

    /// The whole plan's closed-loop minimum pair tension (N) as rule taut
    /// (or rule level with verify="rigid") verified it (rigid plant, dt =
    /// 1e-3 s, the planning controller); None otherwise.
    #[getter]
    fn verified_min_tension(&self) -> Option<f64> {
        self.inner.verified_min_tension()
    }

    /// The whole plan's closed-loop minimum cable tension (N) on the
    /// elastic plant, as rule level with verify="elastic" verified it (the
    /// planning controller, dt = 1e-3 s, 10 RK4 substeps); None otherwise.
    #[getter]
    fn verified_min_cable_tension(&self) -> Option<f64> {
        self.inner.verified_min_cable_tension()
    }

    /// The plant the plan was verified on in closed loop: "rigid",
    /// "elastic", or None when not verified.
    #[getter]
    fn verified_plant(&self) -> Option<String> {
        self.inner.verified_plant().map(serde_name)
    }

    /// The feasibility report on `robot`: static tensions at every
    /// waypoint, lowest reference tension per segment. With `rules=True`,
    /// also each segment's duration under rules az, tension, optimal and
    /// (with `controller`, a CascadePD) taut, planned with the options
    /// `planner_options` (default: the planner's defaults).
    #[pyo3(signature = (robot, rules = false, controller = None, **planner_options))]
    fn feasibility(
        &self,
        py: Python<'_>,
        robot: PyRef<'_, PyRobot>,
        rules: bool,
        controller: Option<PyRef<'_, PyCascadePd>>,
        planner_options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyFeasibility> {
        let robot = robot.robot();
        let inner = if rules {
            let o = with_planner_options(
                "Plan.feasibility",
                PlannerOptions::default(),
                planner_options,
            )?;
            let c = controller.map(|c| c.build(robot)).transpose()?;
            crate::guard::detached(py, || {
                self.inner.feasibility_with_rules(robot, &o, c.as_ref())
            })?
        } else {
            self.inner.feasibility(robot)
        };
        Ok(PyFeasibility {
            inner: inner.map_err(to_py)?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Plan({} segments, {} s, waypoints {:?})",
            self.inner.segments().len(),
            self.inner.duration(),
            self.inner.names()
        )
    }
}

/// Feasibility of a plan. str() is the printed report; to_dict() the data.
#[pyclass(frozen, module = "cspr", name = "Feasibility")]
#[derive(Debug, Clone)]
pub struct PyFeasibility {
    inner: Feasibility,
}

#[pymethods]
impl PyFeasibility {
    /// True when every waypoint tension and every segment's lowest
    /// reference tension is > 0.
    #[getter]
    fn feasible(&self) -> bool {
        self.inner.feasible()
    }

    /// Names of the waypoints with a static pair tension <= 0.
    #[getter]
    fn infeasible_waypoints(&self) -> Vec<String> {
        self.inner
            .infeasible_waypoints()
            .map(|w| w.name.clone())
            .collect()
    }

    /// The report as a dict: feasible, waypoints (index, name, q, payload,
    /// tension, feasible, level_margin (N, the weakest of the 8 cables held
    /// level), level (level_margin > 0: no cable slack at rest)) and segments (index, from, to, duration, payload,
    /// min_tension, min_pair (0-based), min_time, min_az, min_az_time,
    /// level_margin (N, the lowest over the reference poses at the check
    /// times, held level at rest with the segment's payload),
    /// level_margin_q and level_margin_time (s, plan time) where it occurs,
    /// level (level_margin > 0: every pose along it can be held level)).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("feasible", self.inner.feasible())?;
        let w = PyList::empty(py);
        for r in &self.inner.waypoints {
            let e = PyDict::new(py);
            e.set_item("index", r.index)?;
            e.set_item("name", &r.name)?;
            e.set_item("q", r.q.as_slice().to_vec())?;
            e.set_item("payload", r.payload.mass)?;
            e.set_item("tension", r.tension.as_slice().to_vec())?;
            e.set_item("feasible", r.feasible())?;
            e.set_item("level_margin", r.level_margin)?;
            e.set_item("level", r.level())?;
            w.append(e)?;
        }
        d.set_item("waypoints", w)?;
        let s = PyList::empty(py);
        for r in &self.inner.segments {
            let e = PyDict::new(py);
            e.set_item("index", r.index)?;
            e.set_item("from", &r.from)?;
            e.set_item("to", &r.to)?;
            e.set_item("duration", r.duration)?;
            e.set_item("payload", r.payload.mass)?;
            e.set_item("min_tension", r.min_tension)?;
            e.set_item("min_pair", r.min_pair)?;
            e.set_item("min_time", r.min_time)?;
            e.set_item("min_az", r.min_az)?;
            e.set_item("min_az_time", r.min_az_time)?;
            e.set_item("level_margin", r.level_margin)?;
            e.set_item("level_margin_q", r.level_margin_q.as_slice().to_vec())?;
            e.set_item("level_margin_time", r.level_margin_time)?;
            e.set_item("level", r.level())?;
            s.append(e)?;
        }
        d.set_item("segments", s)?;
        let r = PyList::empty(py);
        for x in &self.inner.rule_durations {
            let e = PyDict::new(py);
            e.set_item("az", x.az)?;
            e.set_item("tension", x.tension)?;
            e.set_item("optimal", x.optimal)?;
            e.set_item("taut", x.taut)?;
            r.append(e)?;
        }
        d.set_item("rule_durations", r)?;
        d.set_item("verified_min_tension", self.inner.verified_min_tension)?;
        d.set_item(
            "verified_min_cable_tension",
            self.inner.verified_min_cable_tension,
        )?;
        d.set_item("verified_plant", self.inner.verified_plant.map(serde_name))?;
        Ok(d)
    }

    fn __str__(&self) -> String {
        self.inner.to_string()
    }

    fn __repr__(&self) -> String {
        format!(
            "<Feasibility: {} waypoints, {} segments, {}>",
            self.inner.waypoints.len(),
            self.inner.segments.len(),
            if self.inner.feasible() {
                "feasible".to_string()
            } else {
                format!("INFEASIBLE at {:?}", self.infeasible_waypoints())
            }
        )
    }
}
