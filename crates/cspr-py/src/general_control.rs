//! `cspr.ComputedTorque`, `cspr.WinchPD`, `cspr.move` and the CableRobot
//! arm of `cspr.track`: closed-loop control of any cable robot on its
//! elastic plant (`cspr_core::control`, `cspr_core::sim::track`).
//!
//! A controller object holds its robot and options only; each run builds
//! the core controller afresh, so a run never sees another's warm start
//! and the object can be shared between threads and pickled.

use cspr_core::control::{
    ComputedTorque, ComputedTorqueOptions, Target, TaskGains, TorqueController, WinchGains,
    WinchPd, WinchPdOptions,
};
use cspr_core::model::CableRobot;
use cspr_core::nalgebra::DMatrix;
use cspr_core::sim::track::{track as run_track, TrackOptions, TrackResult};
use cspr_core::statics::distribution::Method;
use cspr_core::trajectory::pose_move::{pose_move, MoveLaw};
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::cable_robot::PyCableRobot;
use crate::control::Obj;
use crate::convert::{read_array, single_dyn as vector, Real};
use crate::elastic::array1;
use crate::errors::{invalid_input, to_py};
use crate::statics::bound as per_entry;

/// `None`, or a float for every entry, or `(size,)`.
fn gains(name: &'static str, ob: Option<&Obj<'_>>, size: usize) -> PyResult<Option<Vec<f64>>> {
    ob.filter(|o| !o.is_none())
        .map(|o| per_entry(name, o, size))
        .transpose()
}

/// `kp` and `kd` given together, `kp` alone (`kd = 2 sqrt(kp)`, critical
/// damping with unit inertia), or neither (`None`).
fn pair(
    names: (&'static str, &'static str),
    kp: Option<Vec<f64>>,
    kd: Option<Vec<f64>>,
) -> PyResult<Option<(Vec<f64>, Vec<f64>)>> {
    match (kp, kd) {
        (None, None) => Ok(None),
        (Some(kp), Some(kd)) => Ok(Some((kp, kd))),
        (Some(kp), None) => {
            let kd = kp.iter().map(|k| 2.0 * k.max(0.0).sqrt()).collect();
            Ok(Some((kp, kd)))
        }
        (None, Some(_)) => Err(invalid_input(
            names.1,
            format!(
                "{} needs {} too (or neither, for the tuned gains)",
                names.1, names.0
            ),
        )),
    }
}

/// An (N, cols) float array as a matrix, each entry finite; errors name
/// `name` and the entry.
fn rows(name: &'static str, ob: &Obj<'_>, cols: usize) -> PyResult<DMatrix<f64>> {
    let array = read_array(name, ob)?;
    let view = array.as_array();
    let (n, c) = match view.shape() {
        [n, c] => (*n, *c),
        s => {
            return Err(invalid_input(
                name,
                format!("{name} must have shape (N, {cols}), got {s:?}"),
            ))
        }
    };
    if c != cols {
        return Err(invalid_input(
            name,
            format!("{name} must have shape (N, {cols}), got ({n}, {c})"),
        ));
    }
    let m = DMatrix::from_fn(n, c, |i, j| view[[i, j]]);
    if let Some(k) = m.iter().position(|v| !v.is_finite()) {
        let (i, j) = (k % n, k / n);
        return Err(to_py(cspr_core::Error::NonFinite {
            field: format!("{name}[{i}, {j}]"),
            value: m[(i, j)],
        }));
    }
    Ok(m)
}

/// A matrix as an (N, cols) float64 array.
fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyAny> {
    Array2::from_shape_fn(m.shape(), |(i, j)| m[(i, j)])
        .into_pyarray(py)
        .into_any()
}

