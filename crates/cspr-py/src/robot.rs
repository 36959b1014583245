//! `cspr.Robot`: the validated robot model, its kinematics and dynamics.

use std::io::Write;
use std::path::{Path, PathBuf};

use cspr_core::error::{check_non_negative, check_positive};
use cspr_core::model::{PoseVector, DOF, PAIRS};
use cspr_core::nalgebra::SVector;
use cspr_core::{Error, FkOptions, Payload, Robot, State};
use pyo3::prelude::*;
use pyo3::types::PyString;

use crate::convert::{
    common_rows, evaluate, finite, map_rows, scalar_or, to_numpy, vector, vector_or, Arg, Integer,
    Item, Real, Rows,
};
use crate::errors::{file_error, to_py};

/// A cable-suspended parallel robot (8 cables, 4 motors): frame, end-effector
/// box, four cable pairs, four drums and gravity. Immutable.
///
/// Poses are q = [x, y, z, delta] in m and rad. Every method takes a single
/// (4,) value or a batch (N, 4) (payload: a float or (N,), in kg) and
/// returns (4,) / (4, 4) or (N, 4) / (N, 4, 4).
///
/// A pose outside the frame box [0, W] x [0, L] x [0, H] is refused
/// (InvalidInputError naming q). A singular pose raises SingularError: a
/// cable shorter than 1e-6 m (for the methods that use cable directions),
/// or, for inverse dynamics and holding torques, a structure matrix whose
/// reciprocal condition number (1-norm) is below 1e-8, e.g. every cable
/// horizontal (see docs/robustness.md).
#[pyclass(frozen, eq, module = "cspr", name = "Robot")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyRobot {
    inner: Robot,
}

impl PyRobot {
    /// The core model.
    pub fn robot(&self) -> &Robot {
        &self.inner
    }
}

impl From<Robot> for PyRobot {
    fn from(inner: Robot) -> Self {
        PyRobot { inner }
    }
}

/// Reads a whole text file of at most
/// `cspr_core::limits::MAX_FILE_BYTES` (InvalidInputError above), without
/// the GIL and interruptible by Ctrl-C even while the read blocks (a FIFO).
pub fn read_file(py: Python<'_>, path: &Path) -> PyResult<String> {
    let owned = path.to_path_buf();
    crate::guard::background(py, "reading a file", move || {
        cspr_core::model::io::text::read_bounded(&owned)
    })?
    .map_err(|e| file_error(path, &e))?
    .map_err(to_py)
}

/// The text argument `name`, refused above
/// `cspr_core::limits::MAX_FILE_BYTES` (the bound of a file) before it is
/// copied or parsed (InvalidInputError naming `name`).
pub fn text_arg(name: &str, text: &Bound<'_, PyString>) -> PyResult<String> {
    let limit = cspr_core::limits::MAX_FILE_BYTES;
    // Characters are at most bytes: a cheap first bound, then the UTF-8 size.
    let too_large = |size: usize| {
        to_py(Error::TooLarge {
            field: name.into(),
            value: format!("a text of {size} bytes"),
            size: size as f64,
            limit: limit as f64,
            unit: "bytes",
        })
    };
    let chars = text.len()?;
    if chars as u64 > limit {
        return Err(too_large(chars));
    }
    let s = text.to_cow()?;
    if s.len() as u64 > limit {
        return Err(too_large(s.len()));
    }
    Ok(s.into_owned())
}

/// `parse(text)` on a thread of its own, without the GIL and interruptible
/// by Ctrl-C ([`crate::guard::background`]).
pub fn parse_text<T: Send + 'static>(
    py: Python<'_>,
    text: String,
    parse: fn(&str) -> cspr_core::Result<T>,
) -> PyResult<T> {
    crate::guard::background(py, "parsing a document", move || parse(&text))?.map_err(to_py)
}

fn parsed(
    py: Python<'_>,
    text: String,
    parse: fn(&str) -> cspr_core::Result<Robot>,
) -> PyResult<PyRobot> {
    parse_text(py, text, parse).map(PyRobot::from)
}

#[pymethods]
impl PyRobot {
    /// The robot of the paper (Table 2) with the same-side cable geometry.
    #[staticmethod]
    fn paper() -> Self {
        Robot::paper().into()
    }

