//! `cspr.Scenario`: a start pose, moves with payloads, planner and
//! controller options (Table 3 built in, or from TOML).

use std::path::PathBuf;

use cspr_core::Scenario;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use crate::control::Obj;
use crate::convert::to_numpy;
use crate::errors::to_py;
use crate::robot::PyRobot;
use crate::schema;
use crate::trajectory::{planner_dict, with_planner_options, PyPlan};

/// A pick-and-place scenario: start pose, moves (each from the previous
/// waypoint to the next, carrying a payload), planner options and
/// controller options.
#[pyclass(frozen, module = "cspr", name = "Scenario")]
#[derive(Debug, Clone)]
pub struct PyScenario {
    inner: Scenario,
}

impl PyScenario {
    /// The core scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.inner
    }
}

impl From<Scenario> for PyScenario {
    fn from(inner: Scenario) -> Self {
        PyScenario { inner }
    }
}

#[pymethods]
impl PyScenario {
    /// Table 3 of the paper: from Q0 = (0.6, 0.6, 0.6, 0) through five
    /// objects and back, 11 segments, default options.
    #[staticmethod]
    fn paper() -> Self {
        PyScenario {
            inner: Scenario::paper(),
        }
    }

    /// Reads a scenario from a TOML file (format in docs/trajectory.md). A
    /// bad file raises ParseError naming the key and the line.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let text = crate::robot::read_file(py, &path)?;
        let inner = crate::robot::parse_text(py, text, Scenario::from_toml_str)?;
        Ok(PyScenario { inner })
    }

    /// Parses a scenario from TOML text (at most 16 MiB, the bound of a
    /// file).
    #[staticmethod]
    fn from_toml_str(py: Python<'_>, text: &Bound<'_, PyString>) -> PyResult<Self> {
        let text = crate::robot::text_arg("text", text)?;
        let inner = crate::robot::parse_text(py, text, Scenario::from_toml_str)?;
        Ok(PyScenario { inner })
    }

    /// Plans every move on `robot` with the scenario's planner options,
    /// overridden by `planner_options` (as in plan_pick_place).
    /// `controller`: the CascadePD that rule taut verifies in closed loop
    /// (None: the scenario's controller options on `robot`).
    #[pyo3(signature = (robot, controller = None, **planner_options))]
    fn plan(
        &self,
        py: Python<'_>,
        robot: PyRef<'_, PyRobot>,
        controller: Option<PyRef<'_, crate::control::PyCascadePd>>,
        planner_options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyPlan> {
        let mut s = self.inner.clone();
        s.planner = with_planner_options("Scenario.plan", s.planner, planner_options)?;
        let robot = robot.robot();
        let c = controller.map(|c| c.build(robot)).transpose()?;
        crate::guard::detached(py, || s.plan_with(robot, c.as_ref()))?
            .map(PyPlan::from)
            .map_err(to_py)
    }

    /// Waypoint names: the start and the end of every move.
    #[getter]
    fn names(&self) -> Vec<String> {
        std::iter::once(&self.inner.start)
            .chain(self.inner.moves.iter().map(|m| &m.to))
            .map(|w| w.name.clone())
            .collect()
    }

    /// Waypoint poses, (moves + 1, 4), m and rad.
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        let w: Vec<_> = std::iter::once(&self.inner.start)
            .chain(self.inner.moves.iter().map(|m| &m.to))
            .map(|w| w.q)
            .collect();
        to_numpy(py, Some(w.len()), &w)
    }

    /// Payload mass of every move, kg.
    #[getter]
    fn payloads(&self) -> Vec<f64> {
        self.inner.moves.iter().map(|m| m.payload.mass).collect()
    }

    /// The planner options as a dict.
    #[getter]
    fn planner<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        planner_dict(py, &self.inner.planner)
    }

    /// The controller options as a dict: kp, kd (None: tuned), crossover
    /// (rad/s), phase_margin_deg, feedforward, damping, mass.
    #[getter]
    fn controller<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        schema::to_dict(py, &self.inner.controller)
    }

    /// The moves as dicts of from, to (names) and payload (kg).
    #[getter]
    fn moves<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for m in &self.inner.moves {
            let d = PyDict::new(py);
            d.set_item("from", &m.from.name)?;
            d.set_item("to", &m.to.name)?;
            d.set_item("payload", m.payload.mass)?;
            l.append(d)?;
        }
        Ok(l)
    }

    fn __len__(&self) -> usize {
        self.inner.moves.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({} moves, waypoints {:?})",
            self.inner.moves.len(),
            self.names()
        )
    }
}
