//! The statics of any cable robot (docs/statics.md): `CableRobot`'s
//! `tension_distribution` and `max_min_tension`, `cspr.wrench_feasible`,
//! `cspr.workspace_hull`, and from a bare wrench matrix `cspr.distribute`,
//! `cspr.max_min_margin`; `cspr.TENSION_METHODS` names the methods
//! ([`cspr_core::statics::distribution::Method::ALL`]).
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

use cspr_core::model::Pose;
use cspr_core::nalgebra::{Quaternion, UnitQuaternion};
use cspr_core::statics::hull::HullOptions;
use cspr_core::statics::robot::Load;
use pyo3::types::PyDict;

use crate::cable_robot::{array, PyCableRobot};
use crate::control::Obj;
use crate::convert::{common_rows, parse, read_array, Integer, Real, Rows};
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
pub(crate) fn bound(name: &'static str, ob: &Obj<'_>, cables: usize) -> PyResult<Vec<f64>> {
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
    array(py, problems.rows, &[m], out)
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

/// The [`Load`] of the Python arguments: `wrench` None or (n,), `f_min`
/// and `f_max` None (the robot's), a float or (m,).
fn load(
    robot: &PyCableRobot,
    wrench: Option<&Obj<'_>>,
    payload: f64,
    f_min: Option<&Obj<'_>>,
    f_max: Option<&Obj<'_>>,
) -> PyResult<Load> {
    let r = robot.robot();
    let wrench = match wrench {
        None => None,
        Some(ob) => {
            let (w, rows) = parse("wrench", ob, r.dof(), check_finite)?;
            if rows.is_some() {
                return Err(invalid_input(
                    "wrench",
                    format!(
                        "wrench must have shape ({},): one wrench for every pose",
                        r.dof()
                    ),
                ));
            }
            Some(w)
        }
    };
    let m = r.cable_count();
    Ok(Load {
        wrench,
        payload,
        f_min: f_min.map(|b| bound("f_min", b, m)).transpose()?,
        f_max: f_max.map(|b| bound("f_max", b, m)).transpose()?,
    })
}

/// `f(pose)` for every pose of `pose` (one or a batch), without the GIL;
/// the first error is raised with its row.
fn each_pose<T: Send>(
    py: Python<'_>,
    robot: &PyCableRobot,
    pose: &Obj<'_>,
    f: impl Fn(&Pose) -> cspr_core::Result<T> + Send + Sync,
) -> PyResult<(Vec<T>, Rows)> {
    let (poses, rows) = robot.poses("pose", pose)?;
    let out = crate::guard::detached(py, || {
        poses
            .iter()
            .enumerate()
            .map(|(k, p)| f(p).map_err(|e| (e, rows.map(|_| k))))
            .collect::<Result<Vec<T>, _>>()
    })?
    .map_err(|(e, row)| at_row(e, row))?;
    Ok((out, rows))
}

#[pymethods]
impl PyCableRobot {
    /// The cable tensions (m,) or (N, m), N, that hold the platform at
    /// `pose` by `method` (one of TENSION_METHODS): W f + wrench = 0 with
    /// f_min <= f <= f_max. `wrench=None`: gravity with `payload` (kg), as
    /// `gravity_wrench`; else the external wrench (n,). `f_min`, `f_max`:
    /// None (the cables' own), a float or (m,). Raises InfeasibleError
    /// (with `margin` and `method`) where no tensions are found.
    #[pyo3(signature = (pose, wrench = None, method = "min_norm", f_min = None, f_max = None, payload = Real::of(0.0)),
           text_signature = "($self, pose, wrench=None, method='min_norm', f_min=None, f_max=None, payload=0.0)")]
    #[allow(clippy::too_many_arguments)]
    fn tension_distribution<'py>(
        &self,
        py: Python<'py>,
        pose: &Obj<'py>,
        wrench: Option<&Obj<'py>>,
        method: &str,
        f_min: Option<&Obj<'py>>,
        f_max: Option<&Obj<'py>>,
        payload: Real,
    ) -> PyResult<Obj<'py>> {
        let method: Method = method.parse().map_err(to_py)?;
        let load = load(self, wrench, payload.named("payload")?, f_min, f_max)?;
        let m = self.robot().cable_count();
        let (out, rows) = each_pose(py, self, pose, |p| {
            self.robot().tension_distribution(p, &load, method)
        })?;
        let flat: Vec<f64> = out
            .iter()
            .flat_map(|d| d.tensions.iter().copied())
            .collect();
        array(py, rows, &[m], flat)
    }

    /// The max-min tension at `pose`, N: the largest t such that tensions
    /// f_min + t <= f <= f_max (the cables' own limits) hold the platform
    /// (wrench as in `tension_distribution`); >= 0 iff feasible. A float,
    /// or (N,) for a batch.
    #[pyo3(signature = (pose, wrench = None, payload = Real::of(0.0)),
           text_signature = "($self, pose, wrench=None, payload=0.0)")]
    fn max_min_tension<'py>(
        &self,
        py: Python<'py>,
        pose: &Obj<'py>,
        wrench: Option<&Obj<'py>>,
        payload: Real,
    ) -> PyResult<Obj<'py>> {
        let load = load(self, wrench, payload.named("payload")?, None, None)?;
        let (out, rows) = each_pose(py, self, pose, |p| self.robot().max_min_tension(p, &load))?;
        match rows {
            None => Ok(out[0].into_pyobject(py)?.into_any()),
            Some(_) => Ok(out.into_pyarray(py).into_any()),
        }
    }
}