    /// Reads and validates a robot from a TOML file.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        parsed(py, read_file(py, &path)?, Robot::from_toml_str)
    }

    /// Reads and validates a robot from a JSON file.
    #[staticmethod]
    fn from_json(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        parsed(py, read_file(py, &path)?, Robot::from_json_str)
    }

    /// Parses and validates a robot from TOML text (at most 16 MiB, the
    /// bound of a file).
    #[staticmethod]
    fn from_toml_str(py: Python<'_>, text: &Bound<'_, PyString>) -> PyResult<Self> {
        parsed(py, text_arg("text", text)?, Robot::from_toml_str)
    }

    /// Parses and validates a robot from JSON text (at most 16 MiB, the
    /// bound of a file).
    #[staticmethod]
    fn from_json_str(py: Python<'_>, text: &Bound<'_, PyString>) -> PyResult<Self> {
        parsed(py, text_arg("text", text)?, Robot::from_json_str)
    }

    /// Builds and validates a robot from a dict shaped like `to_dict()`.
    #[staticmethod]
    fn from_dict(py: Python<'_>, params: &Obj<'_>) -> PyResult<Self> {
        let text = py.import("json")?.call_method1("dumps", (params,))?;
        parsed(py, text_arg("params", text.cast()?)?, Robot::from_json_str)
    }

    /// The description as TOML text.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The description as JSON text.
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// The description as a dict: frame, end_effector, pairs, drums, gravity.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        py.import("json")?
            .call_method1("loads", (self.inner.to_json(),))
    }

    /// Writes the description to `path`, as JSON for `.json` and TOML for
    /// `.toml`. An existing file is replaced only with `overwrite=True`.
    #[pyo3(signature = (path, overwrite = false))]
    fn to_file(&self, path: PathBuf, overwrite: bool) -> PyResult<()> {
        let text = match path.extension().and_then(|e| e.to_str()) {
            Some("json") => self.inner.to_json(),
            Some("toml") => self.inner.to_toml(),
            _ => {
                return Err(to_py(Error::InvalidArgument {
                    field: "path".into(),
                    value: path.display().to_string(),
                    reason: "the file name must end in .toml or .json".into(),
                }))
            }
        };
        let mut options = std::fs::OpenOptions::new();
        options.write(true);
        if overwrite {
            options.create(true).truncate(true);
        } else {
            options.create_new(true);
        }
        options
            .open(&path)
            .and_then(|mut f| f.write_all(text.as_bytes()))
            .map_err(|e| file_error(&path, &e))
    }

    // ---- parameters ----

    /// Home pose (W/2, L/2, H/2, 0), where every motor angle is zero.
    #[getter]
    fn home<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        to_numpy(py, None, &[self.inner.home()])
    }

    /// Cable lengths at home L0, m.
    #[getter]
    fn home_lengths<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        to_numpy(py, None, &[self.inner.home_lengths()])
    }

    /// Frame width W (along X), m.
    #[getter]
    fn frame_width(&self) -> f64 {
        self.inner.params().frame.width
    }

    /// Frame length L (along Y), m.
    #[getter]
    fn frame_length(&self) -> f64 {
        self.inner.params().frame.length
    }

    /// Frame height H (along Z), m.
    #[getter]
    fn frame_height(&self) -> f64 {
        self.inner.params().frame.height
    }

    /// End-effector width w (along its x axis), m.
    #[getter]
    fn ee_width(&self) -> f64 {
        self.inner.params().end_effector.width
    }

    /// End-effector length l (along its y axis), m.
    #[getter]
    fn ee_length(&self) -> f64 {
        self.inner.params().end_effector.length
    }

    /// End-effector height h, m.
    #[getter]
    fn ee_height(&self) -> f64 {
        self.inner.params().end_effector.height
    }

    /// End-effector mass without payload, kg.
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass()
    }

    /// End-effector moment of inertia about Z without payload, kg m^2.
    #[getter]
    fn inertia_z(&self) -> f64 {
        self.inner.inertia_z()
    }

    /// Drum inertias J, kg m^2, shape (4,).
    #[getter]
    fn drum_inertia<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        to_numpy(py, None, &[self.inner.drum_inertia()])
    }

    /// Drum viscous frictions nu, N m s/rad, shape (4,).
    #[getter]
    fn drum_friction<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        to_numpy(py, None, &[self.inner.drum_friction()])
    }

    /// Drum radii r, m, shape (4,).
    #[getter]
    fn drum_radius<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        to_numpy(py, None, &[self.inner.drum_radius()])
    }

    /// Gravity g, m/s^2 (acts along -Z).
    #[getter]
    fn gravity(&self) -> f64 {
        self.inner.gravity()
    }

    /// The four cable pairs, as dicts of exit_upper, exit_lower (world frame)
    /// and attach_upper, attach_lower (end-effector frame), m.
    #[getter]
    fn pairs<'py>(&self, py: Python<'py>) -> PyResult<Obj<'py>> {
        self.to_dict(py)?.get_item("pairs")
    }

    // ---- kinematics ----

    /// Cable vectors from the end-effector to the frame, m: (4, 3) or (N, 4, 3).
    fn cable_vectors<'py>(&self, py: Python<'py>, q: &Obj<'py>) -> PyResult<Obj<'py>> {
        self.of_pose(
            py,
            "geometry (non-finite result) in cable_vectors",
            Checks::Frame,
            q,
            Robot::cable_vectors,
        )
    }

    /// Cable lengths L(q), m.
    fn cable_lengths<'py>(&self, py: Python<'py>, q: &Obj<'py>) -> PyResult<Obj<'py>> {
        self.of_pose(
            py,
            "geometry (non-finite result) in cable_lengths",
            Checks::Frame,
            q,
            Robot::cable_lengths,
        )
    }

    /// Motor angles alpha(q) = (L(q) - L0) / r (eq 6), rad; alpha > 0 pays out.
    fn motor_angles<'py>(&self, py: Python<'py>, q: &Obj<'py>) -> PyResult<Obj<'py>> {
        self.of_pose(
            py,
            "geometry (non-finite result) in motor_angles",
            Checks::Frame,
            q,
            Robot::motor_angles,
        )
    }

    /// Structure matrix A(q), (4, 4): the cable wrench is A T.
    fn structure_matrix<'py>(&self, py: Python<'py>, q: &Obj<'py>) -> PyResult<Obj<'py>> {
        self.of_pose(
            py,
            "geometry (non-finite result) in structure_matrix",
            Checks::Cables,
            q,
            Robot::structure_matrix,
        )
    }

    /// Drum rates alpha' = -A^T q' / r, rad/s.
    fn motor_rates<'py>(&self, py: Python<'py>, q: &Obj<'py>, qd: &Obj<'py>) -> PyResult<Obj<'py>> {
        self.of_state(
            py,
            "geometry (non-finite result) in motor_rates",
            q,
            qd,
            Robot::motor_rates,
        )
    }

    /// Time derivative dA/dt of the structure matrix at (q, q'), (4, 4).
    fn structure_matrix_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
    ) -> PyResult<Obj<'py>> {
        self.of_state(
            py,
            "geometry (non-finite result) in structure_matrix_dot",
            q,
            qd,
            Robot::structure_matrix_dot,
        )
    }

    /// Forward kinematics: the pose whose motor angles are `alpha`, by
    /// step-limited Newton from `guess` (default: home). Raises
    /// ConvergenceError after `max_iter` iterations, InvalidInputError when
    /// the solution is outside the frame.
    #[pyo3(signature = (alpha, guess = None, tol = None, max_iter = None),
           text_signature = "(self, alpha, guess=None, tol=1e-12, max_iter=50)")]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        alpha: &Obj<'py>,
        guess: Option<&Obj<'py>>,
        tol: Option<&Obj<'py>>,
        max_iter: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let tol = crate::convert::real_or("tol", tol, 1e-12)?;
        let max_iter = match max_iter.filter(|m| !m.is_none()) {
            Some(m) => Integer::parse("max_iter", m)?,
            None => 50,
        };
        let alpha = vector("alpha", alpha)?;
        let guess = vector_or("guess", guess, self.inner.home())?;
        let opts = FkOptions {
            tolerance: check_positive("tol", tol).map_err(to_py)?,
            max_iterations: iterations(max_iter)?,
            ..FkOptions::default()
        };
        evaluate(py, &[alpha.shape(), guess.shape()], |k| {
            self.inner
                .forward_kinematics(&alpha.at(k), Some(&guess.at(k)), &opts)
        })
    }

    // ---- dynamics ----

    /// Forward dynamics q''(q, q', tau, payload), m/s^2 and rad/s^2. tau in
    /// N m (> 0 reels in), payload in kg.
    #[pyo3(signature = (q, qd, tau, payload = None), text_signature = "(self, q, qd, tau, payload=0.0)")]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        tau: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let args = DynamicsArgs::<PAIRS>::new(["q", "qd", "tau"], [q, qd, tau], payload)?;
        self.of_dynamics(
            py,
            "geometry (non-finite result) in forward_dynamics",
            &args,
            Robot::forward_dynamics,
        )
    }

    /// Pair tensions T (upper + lower cable), N. A value <= 0 means the pair
    /// is slack and the rigid-cable model does not hold.
    #[pyo3(signature = (q, qd, tau, payload = None), text_signature = "(self, q, qd, tau, payload=0.0)")]
    fn cable_tensions<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        tau: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let args = DynamicsArgs::<PAIRS>::new(["q", "qd", "tau"], [q, qd, tau], payload)?;
        self.of_dynamics(
            py,
            "geometry (non-finite result) in cable_tensions",
            &args,
            Robot::cable_tensions,
        )
    }

    /// Holding torques (statics) at pose q with the payload, N m.
    #[pyo3(signature = (q, payload = None), text_signature = "(self, q, payload=0.0)")]
    fn holding_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let (q, p) = (vector("q", q)?, payload_arg(payload)?);
        evaluate(py, &[q.shape(), p.shape()], |k| {
            let qk = q.at(k);
            self.check(Checks::Frame, &qk)?;
            finite(
                "geometry (non-finite result) in holding_torques",
                &qk,
                self.inner.holding_torques(&qk, Payload::point(p.at(k)))?,
            )
        })
    }

    /// Inverse dynamics tau(q, q', q'', payload), N m.
    #[pyo3(signature = (q, qd, qdd, payload = None), text_signature = "(self, q, qd, qdd, payload=0.0)")]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        qdd: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let args = DynamicsArgs::<DOF>::new(["q", "qd", "qdd"], [q, qd, qdd], payload)?;
        self.of_dynamics(
            py,
            "geometry (non-finite result) in inverse_dynamics",
            &args,
            Robot::inverse_dynamics,
        )
    }

    /// Mechanical energy 1/2 q'^T M q' + 1/2 J |alpha'|^2 + m g z, J: a
    /// float or (N,).
    #[pyo3(signature = (q, qd, payload = None), text_signature = "(self, q, qd, payload=0.0)")]
    fn energy<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let (q, qd, p) = (vector("q", q)?, vector("qd", qd)?, payload_arg(payload)?);
        evaluate(py, &[q.shape(), qd.shape(), p.shape()], |k| {
            let qk = q.at(k);
            self.check(Checks::Cables, &qk)?;
            finite(
                "geometry (non-finite result) in energy",
                &qk,
                self.inner.energy(&qk, &qd.at(k), Payload::point(p.at(k))),
            )
        })
    }

    /// One classical RK4 step of size h (s) with tau held constant:
    /// returns (q_next, qd_next).
    #[pyo3(signature = (q, qd, tau, h, payload = None), text_signature = "(self, q, qd, tau, h, payload=0.0)")]
    fn rk4_step<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        tau: &Obj<'py>,
        h: &Obj<'py>,
        payload: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let h = Real::parse("h", h)?;
        let s = DynamicsArgs::<PAIRS>::new(["q", "qd", "tau"], [q, qd, tau], payload)?;
        let h = check_positive("h", h).map_err(to_py)?;
        let rows = common_rows(&s.shapes())?;
        let next = map_rows(py, rows, |k| {
            let x = State {
                q: s.q.at(k),
                qd: s.a.at(k),
            };
            self.check(Checks::Frame, &x.q)?;
            let n = self.inner.rk4_step(&x, &s.b.at(k), h, s.payload(k))?;
            Ok((
                finite("geometry (non-finite result) in rk4_step", &x.q, n.q)?,
                finite("geometry (non-finite result) in rk4_step", &x.q, n.qd)?,
            ))
        })?;
        let (q_next, qd_next): (Vec<_>, Vec<_>) = next.into_iter().unzip();
        crate::results::Named::State.make(
            py,
            vec![to_numpy(py, rows, &q_next)?, to_numpy(py, rows, &qd_next)?],
        )
    }

    // ---- Python protocol ----

    fn __repr__(&self) -> String {
        let p = self.inner.params();
        let (f, e) = (p.frame, p.end_effector);
        format!(
            "Robot(frame={:?} m, end_effector={:?} m, mass={} kg, inertia_z={} kg m^2, drum_radius={:?} m, gravity={} m/s^2)",
            (f.width, f.length, f.height),
            (e.width, e.length, e.height),
            e.mass,
            e.inertia_z,
            self.inner.drum_radius().as_slice(),
            p.gravity
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Obj<'py>, (String,))> {
        let rebuild = slf.get_type().getattr("from_json_str")?;
        Ok((rebuild, (slf.get().inner.to_json(),)))
    }
}

