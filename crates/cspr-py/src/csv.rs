//! `cspr._cspr._csv_rows`: the rows of `log.csv`, formatted in Rust
//! ([`cspr_core::sim::csv`]) because Python's per-number `repr` is the
//! slow part of writing a log.

use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors::invalid_input;

/// The CSV lines of the 2-D float array `rows` (C-contiguous), each number
/// written as Python's `repr` writes it. Hidden: the package's
/// `logfile.write_csv` is the public way.
#[pyfunction]
pub fn _csv_rows(py: Python<'_>, rows: PyReadonlyArray2<'_, f64>) -> PyResult<String> {
    let cols = rows.shape()[1];
    let data = rows
        .as_slice()
        .map_err(|_| invalid_input("rows", "rows must be a C-contiguous float64 array".into()))?;
    Ok(py.detach(|| cspr_core::sim::csv::csv_rows(data, cols)))
}