/// Wrench feasibility of `poses` ((size,) or (N, size)) of `robot`:
/// `(feasible (N,), margin (N,))` (scalars for one pose). With `max_min`
/// or `min_norm` the margin is the max-min margin (feasible iff >= 0);
/// with a closed form, the margin of its tensions. Wrench, payload and
/// bounds as in `CableRobot.tension_distribution`. Parallel over poses,
/// the same answer whatever the thread count.
#[pyfunction]
#[pyo3(signature = (robot, poses, wrench = None, payload = Real::of(0.0), method = "max_min", f_min = None, f_max = None),
       text_signature = "(robot, poses, wrench=None, payload=0.0, method='max_min', f_min=None, f_max=None)")]
#[allow(clippy::too_many_arguments)]
pub fn wrench_feasible<'py>(
    py: Python<'py>,
    robot: PyRef<'_, PyCableRobot>,
    poses: &Obj<'py>,
    wrench: Option<&Obj<'py>>,
    payload: Real,
    method: &str,
    f_min: Option<&Obj<'py>>,
    f_max: Option<&Obj<'py>>,
) -> PyResult<(Obj<'py>, Obj<'py>)> {
    let method: Method = method.parse().map_err(to_py)?;
    let load = load(&robot, wrench, payload.named("payload")?, f_min, f_max)?;
    let (list, rows) = robot.poses("poses", poses)?;
    let r = robot.robot();
    let out =
        crate::guard::detached(py, || r.wrench_feasible(&list, &load, method))?.map_err(to_py)?;
    let feasible: Vec<bool> = out.iter().map(|f| f.feasible).collect();
    let margin: Vec<f64> = out.iter().map(|f| f.margin).collect();
    match rows {
        None => Ok((
            feasible[0].into_pyobject(py)?.to_owned().into_any(),
            margin[0].into_pyobject(py)?.into_any(),
        )),
        Some(_) => Ok((
            feasible.into_pyarray(py).into_any(),
            margin.into_pyarray(py).into_any(),
        )),
    }
}

