//! Python bindings of cspr (the `cspr._cspr` extension module). Thin
//! wrappers only: the physics lives in `cspr-core`.
//!
//! - [`errors`], the exception hierarchy and the mapping from `cspr_core::Error`;
//! - [`convert`], numpy in and out, shapes, batches;
//! - [`robot`], `cspr.Robot`.

pub mod convert;
pub mod errors;
pub mod robot;

use pyo3::prelude::*;

/// The extension module; `cspr/__init__.py` re-exports its contents.
#[pymodule]
fn _cspr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<robot::PyRobot>()?;
    Ok(())
}