/// Computed-torque control with tension distribution (CASPR's standard;
/// docs/control_general.md): task-space PD on the pose error (the
/// orientation error as a rotation vector), the feedforward
/// `M(q) q''* + C + G`, the tension distribution of `method` (warm-started
/// along a run) giving the cable forces, and the winch torques
/// `tau = r sum f + J alpha''* + nu alpha'*` with a PD on the winch angles
/// that follow from the commanded pose.
///
/// - robot: a cspr.CableRobot.
/// - kp (1/s^2), kd (1/s): task-space gains on accelerations, a float or
///   one per DOF (n,). Neither: `kp = w^2`, `kd = 2 w` at the default
///   natural frequency; kp alone: `kd = 2 sqrt(kp)`.
/// - method: the tension distribution, one of `cspr.TENSION_METHODS`.
/// - measure: "pose" (the controller reads the platform pose and twist,
///   as from a tracker) or "winches" (only the winch angles and rates; the
///   pose is estimated by forward kinematics).
/// - stretch_compensation: with measure="winches", correct the cable
///   lengths for the stretch of the commanded tensions (default True).
/// - winch_kp (N m/rad), winch_kd (N m s/rad): the winch loop's gains, a
///   float or one per winch (k,); default tuned.
#[pyclass(frozen, module = "cspr", name = "ComputedTorque")]
pub struct PyComputedTorque {
    robot: CableRobot,
    options: ComputedTorqueOptions,
}

#[pymethods]
impl PyComputedTorque {
    #[new]
    #[pyo3(signature = (robot, kp = None, kd = None, method = "min_norm", measure = "pose",
                        stretch_compensation = true, winch_kp = None, winch_kd = None),
           text_signature = "(robot, kp=None, kd=None, method='min_norm', measure='pose', stretch_compensation=True, winch_kp=None, winch_kd=None)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: PyRef<'_, PyCableRobot>,
        kp: Option<&Obj<'_>>,
        kd: Option<&Obj<'_>>,
        method: &str,
        measure: &str,
        stretch_compensation: bool,
        winch_kp: Option<&Obj<'_>>,
        winch_kd: Option<&Obj<'_>>,
    ) -> PyResult<Self> {
        let robot = robot.robot().clone();
        let (n, k) = (robot.dof(), robot.winch_count());
        let task = pair(("kp", "kd"), gains("kp", kp, n)?, gains("kd", kd, n)?)?;
        let winch = pair(
            ("winch_kp", "winch_kd"),
            gains("winch_kp", winch_kp, k)?,
            gains("winch_kd", winch_kd, k)?,
        )?;
        let gains = task
            .map(|(kp, kd)| TaskGains::new(&robot, &kp, &kd))
            .transpose()
            .map_err(to_py)?;
        let winch_gains = winch
            .map(|(kp, kd)| WinchGains::new(&robot, &kp, &kd))
            .transpose()
            .map_err(to_py)?;
        let options = ComputedTorqueOptions {
            gains,
            winch_gains,
            method: method.parse().map_err(to_py)?,
            measure: measure.parse().map_err(to_py)?,
            stretch_compensation,
        };
        // Refuse what the core refuses now, not at the first run.
        ComputedTorque::new(&robot, &options).map_err(to_py)?;
        Ok(PyComputedTorque { robot, options })
    }

    /// The task-space gains: `(kp (n,) 1/s^2, kd (n,) 1/s)`.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<(Obj<'py>, Obj<'py>)> {
        let c = self.build()?;
        Ok((array1(py, &c.gains().kp), array1(py, &c.gains().kd)))
    }

    /// The winch loop's gains: `(kp (k,) N m/rad, kd (k,) N m s/rad)`.
    #[getter]
    fn winch_gains<'py>(&self, py: Python<'py>) -> PyResult<(Obj<'py>, Obj<'py>)> {
        let c = self.build()?;
        let g = c.winch_gains();
        Ok((array1(py, &g.kp), array1(py, &g.kd)))
    }

    /// The tension-distribution method.
    #[getter]
    fn method(&self) -> &'static str {
        self.options.method.name()
    }

    /// What the controller reads: "pose" or "winches".
    #[getter]
    fn measure(&self) -> &'static str {
        self.options.measure.name()
    }

    /// The winch torques (k,), N m (> 0 reels in), of one step from plant
    /// state `state` (`ElasticPlant.state()` of a CableRobot) toward the
    /// reference `pose` (P,), `twist` (n,) and `accel` (n,), carrying
    /// `payload` kg. A fresh controller each call (no warm start).
    #[pyo3(signature = (state, pose, twist, accel, payload = Real::of(0.0)),
           text_signature = "($self, state, pose, twist, accel, payload=0.0)")]
    fn torques<'py>(
        &self,
        py: Python<'py>,
        state: &Obj<'py>,
        pose: &Obj<'py>,
        twist: &Obj<'py>,
        accel: &Obj<'py>,
        payload: Real,
    ) -> PyResult<Obj<'py>> {
        let mut c = self.build()?;
        let payload = payload.named("payload")?;
        one_step(py, &self.robot, &mut c, state, pose, twist, accel, payload)
    }

    fn __repr__(&self) -> String {
        format!(
            "ComputedTorque(robot={:?}, method={:?}, measure={:?})",
            self.robot.name(),
            self.options.method.name(),
            self.options.measure.name()
        )
    }
}

