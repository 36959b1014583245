//! `Robot.yaw_range`, `cspr.workspace` and `Scenario.repaired`: the static
//! workspace and waypoint repair.

use std::f64::consts::FRAC_PI_4;

use cspr_core::error::check_finite;
use cspr_core::repair::Hold;
use cspr_core::statics::level::level_map;
use cspr_core::statics::workspace::{self as ws, StaticBounds};
use cspr_core::Payload;
use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::control::Obj;
use crate::convert::parse;
use crate::errors::to_py;
use crate::robot::PyRobot;
use crate::scenario::PyScenario;

fn bounds(
    payload: f64,
    tension_min: f64,
    tension_max: f64,
    search: (f64, f64),
) -> PyResult<StaticBounds> {
    let b = StaticBounds {
        payload,
        tension_min,
        tension_max,
        search,
    };
    b.validate().map_err(to_py)?;
    Ok(b)
}

#[pymethods]
impl PyRobot {
    /// The feasible yaw intervals at position `xyz` (m): a list of
    /// (lo, hi) in rad, where every static pair tension holding `payload`
    /// (kg) lies in [tension_min, tension_max] (N), within `search` (rad).
    /// The edges are roots of T_i(delta) = bound, exact to 1e-9 rad. For
    /// `xyz` of shape (N, 3), a list of N such lists.
    #[pyo3(signature = (xyz, payload = 0.0, tension_min = 0.0, tension_max = f64::INFINITY, search = (-FRAC_PI_4, FRAC_PI_4)))]
    fn yaw_range<'py>(
        &self,
        py: Python<'py>,
        xyz: &Obj<'py>,
        payload: f64,
        tension_min: f64,
        tension_max: f64,
        search: (f64, f64),
    ) -> PyResult<Obj<'py>> {
        let b = bounds(payload, tension_min, tension_max, search)?;
        let (flat, rows) = parse("xyz", xyz, 3, check_finite)?;
        let robot = self.robot();
        let ranges = crate::guard::detached(py, || {
            let mut poller = cspr_core::interrupt::Poller::default();
            flat.chunks_exact(3)
                .map(|p| {
                    poller.tick(ws::YAW_BRACKETS, "yaw_range")?;
                    ws::yaw_range(robot, [p[0], p[1], p[2]], &b)
                })
                .collect::<cspr_core::Result<Vec<_>>>()
        })?
        .map_err(to_py)?;
        let lists = ranges
            .into_iter()
            .map(|r| PyList::new(py, r))
            .collect::<PyResult<Vec<_>>>()?;
        match rows {
            None => Ok(lists.into_iter().next().expect("one row").into_any()),
            Some(_) => Ok(PyList::new(py, lists)?.into_any()),
        }
    }
}

/// The static workspace of `robot` on the grid x * y * z (m; floats or 1-D
/// arrays): a dict with x, y, z, yaw_width (nx, ny, nz; total width of the
/// feasible yaw intervals in `search`, rad), feasible_at_zero (nx, ny, nz,
/// bool) and feasible_fraction (share of grid points where some yaw works).
/// With `level=True` also the level statics at yaw `level_delta` (rad):
/// level_margin (nx, ny, nz; the weakest of the 8 cables of the drum-given
/// split, N), level_capacity (the best
/// split's, N), level_fraction and capacity_fraction (share of the grid
/// points where they are >= tension_min).
#[pyfunction]
#[pyo3(signature = (robot, x, y, z, payload = 0.0, tension_min = 0.0, tension_max = f64::INFINITY, search = (-FRAC_PI_4, FRAC_PI_4), level = false, level_delta = 0.0))]
#[allow(clippy::too_many_arguments)]
pub fn workspace<'py>(
    py: Python<'py>,
    robot: PyRef<'_, PyRobot>,
    x: &Obj<'py>,
    y: &Obj<'py>,
    z: &Obj<'py>,
    payload: f64,
    tension_min: f64,
    tension_max: f64,
    search: (f64, f64),
    level: bool,
    level_delta: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let b = bounds(payload, tension_min, tension_max, search)?;
    check_finite("level_delta", level_delta).map_err(to_py)?;
    let (x, _) = parse("x", x, 0, check_finite)?;
    let (y, _) = parse("y", y, 0, check_finite)?;
    let (z, _) = parse("z", z, 0, check_finite)?;
    let robot = robot.robot();
    let map =
        crate::guard::detached(py, || ws::workspace(robot, &x, &y, &z, &b))?.map_err(to_py)?;
    let shape = [map.x.len(), map.y.len(), map.z.len()];
    let d = PyDict::new(py);
    d.set_item("feasible_fraction", map.feasible_fraction())?;
    d.set_item("x", map.x.clone().into_pyarray(py))?;
    d.set_item("y", map.y.clone().into_pyarray(py))?;
    d.set_item("z", map.z.clone().into_pyarray(py))?;
    d.set_item(
        "yaw_width",
        map.yaw_width.clone().into_pyarray(py).reshape(shape)?,
    )?;
    d.set_item(
        "feasible_at_zero",
        map.feasible_at_zero
            .clone()
            .into_pyarray(py)
            .reshape(shape)?,
    )?;
    if level {
        let m = crate::guard::detached(py, || {
            level_map(
                robot,
                &map.x,
                &map.y,
                &map.z,
                level_delta,
                Payload::point(payload),
                true,
            )
        })?
        .map_err(to_py)?;
        d.set_item("level_fraction", m.level_fraction(tension_min))?;
        d.set_item("capacity_fraction", m.capacity_fraction(tension_min))?;
        d.set_item(
            "level_margin",
            m.margin.clone().into_pyarray(py).reshape(shape)?,
        )?;
        d.set_item(
            "level_capacity",
            m.capacity.clone().into_pyarray(py).reshape(shape)?,
        )?;
    }
    Ok(d)
}

#[pymethods]
impl PyScenario {
    /// A copy in which every waypoint can be held at rest with static pair
    /// tensions >= tension_min (N), with each payload held there (before
    /// and after a pick-up), and the list of changes. A waypoint that
    /// breaks the bound turns to the nearest feasible yaw; if none works it
    /// is raised by the smallest height step that works. Each change is a
    /// dict: index, name, field ("delta" in rad or "z" in m), old, new,
    /// reason, text. With `level=True` a waypoint must instead be held
    /// level with every one of the 8 cables of the drum-given split >=
    /// tension_min (Robot.level_margin); one that no yaw and no height
    /// makes level raises InvalidInputError naming it.
    #[pyo3(signature = (robot, tension_min = 0.5, level = false))]
    fn repaired<'py>(
        &self,
        py: Python<'py>,
        robot: PyRef<'_, PyRobot>,
        tension_min: f64,
        level: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let robot = robot.robot();
        let s = self.scenario();
        let hold = if level { Hold::Level } else { Hold::Pairs };
        let (fixed, changes) =
            crate::guard::detached(py, || s.repaired_to(robot, tension_min, hold))?
                .map_err(to_py)?;
        let list = PyList::empty(py);
        for c in &changes {
            let d = PyDict::new(py);
            d.set_item("index", c.index)?;
            d.set_item("name", &c.name)?;
            d.set_item("field", c.field)?;
            d.set_item("old", c.old)?;
            d.set_item("new", c.new)?;
            d.set_item("reason", &c.reason)?;
            d.set_item("text", c.to_string())?;
            list.append(d)?;
        }
        let fixed = Bound::new(py, PyScenario::from(fixed))?.into_any();
        crate::results::Named::Repaired.make(py, vec![fixed, list.into_any()])
    }
}
