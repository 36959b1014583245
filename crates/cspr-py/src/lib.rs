//! Python bindings of cspr (the `cspr._cspr` extension module). Thin
//! wrappers only: the physics lives in `cspr-core`.
//!
//! - [`errors`], the exception hierarchy and the mapping from `cspr_core::Error`;
//! - [`convert`], numpy in and out, shapes, batches;
//! - [`guard`], Ctrl-C and panics at the boundary of the core's work;
//! - [`robot`], `cspr.Robot`; [`level`], its level statics (`level_split`, ...);
//! - [`cable_robot`], `cspr.CableRobot`: any cable robot, its files and kinematics;
//! - [`dynamics`], `CableRobot`'s rigid-platform dynamics (`mass_matrix`, `forward_dynamics`, `inverse_dynamics`, `step`, `energy`);
//! - [`control`], `cspr.tune_cascade_pd` and `cspr.CascadePD`;
//! - [`trajectory`], `cspr.plan_pick_place`, `cspr.Segment`, `cspr.Plan`, `cspr.Feasibility`;
//! - [`scenario`], `cspr.Scenario`;
//! - [`sim`], `cspr.simulate`, `cspr.track`, `cspr.SimResult`;
//! - [`simd`], `cspr.simd`;
//! - [`batch`], `cspr.simulate_batch`;
//! - [`schema`], keyword options through the core's serde schema, `cspr._cspr.option_schema`.
//! - [`pickle`], pickling of Scenario, CascadePD and SimResult.

pub mod batch;
pub mod cable_robot;
pub mod control;
pub mod convert;
pub mod csv;
pub mod dynamics;
pub mod elastic;
pub mod elastic_plant;
pub mod errors;
pub mod general_control;
pub mod guard;
pub mod level;
pub mod pairs;
pub mod paper;
pub mod pickle;
pub mod progress;
pub mod results;
pub mod robot;
pub mod scenario;
pub mod schema;
pub mod sim;
pub mod sim_result;
pub mod simd;
pub mod statics;
pub mod trajectory;
pub mod workspace;

use pyo3::prelude::*;

/// The extension module; `cspr/__init__.py` re-exports its contents.
#[pymodule]
fn _cspr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // Load numpy's C API now: loading it later, while a KeyboardInterrupt
    // is pending, fails.
    numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    // Test-only, hidden: not in `__all__` (see guard::_panic_for_test).
    m.setattr(
        "_panic_for_test",
        wrap_pyfunction!(guard::_panic_for_test, m)?,
    )?;
    errors::register(m)?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<cable_robot::PyCableRobot>()?;
    m.add_function(wrap_pyfunction!(control::tune_cascade_pd, m)?)?;
    m.add_class::<control::PyCascadePd>()?;
    m.add_function(wrap_pyfunction!(trajectory::plan_pick_place, m)?)?;
    m.add_class::<trajectory::PySegment>()?;
    m.add_class::<trajectory::PyPlan>()?;
    m.add_class::<trajectory::PyFeasibility>()?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::track, m)?)?;
    m.add_class::<sim_result::PySimResult>()?;
    m.add_function(wrap_pyfunction!(batch::simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(schema::option_schema, m)?)?;
    results::register(m)?;
    m.add_function(wrap_pyfunction!(paper::_paper_constants, m)?)?;
    m.add_function(wrap_pyfunction!(csv::_csv_rows, m)?)?;
    m.add_function(wrap_pyfunction!(workspace::workspace, m)?)?;
    m.add_function(wrap_pyfunction!(simd::simd, m)?)?;
    elastic::register(m)?;
    general_control::register(m)?;
    statics::register(m)?;
    Ok(())
}
