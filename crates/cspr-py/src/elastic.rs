//! `cspr.ElasticPlant`, `Robot.elastic_equilibrium`,
//! `Robot.natural_frequencies` and the elastic parts of `cspr.SimResult`:
//! the 6-DOF elastic-cable plant of `cspr_core::elastic` from Python.

use cspr_core::elastic::{ElasticPlant, ElasticState, STATE_LEN};
use cspr_core::error::{check_non_negative, check_positive};
use cspr_core::model::PAIRS;
use cspr_core::sim::elastic::ElasticRun;
use cspr_core::{Error, Payload, Robot};
use numpy::ndarray::Array2;
use std::sync::{Mutex, MutexGuard, TryLockError};

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::control::{single, Obj};
use crate::convert::single_dyn as vector;
use crate::errors::{invalid_input, new_error, to_py, Kind};
use crate::results::Named;
use crate::robot::PyRobot;
use crate::sim_result::PySimResult;

fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

fn pairs<'py>(py: Python<'py>, t: &[[f64; 2]; PAIRS]) -> Bound<'py, PyAny> {
    Array2::from_shape_fn((PAIRS, 2), |(i, s)| t[i][s])
        .into_pyarray(py)
        .into_any()
}

/// The 6-DOF end-effector on eight elastic, tension-only cables wound on
/// the four drums, integrated by RK4 (docs/elastic.md). The plant protocol
/// of `cspr.mujoco.MujocoPlant` (`step`, `pose`, `pose_rate`, `drums`,
/// `tensions` (4,) per pair, `pair_tensions`, `cable_tensions` (4, 2),
/// `set_payload`, `timestep`), so it can be passed as `plant=` to
/// `simulate` and `track`.
///
/// - robot: a cspr.Robot (its `[cables]` table gives EA and CA per cable).
/// - q0: pose (4,) [x, y, z, yaw], m and rad.
/// - payload: kg at the EE centre (default 0).
/// - timestep: RK4 step of `step`, s (default 1e-4); refused when above the
///   stability limit of the highest natural frequency (drum-cable modes
///   included), with the step that would be stable.
/// - settle: start at the elastic equilibrium of q0 (drums at IK(q0), at
///   rest; default), or at q0 itself with unstretched cables (False).
///
/// One plant is used by one thread at a time: a call while another
/// thread's `step` runs raises `cspr.BusyError`.
#[pyclass(frozen, module = "cspr", name = "ElasticPlant")]
pub struct PyElasticPlant {
    plant: Mutex<ElasticPlant>,
    timestep: f64,
}

impl PyElasticPlant {
    /// The plant, or BusyError when another thread holds it.
    fn lock(&self) -> PyResult<MutexGuard<'_, ElasticPlant>> {
        match self.plant.try_lock() {
            Ok(g) => Ok(g),
            // A panic inside the guard left no half-written state: every
            // method writes the plant only after its checks pass.
            Err(TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(TryLockError::WouldBlock) => Err(new_error(
                Kind::Busy,
                "ElasticPlant is busy: another thread is using it (e.g. in step()); \
                 use one plant per thread, or wait for the call to return"
                    .into(),
                None,
                None,
            )),
        }
    }
}

