//! Named tuples of results: `cspr.Gains(kp, kd)` from `tune_cascade_pd`,
//! `cspr.State(q, qd)` from `SimResult.final_state` and
//! `cspr.ElasticEquilibrium` from `Robot.elastic_equilibrium`. They unpack as
//! the bare tuples they replace (`kp, kd = tune_cascade_pd(robot)`) and
//! name their fields (`tune_cascade_pd(robot).kp`).

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyTuple, PyType};

/// The named tuple classes: (name, fields, doc).
const CLASSES: [(&str, &str, &str); 3] = [
    (
        "Gains",
        "kp kd",
        "Cascade PD gains per motor: kp (N m/rad, (4,)) and kd (N m s/rad, (4,)).",
    ),
    (
        "State",
        "q qd",
        "A plant state: pose q (m, rad, (4,)) and pose rate qd (m/s, rad/s, (4,)).",
    ),
    (
        "ElasticEquilibrium",
        "position rotation tensions torques",
        "Elastic equilibrium: position (3,) m, rotation (3, 3) EE to world, cable \
         tensions (4, 2) N (pair, [upper, lower]), holding torques (4,) N m.",
    ),
];

/// One of the classes of `CLASSES`.
#[derive(Debug, Clone, Copy)]
pub enum Named {
    /// `Gains(kp, kd)`.
    Gains = 0,
    /// `State(q, qd)`.
    State = 1,
    /// `ElasticEquilibrium(position, rotation, tensions, torques)`.
    ElasticEquilibrium = 2,
}

impl Named {
    fn class(self, py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
        static TYPES: [PyOnceLock<Py<PyType>>; CLASSES.len()] =
            [const { PyOnceLock::new() }; CLASSES.len()];
        TYPES[self as usize]
            .get_or_try_init(py, || {
                let (name, fields, doc) = CLASSES[self as usize];
                let kwargs = pyo3::types::PyDict::new(py);
                kwargs.set_item("module", "cspr")?;
                let class = py.import("collections")?.call_method(
                    "namedtuple",
                    (name, fields),
                    Some(&kwargs),
                )?;
                class.setattr("__doc__", doc)?;
                Ok(class.cast_into::<PyType>()?.unbind())
            })
            .map(|c| c.bind(py))
    }

    /// An instance with `values` (in field order).
    pub fn make<'py>(
        self,
        py: Python<'py>,
        values: Vec<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.class(py)?.call1(PyTuple::new(py, values)?)
    }
}

/// Adds the classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    for (k, named) in [Named::Gains, Named::State, Named::ElasticEquilibrium]
        .into_iter()
        .enumerate()
    {
        m.add(CLASSES[k].0, named.class(m.py())?)?;
    }
    Ok(())
}
