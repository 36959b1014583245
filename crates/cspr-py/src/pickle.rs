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

use cspr_core::model::DOF;
use cspr_core::{Error, Scenario, State, Summary};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};

use crate::control::{Obj, PyCascadePd};
use crate::errors::{invalid_input, to_py};
use crate::scenario::PyScenario;
use crate::sim_result::ElasticExtra;
use crate::sim_result::{PySimResult, SimResultParts};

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

/// Checks that array `name` has `shape`; the error names it.
fn check_shape(py: Python<'_>, name: &str, a: &Py<PyAny>, shape: &[usize]) -> PyResult<()> {
    let got: Vec<usize> = a
        .bind(py)
        .getattr("shape")?
        .extract()
        .map_err(|_| invalid_input(name, format!("SimResult: `{name}` must be an array")))?;
    if got != shape {
        return Err(invalid_input(
            name,
            format!("SimResult: `{name}` must have shape {shape:?}, got {got:?}"),
        ));
    }
    Ok(())
}

/// Checks the log arrays of a pickled SimResult as a run writes them: one
/// row count N for all ((N,) times, payloads and segments, (N, 4) the
/// others), finite times, non-decreasing, finite final time and state.
/// Returns N.
fn check_log_arrays(
    py: Python<'_>,
    arrays: &[Py<PyAny>; 12],
    final_time: f64,
    q: &[f64; DOF],
    qd: &[f64; DOF],
) -> PyResult<usize> {
    const NAMES: [&str; 12] = [
        "t",
        "q",
        "qd",
        "q_ref",
        "alpha",
        "alpha_ref",
        "tau",
        "tau_ff",
        "tau_fb",
        "tension",
        "payload",
        "segment",
    ];
    let rows = arrays[0].bind(py).len()?;
    for (name, a) in NAMES.iter().zip(arrays) {
        let (column, table) = ([rows], [rows, 4]);
        let one = matches!(*name, "t" | "payload" | "segment");
        check_shape(py, name, a, if one { &column } else { &table })?;
    }
    let t: numpy::PyReadonlyArray1<'_, f64> = arrays[0]
        .bind(py)
        .extract()
        .map_err(|_| invalid_input("t", "SimResult: `t` must be a float64 array".into()))?;
    let t = t.as_array();
    for (k, &v) in t.iter().enumerate() {
        cspr_core::error::check_finite(&format!("t[{k}]"), v).map_err(to_py)?;
        if k > 0 && v < t[k - 1] {
            return Err(invalid_input(
                "t",
                format!("SimResult: `t` must not decrease, t[{k}] < t[{}]", k - 1),
            ));
        }
    }
    cspr_core::error::check_finite("final_time", final_time).map_err(to_py)?;
    cspr_core::error::check_all_finite("final_state.q", q).map_err(to_py)?;
    cspr_core::error::check_all_finite("final_state.qd", qd).map_err(to_py)?;
    Ok(rows)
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
    /// Validated as a scenario file is ([`Scenario::validate`]).
    #[staticmethod]
    fn _from_pickle(py: Python<'_>, text: &Bound<'_, PyString>) -> PyResult<Self> {
        let text = crate::robot::text_arg("text", text)?;
        let s: Scenario = crate::robot::parse_text(py, text, |t| {
            serde_json::from_str::<Scenario>(t).map_err(|e| Error::Parse {
                format: "JSON",
                line: Some(e.line()),
                message: format!("Scenario: {e}"),
            })
        })?;
        s.validate().map_err(to_py)?;
        Ok(PyScenario::from(s))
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
    [f64; DOF],
    [f64; DOF],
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
        q: [f64; DOF],
        qd: [f64; DOF],
        summary: &str,
        elastic: Option<ElasticState>,
    ) -> PyResult<Self> {
        let n = arrays.len();
        let arrays: [Py<PyAny>; 12] = arrays.try_into().map_err(|_| {
            PyValueError::new_err(format!(
                "SimResult._from_pickle: `arrays` must hold the 12 log arrays, got {n}"
            ))
        })?;
        let summary = from_json::<Summary>("SimResult.summary", summary)?;
        let rows = check_log_arrays(py, &arrays, final_time, &q, &qd)?;
        let parts = SimResultParts {
            arrays,
            final_time,
            final_state: State {
                q: q.into(),
                qd: qd.into(),
            },
            summary,
        };
        let mut r = PySimResult::from_parts(parts, rows);
        r.elastic = elastic
            .map(|(rp, ct, s)| {
                check_shape(py, "roll_pitch", &rp, &[rows, 2])?;
                check_shape(py, "cable_tension", &ct, &[rows, 4, 2])?;
                let summary = from_json("SimResult elastic summary", &s)?;
                Ok::<_, PyErr>(ElasticExtra::from_parts(rp, ct, summary))
            })
            .transpose()?;
        Ok(r)
    }
}