#[pymethods]
impl PyElasticPlant {
    #[new]
    #[pyo3(
        signature = (robot, q0, payload = None, timestep = None, settle = true),
        text_signature = "(robot, q0, payload=0.0, timestep=0.0001, settle=True)"
    )]
    fn new(
        py: Python<'_>,
        robot: PyRef<'_, PyRobot>,
        q0: &Obj<'_>,
        payload: Option<&Obj<'_>>,
        timestep: Option<&Obj<'_>>,
        settle: bool,
    ) -> PyResult<Self> {
        let q0 = single("q0", q0)?;
        let payload = crate::convert::real_or("payload", payload, 0.0)?;
        let timestep = crate::convert::real_or("timestep", timestep, 1e-4)?;
        check_non_negative("payload", payload).map_err(to_py)?;
        check_positive("timestep", timestep).map_err(to_py)?;
        let robot = robot.robot().clone();
        let plant = crate::guard::detached(py, move || {
            let plant = ElasticPlant::new(&robot, &q0, Payload::point(payload), settle)?;
            plant.check_timestep("timestep", timestep, false)?;
            Ok::<_, Error>(plant)
        })?
        .map_err(to_py)?;
        Ok(PyElasticPlant {
            plant: Mutex::new(plant),
            timestep,
        })
    }

    /// The state (21,): p (3), quaternion (w, x, y, z) (4), v (3), omega
    /// (3, world axes), alpha (4), alpha' (4); SI units.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(array1(py, self.lock()?.state_vector().as_slice()))
    }

    /// Sets the state (21,) (a list or an array of any real dtype):
    /// finite, quaternion of unit norm within 1e-9 (then normalised), every
    /// cable attachment inside the frame, a finite energy.
    fn set_state(&self, x: &Obj<'_>) -> PyResult<()> {
        let v = vector("x", x, STATE_LEN)?;
        self.lock()?
            .set_state(&ElasticState::from_column_slice(&v))
            .map_err(to_py)
    }

    /// `n` RK4 steps of `timestep` with drum torques `tau` (4,) (N m, > 0
    /// reels in) held, without the GIL and interruptible by Ctrl-C.
    /// Errors: a non-finite state, a cable attachment leaving the frame
    /// (with the time and the cable).
    #[pyo3(signature = (tau, n = None), text_signature = "(self, /, tau, n=1)")]
    fn step(&self, py: Python<'_>, tau: &Obj<'_>, n: Option<&Obj<'_>>) -> PyResult<()> {
        let n = match n.filter(|n| !n.is_none()) {
            Some(n) => crate::convert::Integer::parse("n", n)?,
            None => 1,
        };
        let tau = single("tau", tau)?;
        if n < 1 {
            return Err(to_py(Error::InvalidArgument {
                field: "n".into(),
                value: n.to_string(),
                reason: "must be an integer >= 1".into(),
            }));
        }
        let h = self.timestep;
        let mut plant = self.lock()?;
        let plant = &mut *plant;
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
        let (q, rp) = self.lock()?.pose();
        PyTuple::new(py, [array1(py, q.as_slice()), array1(py, &rp)])
    }

    /// Q' (4,): the EE centre's velocity (m/s) and the yaw rate (rad/s).
    fn pose_rate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        use cspr_core::sim::Plant;
        let s = self.lock()?.state().map_err(to_py)?;
        Ok(array1(py, s.qd.as_slice()))
    }

    /// `(alpha (4,), alpha_dot (4,))`, rad and rad/s.
    fn drums<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let x = self.lock()?.state_vector();
        PyTuple::new(
            py,
            [
                array1(py, &x.as_slice()[13..17]),
                array1(py, &x.as_slice()[17..21]),
            ],
        )
    }

    /// Pair tensions T_i = upper + lower (4,), N, at the current state, as
    /// `MujocoPlant.tensions` (a value <= 0: the pair is slack). They
    /// depend on the state only; `tau` (4,), accepted for the plant
    /// protocol, is checked and not used.
    #[pyo3(signature = (tau = None))]
    fn tensions<'py>(&self, py: Python<'py>, tau: Option<&Obj<'_>>) -> PyResult<Bound<'py, PyAny>> {
        let t = self.cables(tau)?;
        let pair: Vec<f64> = t.iter().map(|c| c[0] + c[1]).collect();
        Ok(array1(py, &pair))
    }

    /// Pair tensions (4,), N: the same as `tensions`, under the name of
    /// `cspr.Robot.pair_tensions`.
    #[pyo3(signature = (tau = None))]
    fn pair_tensions<'py>(
        &self,
        py: Python<'py>,
        tau: Option<&Obj<'_>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.tensions(py, tau)
    }

    /// Tension of each cable (4, 2), N: pair i, [upper, lower], at the
    /// current state (`tau` as in `tensions`).
    #[pyo3(signature = (tau = None))]
    fn cable_tensions<'py>(
        &self,
        py: Python<'py>,
        tau: Option<&Obj<'_>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(pairs(py, &self.cables(tau)?))
    }

    /// Sets the payload, kg (a point mass at the EE centre).
    fn set_payload(&self, kg: &Obj<'_>) -> PyResult<()> {
        let kg = crate::convert::Real::parse("kg", kg)?;
        self.lock()?.set_payload(Payload::point(kg)).map_err(to_py)
    }

    /// With `hold` (default True) the drums are held still (alpha'' = 0),
    /// as in the energy and MuJoCo checks; False frees them again.
    #[pyo3(signature = (hold = true))]
    fn hold_drums(&self, hold: bool) -> PyResult<()> {
        self.lock()?.set_hold_drums(hold);
        Ok(())
    }

    /// RK4 step, s.
    #[getter]
    fn timestep(&self) -> f64 {
        self.timestep
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> PyResult<f64> {
        Ok(self.lock()?.time())
    }

    /// Holding torques of the settled start (4,), N m (zeros without settle).
    fn holding_torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(array1(py, self.lock()?.holding_torques().as_slice()))
    }

    /// Total energy, J: kinetic (EE and drums) + m g z + elastic.
    fn energy(&self) -> PyResult<f64> {
        self.lock()?.energy().map_err(to_py)
    }

    /// Highest natural frequency at the current state, Hz (end-effector
    /// and drum-cable modes).
    fn highest_frequency(&self, py: Python<'_>) -> PyResult<f64> {
        let plant = *self.lock()?;
        crate::guard::detached(py, move || plant.highest_frequency(false))?.map_err(to_py)
    }

    fn __repr__(&self) -> PyResult<String> {
        let plant = self.lock()?;
        let (q, rp) = plant.pose();
        Ok(format!(
            "ElasticPlant(t={} s, q=[{:.6}, {:.6}, {:.6}, {:.6}], roll_pitch=[{:.3e}, {:.3e}], timestep={} s)",
            plant.time(),
            q[0],
            q[1],
            q[2],
            q[3],
            rp[0],
            rp[1],
            self.timestep
        ))
    }
}

impl PyElasticPlant {
    /// The eight tensions by pair; `tau`, if given, must be a finite (4,).
    fn cables(&self, tau: Option<&Obj<'_>>) -> PyResult<[[f64; 2]; PAIRS]> {
        if let Some(t) = tau.filter(|t| !t.is_none()) {
            single::<PAIRS>("tau", t)?;
        }
        self.lock()?.tensions().map_err(to_py)
    }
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
    m.add_class::<PyElasticPlant>()
}
