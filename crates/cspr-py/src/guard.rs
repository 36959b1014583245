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

/// How often [`background`] asks the interrupt hook while it waits.
const BACKGROUND_POLL: std::time::Duration = std::time::Duration::from_millis(5);

/// Runs `work` on a thread of its own while this one waits without the GIL,
/// asking the interrupt hook every few milliseconds: for work that cannot
/// poll itself, such as a read that blocks (a FIFO, a slow device) or a
/// parser. Ctrl-C then raises KeyboardInterrupt at once; the abandoned
/// thread ends when its work does. A panic in `work` is an InternalError.
pub fn background<T: Send + 'static>(
    py: Python<'_>,
    what: &'static str,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    use std::sync::mpsc::{channel, RecvTimeoutError};
    let (tx, rx) = channel();
    let spawned = std::thread::Builder::new()
        .name("cspr-background".into())
        .spawn(move || {
            let _ = tx.send(work());
        });
    let handle = match spawned {
        Ok(h) => h,
        Err(e) => {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                "{what}: cannot start a thread: {e}"
            )))
        }
    };
    let waited = detached(py, move || loop {
        match rx.recv_timeout(BACKGROUND_POLL) {
            Ok(v) => return Ok(v),
            Err(RecvTimeoutError::Timeout) => cspr_core::interrupt::check(what)?,
            Err(RecvTimeoutError::Disconnected) => match handle.join() {
                Err(payload) => std::panic::resume_unwind(payload),
                Ok(()) => unreachable!("the worker sends before it ends"),
            },
        }
    })?;
    waited.map_err(crate::errors::to_py)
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
