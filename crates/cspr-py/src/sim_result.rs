//! `cspr.SimResult`: a closed-loop run's log as numpy arrays, its summary
//! and final state, and what a run on the elastic plant adds (roll and
//! pitch, the eight cable tensions, the elastic summary).

use cspr_core::sim::elastic::{ElasticParts, ElasticSummary};
use cspr_core::sim::{SimResult, Summary};
use cspr_core::State;
use numpy::ndarray::{Array2, Array3};
use numpy::IntoPyArray;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use crate::control::Obj;
use crate::convert::to_numpy;
use crate::results::Named;

/// The closed-loop result: numpy arrays with one row per control step,
/// the summary, the final state.
#[pyclass(frozen, module = "cspr", name = "SimResult")]
pub struct PySimResult {
    /// Time t_k = k dt, s, (N,).
    #[pyo3(get)]
    t: Py<PyAny>,
    /// Plant pose Q, (N, 4).
    #[pyo3(get)]
    q: Py<PyAny>,
    /// Plant pose rate Q', (N, 4).
    #[pyo3(get)]
    qd: Py<PyAny>,
    /// Reference pose Q*, (N, 4).
    #[pyo3(get)]
    q_ref: Py<PyAny>,
    /// Measured drum angles, rad, (N, 4).
    #[pyo3(get)]
    alpha: Py<PyAny>,
    /// Reference drum angles, rad, (N, 4).
    #[pyo3(get)]
    alpha_ref: Py<PyAny>,
    /// Torques, N m, (N, 4).
    #[pyo3(get)]
    tau: Py<PyAny>,
    /// Feedforward part, N m, (N, 4).
    #[pyo3(get)]
    tau_ff: Py<PyAny>,
    /// Feedback part, N m, (N, 4).
    #[pyo3(get)]
    tau_fb: Py<PyAny>,
    /// Pair tensions (minimum over the step's substeps), N, (N, 4).
    #[pyo3(get)]
    tension: Py<PyAny>,
    /// Payload carried, kg, (N,).
    #[pyo3(get)]
    payload: Py<PyAny>,
    /// Segment index, (N,) int64.
    #[pyo3(get)]
    segment: Py<PyAny>,
    /// End of the last control step run, s.
    #[pyo3(get)]
    final_time: f64,
    rows: usize,
    final_state: State,
    summary: Summary,
    /// Roll, pitch, cable tensions and summary of an elastic run.
    pub(crate) elastic: Option<ElasticExtra>,
}

/// `v` (4 values per row) as an (N, 4) array, moved, not copied.
fn rows4(py: Python<'_>, n: usize, v: Vec<f64>) -> PyResult<Py<PyAny>> {
    let a =
        Array2::from_shape_vec((n, 4), v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}

impl PySimResult {
    pub fn new(py: Python<'_>, r: SimResult) -> PyResult<Self> {
        let log = r.log.unwrap_or_default();
        let n = log.len();
        let segment: Vec<i64> = log.segment.iter().map(|&s| s as i64).collect();
        Ok(PySimResult {
            t: log.t.into_pyarray(py).into_any().unbind(),
            q: rows4(py, n, log.q)?,
            qd: rows4(py, n, log.qd)?,
            q_ref: rows4(py, n, log.q_ref)?,
            alpha: rows4(py, n, log.alpha)?,
            alpha_ref: rows4(py, n, log.alpha_ref)?,
            tau: rows4(py, n, log.tau)?,
            tau_ff: rows4(py, n, log.tau_ff)?,
            tau_fb: rows4(py, n, log.tau_fb)?,
            tension: rows4(py, n, log.tension)?,
            payload: log.payload.into_pyarray(py).into_any().unbind(),
            segment: segment.into_pyarray(py).into_any().unbind(),
            final_time: r.final_time,
            rows: n,
            final_state: r.final_state,
            summary: r.summary,
            elastic: r.elastic.map(|e| extra(py, *e)).transpose()?,
        })
    }
}

/// `value` serialised to JSON and loaded as Python objects.
fn to_python<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Obj<'py>> {
    let text = serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

#[pymethods]
impl PySimResult {
    /// The summary as a dict: overall and segments (steps, duration,
    /// max_error_x/y/z/delta, max_error_3d, min_tension, max_tension,
    /// slack_time, min_ref_accel_z, slack_intervals: pair, start, end,
    /// min_tension, segment), stopped, dt, substeps, slack_threshold (N;
    /// also under its former name tension_min).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        let d = to_python(py, &self.summary)?;
        d.set_item("tension_min", self.summary.slack_threshold)?;
        if let Some(e) = &self.elastic {
            add_summary(py, &d, e)?;
        }
        Ok(d)
    }

    /// Where the run stopped on slack (time, pair, tension, segment), or
    /// None.
    #[getter]
    fn stopped<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        to_python(py, &self.summary.stopped)
    }

    /// Plant state at final_time: `State(q (4,), qd (4,))`, a named tuple.
    #[getter]
    fn final_state<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        let x = &self.final_state;
        Named::State.make(
            py,
            vec![to_numpy(py, None, &[x.q])?, to_numpy(py, None, &[x.qd])?],
        )
    }

    /// The summary as a text table (cspr_core's `Display` of the summary):
    /// one row per segment and overall (errors in mm and degrees, tensions
    /// in N), the slack intervals and where the run stopped. `names`: the
    /// waypoint names (one more than the segments), to label the segments.
    #[pyo3(signature = (names = None))]
    fn report(&self, names: Option<Vec<String>>) -> String {
        self.summary.report(names.as_deref())
    }

    /// The summary table, as report().
    fn __str__(&self) -> String {
        self.summary.to_string()
    }

    fn __len__(&self) -> usize {
        self.rows
    }

    fn __repr__(&self) -> String {
        let o = &self.summary.overall;
        format!(
            "SimResult({} steps, dt={} s, substeps={}, max 3D error {:.3e} m, {} slack intervals{})",
            self.rows,
            self.summary.dt,
            self.summary.substeps,
            o.max_error_3d,
            o.slack_intervals.len(),
            if self.summary.stopped.is_some() { ", stopped on slack" } else { "" }
        )
    }
}