impl PyComputedTorque {
    fn build(&self) -> PyResult<ComputedTorque> {
        ComputedTorque::new(&self.robot, &self.options).map_err(to_py)
    }
}

/// Joint-space PD on the winch angles with the statics feedforward (the
/// analogue of the paper robot's cascade PD): the winch angles and rates
/// of the reference pose by inverse kinematics, a PD on their error, and
/// the holding torques of the tension distribution of `method` for the
/// wrench the reference needs. It reads only the winches.
///
/// - robot: a cspr.CableRobot.
/// - kp (N m/rad), kd (N m s/rad): a float or one per winch (k,);
///   neither: tuned; kp alone: `kd = 2 sqrt(kp)`.
/// - method: the tension distribution, one of `cspr.TENSION_METHODS`.
#[pyclass(frozen, module = "cspr", name = "WinchPD")]
pub struct PyWinchPd {
    robot: CableRobot,
    options: WinchPdOptions,
}

#[pymethods]
impl PyWinchPd {
    #[new]
    #[pyo3(signature = (robot, kp = None, kd = None, method = "min_norm"),
           text_signature = "(robot, kp=None, kd=None, method='min_norm')")]
    fn new(
        robot: PyRef<'_, PyCableRobot>,
        kp: Option<&Obj<'_>>,
        kd: Option<&Obj<'_>>,
        method: &str,
    ) -> PyResult<Self> {
        let robot = robot.robot().clone();
        let k = robot.winch_count();
        let g = pair(("kp", "kd"), gains("kp", kp, k)?, gains("kd", kd, k)?)?;
        let gains = g
            .map(|(kp, kd)| WinchGains::new(&robot, &kp, &kd))
            .transpose()
            .map_err(to_py)?;
        let method: Method = method.parse().map_err(to_py)?;
        let options = WinchPdOptions { gains, method };
        WinchPd::new(&robot, &options).map_err(to_py)?;
        Ok(PyWinchPd { robot, options })
    }

    /// The gains: `(kp (k,) N m/rad, kd (k,) N m s/rad)`.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<(Obj<'py>, Obj<'py>)> {
        let c = self.build()?;
        Ok((array1(py, &c.gains().kp), array1(py, &c.gains().kd)))
    }

    /// The tension-distribution method.
    #[getter]
    fn method(&self) -> &'static str {
        self.options.method.name()
    }

    /// The winch torques (k,) of one step, as `ComputedTorque.torques`.
    #[pyo3(signature = (state, pose, twist, accel, payload = Real::of(0.0)),
           text_signature = "($self, state, pose, twist, accel, payload=0.0)")]
    fn torques<'py>(
        &self,
        py: Python<'py>,
        state: &Obj<'py>,
        pose: &Obj<'py>,
        twist: &Obj<'py>,
        accel: &Obj<'py>,
        payload: Real,
    ) -> PyResult<Obj<'py>> {
        let mut c = self.build()?;
        let payload = payload.named("payload")?;
        one_step(py, &self.robot, &mut c, state, pose, twist, accel, payload)
    }

    fn __repr__(&self) -> String {
        format!(
            "WinchPD(robot={:?}, method={:?})",
            self.robot.name(),
            self.options.method.name()
        )
    }
}

impl PyWinchPd {
    fn build(&self) -> PyResult<WinchPd> {
        WinchPd::new(&self.robot, &self.options).map_err(to_py)
    }
}

