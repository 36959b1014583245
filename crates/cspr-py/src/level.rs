//! The level statics of the paper's robot on `cspr.Robot`: the drum-given
//! split of the eight cable tensions, its margin and the best split's
//! (docs/workspace.md).

use cspr_core::Payload;
use pyo3::prelude::*;

use crate::convert::{evaluate, vector};
use crate::robot::{payload_arg, PyRobot};

use crate::control::Obj;

#[pymethods]
impl PyRobot {
    /// The drum-given split of the eight cable tensions at the level pose
    /// `q` (4,) or (N, 4) holding `payload` kg (a float or (N,)), N: (4, 2)
    /// or (N, 4, 2), by pair then [upper, lower] like
    /// `elastic_equilibrium(...).tensions`. The stiffness-weighted
    /// least-norm solution of W T + w = 0 (minimise sum T_j^2 L_j / EA_j),
    /// no sign constraint: a negative entry is a cable that goes slack.
    #[pyo3(signature = (q, payload = None), text_signature = "(self, q, payload=0.0)")]
    fn level_split<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let (q, p) = (vector("q", q)?, payload_arg(payload)?);
        evaluate(py, &[q.shape(), p.shape()], |k| {
            self.robot().level_split(&q.at(k), Payload::point(p.at(k)))
        })
    }

    /// The smallest entry of `level_split(q, payload)`, N: a float or (N,).
    /// > 0 where the pose can be held level with every cable taut.
    #[pyo3(signature = (q, payload = None), text_signature = "(self, q, payload=0.0)")]
    fn level_margin<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let (q, p) = (vector("q", q)?, payload_arg(payload)?);
        evaluate(py, &[q.shape(), p.shape()], |k| {
            self.robot().level_margin(&q.at(k), Payload::point(p.at(k)))
        })
    }

    /// The best split's smallest tension at the level pose `q`, N (a float
    /// or (N,)): the largest t such that some T with W T + w = 0 has every
    /// T_j >= t (an LP), what eight independent winches could hold. Always
    /// >= `level_margin`.
    #[pyo3(signature = (q, payload = None), text_signature = "(self, q, payload=0.0)")]
    fn level_capacity<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let (q, p) = (vector("q", q)?, payload_arg(payload)?);
        evaluate(py, &[q.shape(), p.shape()], |k| {
            self.robot()
                .level_capacity(&q.at(k), Payload::point(p.at(k)))
        })
    }
}