/// The payload argument, kg: finite and >= 0; `None` is no payload.
pub(crate) fn payload_arg(ob: Option<&Obj<'_>>) -> PyResult<Arg<f64>> {
    scalar_or("payload", ob, 0.0, check_non_negative)
}

/// `max_iter` as an iteration count >= 1.
fn iterations(max_iter: i64) -> PyResult<usize> {
    usize::try_from(max_iter)
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| {
            to_py(Error::InvalidArgument {
                field: "max_iter".into(),
                value: max_iter.to_string(),
                reason: "must be an integer >= 1".into(),
            })
        })
}

/// The (q, a, b, payload) arguments of the dynamics methods: (q, qd, tau)
/// or (q, qd, qdd).
/// `B` is the size of `b`: [`PAIRS`] for `tau`, [`DOF`] for `qdd`.
struct DynamicsArgs<const B: usize> {
    q: Arg<PoseVector>,
    a: Arg<PoseVector>,
    b: Arg<SVector<f64, B>>,
    payload: Arg<f64>,
}

impl<const B: usize> DynamicsArgs<B> {
    fn new(
        names: [&'static str; 3],
        values: [&Obj<'_>; 3],
        payload: Option<&Obj<'_>>,
    ) -> PyResult<Self> {
        Ok(DynamicsArgs {
            q: vector(names[0], values[0])?,
            a: vector(names[1], values[1])?,
            b: vector(names[2], values[2])?,
            payload: payload_arg(payload)?,
        })
    }

    fn shapes(&self) -> [(&'static str, Rows); 4] {
        [
            self.q.shape(),
            self.a.shape(),
            self.b.shape(),
            self.payload.shape(),
        ]
    }

    fn payload(&self, k: usize) -> Payload {
        Payload::point(self.payload.at(k))
    }
}

/// What a method checks of its pose `q` (every method refuses a pose
/// outside the frame box, `InvalidInputError` naming `q`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Checks {
    /// The pose is inside the frame box.
    Frame,
    /// Also every cable at least `cspr_core::limits::MIN_CABLE_LENGTH`
    /// long (`SingularError`): the method uses the cable directions.
    Cables,
}

/// Any Python object (an argument or a result).
type Obj<'py> = Bound<'py, PyAny>;

impl PyRobot {
    /// `f(q)` for the pose argument `q`, row by row.
    fn of_pose<'py, T: Item + Send>(
        &self,
        py: Python<'py>,
        what: &'static str,
        checks: Checks,
        q: &Obj<'py>,
        f: impl Fn(&Robot, &PoseVector) -> T + Sync,
    ) -> PyResult<Obj<'py>> {
        let q = vector("q", q)?;
        evaluate(py, &[q.shape()], |k| {
            let qk = q.at(k);
            self.check(checks, &qk)?;
            finite(what, &qk, f(&self.inner, &qk))
        })
    }

