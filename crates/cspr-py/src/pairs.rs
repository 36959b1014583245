//! `Robot.pair_tensions`: the tension of each cable pair (upper + lower),
//! under the name that says so. `Robot.cable_tensions` is the same method
//! under its former name; `cspr.mujoco.MujocoPlant.cable_tensions` gives
//! the tension of each cable, (4, 2).

use pyo3::prelude::*;

use crate::robot::PyRobot;

#[pymethods]
impl PyRobot {
    /// Pair tensions T (upper + lower cable), N, (4,) or (N, 4): the same as
    /// `cable_tensions`. A value <= 0 means the pair is slack and the
    /// rigid-cable model does not hold.
    #[pyo3(signature = (q, qd, tau, payload = None), text_signature = "(self, q, qd, tau, payload=0.0)")]
    fn pair_tensions<'py>(
        slf: &Bound<'py, Self>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        payload: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        slf.call_method1("cable_tensions", (q, qd, tau, payload))
    }
}
