//! The boundary between Python and the core's long computations:
//! Ctrl-C and Rust panics.
//!
//! [`detached`] runs core work without the GIL and [`attached`] with it;
//! both install the core's interrupt hook ([`cspr_core::interrupt`]),
//! which re-acquires the GIL briefly every few thousand steps to run
//! Python's signal handlers (`Python::check_signals`): a KeyboardInterrupt
//! raised there stops the work, and is what the call raises. Both catch a
//! Rust panic and raise `cspr.InternalError` ("internal error, please
//! report") instead of letting it cross into Python.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

use pyo3::prelude::*;

use crate::errors::{new_error, Kind};

/// The exception raised for a Rust panic with payload `payload`.
pub fn internal_error(payload: &(dyn std::any::Any + Send)) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into());
    new_error(
        Kind::Internal,
        format!("internal error, please report: {what}"),
        None,
        None,
    )
}

/// Runs `work` under the interrupt hook, catching panics. The signal
/// handlers' first error (KeyboardInterrupt) wins over `work`'s result.
fn guarded<T>(work: impl FnOnce() -> T) -> PyResult<T> {
    let raised: Mutex<Option<PyErr>> = Mutex::new(None);
    let hook = || {
        let mut raised = raised.lock().unwrap_or_else(|p| p.into_inner());
        if raised.is_some() {
            return true;
        }
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            *raised = Some(e);
            return true;
        }
        false
    };
    let out = catch_unwind(AssertUnwindSafe(|| {
        cspr_core::interrupt::with_hook(&hook, work)
    }));
    if let Some(e) = raised.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    out.map_err(|payload| internal_error(payload.as_ref()))
}

/// Runs `work` without the GIL (see the module doc).
pub fn detached<T: Send>(py: Python<'_>, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| guarded(work))
}

/// Runs `work` with the GIL held (for work that calls Python objects).
pub fn attached<T>(_py: Python<'_>, work: impl FnOnce() -> T) -> PyResult<T> {
    guarded(work)
}

/// Panics inside [`detached`] (or [`attached`] with `detached=False`), to
/// test that no panic crosses into Python: raises `cspr.InternalError`.
/// Test-only and hidden: `cspr._cspr._panic_for_test`, not part of the API.
#[pyfunction]
#[pyo3(signature = (detached = true))]
pub fn _panic_for_test(py: Python<'_>, detached: bool) -> PyResult<()> {
    let boom = || -> () { panic!("a deliberate panic for the test suite") };
    if detached {
        self::detached(py, boom)
    } else {
        attached(py, boom)
    }
}