/// The parts of a [`PySimResult`], for pickling (`crate::pickle`): the
/// twelve log arrays in field order, the final time, the final state and
/// the summary.
pub(crate) struct SimResultParts {
    pub arrays: [Py<PyAny>; 12],
    pub final_time: f64,
    pub final_state: State,
    pub summary: Summary,
}

impl PySimResult {
    /// Its parts (the arrays shared, not copied).
    pub(crate) fn parts(&self, py: Python<'_>) -> SimResultParts {
        let a = [
            &self.t,
            &self.q,
            &self.qd,
            &self.q_ref,
            &self.alpha,
            &self.alpha_ref,
            &self.tau,
            &self.tau_ff,
            &self.tau_fb,
            &self.tension,
            &self.payload,
            &self.segment,
        ];
        SimResultParts {
            arrays: a.map(|x| x.clone_ref(py)),
            final_time: self.final_time,
            final_state: self.final_state,
            summary: self.summary.clone(),
        }
    }

    /// A result from its parts; `rows` is the length of the time array.
    pub(crate) fn from_parts(p: SimResultParts, rows: usize) -> Self {
        let [t, q, qd, q_ref, alpha, alpha_ref, tau, tau_ff, tau_fb, tension, payload, segment] =
            p.arrays;
        PySimResult {
            t,
            q,
            qd,
            q_ref,
            alpha,
            alpha_ref,
            tau,
            tau_ff,
            tau_fb,
            tension,
            payload,
            segment,
            final_time: p.final_time,
            rows,
            final_state: p.final_state,
            summary: p.summary,
            // Set by the caller for a result of the elastic plant.
            elastic: None,
        }
    }
}

/// What an elastic run adds to its SimResult.
pub struct ElasticExtra {
    roll_pitch: Py<PyAny>,
    cable_tension: Py<PyAny>,
    summary: ElasticSummary,
}

impl ElasticExtra {
    /// roll_pitch, cable_tension (shared, not copied) and the summary, for pickling.
    pub fn parts(&self, py: Python<'_>) -> (Py<PyAny>, Py<PyAny>, &ElasticSummary) {
        (
            self.roll_pitch.clone_ref(py),
            self.cable_tension.clone_ref(py),
            &self.summary,
        )
    }

    /// The parts of [`ElasticExtra::parts`] put back together.
    pub fn from_parts(
        roll_pitch: Py<PyAny>,
        cable_tension: Py<PyAny>,
        summary: ElasticSummary,
    ) -> Self {
        ElasticExtra {
            roll_pitch,
            cable_tension,
            summary,
        }
    }
}

/// The Python parts of an elastic run's [`ElasticParts`]: roll_pitch
/// (N, 2) and cable_tension (N, 4, 2) arrays, moved, not copied.
pub fn extra(py: Python<'_>, parts: ElasticParts) -> PyResult<ElasticExtra> {
    let log = parts.log.unwrap_or_default();
    let n = log.roll_pitch.len() / 2;
    let rp = Array2::from_shape_vec((n, 2), log.roll_pitch)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    let ct = Array3::from_shape_vec((n, 4, 2), log.cable_tension)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(ElasticExtra {
        roll_pitch: rp.into_pyarray(py).into_any().unbind(),
        cable_tension: ct.into_pyarray(py).into_any().unbind(),
        summary: parts.summary,
    })
}

/// Adds the elastic summary to the summary dict `d` under "elastic":
/// cable_slack (pair, side, start, end, min_tension), max_roll, max_pitch
/// (rad), lowest_frequency (time, q, payload, frequency Hz),
/// waypoint_frequencies, highest_frequency (Hz), timestep (s).
pub fn add_summary<'py>(py: Python<'py>, d: &Obj<'py>, e: &ElasticExtra) -> PyResult<()> {
    let text = serde_json::to_string(&e.summary)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    d.set_item(
        "elastic",
        py.import("json")?.call_method1("loads", (text,))?,
    )
}

#[pymethods]
impl PySimResult {
    /// Roll and pitch (N, 2), rad, at the control instants; None for a run
    /// on the rigid plant (which holds them at zero).
    #[getter]
    fn roll_pitch(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.elastic.as_ref().map(|e| e.roll_pitch.clone_ref(py))
    }

    /// Cable tensions (N, 4, 2): pair i, [upper, lower], N, minimum over
    /// the step's substeps; None for a run on the rigid plant.
    #[getter]
    fn cable_tension(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.elastic.as_ref().map(|e| e.cable_tension.clone_ref(py))
    }
}
