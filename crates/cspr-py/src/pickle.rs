//! Pickling of `cspr.Scenario`, `cspr.CascadePD` and `cspr.SimResult`
//! (`cspr.Robot` pickles through its JSON in [`crate::robot`]), so that
//! they can be sent to other processes (`multiprocessing`, Dask workers).
//!
//! Each class gets a `__reduce__` in its own `#[pymethods]` block:
//!
//! - `Scenario`: its serde JSON, rebuilt by `Scenario._from_pickle`;
//! - `CascadePD`: its constructor with its own gains (numpy arrays),
//!   modes and model (a `Robot`, which pickles itself);
//! - `SimResult`: its numpy arrays as they are, the final state as floats
//!   and the summary as serde JSON, rebuilt by `SimResult._from_pickle`;
//!   a result of the elastic plant adds its roll_pitch and cable_tension
//!   arrays and its elastic summary (JSON).
//!
//! JSON floats are written shortest-round-trip and parsed exactly
//! (serde_json's `float_roundtrip`), so a pickled object is bit-identical
//! to the original.

use cspr_core::{Error, Scenario, State, Summary};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::control::{Obj, PyCascadePd};
use crate::elastic::ElasticExtra;
use crate::errors::to_py;
use crate::scenario::PyScenario;
use crate::sim::{PySimResult, SimResultParts};

/// `text` as a `T`, or a ParseError naming what was being unpickled.
fn from_json<T: serde::de::DeserializeOwned>(what: &str, text: &str) -> PyResult<T> {
    serde_json::from_str(text).map_err(|e| {
        to_py(Error::Parse {
            format: "JSON",
            line: Some(e.line()),
            message: format!("{what}: {e}"),
        })
    })
}

/// `value` as JSON text.
fn to_json<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_string(value).expect("cspr types serialise to JSON")
}

#[pymethods]
impl PyScenario {
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Obj<'py>, (String,))> {
        let rebuild = slf.get_type().getattr("_from_pickle")?;
        Ok((rebuild, (to_json(slf.get().scenario()),)))
    }

    /// The scenario of `__reduce__`'s JSON (for pickle).
    #[staticmethod]
    fn _from_pickle(text: &str) -> PyResult<Self> {
        from_json::<Scenario>("Scenario", text).map(PyScenario::from)
    }
}

#[pymethods]
impl PyCascadePd {
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Obj<'py>, Bound<'py, PyTuple>)> {
        let args = ["kp", "kd", "feedforward", "damping", "mass", "model"]
            .into_iter()
            .map(|name| slf.getattr(name))
            .collect::<PyResult<Vec<_>>>()?;
        Ok((slf.get_type().into_any(), PyTuple::new(slf.py(), args)?))
    }
}

/// The elastic parts of a pickled SimResult: roll_pitch, cable_tension,
/// the elastic summary as JSON.
type ElasticState = (Py<PyAny>, Py<PyAny>, String);

/// What `SimResult.__reduce__` passes to `SimResult._from_pickle`: the
/// twelve log arrays, final_time, final q and qd, the summary as JSON, and
/// the elastic parts of a run on the elastic plant (else None).
type SimResultState = (
    Vec<Py<PyAny>>,
    f64,
    [f64; 4],
    [f64; 4],
    String,
    Option<ElasticState>,
);

#[pymethods]
impl PySimResult {
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Obj<'py>, SimResultState)> {
        let py = slf.py();
        let p = slf.get().parts(py);
        let rebuild = slf.get_type().getattr("_from_pickle")?;
        let x = p.final_state;
        let elastic = slf.get().elastic.as_ref().map(|e| {
            let (rp, ct, summary) = e.parts(py);
            (rp, ct, to_json(summary))
        });
        Ok((
            rebuild,
            (
                p.arrays.into(),
                p.final_time,
                x.q.into(),
                x.qd.into(),
                to_json(&p.summary),
                elastic,
            ),
        ))
    }

    /// The result of `__reduce__`'s parts (for pickle).
    #[staticmethod]
    #[pyo3(signature = (arrays, final_time, q, qd, summary, elastic = None))]
    fn _from_pickle(
        py: Python<'_>,
        arrays: Vec<Py<PyAny>>,
        final_time: f64,
        q: [f64; 4],
        qd: [f64; 4],
        summary: &str,
        elastic: Option<ElasticState>,
    ) -> PyResult<Self> {
        let n = arrays.len();
        let arrays: [Py<PyAny>; 12] = arrays.try_into().map_err(|_| {
            PyValueError::new_err(format!(
                "SimResult._from_pickle: `arrays` must hold the 12 log arrays, got {n}"
            ))
        })?;
        let rows = arrays[0].bind(py).len()?;
        let parts = SimResultParts {
            arrays,
            final_time,
            final_state: State {
                q: q.into(),
                qd: qd.into(),
            },
            summary: from_json::<Summary>("SimResult.summary", summary)?,
        };
        let mut r = PySimResult::from_parts(parts, rows);
        r.elastic = elastic
            .map(|(rp, ct, s)| {
                let summary = from_json("SimResult elastic summary", &s)?;
                Ok::<_, PyErr>(ElasticExtra::from_parts(rp, ct, summary))
            })
            .transpose()?;
        Ok(r)
    }
}
