//! `cspr.ElasticPlant`, `Robot.elastic_equilibrium`,
//! `Robot.natural_frequencies` and the elastic parts of `cspr.SimResult`:
//! the 6-DOF elastic-cable plant of `cspr_core::elastic` from Python.

use cspr_core::elastic::{
    ElasticParts, ElasticPlant, ElasticRun, ElasticState, ElasticSummary, STATE_LEN,
};
use cspr_core::error::{check_non_negative, check_positive};
use cspr_core::{Error, Payload, Robot};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::control::{pose, Obj};
use crate::errors::{invalid_input, to_py};
use crate::results::Named;
use crate::robot::PyRobot;
use crate::sim::PySimResult;

/// A (n,) float argument with finite entries; the error names `name`.
fn vector(name: &'static str, ob: &Obj<'_>, n: usize) -> PyResult<Vec<f64>> {
    let arr: PyReadonlyArrayDyn<'_, f64> = ob
        .extract()
        .map_err(|_| invalid_input(name, format!("{name} must be an array of {n} floats")))?;
    let a = arr.as_array();
    if a.shape() != [n] {
        return Err(invalid_input(
            name,
            format!("{name} must have shape ({n},), got {:?}", a.shape()),
        ));
    }
    let v: Vec<f64> = a.iter().copied().collect();
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(to_py(Error::NonFinite {
            field: format!("{name}[{i}]"),
            value: *x,
        }));
    }
    Ok(v)
}

fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

fn pairs<'py>(py: Python<'py>, t: &[[f64; 2]; 4]) -> Bound<'py, PyAny> {
    Array2::from_shape_fn((4, 2), |(i, s)| t[i][s])
        .into_pyarray(py)
        .into_any()
}

/// The 6-DOF end-effector on eight elastic, tension-only cables wound on
/// the four drums, integrated by RK4 (docs/elastic.md). Same methods as
/// `cspr.mujoco.MujocoPlant`.
///
/// - robot: a cspr.Robot (its `[cables]` table gives EA and CA per cable).
/// - q0: pose (4,) [x, y, z, yaw], m and rad.
/// - payload: kg at the EE centre (default 0).
/// - timestep: RK4 step of `step`, s (default 1e-4); refused when above the
///   stability limit of the highest natural frequency (drum-cable modes
///   included), with the step that would be stable.
/// - settle: start at the elastic equilibrium of q0 (drums at IK(q0), at
///   rest; default), or at q0 itself with unstretched cables (False).
#[pyclass(module = "cspr", name = "ElasticPlant")]
pub struct PyElasticPlant {
    plant: ElasticPlant,
    timestep: f64,
}

#[pymethods]
impl PyElasticPlant {
    #[new]
    #[pyo3(signature = (robot, q0, payload = 0.0, timestep = 1e-4, settle = true))]
    fn new(
        robot: PyRef<'_, PyRobot>,
        q0: &Obj<'_>,
        payload: f64,
        timestep: f64,
        settle: bool,
    ) -> PyResult<Self> {
        let q0 = pose("q0", q0)?;
        check_non_negative("payload", payload).map_err(to_py)?;
        check_positive("timestep", timestep).map_err(to_py)?;
        let plant = ElasticPlant::new(robot.robot(), &q0, Payload::point(payload), settle)
            .map_err(to_py)?;
        plant
            .check_timestep("timestep", timestep, false)
            .map_err(to_py)?;
        Ok(PyElasticPlant { plant, timestep })
    }