/// The hull of `robot`'s wrench-feasible workspace around `center` (3,)
/// (m) at constant orientation (`orientation` (qw, qx, qy, qz), default
/// the identity), by ray bisection from the centre over the octahedron
/// subdivided `subdivisions` times, on [0, search_max] m to `tol` m, with
/// `method`'s feasibility (docs/statics.md). A dict: volume (m^3),
/// surface (m^2), vertices (V, 3), triangles (T, 3), center,
/// center_feasible.
#[pyfunction]
#[pyo3(signature = (robot, center, method = "closed_form", f_min = None, f_max = None, wrench = None, subdivisions = Integer::of(3), tol = Real::of(1e-4), payload = Real::of(0.0), orientation = None, search_max = Real::of(12.0)),
       text_signature = "(robot, center, method='closed_form', f_min=None, f_max=None, wrench=None, subdivisions=3, tol=0.0001, payload=0.0, orientation=None, search_max=12.0)")]
#[allow(clippy::too_many_arguments)]
pub fn workspace_hull<'py>(
    py: Python<'py>,
    robot: PyRef<'_, PyCableRobot>,
    center: &Obj<'py>,
    method: &str,
    f_min: Option<&Obj<'py>>,
    f_max: Option<&Obj<'py>>,
    wrench: Option<&Obj<'py>>,
    subdivisions: Integer,
    tol: Real,
    payload: Real,
    orientation: Option<&Obj<'py>>,
    search_max: Real,
) -> PyResult<Bound<'py, PyDict>> {
    let method: Method = method.parse().map_err(to_py)?;
    let load = load(&robot, wrench, payload.named("payload")?, f_min, f_max)?;
    let (c, rows) = parse("center", center, 3, check_finite)?;
    if rows.is_some() {
        return Err(invalid_input(
            "center",
            "center must have shape (3,)".into(),
        ));
    }
    let rotation = match orientation {
        None => UnitQuaternion::identity(),
        Some(ob) => {
            let (q, rows) = parse("orientation", ob, 4, check_finite)?;
            let quat = Quaternion::new(q[0], q[1], q[2], q[3]);
            let norm = quat.norm();
            if rows.is_some() || (norm - 1.0).abs() > 1e-6 {
                return Err(to_py(Error::NonUnitQuaternion {
                    field: "orientation".into(),
                    norm,
                    tolerance: 1e-6,
                }));
            }
            UnitQuaternion::new_normalize(quat)
        }
    };
    let options = HullOptions {
        subdivisions: subdivisions.count("subdivisions")?,
        tol: tol.named("tol")?,
        search_max: search_max.named("search_max")?,
    };
    let r = robot.robot();
    let hull = crate::guard::detached(py, || {
        r.workspace_hull([c[0], c[1], c[2]], rotation, &load, method, &options)
    })?
    .map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("volume", hull.volume)?;
    d.set_item("surface", hull.surface)?;
    let v: Vec<f64> = hull.vertices.iter().flatten().copied().collect();
    let t: Vec<usize> = hull.triangles.iter().flatten().copied().collect();
    d.set_item(
        "vertices",
        Array2::from_shape_vec((hull.vertices.len(), 3), v)
            .expect("V rows of 3")
            .into_pyarray(py),
    )?;
    d.set_item(
        "triangles",
        Array2::from_shape_vec((hull.triangles.len(), 3), t)
            .expect("T rows of 3")
            .into_pyarray(py),
    )?;
    d.set_item("center", hull.center.to_vec().into_pyarray(py))?;
    d.set_item("center_feasible", hull.center_feasible)?;
    Ok(d)
}

/// Adds the functions and `TENSION_METHODS` (the names of
/// [`Method::ALL`]) to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(distribute, m)?)?;
    m.add_function(wrap_pyfunction!(max_min_margin, m)?)?;
    m.add_function(wrap_pyfunction!(wrench_feasible, m)?)?;
    m.add_function(wrap_pyfunction!(workspace_hull, m)?)?;
    m.add(
        "TENSION_METHODS",
        PyTuple::new(m.py(), Method::ALL.map(Method::name))?,
    )?;
    Ok(())
}