/// One controller step from Python (the `torques` methods).
#[allow(clippy::too_many_arguments)]
fn one_step<'py>(
    py: Python<'py>,
    robot: &CableRobot,
    c: &mut dyn TorqueController,
    state: &Obj<'py>,
    pose: &Obj<'py>,
    twist: &Obj<'py>,
    accel: &Obj<'py>,
    payload: f64,
) -> PyResult<Obj<'py>> {
    let (p, n, k) = (robot.kind().pose_size(), robot.dof(), robot.winch_count());
    let len = p + n + 2 * k;
    let state = vector("state", state, len)?;
    let pose = vector("pose", pose, p)?;
    let twist = vector("twist", twist, n)?;
    let accel = vector("accel", accel, n)?;
    c.set_payload(payload).map_err(to_py)?;
    let mut tau = vec![0.0; k];
    let target = Target {
        pose: &pose,
        twist: &twist,
        accel: &accel,
    };
    c.torques_into(&state, &target, &mut tau).map_err(to_py)?;
    Ok(array1(py, &tau))
}

/// The move of `robot`'s platform from `pose_a` to `pose_b` (each (P,))
/// in `duration` s on `law` ("quintic", "cubic" or "linear"), the
/// position on the straight line and the orientation by slerp, sampled
/// every `dt` s: a dict of t (N,) s, q (N, P), qd (N, n) and qdd (N, n)
/// (twist and its rate, world axes).
#[pyfunction(name = "move")]
#[pyo3(signature = (robot, pose_a, pose_b, duration, law = "quintic", dt = Real::of(1e-3)),
       text_signature = "(robot, pose_a, pose_b, duration, law='quintic', dt=0.001)")]
pub fn pose_move_py<'py>(
    py: Python<'py>,
    robot: PyRef<'_, PyCableRobot>,
    pose_a: &Obj<'py>,
    pose_b: &Obj<'py>,
    duration: Real,
    law: &str,
    dt: Real,
) -> PyResult<Bound<'py, PyDict>> {
    let (duration, dt) = (duration.named("duration")?, dt.named("dt")?);
    let r = robot.robot();
    let p = r.kind().pose_size();
    let (a, b) = (vector("pose_a", pose_a, p)?, vector("pose_b", pose_b, p)?);
    let law: MoveLaw = law.parse().map_err(to_py)?;
    let m =
        crate::guard::detached(py, || pose_move(r, &a, &b, duration, law, dt))?.map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("t", array1(py, &m.t))?;
    d.set_item("q", matrix(py, &m.q))?;
    d.set_item("qd", matrix(py, &m.qd))?;
    d.set_item("qdd", matrix(py, &m.qdd))?;
    Ok(d)
}

/// The options of a CableRobot's `track` beside the reference.
pub struct GeneralTrack<'a, 'py> {
    pub controller: Option<&'a Obj<'py>>,
    pub dt: Option<&'a Obj<'py>>,
    pub substeps: Option<&'a Obj<'py>>,
    pub plant: Option<&'a Obj<'py>>,
    pub settle: Option<&'a Obj<'py>>,
    pub pretension: Option<&'a Obj<'py>>,
}

