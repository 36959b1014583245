//! `Robot.elastic_equilibrium`, `Robot.natural_frequencies`, the elastic
//! parts of `cspr.SimResult` and the `plant="elastic"` runs: the 6-DOF
//! elastic-cable plant of `cspr_core::elastic` from Python
//! (`cspr.ElasticPlant` is [`crate::elastic_plant`]).

use cspr_core::model::PAIRS;
use cspr_core::sim::elastic::ElasticRun;
use cspr_core::{Payload, Robot};
use numpy::ndarray::Array2;

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;

use crate::control::{single, Obj};
use crate::errors::{invalid_input, to_py};
use crate::results::Named;
use crate::robot::PyRobot;
use crate::sim_result::PySimResult;

pub(crate) fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

pub(crate) fn pairs<'py>(py: Python<'py>, t: &[[f64; 2]; PAIRS]) -> Bound<'py, PyAny> {
    Array2::from_shape_fn((PAIRS, 2), |(i, s)| t[i][s])
        .into_pyarray(py)
        .into_any()
}

#[pymethods]
impl PyRobot {
    /// The elastic equilibrium at pose `q` (4,) with `payload` kg: drums
    /// locked at IK(q), zero net force and moment. A named tuple
    /// (position (3,) m, rotation (3, 3) EE to world, tensions (4, 2) N,
    /// torques (4,) N m holding torques, roll_pitch (2,) rad: how far the
    /// end-effector tilts, large where `level_margin(q, payload) < 0`).
    #[pyo3(signature = (q, payload = None), text_signature = "(self, /, q, payload=0.0)")]
    fn elastic_equilibrium<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = single("q", q)?;
        let payload = Payload::point(crate::convert::real_or("payload", payload, 0.0)?);
        let robot = self.robot();
        let eq = crate::guard::detached(py, || robot.elastic_equilibrium(&q, payload))?
            .map_err(to_py)?;
        let rot = Array2::from_shape_fn((3, 3), |(i, j)| eq.rotation[(i, j)]);
        Named::ElasticEquilibrium.make(
            py,
            vec![
                array1(py, eq.position.as_slice()),
                rot.into_pyarray(py).into_any(),
                pairs(py, &eq.tensions),
                array1(py, eq.torques.as_slice()),
                array1(py, &eq.roll_pitch()),
            ],
        )
    }

    /// The six natural frequencies (6,), Hz, ascending, of the end-effector
    /// at the elastic equilibrium of `q` (4,) with `payload` kg, drums
    /// locked.
    #[pyo3(signature = (q, payload = None), text_signature = "(self, /, q, payload=0.0)")]
    fn natural_frequencies<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = single("q", q)?;
        let payload = Payload::point(crate::convert::real_or("payload", payload, 0.0)?);
        let robot = self.robot();
        let f = crate::guard::detached(py, || robot.natural_frequencies(&q, payload))?
            .map_err(to_py)?;
        Ok(array1(py, f.as_slice()))
    }
}

/// The SimResult of an elastic run, with roll_pitch and cable_tension.
pub fn result(py: Python<'_>, run: ElasticRun) -> PyResult<PySimResult> {
    PySimResult::new(py, run.into())
}

/// `plant="elastic"` arm of simulate/track: runs without the GIL.
pub fn run<R: cspr_core::Reference + Sync + ?Sized>(
    py: Python<'_>,
    robot: &Robot,
    reference: &R,
    controller: &cspr_core::CascadePd,
    options: &cspr_core::SimOptions,
    start_given: bool,
    progress: Option<&mut (dyn FnMut(f64) + Send)>,
) -> PyResult<cspr_core::Result<ElasticRun>> {
    if start_given {
        return Err(invalid_input(
            "q0",
            "plant='elastic' starts at the elastic equilibrium of the first reference pose: leave q0 and qd0 as None".into(),
        ));
    }
    crate::guard::detached(py, || {
        let progress = progress.map(|p| p as &mut dyn FnMut(f64));
        cspr_core::sim::elastic::simulate_elastic(robot, reference, controller, options, progress)
    })
}

/// Registers `cspr.ElasticPlant` (the Robot and SimResult methods come
/// with their classes).
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<crate::elastic_plant::PyElasticPlant>()
}
