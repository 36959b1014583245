//! `cspr.distribute`, `cspr.max_min_margin` and `cspr.TENSION_METHODS`: the
//! tension distribution of any robot from its wrench matrix
//! ([`cspr_core::statics::distribution`]).
//!
//! A wrench matrix is `(n, m)` or a batch `(N, n, m)`; a wrench `(n,)` or
//! `(N, n)`; single arguments broadcast against batched ones. `f_min` and
//! `f_max` are a float (every cable) or `(m,)`.

use cspr_core::error::check_finite;
use cspr_core::nalgebra::DMatrix;
use cspr_core::statics::distribution::{Method, Problem, TensionSolver};
use cspr_core::Error;
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::control::Obj;
use crate::convert::{common_rows, parse, read_array, Rows};
use crate::errors::{at_row, invalid_input, to_py};

/// A parsed batch of tension-distribution problems.
struct Problems {
    dof: usize,
    cables: usize,
    /// Wrench matrices, row-major `(n, m)` each, one or one per row.
    w: Vec<f64>,
    w_rows: Rows,
    wrench: Vec<f64>,
    wrench_rows: Rows,
    f_min: Vec<f64>,
    f_max: Vec<f64>,
    rows: Rows,
}

/// `f_min` or `f_max`: a float for every cable, or `(m,)`.
fn bound(name: &'static str, ob: &Obj<'_>, cables: usize) -> PyResult<Vec<f64>> {
    let array = read_array(name, ob)?;
    let view = array.as_array();
    match view.shape() {
        [] => Ok(vec![
            view.iter().copied().next().unwrap_or(f64::NAN);
            cables
        ]),
        [m] if *m == cables => Ok(view.iter().copied().collect()),
        s => Err(invalid_input(
            name,
            format!("{name} must be a float or have shape ({cables},), got {s:?}"),
        )),
    }
}

impl Problems {
    fn parse(
        wrench_matrix: &Obj<'_>,
        wrench: &Obj<'_>,
        f_min: &Obj<'_>,
        f_max: &Obj<'_>,
    ) -> PyResult<Self> {
        let array = read_array("wrench_matrix", wrench_matrix)?;
        let view = array.as_array();
        let (w_rows, dof, cables) = match view.shape() {
            [n, m] => (None, *n, *m),
            [k, n, m] => (Some(*k), *n, *m),
            s => {
                return Err(invalid_input(
                    "wrench_matrix",
                    format!("wrench_matrix must have shape (n, m) or (N, n, m), got {s:?}"),
                ))
            }
        };
        let w: Vec<f64> = view.iter().copied().collect();
        let (wrench, wrench_rows) = parse("wrench", wrench, dof, check_finite)?;
        let rows = common_rows(&[("wrench_matrix", w_rows), ("wrench", wrench_rows)])?;
        Ok(Problems {
            dof,
            cables,
            w,
            w_rows,
            wrench,
            wrench_rows,
            f_min: bound("f_min", f_min, cables)?,
            f_max: bound("f_max", f_max, cables)?,
            rows,
        })
    }

    /// Solves every row with `solve(solver, problem, out)`, writing `width`
    /// numbers per row.
    fn run(
        &self,
        method: Method,
        width: usize,
        solve: impl Fn(&mut TensionSolver, &Problem<'_>, &mut [f64]) -> cspr_core::Result<()>,
    ) -> Result<Vec<f64>, (Error, Option<usize>)> {
        let (n, m) = (self.dof, self.cables);
        let count = self.rows.unwrap_or(1);
        let mut solver = TensionSolver::new(method);
        // Each row alone, as a single call would give it.
        solver.set_warm_start(false);
        let mut buf = DMatrix::zeros(n, m);
        let mut out = vec![0.0; count * width];
        for k in 0..count {
            let at = |rows: Rows| if rows.is_some() { k } else { 0 };
            let w = &self.w[at(self.w_rows) * n * m..][..n * m];
            for i in 0..n {
                for j in 0..m {
                    buf[(i, j)] = w[i * m + j];
                }
            }
            let wrench = &self.wrench[at(self.wrench_rows) * n..][..n];
            let row = self.rows.map(|_| k);
            let p = Problem::new(buf.as_view(), wrench, &self.f_min, &self.f_max)
                .map_err(|e| (e, row))?;
            solve(&mut solver, &p, &mut out[k * width..][..width]).map_err(|e| (e, row))?;
        }
        Ok(out)
    }
}

/// The cable tensions (N) that hold `wrench` with the wrench matrix
/// `wrench_matrix` (W f + wrench = 0) within `f_min <= f <= f_max`, by
/// `method` (one of `TENSION_METHODS`): `(m,)`, or `(N, m)` for a batch.
/// Raises InfeasibleError (with `margin` and `method`) where no tensions
/// are found, SingularError where W W^T is singular (closed forms).
#[pyfunction]
#[pyo3(signature = (wrench_matrix, wrench, f_min, f_max, method = "min_norm"))]
pub fn distribute<'py>(
    py: Python<'py>,
    wrench_matrix: &Obj<'py>,
    wrench: &Obj<'py>,
    f_min: &Obj<'py>,
    f_max: &Obj<'py>,
    method: &str,
) -> PyResult<Obj<'py>> {
    let method: Method = method.parse().map_err(to_py)?;
    let problems = Problems::parse(wrench_matrix, wrench, f_min, f_max)?;
    let m = problems.cables;
    let out = crate::guard::detached(py, || {
        problems.run(method, m, |s, p, out| s.solve_into(p, out).map(|_| ()))
    })?
    .map_err(|(e, row)| at_row(e, row))?;
    match problems.rows {
        None => Ok(out.into_pyarray(py).into_any()),
        Some(k) => Ok(Array2::from_shape_vec((k, m), out)
            .expect("k rows of m")
            .into_pyarray(py)
            .into_any()),
    }
}

/// The max-min margin (N): the largest t with W f + wrench = 0 and
/// f_min + t <= f <= f_max; a feasible distribution exists iff it is >= 0
/// (+inf where the cables can pretension without bound, -inf where even
/// f <= f_max cannot hold the wrench). A float, or `(N,)` for a batch.
#[pyfunction]
#[pyo3(signature = (wrench_matrix, wrench, f_min, f_max))]
pub fn max_min_margin<'py>(
    py: Python<'py>,
    wrench_matrix: &Obj<'py>,
    wrench: &Obj<'py>,
    f_min: &Obj<'py>,
    f_max: &Obj<'py>,
) -> PyResult<Obj<'py>> {
    let problems = Problems::parse(wrench_matrix, wrench, f_min, f_max)?;
    let out = crate::guard::detached(py, || {
        problems.run(Method::MaxMin, 1, |s, p, out| {
            out[0] = s.max_min_margin(p)?;
            Ok(())
        })
    })?
    .map_err(|(e, row)| at_row(e, row))?;
    match problems.rows {
        None => Ok(out[0].into_pyobject(py)?.into_any()),
        Some(_) => Ok(out.into_pyarray(py).into_any()),
    }
}

/// Adds the functions and `TENSION_METHODS` (the names of
/// [`Method::ALL`]) to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(distribute, m)?)?;
    m.add_function(wrap_pyfunction!(max_min_margin, m)?)?;
    m.add(
        "TENSION_METHODS",
        PyTuple::new(m.py(), Method::ALL.map(Method::name))?,
    )?;
    Ok(())
}
