//! The `progress` argument of `simulate`, `track` and `simulate_batch`:
//! one callback signature, `progress(fraction)` with the fraction done in
//! [0, 1] (the last call is with 1.0 exactly), and one implementation.
//!
//! `True` shows a line on stderr (`cspr.sim.text_progress`, labelled by the
//! function); `False` and `None` show nothing; a callable is called. An
//! exception raised by the callable stops the run and is raised.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

/// Where progress goes.
pub enum Progress {
    /// Nowhere.
    Quiet,
    /// To this callable, taking the fraction done.
    Call(Py<PyAny>),
}

impl Progress {
    /// The `progress` argument of `function` (its label on stderr).
    pub fn parse(function: &str, ob: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let Some(ob) = ob.filter(|o| !o.is_none()) else {
            return Ok(Progress::Quiet);
        };
        if ob.is_instance_of::<PyBool>() {
            if !ob.is_truthy()? {
                return Ok(Progress::Quiet);
            }
            let text = ob.py().import("cspr.sim")?.getattr("text_progress")?;
            let kwargs = PyDict::new(ob.py());
            kwargs.set_item("label", function)?;
            let f = ob
                .py()
                .import("functools")?
                .call_method("partial", (text,), Some(&kwargs))?;
            return Ok(Progress::Call(f.unbind()));
        }
        if ob.is_callable() {
            return Ok(Progress::Call(ob.clone().unbind()));
        }
        Err(PyTypeError::new_err(format!(
            "{function}(): progress must be True, False, None or a callable taking the fraction done (0 to 1), got {}",
            ob.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into())
        )))
    }

    /// Whether anything is shown.
    pub fn is_quiet(&self) -> bool {
        matches!(self, Progress::Quiet)
    }

    /// Reports `fraction` done (with the GIL).
    pub fn report(&self, py: Python<'_>, fraction: f64) -> PyResult<()> {
        match self {
            Progress::Quiet => Ok(()),
            Progress::Call(f) => f.call1(py, (fraction,)).map(|_| ()),
        }
    }
}
