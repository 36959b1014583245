//! `Robot.yaw_range`, `cspr.workspace` and `Scenario.repaired`: the static
//! workspace and waypoint repair.

use cspr_core::error::check_finite;
use cspr_core::repair::Hold;
use cspr_core::statics::level::level_map;
use cspr_core::statics::workspace::{self as ws, StaticBounds};
use cspr_core::Payload;
use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::control::Obj;
use crate::convert::{parse, parse_at_most, real_or};

/// Most positions of one `yaw_range` call (its result is a Python list of
/// lists, one per position).
const MAX_YAW_ROWS: usize = 1 << 24;
use crate::errors::to_py;
use crate::robot::PyRobot;
use crate::scenario::PyScenario;

/// The static bounds from the keyword arguments (real numbers, not bools;
/// `search` a pair of them), validated.
fn bounds(
    payload: Option<&Obj<'_>>,
    tension_min: Option<&Obj<'_>>,
    tension_max: Option<&Obj<'_>>,
    search: Option<&Obj<'_>>,
) -> PyResult<StaticBounds> {
    let d = StaticBounds::default();
    let search = match search.filter(|s| !s.is_none()) {
        None => d.search,
        Some(s) => {
            let (v, rows) = parse("search", s, 2, |_, v| Ok(v))?;
            if rows.is_some() {
                return Err(crate::errors::invalid_input(
                    "search",
                    "search must be a pair (lo, hi) of yaws in rad, not a batch".into(),
                ));
            }
            (v[0], v[1])
        }
    };
    let b = StaticBounds {
        payload: real_or("payload", payload, d.payload)?,
        tension_min: real_or("tension_min", tension_min, d.tension_min)?,
        tension_max: real_or("tension_max", tension_max, d.tension_max)?,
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
    #[pyo3(signature = (xyz, payload = None, tension_min = None, tension_max = None, search = None),
           text_signature = "(self, /, xyz, payload=0.0, tension_min=0.0, tension_max=inf, search=(-0.7853981633974483, 0.7853981633974483))")]
    fn yaw_range<'py>(
        &self,
        py: Python<'py>,
        xyz: &Obj<'py>,
        payload: Option<&Obj<'py>>,
        tension_min: Option<&Obj<'py>>,
        tension_max: Option<&Obj<'py>>,
        search: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let b = bounds(payload, tension_min, tension_max, search)?;
        // The result is a list of Python lists: bound the rows before copying.
        let (flat, rows) = parse_at_most("xyz", xyz, 3, check_finite, 3 * MAX_YAW_ROWS)?;
        let robot = self.robot();
        let mut ranges = crate::convert::try_vec("the result", flat.len() / 3)?;
        crate::guard::detached(py, || {
            let mut poller = cspr_core::interrupt::Poller::default();
            for p in flat.chunks_exact(3) {
                poller.tick(ws::yaw_cells(&b), "yaw_range")?;
                ranges.push(ws::yaw_range(robot, [p[0], p[1], p[2]], &b)?);
            }
            Ok::<_, cspr_core::Error>(())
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
#[pyo3(signature = (robot, x, y, z, payload = None, tension_min = None, tension_max = None, search = None, level = false, level_delta = None),
       text_signature = "(robot, x, y, z, payload=0.0, tension_min=0.0, tension_max=inf, search=(-0.7853981633974483, 0.7853981633974483), level=False, level_delta=0.0)")]
#[allow(clippy::too_many_arguments)]
pub fn workspace<'py>(
    py: Python<'py>,
    robot: PyRef<'_, PyRobot>,
    x: &Obj<'py>,
    y: &Obj<'py>,
    z: &Obj<'py>,
    payload: Option<&Obj<'py>>,
    tension_min: Option<&Obj<'py>>,
    tension_max: Option<&Obj<'py>>,
    search: Option<&Obj<'py>>,
    level: bool,
    level_delta: Option<&Obj<'py>>,
) -> PyResult<Bound<'py, PyDict>> {
    let b = bounds(payload, tension_min, tension_max, search)?;
    let level_delta = real_or("level_delta", level_delta, 0.0)?;
    // Each axis is checked against the point limit from its shape, before
    // it is copied (the core checks the product).
    let limit = ws::MAX_WORKSPACE_POINTS;
    let (x, _) = parse_at_most("x", x, 0, check_finite, limit)?;
    let (y, _) = parse_at_most("y", y, 0, check_finite, limit)?;
    let (z, _) = parse_at_most("z", z, 0, check_finite, limit)?;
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
                Payload::point(b.payload),
                true,
            )
        })?
        .map_err(to_py)?;
        d.set_item("level_fraction", m.level_fraction(b.tension_min))?;
        d.set_item("capacity_fraction", m.capacity_fraction(b.tension_min))?;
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
    #[pyo3(signature = (robot, tension_min = None, level = false), text_signature = "(self, /, robot, tension_min=0.5, level=False)")]
    fn repaired<'py>(
        &self,
        py: Python<'py>,
        robot: PyRef<'_, PyRobot>,
        tension_min: Option<&Obj<'py>>,
        level: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let tension_min = real_or("tension_min", tension_min, 0.5)?;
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
