//! Named tuples of results: `cspr.Gains(kp, kd)` from `tune_cascade_pd`,
//! `cspr.State(q, qd)` from `SimResult.final_state` and `Robot.rk4_step`,
//! `cspr.ElasticEquilibrium` from `Robot.elastic_equilibrium`,
//! `cspr.Sample(q, qd, qdd)` from `Segment.at`, `cspr.PathPoint` from
//! `Segment.path` and `cspr.Repaired` from `Scenario.repaired`. They unpack as
//! the bare tuples they replace (`kp, kd = tune_cascade_pd(robot)`) and
//! name their fields (`tune_cascade_pd(robot).kp`).

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyTuple, PyType};

/// The named tuple classes: (name, fields, doc).
const CLASSES: [(&str, &str, &str); 6] = [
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
        "position rotation tensions torques roll_pitch",
        "Elastic equilibrium: position (3,) m, rotation (3, 3) EE to world, cable \
         tensions (4, 2) N (pair, [upper, lower]), holding torques (4,) N m, and \
         roll_pitch (2,) rad, how far the end-effector tilts (R = R_z R_y(pitch) \
         R_x(roll)): about 1e-5 rad where the pose can be held level, more where \
         level_margin < 0 and a cable goes slack.",
    ),
    (
        "Sample",
        "q qd qdd",
        "A reference sample: pose q (m, rad), rate qd (m/s, rad/s) and acceleration \
         qdd (m/s^2, rad/s^2); (4,) each for one time, (N, 4) each for N times.",
    ),
    (
        "PathPoint",
        "q dq_ds d2q_ds2",
        "A point of a geometric path: pose q (m, rad) and its first (1, rad/m) and \
         second (1/m, rad/m^2) derivatives in the path variable s; (4,) each for \
         one s, (N, 4) each for N values.",
    ),
    (
        "Repaired",
        "scenario changes",
        "A repaired scenario and the list of its changes (dicts: index, name, field, \
         old, new, reason, text).",
    ),
];

/// One of the classes of `CLASSES`.
#[derive(Debug, Clone, Copy)]
pub enum Named {
    /// `Gains(kp, kd)`.
    Gains = 0,
    /// `State(q, qd)`.
    State = 1,
    /// `ElasticEquilibrium(position, rotation, tensions, torques, roll_pitch)`.
    ElasticEquilibrium = 2,
    /// `Sample(q, qd, qdd)`.
    Sample = 3,
    /// `PathPoint(q, dq_ds, d2q_ds2)`.
    PathPoint = 4,
    /// `Repaired(scenario, changes)`.
    Repaired = 5,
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
    for (k, named) in [
        Named::Gains,
        Named::State,
        Named::ElasticEquilibrium,
        Named::Sample,
        Named::PathPoint,
        Named::Repaired,
    ]
    .into_iter()
    .enumerate()
    {
        m.add(CLASSES[k].0, named.class(m.py())?)?;
    }
    Ok(())
}
