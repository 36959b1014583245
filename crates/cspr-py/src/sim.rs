//! `cspr.simulate`, `cspr.track` and `cspr.SimResult`: the closed loop from
//! Python, on the rigid cspr plant (without the GIL) or on a Python plant
//! object (MuJoCo, or any object with the plant methods).

use std::cell::RefCell;

use cspr_core::control::CascadePd;
use cspr_core::error::check_non_negative;
use cspr_core::model::{PairVector, PoseVector};
use cspr_core::sim::{self, Plant, SimOptions};
use cspr_core::{
    ControllerConfig, Error, Payload, RefSample, Reference, Robot, SampledReference, State,
};
use numpy::PyArray1;
use pyo3::exceptions::{PyImportError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::control::{choice, single, ControllerArg, Obj};
use crate::convert::{common_rows, repr, scalar, to_numpy, vector};
use crate::errors::{invalid_input, to_py};
use crate::progress::Progress;
use crate::robot::PyRobot;
use crate::scenario::PyScenario;
use crate::schema;
use crate::sim_result::PySimResult;
use crate::trajectory::{with_planner_options, PyPlan};

/// The methods a plant object must have.
const PLANT_METHODS: [&str; 5] = ["set_payload", "step", "pose", "drums", "tensions"];

/// Which plant a run drives.
enum PlantArg<'py> {
    /// cspr's rigid-cable model (`plant="cspr"`, the default).
    Rigid,
    /// `cspr.mujoco.MujocoPlant`, built for the run (`plant="mujoco"`).
    Mujoco,
    /// cspr's 6-DOF elastic-cable plant (`plant="elastic"`).
    Elastic,
    /// A Python object with the plant methods.
    Object(Obj<'py>),
}

impl<'py> PlantArg<'py> {
    fn parse(ob: Option<Obj<'py>>) -> PyResult<Self> {
        let Some(ob) = ob.filter(|o| !o.is_none()) else {
            return Ok(PlantArg::Rigid);
        };
        if let Ok(s) = ob.cast::<PyString>() {
            let name = s.to_cow()?;
            if name == "elastic" {
                return Ok(PlantArg::Elastic);
            }
            let rigid = choice(
                "plant",
                &name,
                &[("cspr", true), ("mujoco", false)],
            )
            .map_err(|_| {
                invalid_input(
                    "plant",
                    format!(
                        "invalid `plant` = '{name}': must be one of 'cspr', 'mujoco', 'elastic', or an object with the methods {}",
                        PLANT_METHODS.join(", ")
                    ),
                )
            })?;
            return Ok(if rigid {
                PlantArg::Rigid
            } else {
                PlantArg::Mujoco
            });
        }
        let missing: Vec<&str> = PLANT_METHODS
            .iter()
            .copied()
            .filter(|m| !ob.hasattr(*m).unwrap_or(false))
            .collect();
        if !missing.is_empty() {
            return Err(PyTypeError::new_err(format!(
                "plant must be 'cspr', 'mujoco', 'elastic' or an object with the methods {}; {} lacks {}",
                PLANT_METHODS.join(", "),
                repr(&ob),
                missing.join(", ")
            )));
        }
        Ok(PlantArg::Object(ob))
    }
}

/// A Python plant object driven through its methods (with the GIL held):
///
/// - `set_payload(kg)` when the carried payload changes;
/// - per substep, with `tau` the held (4,) torques (N m): first
///   `tensions(tau)` -> (4,) pair tensions at the current state under `tau`
///   (N), then `step(tau, 1)`; the tensions are those of the substep's
///   start, the instant [`RigidPlant`](cspr_core::sim::RigidPlant) observes;
/// - `pose()` -> `(q (4,), roll_pitch (2,))` and `drums()` ->
///   `(alpha (4,), alpha_dot (4,))` at the control instants;
/// - `pose_rate()` -> (4,), if the object has it; otherwise `Q'` is solved
///   from the drum rates with the plant robot's structure matrix,
///   `A^T Q' = -r alpha'`.
///
/// A Python exception in a method is kept and raised after the run.
struct ObjectPlant<'py, 'r> {
    obj: Obj<'py>,
    robot: &'r Robot,
    has_rate: bool,
    payload: Option<f64>,
    err: RefCell<Option<PyErr>>,
}

impl<'py, 'r> ObjectPlant<'py, 'r> {
    fn new(obj: Obj<'py>, robot: &'r Robot) -> PyResult<Self> {
        Ok(ObjectPlant {
            has_rate: obj.hasattr("pose_rate")?,
            obj,
            robot,
            payload: None,
            err: RefCell::new(None),
        })
    }

    /// Keeps the first Python error; the core sees a placeholder.
    fn keep<T>(&self, r: PyResult<T>) -> cspr_core::Result<T> {
        r.map_err(|e| {
            let reason = e.to_string();
            self.err.borrow_mut().get_or_insert(e);
            Error::InvalidArgument {
                field: "plant".into(),
                value: repr(&self.obj),
                reason,
            }
        })
    }

    fn pair(&self, method: &str) -> PyResult<(Obj<'py>, Obj<'py>)> {
        self.obj.call_method0(method)?.extract().map_err(|_| {
            PyTypeError::new_err(format!("plant.{method}() must return a pair of arrays"))
        })
    }

    fn drums_py(&self) -> PyResult<(PairVector, PairVector)> {
        let (a, ad) = self.pair("drums")?;
        Ok((
            single("plant.drums()[0]", &a)?,
            single("plant.drums()[1]", &ad)?,
        ))
    }

    fn state_py(&self) -> PyResult<State> {
        let q = single("plant.pose()[0]", &self.pair("pose")?.0)?;
        let qd = if self.has_rate {
            single("plant.pose_rate()", &self.obj.call_method0("pose_rate")?)?
        } else {
            let (_, alpha_d) = self.drums_py()?;
            let b = -self.robot.drum_radius().component_mul(&alpha_d);
            self.robot
                .structure_matrix(&q)
                .transpose()
                .lu()
                .solve(&b)
                .ok_or_else(|| {
                    to_py(Error::Singular {
                        what: "structure matrix (pose rate from the drum rates)",
                        q: q.into(),
                    })
                })?
        };
        Ok(State { q, qd })
    }
}

impl Plant for ObjectPlant<'_, '_> {
    fn state(&self) -> cspr_core::Result<State> {
        self.keep(self.state_py())
    }

    fn drums(&self) -> cspr_core::Result<(PairVector, PairVector)> {
        self.keep(self.drums_py())
    }

    fn advance<F: FnMut(usize, &PairVector)>(
        &mut self,
        tau: &PairVector,
        payload: Payload,
        _dt: f64,
        substeps: usize,
        mut observe: F,
    ) -> cspr_core::Result<()> {
        let py = self.obj.py();
        let r = (|| -> PyResult<()> {
            if self.payload != Some(payload.mass) {
                self.obj.call_method1("set_payload", (payload.mass,))?;
                self.payload = Some(payload.mass);
            }
            for j in 0..substeps {
                // A fresh array per call: a method that writes into its
                // argument cannot change the torque the other one gets.
                let t = || PyArray1::from_slice(py, tau.as_slice());
                let tension = single(
                    "plant.tensions(tau)",
                    &self.obj.call_method1("tensions", (t(),))?,
                )?;
                self.obj.call_method1("step", (t(), 1))?;
                observe(j, &tension);
            }
            Ok(())
        })();
        self.keep(r)
    }
}

/// Largest relative difference between a plant object's time step and
/// `dt / substeps` (rounding of the division and of a decimal timestep).
const TIMESTEP_TOLERANCE: f64 = 1e-9;

/// Checks that a plant object steps by `dt / substeps`: its `timestep`
/// attribute, or `model.opt.timestep` (a MuJoCo model), when it has one.
/// A mismatch would run the plant at the wrong rate without a word.
fn check_plant_timestep(obj: &Obj<'_>, options: &SimOptions) -> PyResult<()> {
    let found = match obj.getattr("timestep") {
        Ok(t) => Some(("plant.timestep", t)),
        Err(_) => obj
            .getattr("model")
            .and_then(|m| m.getattr("opt"))
            .and_then(|o| o.getattr("timestep"))
            .ok()
            .map(|t| ("plant.model.opt.timestep", t)),
    };
    let Some((name, value)) = found else {
        return Ok(());
    };
    let h = crate::convert::Real::parse(name, &value)?;
    let want = options.dt / options.substeps as f64;
    if (h - want).abs() <= TIMESTEP_TOLERANCE * want {
        return Ok(());
    }
    Err(to_py(Error::InvalidArgument {
        field: name.into(),
        value: cspr_core::error::Num(h).to_string(),
        reason: format!(
            "the plant must step by dt / substeps = {} / {} = {} s; make it with that \
             timestep, or pass dt and substeps that give its own",
            cspr_core::error::Num(options.dt),
            options.substeps,
            cspr_core::error::Num(want)
        ),
    }))
}

/// The run options of `simulate` and `track`.
struct RunArgs<'py> {
    options: SimOptions,
    progress: Progress,
    plant: PlantArg<'py>,
}

