//! `cspr.plan_pick_place`, `cspr.Segment`, `cspr.Plan` and
//! `cspr.Feasibility`: the pick-and-place planner and its reports.

use cspr_core::error::check_finite;
use cspr_core::nalgebra::Vector4;
use cspr_core::sim::step_count;
use cspr_core::trajectory::{DurationRule, Feasibility, Plan, PlannerOptions, Segment, TimeLaw};
use cspr_core::{Payload, RefSample, Reference};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::control::{choice, float_option, keywords, name_of, pose, str_option, Obj};
use crate::convert::{scalar, to_numpy, Rows};
use crate::errors::{invalid_input, to_py};
use crate::robot::PyRobot;

/// Time laws by name.
pub const TIME_LAW: [(&str, TimeLaw); 2] =
    [("cubic", TimeLaw::Cubic), ("quintic", TimeLaw::Quintic)];
/// Duration rules by name.
pub const RULE: [(&str, DurationRule); 2] =
    [("az", DurationRule::Az), ("tension", DurationRule::Tension)];

/// The planner option names.
pub const PLANNER_OPTIONS: [&str; 12] = [
    "h0",
    "h1",
    "b0",
    "b1",
    "b2",
    "time_law",
    "rule",
    "az_min",
    "tension_min",
    "grid",
    "samples",
    "max_duration",
];

/// `base` with the keyword options of `kwargs` applied and checked
/// ([`PlannerOptions::validate`], fields `planner.<name>`). Unknown
/// keywords raise TypeError.
pub fn with_planner_options(
    function: &str,
    base: PlannerOptions,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<PlannerOptions> {
    let mut o = base;
    for (key, value) in keywords(function, kwargs, &PLANNER_OPTIONS)? {
        set_planner_option(&mut o, &key, &value)?;
    }
    o.validate().map_err(to_py)?;
    Ok(o)
}

/// Sets one planner option by name (one of [`PLANNER_OPTIONS`]).
pub fn set_planner_option(o: &mut PlannerOptions, key: &str, value: &Obj<'_>) -> PyResult<()> {
    let field = format!("planner.{key}");
    let f = || float_option(&field, value);
    match key {
        "h0" => o.h0 = f()?,
        "h1" => o.h1 = f()?,
        "b0" => o.b0 = f()?,
        "b1" => o.b1 = f()?,
        "b2" => o.b2 = f()?,
        "az_min" => o.az_min = f()?,
        "tension_min" => o.tension_min = f()?,
        "grid" => o.grid = f()?,
        "max_duration" => o.max_duration = f()?,
        "time_law" => o.time_law = choice(&field, &str_option(&field, value)?, &TIME_LAW)?,
        "rule" => o.rule = choice(&field, &str_option(&field, value)?, &RULE)?,
        _ => {
            // "samples"
            o.samples = value.extract::<usize>().map_err(|_| {
                invalid_input(
                    &field,
                    format!(
                        "`{field}` must be an integer >= 2, got {}",
                        crate::control::repr(value)
                    ),
                )
            })?
        }
    }
    Ok(())
}

/// The options as a dict (lengths m, accelerations m/s^2, tensions N, times s).
pub fn planner_dict<'py>(py: Python<'py>, o: &PlannerOptions) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in [
        ("h0", o.h0),
        ("h1", o.h1),
        ("b0", o.b0),
        ("b1", o.b1),
        ("b2", o.b2),
        ("az_min", o.az_min),
        ("tension_min", o.tension_min),
        ("grid", o.grid),
        ("max_duration", o.max_duration),
    ] {
        d.set_item(k, v)?;
    }
    d.set_item("time_law", name_of(o.time_law, &TIME_LAW))?;
    d.set_item("rule", name_of(o.rule, &RULE))?;
    d.set_item("samples", o.samples)?;
    Ok(d)
}

/// `(q, qd, qdd)` of `samples` as numpy arrays, (4,) each for a single
/// time or (N, 4) each.
fn sample_tuple<'py>(
    py: Python<'py>,
    rows: Rows,
    samples: &[RefSample],
) -> PyResult<Bound<'py, PyTuple>> {
    let pick = |f: fn(&RefSample) -> Vector4<f64>| samples.iter().map(f).collect::<Vec<_>>();
    PyTuple::new(
        py,
        [
            to_numpy(py, rows, &pick(|s| s.q))?,
            to_numpy(py, rows, &pick(|s| s.qd))?,
            to_numpy(py, rows, &pick(|s| s.qdd))?,
        ],
    )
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

    /// "cubic" or "quintic".
    #[getter]
    fn time_law(&self) -> &'static str {
        name_of(self.inner.time_law(), &TIME_LAW)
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
    /// (4,) each for a float, (N, 4) each for an array of N times. Outside
    /// [0, T] the end pose is held at rest.
    fn sample<'py>(&self, py: Python<'py>, t: &Obj<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let t = scalar("t", t, check_finite)?;
        let rows = t.shape().1;
        let samples: Vec<RefSample> = (0..rows.unwrap_or(1))
            .map(|k| self.inner.sample(t.at(k)))
            .collect();
        sample_tuple(py, rows, &samples)
    }

    fn __repr__(&self) -> String {
        format!(
            "Segment(start={:?}, end={:?}, duration={} s, payload={} kg, time_law='{}')",
            self.inner.path().start().as_slice(),
            self.inner.path().end().as_slice(),
            self.inner.duration(),
            self.inner.payload().mass,
            self.time_law()
        )
    }
}

/// Plans one pick-and-place segment from pose `qa` to `qb` carrying
/// `payload` (kg). `planner_options`: h0, h1, b0, b1, b2 (m),
/// time_law="cubic"|"quintic", rule="az"|"tension", az_min (m/s^2),
/// tension_min (N), grid (s), samples, max_duration (s).
#[pyfunction]
#[pyo3(signature = (robot, qa, qb, payload = 0.0, **planner_options))]
pub fn plan_pick_place(
    robot: PyRef<'_, PyRobot>,
    qa: &Obj<'_>,
    qb: &Obj<'_>,
    payload: f64,
    planner_options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PySegment> {
    let (a, b) = (pose("qa", qa)?, pose("qb", qb)?);
    let o = with_planner_options(
        "plan_pick_place",
        PlannerOptions::default(),
        planner_options,
    )?;
    let inner = cspr_core::plan_pick_place(robot.robot(), &a, &b, Payload::point(payload), &o)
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
    /// (N, 4), payload (N,, kg) and segment (N,, int).
    fn sample<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<Bound<'py, PyDict>> {
        let dt = cspr_core::error::check_positive("dt", dt).map_err(to_py)?;
        let n = step_count(self.inner.duration(), dt).map_err(to_py)?;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let samples: Vec<RefSample> = t.iter().map(|&t| self.inner.sample(t)).collect();
        let d = PyDict::new(py);
        let (q, qd, qdd) = sample_tuple(py, Some(n), &samples)?.extract::<(Obj, Obj, Obj)>()?;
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

    /// The feasibility report on `robot`: static tensions at every
    /// waypoint, lowest reference tension per segment.
    fn feasibility(&self, robot: PyRef<'_, PyRobot>) -> PyResult<PyFeasibility> {
        Ok(PyFeasibility {
            inner: self.inner.feasibility(robot.robot()).map_err(to_py)?,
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
    /// tension, feasible) and segments (index, from, to, duration, payload,
    /// min_tension, min_pair (0-based), min_time, min_az, min_az_time).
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
            s.append(e)?;
        }
        d.set_item("segments", s)?;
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
