//! The paper's constants for `cspr.paper` (python/cspr/paper.py), from
//! [`cspr_core::model::paper`].

use cspr_core::model::paper;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The constants as a dict (name -> float or list of floats).
#[pyfunction]
pub fn _paper_constants(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("FIG6_Q0", paper::FIG6_Q0.to_vec())?;
    d.set_item("FIG6_TAU0", paper::FIG6_TAU0)?;
    d.set_item("FIG6_TAU_STEP", paper::FIG6_TAU_STEP)?;
    d.set_item("FIG6_TAU", paper::fig6_torques().as_slice().to_vec())?;
    d.set_item("EQ30_KP", paper::EQ30_KP)?;
    d.set_item("EQ30_KD", paper::EQ30_KD)?;
    d.set_item("CROSSOVER", paper::CROSSOVER)?;
    d.set_item("PHASE_MARGIN_DEG", paper::PHASE_MARGIN_DEG)?;
    Ok(d)
}