    /// The state (21,): p (3), quaternion (w, x, y, z) (4), v (3), omega
    /// (3, world axes), alpha (4), alpha' (4); SI units.
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array1(py, self.plant.state_vector().as_slice())
    }

    /// Sets the state (21,): finite, quaternion of unit norm within 1e-9
    /// (then normalised), every cable attachment inside the frame.
    fn set_state(&mut self, x: &Obj<'_>) -> PyResult<()> {
        let v = vector("x", x, STATE_LEN)?;
        self.plant
            .set_state(&ElasticState::from_column_slice(&v))
            .map_err(to_py)
    }

    /// `n` RK4 steps of `timestep` with drum torques `tau` (4,) (N m, > 0
    /// reels in) held. Errors: a non-finite state, a cable attachment
    /// leaving the frame (with the time and the cable).
    #[pyo3(signature = (tau, n = crate::convert::Integer(1)), text_signature = "(self, /, tau, n=1)")]
    fn step(&mut self, py: Python<'_>, tau: &Obj<'_>, n: crate::convert::Integer) -> PyResult<()> {
        let n = n.0;
        let tau = pose("tau", tau)?;
        if n < 1 {
            return Err(to_py(Error::InvalidArgument {
                field: "n".into(),
                value: n.to_string(),
                reason: "must be an integer >= 1".into(),
            }));
        }
        let h = self.timestep;
        let plant = &mut self.plant;
        crate::guard::detached(py, || {
            for k in 0..n {
                cspr_core::interrupt::poll(k as usize, "ElasticPlant.step")?;
                plant.step(&tau, h)?;
            }
            Ok::<_, Error>(())
        })?
        .map_err(to_py)
    }

    /// `(q, roll_pitch)`: q (4,) = x, y, z, yaw (m, rad) of the EE centre,
    /// roll_pitch (2,) rad, with R = R_z(yaw) R_y(pitch) R_x(roll).
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let (q, rp) = self.plant.pose();
        PyTuple::new(py, [array1(py, q.as_slice()), array1(py, &rp)])
    }

    /// `(alpha (4,), alpha_dot (4,))`, rad and rad/s.
    fn drums<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let x = self.plant.state_vector();
        PyTuple::new(
            py,
            [
                array1(py, &x.as_slice()[13..17]),
                array1(py, &x.as_slice()[17..21]),
            ],
        )
    }

    /// Cable tensions (4, 2) at the current state: pair i, [upper, lower],
    /// N. They depend on the state only; `tau` is accepted for the plant
    /// protocol of simulate() and not used.
    #[pyo3(signature = (tau = None))]
    fn tensions<'py>(&self, py: Python<'py>, tau: Option<&Obj<'_>>) -> PyResult<Bound<'py, PyAny>> {
        let _ = tau;
        Ok(pairs(py, &self.plant.tensions().map_err(to_py)?))
    }

    /// Sets the payload, kg (a point mass at the EE centre).
    fn set_payload(&mut self, kg: f64) -> PyResult<()> {
        self.plant.set_payload(Payload::point(kg)).map_err(to_py)
    }

    /// With `hold` (default True) the drums are held still (alpha'' = 0),
    /// as in the energy and MuJoCo checks; False frees them again.
    #[pyo3(signature = (hold = true))]
    fn hold_drums(&mut self, hold: bool) {
        self.plant.set_hold_drums(hold);
    }

    /// RK4 step, s.
    #[getter]
    fn timestep(&self) -> f64 {
        self.timestep
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.plant.time()
    }

    /// Holding torques of the settled start (4,), N m (zeros without settle).
    fn holding_torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array1(py, self.plant.holding_torques().as_slice())
    }

    /// Total energy, J: kinetic (EE and drums) + m g z + elastic.
    fn energy(&self) -> PyResult<f64> {
        self.plant.energy().map_err(to_py)
    }

    /// Highest natural frequency at the current state, Hz (end-effector
    /// and drum-cable modes).
    fn highest_frequency(&self) -> PyResult<f64> {
        self.plant.highest_frequency(false).map_err(to_py)
    }

    fn __repr__(&self) -> String {
        let (q, rp) = self.plant.pose();
        format!(
            "ElasticPlant(t={} s, q=[{:.6}, {:.6}, {:.6}, {:.6}], roll_pitch=[{:.3e}, {:.3e}], timestep={} s)",
            self.plant.time(),
            q[0],
            q[1],
            q[2],
            q[3],
            rp[0],
            rp[1],
            self.timestep
        )
    }
}

#[pymethods]
impl PyRobot {
    /// The elastic equilibrium at pose `q` (4,) with `payload` kg: drums
    /// locked at IK(q), zero net force and moment. A named tuple
    /// (position (3,) m, rotation (3, 3) EE to world, tensions (4, 2) N,
    /// torques (4,) N m holding torques, roll_pitch (2,) rad: how far the
    /// end-effector tilts, large where `level_margin(q, payload) < 0`).
    #[pyo3(signature = (q, payload = 0.0))]
    fn elastic_equilibrium<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        payload: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = pose("q", q)?;
        let eq = self
            .robot()
            .elastic_equilibrium(&q, Payload::point(payload))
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
    #[pyo3(signature = (q, payload = 0.0))]
    fn natural_frequencies<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        payload: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = pose("q", q)?;
        let f = self
            .robot()
            .natural_frequencies(&q, Payload::point(payload))
            .map_err(to_py)?;
        Ok(array1(py, f.as_slice()))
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

/// The SimResult of an elastic run, with roll_pitch and cable_tension.
pub fn result(py: Python<'_>, run: ElasticRun) -> PyResult<PySimResult> {
    PySimResult::new(py, run.into())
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
        cspr_core::elastic::simulate_elastic(robot, reference, controller, options, progress)
    })
}

/// Registers `cspr.ElasticPlant` (the Robot and SimResult methods come
/// with their classes).
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyElasticPlant>()
}