/// The simulation option keywords of `simulate` and `track`, each `None`
/// when not given.
type SimKeywords<'a, 'py> = [(&'static str, Option<&'a Obj<'py>>); 4];

impl<'py> RunArgs<'py> {
    fn parse(
        function: &str,
        options: SimKeywords<'_, 'py>,
        progress: Option<&Obj<'py>>,
        plant: Option<Obj<'py>>,
    ) -> PyResult<Self> {
        let items = options
            .into_iter()
            .filter_map(|(k, v)| v.map(|v| (k.to_string(), v.clone())));
        Ok(RunArgs {
            options: schema::apply(function, &SimOptions::default(), items)?,
            progress: Progress::parse(function, progress)?,
            plant: PlantArg::parse(plant)?,
        })
    }

    /// Runs `controller` on `reference`, the plant starting at `q0`
    /// (default: the first reference pose) and `qd0` (default: at rest).
    fn run<R: Reference + Sync + ?Sized>(
        self,
        py: Python<'py>,
        robot: &Robot,
        reference: &R,
        controller: &CascadePd,
        q0: Option<PoseVector>,
        qd0: Option<PoseVector>,
    ) -> PyResult<PySimResult> {
        let mut options = self.options;
        let x0 = State {
            q: q0.unwrap_or_else(|| reference.sample(0.0).q),
            qd: qd0.unwrap_or_else(PoseVector::zeros),
        };
        let mut failed: Option<PyErr> = None;
        let callback = self.progress;
        let mut report = |f: f64| {
            Python::attach(|py| {
                if let Err(e) = callback.report(py, f) {
                    failed.get_or_insert(e);
                }
            });
        };
        let progress =
            (!callback.is_quiet()).then_some(&mut report as &mut (dyn FnMut(f64) + Send));
        let obj = match self.plant {
            PlantArg::Rigid => {
                options.initial = Some(x0);
                let r = crate::guard::detached(py, || {
                    let progress = progress.map(|p| p as &mut dyn FnMut(f64));
                    sim::simulate(robot, reference, controller, &options, progress)
                })?;
                if let Some(e) = failed {
                    return Err(e);
                }
                return PySimResult::new(py, r.map_err(to_py)?);
            }
            PlantArg::Elastic => {
                let given = q0.is_some() || qd0.is_some();
                let r = crate::elastic::run(
                    py, robot, reference, controller, &options, given, progress,
                )?;
                if let Some(e) = failed {
                    return Err(e);
                }
                return crate::elastic::result(py, r.map_err(to_py)?);
            }
            PlantArg::Mujoco => {
                robot.check_pose("q0", &x0.q).map_err(to_py)?;
                let module = py.import("cspr.mujoco").map_err(|e| {
                    PyImportError::new_err(format!(
                        "plant='mujoco' needs the cspr.mujoco module and the mujoco package: \
                         pip install .[mujoco] ({e})"
                    ))
                })?;
                let kwargs = PyDict::new(py);
                kwargs.set_item("timestep", options.dt / options.substeps as f64)?;
                if let Some(v) = qd0 {
                    kwargs.set_item("qd0", to_numpy(py, None, &[v])?)?;
                }
                module.getattr("MujocoPlant")?.call(
                    (PyRobot::from(robot.clone()), to_numpy(py, None, &[x0.q])?),
                    Some(&kwargs),
                )?
            }
            PlantArg::Object(obj) => {
                if q0.is_some() || qd0.is_some() {
                    return Err(invalid_input(
                        if q0.is_some() { "q0" } else { "qd0" },
                        "a plant object starts in its own state: leave q0 and qd0 as None".into(),
                    ));
                }
                check_plant_timestep(&obj, &options)?;
                obj
            }
        };
        let mut plant = ObjectPlant::new(obj, robot)?;
        let progress = progress.map(|p| p as &mut dyn FnMut(f64));
        let r = crate::guard::attached(py, || {
            sim::simulate_plant(&mut plant, reference, controller, &options, progress)
        })?;
        if let Some(e) = plant.err.take().or(failed) {
            return Err(e);
        }
        PySimResult::new(py, r.map_err(to_py)?)
    }
}

/// Simulates `scenario` in closed loop on `robot` (the plant, with the
/// true payloads) and returns a SimResult.
///
/// - scenario: a Scenario (planned here with its planner options, overridden
///   by `tension_min` and `planner_options`: h0, h1, b0, b1, b2, time_law,
///   rule, az_min, grid, samples, max_duration) or a Plan.
/// - controller: a CascadePD, a dict of controller options over the
///   scenario's (kp, kd, crossover, phase_margin_deg, feedforward, damping,
///   mass), or None: the scenario's controller options on `robot` (the
///   defaults for a Plan).
/// - dt: control period, s; substeps: RK4 steps per period (None: the
///   default of the convergence study).
/// - on_slack: "flag" (record every slack interval and go on) or "stop".
/// - slack_threshold: a pair at or below it is slack, N (default 0).
/// - tension_min: the planner's lower tension bound for rule="tension"
///   (pair tensions) or rule="level" (the 8 cable tensions), N
///   (a planner option; None: the scenario's).
/// - progress: a callable taking the fraction done (about every 1 %, last
///   1.0), or True for a line on stderr (cspr.sim.text_progress).
/// - plant: "cspr" (rigid model, run without the GIL), "mujoco"
///   (cspr.mujoco.MujocoPlant(robot, q0, timestep=dt / substeps), with
///   qd0= when given), or an object with set_payload(kg), step(tau, n),
///   pose(), drums(), tensions(tau): per substep the loop calls
///   tensions(tau), the pair tensions (N) at the current state under the
///   held torques tau (N m), then step(tau, 1), so the log holds the
///   tensions at each substep's start, as on the rigid plant.
#[pyfunction]
#[pyo3(signature = (
    robot, scenario, controller = None, dt = None, substeps = None, on_slack = None,
    slack_threshold = None, tension_min = None, progress = None, plant = None, **planner_options
), text_signature = "(robot, scenario, controller=None, dt=0.001, substeps=1, on_slack='flag', slack_threshold=0.0, tension_min=None, progress=None, plant='cspr', **planner_options)")]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    robot: PyRef<'_, PyRobot>,
    scenario: &Obj<'py>,
    controller: Option<Obj<'py>>,
    dt: Option<Obj<'py>>,
    substeps: Option<Obj<'py>>,
    on_slack: Option<Obj<'py>>,
    slack_threshold: Option<Obj<'py>>,
    tension_min: Option<Obj<'py>>,
    progress: Option<Obj<'py>>,
    plant: Option<Obj<'py>>,
    planner_options: Option<&Bound<'py, PyDict>>,
) -> PyResult<PySimResult> {
    let run = RunArgs::parse(
        "simulate",
        [
            ("dt", dt.as_ref()),
            ("substeps", substeps.as_ref()),
            ("on_slack", on_slack.as_ref()),
            ("slack_threshold", slack_threshold.as_ref()),
        ],
        progress.as_ref(),
        plant,
    )?;
    let planner = PyDict::new(py);
    if let Some(d) = planner_options {
        planner.update(d.as_mapping())?;
    }
    if let Some(t) = tension_min.filter(|t| !t.is_none()) {
        planner.set_item("tension_min", t)?;
    }
    let robot = robot.robot();
    if let Ok(plan) = scenario.cast::<PyPlan>() {
        if !planner.is_empty() {
            return Err(PyTypeError::new_err(
                "simulate() got planner options with a Plan: they apply to a Scenario only",
            ));
        }
        let c = ControllerArg::parse(
            "simulate",
            controller.as_ref(),
            &ControllerConfig::default(),
        )?
        .build(py, robot)?;
        return run.run(py, robot, plan.get().plan(), &c, None, None);
    }
    let Ok(s) = scenario.cast::<PyScenario>() else {
        return Err(PyTypeError::new_err(format!(
            "scenario must be a cspr.Scenario or a cspr.Plan, got {}",
            repr(scenario)
        )));
    };
    let mut s = s.get().scenario().clone();
    s.planner = with_planner_options("simulate", s.planner, Some(&planner))?;
    let c =
        ControllerArg::parse("simulate", controller.as_ref(), &s.controller)?.build(py, robot)?;
    let plan = crate::guard::detached(py, || s.plan_with(robot, Some(&c)))?.map_err(to_py)?;
    run.run(py, robot, &plan, &c, None, None)
}