    /// The checks of a pose argument `q` before a method uses it.
    fn check(&self, checks: Checks, q: &PoseVector) -> cspr_core::Result<()> {
        self.inner.check_pose("q", q)?;
        if checks == Checks::Cables {
            self.inner.check_cable_lengths(q, &self.inner.cables(q))?;
        }
        Ok(())
    }

    /// `f(q, qd)` for a pose and a pose rate, row by row.
    fn of_state<'py, T: Item + Send>(
        &self,
        py: Python<'py>,
        what: &'static str,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        f: impl Fn(&Robot, &PoseVector, &PoseVector) -> T + Sync,
    ) -> PyResult<Obj<'py>> {
        let (q, qd) = (vector("q", q)?, vector("qd", qd)?);
        evaluate(py, &[q.shape(), qd.shape()], |k| {
            let qk = q.at(k);
            self.check(Checks::Cables, &qk)?;
            finite(what, &qk, f(&self.inner, &qk, &qd.at(k)))
        })
    }

    /// `f(q, a, b, payload)` for the dynamics methods, row by row.
    fn of_dynamics<'py, const B: usize, const R: usize>(
        &self,
        py: Python<'py>,
        what: &'static str,
        args: &DynamicsArgs<B>,
        f: impl Fn(
                &Robot,
                &PoseVector,
                &PoseVector,
                &SVector<f64, B>,
                Payload,
            ) -> cspr_core::Result<SVector<f64, R>>
            + Sync,
    ) -> PyResult<Obj<'py>> {
        evaluate(py, &args.shapes(), |k| {
            let qk = args.q.at(k);
            self.check(Checks::Frame, &qk)?;
            let out = f(
                &self.inner,
                &qk,
                &args.a.at(k),
                &args.b.at(k),
                args.payload(k),
            )?;
            finite(what, &qk, out)
        })
    }
}