/// `cspr.track` with a CableRobot: the run, as a `cspr.general.TrackResult`.
pub fn track<'py>(
    py: Python<'py>,
    robot: &PyCableRobot,
    refs: [&Obj<'py>; 3],
    payload: &Obj<'py>,
    args: GeneralTrack<'_, 'py>,
) -> PyResult<Obj<'py>> {
    let r = robot.robot();
    if let Some(p) = args.plant.filter(|p| !p.is_none()) {
        let name: String = p
            .extract()
            .map_err(|_| PyTypeError::new_err("plant must be \"elastic\" for a CableRobot"))?;
        if name != "elastic" {
            return Err(invalid_input(
                "plant",
                format!(
                    "plant={name:?}: a CableRobot runs on its elastic plant, plant=\"elastic\" \
                     (with rigid cables a redundant robot has no unique tensions)"
                ),
            ));
        }
    }
    let (p, n) = (r.kind().pose_size(), r.dof());
    let q = rows("q_ref", refs[0], p)?;
    let qd = rows("qd_ref", refs[1], n)?;
    let qdd = rows("qdd_ref", refs[2], n)?;
    let payload = crate::convert::Real::parse("payload", payload)?;
    let defaults = TrackOptions::default();
    let flag = |name: &str, ob: Option<&Obj<'_>>, default: bool| -> PyResult<bool> {
        match ob.filter(|o| !o.is_none()) {
            None => Ok(default),
            Some(o) => o
                .extract::<bool>()
                .map_err(|_| PyTypeError::new_err(format!("{name} must be a bool"))),
        }
    };
    let options = TrackOptions {
        dt: crate::convert::real_or("dt", args.dt, defaults.dt)?,
        substeps: match args.substeps.filter(|s| !s.is_none()) {
            Some(s) => crate::convert::Integer::parse("substeps", s)?
                .try_into()
                .map_err(|_| invalid_input("substeps", "substeps must be >= 1".into()))?,
            None => defaults.substeps,
        },
        settle: flag("settle", args.settle, defaults.settle)?,
        pretension: flag("pretension", args.pretension, defaults.pretension)?,
    };
    let controller = args.controller.filter(|c| !c.is_none());
    let run = |c: &mut (dyn TorqueController + Send)| {
        crate::guard::detached(py, || run_track(r, &q, &qd, &qdd, payload, c, &options))
    };
    let result = match controller {
        None => run(&mut ComputedTorque::new(r, &ComputedTorqueOptions::default()).map_err(to_py)?),
        Some(c) => {
            if let Ok(c) = c.cast::<PyComputedTorque>() {
                run(&mut c.get().build()?)
            } else if let Ok(c) = c.cast::<PyWinchPd>() {
                run(&mut c.get().build()?)
            } else {
                return Err(PyTypeError::new_err(format!(
                    "controller must be a cspr.ComputedTorque or a cspr.WinchPD for a CableRobot, got {}",
                    c.get_type().name()?
                )));
            }
        }
    }?
    .map_err(to_py)?;
    result_object(py, r, &q, payload, &options, result)
}

/// The `cspr.general.TrackResult` of a run.
fn result_object<'py>(
    py: Python<'py>,
    robot: &CableRobot,
    q_ref: &DMatrix<f64>,
    payload: f64,
    options: &TrackOptions,
    r: TrackResult,
) -> PyResult<Obj<'py>> {
    let slack = PyList::empty(py);
    for s in &r.slack {
        let d = PyDict::new(py);
        d.set_item("cable", s.cable)?;
        d.set_item("start", s.start)?;
        d.set_item("end", s.end)?;
        d.set_item("min_tension", s.min_tension)?;
        slack.append(d)?;
    }
    let kw = PyDict::new(py);
    kw.set_item("t", array1(py, &r.time))?;
    kw.set_item("q", matrix(py, &r.pose))?;
    kw.set_item("q_ref", matrix(py, q_ref))?;
    kw.set_item("qd", matrix(py, &r.twist))?;
    kw.set_item("cable_tension", matrix(py, &r.cable_tension))?;
    kw.set_item("winch_angle", matrix(py, &r.winch_angle))?;
    kw.set_item("winch_torque", matrix(py, &r.winch_torque))?;
    kw.set_item("position_error", array1(py, &r.position_error))?;
    kw.set_item("orientation_error", array1(py, &r.orientation_error))?;
    kw.set_item("slack", slack)?;
    kw.set_item("robot", robot.name())?;
    kw.set_item("dt", options.dt)?;
    kw.set_item("substeps", options.substeps)?;
    kw.set_item("payload", payload)?;
    kw.set_item("min_tension", r.summary.min_tension)?;
    kw.set_item("min_tension_cable", r.summary.min_tension_cable)?;
    py.import("cspr.general")?
        .getattr("TrackResult")?
        .call((), Some(&kw))
}

/// Registers the controllers and `move`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyComputedTorque>()?;
    m.add_class::<PyWinchPd>()?;
    m.add_function(wrap_pyfunction!(pose_move_py, m)?)
}