/// Tracks an arbitrary reference sampled at the control period `dt`:
/// `q_ref`, `qd_ref`, `qdd_ref` (N, 4; m, rad and their rates) and
/// `payload` (kg, a float or (N,)), optionally `segment` (N,) ints
/// (non-decreasing segment indices for the summary), with `controller`
/// (a CascadePD, a dict of controller options, or None: the default
/// options: eq (26) gains, paper feedforward, measured damping, known
/// mass). Row k of the reference is held over [k dt, (k + 1) dt).
///
/// The plant starts at `q0` (default: the first reference pose) with rate
/// `qd0` (default: at rest). `tension_min` is the former name of
/// `slack_threshold` (it warns). Other options as in simulate().
///
/// With a `CableRobot` (any robot) the run is on its elastic plant
/// (`plant="elastic"`, the default there), `controller` a
/// `cspr.ComputedTorque` (default) or a `cspr.WinchPD`, the reference
/// (N, P), (N, n), (N, n) (`cspr.move` makes one), `substeps` default 10,
/// `settle` (default True: start at rest at the elastic equilibrium near
/// the first reference pose) and `pretension` (default False); it returns
/// a `cspr.general.TrackResult`. The options of the paper's robot only
/// (q0, qd0, on_slack, slack_threshold, tension_min, progress, segment)
/// are refused there.
#[pyfunction]
#[pyo3(signature = (
    robot, q_ref, qd_ref, qdd_ref, payload, controller = None, dt = None, substeps = None,
    q0 = None, qd0 = None, on_slack = None, slack_threshold = None, tension_min = None,
    progress = None, plant = None, segment = None, settle = None, pretension = None
), text_signature = "(robot, q_ref, qd_ref, qdd_ref, payload, controller=None, dt=0.001, substeps=1, q0=None, qd0=None, on_slack='flag', slack_threshold=0.0, tension_min=None, progress=None, plant='cspr', segment=None, settle=None, pretension=None)")]
#[allow(clippy::too_many_arguments)]
pub fn track<'py>(
    py: Python<'py>,
    robot: &Obj<'py>,
    q_ref: &Obj<'py>,
    qd_ref: &Obj<'py>,
    qdd_ref: &Obj<'py>,
    payload: &Obj<'py>,
    controller: Option<Obj<'py>>,
    dt: Option<Obj<'py>>,
    substeps: Option<Obj<'py>>,
    q0: Option<Obj<'py>>,
    qd0: Option<Obj<'py>>,
    on_slack: Option<Obj<'py>>,
    slack_threshold: Option<Obj<'py>>,
    tension_min: Option<Obj<'py>>,
    progress: Option<Obj<'py>>,
    plant: Option<Obj<'py>>,
    segment: Option<Obj<'py>>,
    settle: Option<Obj<'py>>,
    pretension: Option<Obj<'py>>,
) -> PyResult<Obj<'py>> {
    let given = |o: &Option<Obj<'py>>| o.as_ref().is_some_and(|o| !o.is_none());
    if let Ok(general) = robot.cast::<crate::cable_robot::PyCableRobot>() {
        let paper_only = [
            ("q0", &q0),
            ("qd0", &qd0),
            ("on_slack", &on_slack),
            ("slack_threshold", &slack_threshold),
            ("tension_min", &tension_min),
            ("progress", &progress),
            ("segment", &segment),
        ];
        if let Some((name, _)) = paper_only.iter().find(|(_, o)| given(o)) {
            return Err(invalid_input(
                name,
                format!("track({name}=...) is an option of the paper's robot (a cspr.Robot), not of a CableRobot"),
            ));
        }
        return crate::general_control::track(
            py,
            general.get(),
            [q_ref, qd_ref, qdd_ref],
            payload,
            crate::general_control::GeneralTrack {
                controller: controller.as_ref(),
                dt: dt.as_ref(),
                substeps: substeps.as_ref(),
                plant: plant.as_ref(),
                settle: settle.as_ref(),
                pretension: pretension.as_ref(),
            },
        );
    }
    if let Some((name, _)) = [("settle", &settle), ("pretension", &pretension)]
        .iter()
        .find(|(_, o)| given(o))
    {
        return Err(invalid_input(
            name,
            format!("track({name}=...) is an option of a CableRobot's run"),
        ));
    }
    let robot: PyRef<'_, PyRobot> = robot.extract()?;
    let segment = segment.filter(|s| !s.is_none());
    let tension_min = tension_min.filter(|t| !t.is_none());
    let threshold = match (slack_threshold.filter(|t| !t.is_none()), tension_min) {
        (Some(_), Some(_)) => {
            return Err(PyTypeError::new_err(
                "track() got both slack_threshold and its former name tension_min",
            ))
        }
        (Some(t), None) => Some(t),
        (None, Some(t)) => {
            PyErr::warn(
                py,
                &py.get_type::<pyo3::exceptions::PyDeprecationWarning>(),
                c"track(tension_min=...) is now slack_threshold=...",
                1,
            )?;
            Some(t)
        }
        (None, None) => None,
    };
    let run = RunArgs::parse(
        "track",
        [
            ("dt", dt.as_ref()),
            ("substeps", substeps.as_ref()),
            ("on_slack", on_slack.as_ref()),
            ("slack_threshold", threshold.as_ref()),
        ],
        progress.as_ref(),
        plant,
    )?;
    let (q, qd, qdd) = (
        vector("q_ref", q_ref)?,
        vector("qd_ref", qd_ref)?,
        vector("qdd_ref", qdd_ref)?,
    );
    let p = scalar("payload", payload, check_non_negative)?;
    let n = common_rows(&[q.shape(), qd.shape(), qdd.shape(), p.shape()])?.unwrap_or(1);
    let segment = segment
        .map(|s| crate::convert::indices("segment", &s, n))
        .transpose()?;
    let mut samples = crate::convert::try_vec("q_ref", n)?;
    for k in 0..n {
        if k % crate::convert::SIGNAL_CHECK_EVERY == 0 {
            py.check_signals()?;
        }
        samples.push(RefSample {
            q: q.at(k),
            qd: qd.at(k),
            qdd: qdd.at(k),
            payload: Payload::point(p.at(k)),
            segment: segment.as_ref().map_or(0, |s| s[k]),
        });
    }
    let reference = SampledReference::new(run.options.dt, samples).map_err(to_py)?;
    let opt_pose = |name: &'static str, ob: Option<Obj<'py>>| -> PyResult<Option<PoseVector>> {
        ob.filter(|o| !o.is_none())
            .map(|o| single(name, &o))
            .transpose()
    };
    let (q0, qd0) = (opt_pose("q0", q0)?, opt_pose("qd0", qd0)?);
    let robot = robot.robot();
    let c = ControllerArg::parse("track", controller.as_ref(), &ControllerConfig::default())?
        .build(py, robot)?;
    Ok(run
        .run(py, robot, &reference, &c, q0, qd0)?
        .into_pyobject(py)?
        .into_any())
}
