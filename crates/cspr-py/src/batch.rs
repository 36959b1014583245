//! `cspr.simulate_batch`: many closed-loop runs in parallel on the rigid
//! or the elastic plant, without the GIL, with progress and Ctrl-C.
//!
//! Each run is a dict of `cspr.simulate` keyword arguments plus the
//! variations of [`cspr_core::batch::Run`]. `RunParser` turns the list
//! into core runs; runs that name the same scenario object (or none: the
//! paper's) with the same planner options share one scenario, and so one
//! plan.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use cspr_core::batch::{simulate_batch_with as run_batch, BatchControl, ControllerSpec, Outcome};
use cspr_core::control::CascadePd;
use cspr_core::sim::SimOptions;
use cspr_core::{ControllerConfig, ModelError, PlantKind, Reference, Robot, Run, Scenario, Source};
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyKeyboardInterrupt, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString};

use crate::control::{single, ControllerArg, Obj};
use crate::convert::repr;
use crate::errors::{invalid_input, to_py};
use crate::progress::Progress;
use crate::robot::PyRobot;
use crate::scenario::PyScenario;
use crate::schema;
use crate::sim_result::PySimResult;
use crate::trajectory::{with_planner_options, PyPlan};
use cspr_core::trajectory::PlannerOptions;

/// Run keys besides the option sets' fields (simulation, controller and
/// planner options).
const RUN_KEYS: [&str; 6] = [
    "scenario",
    "controller",
    "payloads",
    "model_error",
    "q0_offset",
    "plant",
];

/// The `plant` of a batch or a run: "cspr" (rigid) or "elastic".
fn plant_kind(ob: &Obj<'_>) -> PyResult<PlantKind> {
    match ob.extract::<String>().as_deref() {
        Ok("cspr") => Ok(PlantKind::Rigid),
        Ok("elastic") => Ok(PlantKind::Elastic),
        _ => Err(invalid_input(
            "plant",
            format!(
                "invalid `plant` = {}: simulate_batch runs 'cspr' (rigid) or 'elastic'",
                repr(ob)
            ),
        )),
    }
}

/// `err` with its message prefixed by `runs[i]: `, of the same class, with
/// the same `field` and with `row = i`.
fn in_run(py: Python<'_>, i: usize, err: PyErr) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let old = err.value(py);
        let exc = old
            .get_type()
            .call1((format!("runs[{i}]: {}", old.str()?),))?;
        let field = old.getattr("field").ok();
        exc.setattr("field", field)?;
        exc.setattr("row", i)?;
        Ok(PyErr::from_value(exc))
    };
    build().unwrap_or(err)
}

/// Where a run key goes.
#[derive(Clone, Copy, PartialEq)]
enum Group {
    Run,
    Simulation,
    Controller,
    Planner,
}

/// The group of `key`, or None for an unknown key.
fn group_of(key: &str) -> PyResult<Option<Group>> {
    Ok(if RUN_KEYS.contains(&key) {
        Some(Group::Run)
    } else if schema::names::<SimOptions>()?.contains(&key) {
        Some(Group::Simulation)
    } else if schema::names::<ControllerConfig>()?.contains(&key) {
        Some(Group::Controller)
    } else if schema::names::<PlannerOptions>()?.contains(&key) {
        Some(Group::Planner)
    } else {
        None
    })
}

/// Every allowed run key, for messages.
fn allowed_keys() -> PyResult<String> {
    let mut keys: Vec<&str> = RUN_KEYS.to_vec();
    keys.extend(schema::names::<SimOptions>()?);
    keys.extend(schema::names::<ControllerConfig>()?);
    keys.extend(schema::names::<PlannerOptions>()?);
    keys.sort_unstable();
    keys.dedup();
    Ok(keys.join(", "))
}

/// Turns run dicts into core runs, sharing scenarios, plans and
/// controllers by Python object.
struct RunParser<'r> {
    robot: &'r Robot,
    keep_log: bool,
    /// The batch's plant, for runs without a `plant` key.
    plant: PlantKind,
    paper: Arc<Scenario>,
    /// By (scenario object id, 0 for the paper's; planner options).
    scenarios: HashMap<(usize, String), Arc<Scenario>>,
    /// By plan object id.
    plans: HashMap<usize, Arc<dyn Reference + Send + Sync>>,
    /// By controller object id.
    controllers: HashMap<usize, Arc<CascadePd>>,
    /// The objects whose ids are keys above, held so that no id is reused
    /// while parsing (runs may come from a generator).
    held: Vec<Py<PyAny>>,
}

impl<'r> RunParser<'r> {
    fn new(robot: &'r Robot, keep_log: bool, plant: PlantKind) -> Self {
        RunParser {
            robot,
            keep_log,
            plant,
            paper: Arc::new(Scenario::paper()),
            scenarios: HashMap::new(),
            plans: HashMap::new(),
            controllers: HashMap::new(),
            held: Vec::new(),
        }
    }

    /// The id of `ob`, kept valid until parsing ends.
    fn hold(&mut self, ob: &Obj<'_>) -> usize {
        self.held.push(ob.clone().unbind());
        ob.as_ptr() as usize
    }

    /// Run `i`; its errors say `runs[i]: ` and name the key.
    fn parse(&mut self, py: Python<'_>, i: usize, ob: &Obj<'_>) -> PyResult<Run> {
        self.parse_dict(py, ob).map_err(|e| in_run(py, i, e))
    }

    fn parse_dict<'py>(&mut self, py: Python<'py>, ob: &Obj<'py>) -> PyResult<Run> {
        let dict = ob.cast::<PyDict>().map_err(|_| {
            PyTypeError::new_err(format!(
                "a run must be a dict of simulate() keyword arguments and variations, got {}",
                repr(ob)
            ))
        })?;
        // Split the keys by group; a key set to None counts as absent.
        let planner = PyDict::new(py);
        let (mut sim, mut ctrl) = (Vec::new(), Vec::new());
        let mut keys: HashMap<String, Obj<'py>> = HashMap::new();
        for (k, v) in dict.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("run keys must be strings, got {}", repr(&k)))
            })?;
            let Some(group) = group_of(&key)? else {
                return Err(PyTypeError::new_err(format!(
                    "unknown key '{key}' (allowed: {})",
                    allowed_keys()?
                )));
            };
            if v.is_none() {
                continue;
            }
            match group {
                Group::Run => {
                    keys.insert(key, v);
                }
                Group::Simulation => sim.push((key, v)),
                Group::Controller => ctrl.push((key, v)),
                Group::Planner => planner.set_item(&key, &v)?,
            }
        }
        let mut options = schema::apply("simulate_batch", &SimOptions::default(), sim)?;
        options.keep_log = self.keep_log;
        let (source, config) = self.source(keys.get("scenario"), &planner)?;
        let controller = self.controller(py, keys.get("controller"), ctrl, config)?;
        let payloads = keys
            .get("payloads")
            .map(|v| {
                // Real numbers only (no bools), each named `payloads[k]`.
                let bad = || {
                    invalid_input(
                        "payloads",
                        format!(
                            "`payloads` must be a list of masses in kg, one per object of the scenario, got {}",
                            repr(v)
                        ),
                    )
                };
                if v.is_instance_of::<PyString>() || v.is_instance_of::<PyDict>() {
                    return Err(bad());
                }
                let items = v.try_iter().map_err(|_| bad())?;
                items
                    .enumerate()
                    .map(|(k, item)| {
                        let name = format!("payloads[{k}]");
                        crate::convert::Real::parse(&name, &item?)
                    })
                    .collect::<PyResult<Vec<f64>>>()
            })
            .transpose()?;
        let model_error = match keys.get("model_error") {
            None => ModelError::NONE,
            Some(v) => {
                let d = v.cast::<PyDict>().map_err(|_| {
                    invalid_input(
                        "model_error",
                        format!(
                            "`model_error` must be a dict of relative errors ({}), got {}",
                            schema::names::<ModelError>().unwrap_or_default().join(", "),
                            repr(v)
                        ),
                    )
                })?;
                schema::parse("simulate_batch", &ModelError::NONE, Some(d))?
            }
        };
        let q0_offset = keys
            .get("q0_offset")
            .map(|v| single("q0_offset", v))
            .transpose()?
            .unwrap_or_default();
        let run = Run {
            source,
            payloads,
            model_error,
            controller,
            q0_offset,
            options,
            plant: keys
                .get("plant")
                .map(plant_kind)
                .transpose()?
                .unwrap_or(self.plant),
        };
        run.validate(self.robot).map_err(to_py)?;
        Ok(run)
    }

    /// The source and the base controller options (the scenario's, or the
    /// defaults for a plan).
    fn source(
        &mut self,
        scenario: Option<&Obj<'_>>,
        planner: &Bound<'_, PyDict>,
    ) -> PyResult<(Source, ControllerConfig)> {
        let (id, base) = match scenario {
            None => (0, Arc::clone(&self.paper)),
            Some(ob) => {
                if let Ok(plan) = ob.cast::<PyPlan>() {
                    if !planner.is_empty() {
                        return Err(PyTypeError::new_err(
                            "planner options apply to a Scenario only, not to a Plan",
                        ));
                    }
                    let id = self.hold(ob);
                    let plan = self
                        .plans
                        .entry(id)
                        .or_insert_with(|| Arc::new(plan.get().plan().clone()));
                    return Ok((
                        Source::Reference(Arc::clone(plan)),
                        ControllerConfig::default(),
                    ));
                }
                let Ok(s) = ob.cast::<PyScenario>() else {
                    return Err(PyTypeError::new_err(format!(
                        "scenario must be a cspr.Scenario or a cspr.Plan, got {}",
                        repr(ob)
                    )));
                };
                (self.hold(ob), Arc::new(s.get().scenario().clone()))
            }
        };
        let options = with_planner_options("simulate_batch", base.planner, Some(planner))?;
        let config = base.controller;
        let scenario = self
            .scenarios
            .entry((id, format!("{options:?}")))
            .or_insert_with(|| {
                let mut s = (*base).clone();
                s.planner = options;
                Arc::new(s)
            });
        Ok((Source::Scenario(Arc::clone(scenario)), config))
    }

    /// `controller` (as in simulate(): a CascadePD, a dict of controller
    /// options or None), or the controller option keys `options` over
    /// `base`, or the scenario's options.
    fn controller<'py>(
        &mut self,
        py: Python<'py>,
        controller: Option<&Obj<'py>>,
        options: Vec<(String, Obj<'py>)>,
        base: ControllerConfig,
    ) -> PyResult<ControllerSpec> {
        let Some(ob) = controller else {
            if options.is_empty() {
                return Ok(ControllerSpec::Scenario);
            }
            return schema::apply("simulate_batch", &base, options).map(ControllerSpec::Config);
        };
        if !options.is_empty() {
            let names: Vec<&str> = options.iter().map(|(k, _)| k.as_str()).collect();
            return Err(invalid_input(
                "controller",
                format!(
                    "give either `controller` or the controller options, not both (got {})",
                    names.join(", ")
                ),
            ));
        }
        match ControllerArg::parse("simulate_batch", Some(ob), &base)? {
            ControllerArg::Config(c) => Ok(ControllerSpec::Config(c)),
            ControllerArg::Object(c) => {
                let id = self.hold(ob);
                if let Some(c) = self.controllers.get(&id) {
                    return Ok(ControllerSpec::Given(Arc::clone(c)));
                }
                let c = Arc::new(c.bind(py).get().build(self.robot)?);
                self.controllers.insert(id, Arc::clone(&c));
                Ok(ControllerSpec::Given(c))
            }
        }
    }
}

/// The `progress` argument as given: a flag or anything else (checked by
/// [`Progress::parse`]); a type so that its default can be `True`.
#[derive(FromPyObject)]
pub enum ProgressArg {
    /// True: a line on stderr; False: nothing.
    Flag(bool),
    /// A callable taking the fraction done.
    Other(Py<PyAny>),
}

/// Runs `runs` on a pool of `threads` workers while this thread, between
/// short sleeps without the GIL, polls Python's signals and shows
/// progress. On KeyboardInterrupt (or an error of the progress callable)
/// it cancels the batch, waits for the runs under way and raises.
fn run_all(
    py: Python<'_>,
    robot: &Robot,
    runs: &[Run],
    threads: Option<usize>,
    progress: &Progress,
    lanes: bool,
) -> PyResult<Vec<Outcome>> {
    let control = BatchControl::default();
    let total = runs.len();
    let (outcomes, stop) = std::thread::scope(|s| {
        let worker = s.spawn(|| run_batch(robot, runs, threads, &control, lanes));
        let mut stop: Option<PyErr> = None;
        let mut shown = Instant::now();
        while !worker.is_finished() {
            py.detach(|| std::thread::sleep(Duration::from_millis(10)));
            if stop.is_some() {
                continue;
            }
            let mut check = || -> PyResult<()> {
                py.check_signals()?;
                if shown.elapsed() >= Duration::from_millis(250) {
                    shown = Instant::now();
                    progress.report(py, control.finished() as f64 / total.max(1) as f64)?;
                }
                Ok(())
            };
            if let Err(e) = check() {
                control.cancel();
                stop = Some(e);
            }
        }
        (worker.join(), stop)
    });
    let outcomes = outcomes
        .map_err(|payload| crate::guard::internal_error(payload.as_ref()))?
        .map_err(to_py)?;
    let done = control.finished();
    match stop {
        Some(e) if e.is_instance_of::<PyKeyboardInterrupt>(py) => {
            Err(PyKeyboardInterrupt::new_err(format!(
                "simulate_batch interrupted: {done} of {total} runs finished"
            )))
        }
        Some(e) => Err(e),
        None => {
            progress.report(py, 1.0)?;
            Ok(outcomes)
        }
    }
}

/// The figures of every run as arrays, one row per run.
fn results<'py>(
    py: Python<'py>,
    outcomes: Vec<Outcome>,
    plants: &[PlantKind],
    logs: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let n = outcomes.len();
    let nan = f64::NAN;
    let mut max_error = Array2::from_elem((n, 4), nan);
    let (mut e3, mut tmin, mut tmax, mut slack, mut stop_time, mut final_time) = (
        vec![nan; n],
        vec![nan; n],
        vec![nan; n],
        vec![nan; n],
        vec![nan; n],
        vec![nan; n],
    );
    let (mut intervals, mut steps) = (vec![0i64; n], vec![0i64; n]);
    // What only an elastic run has: NaN and 0 for the other runs.
    let (mut max_roll, mut max_pitch, mut lowest) = (vec![nan; n], vec![nan; n], vec![nan; n]);
    let mut cable_slack = vec![0i64; n];
    let plant: Vec<&str> = plants
        .iter()
        .map(|p| match p {
            PlantKind::Rigid => "cspr",
            PlantKind::Elastic => "elastic",
        })
        .collect();
    let mut stopped = vec![false; n];
    let errors = PyList::empty(py);
    let log_list = PyList::empty(py);
    for (k, outcome) in outcomes.into_iter().enumerate() {
        let r = match outcome.expect("a finished batch has an outcome for every run") {
            Ok(r) => r,
            Err(e) => {
                errors.append(e.to_string())?;
                log_list.append(py.None())?;
                continue;
            }
        };
        errors.append("")?;
        let o = &r.summary.overall;
        for (j, v) in [
            o.max_error_x,
            o.max_error_y,
            o.max_error_z,
            o.max_error_delta,
        ]
        .into_iter()
        .enumerate()
        {
            max_error[[k, j]] = v;
        }
        e3[k] = o.max_error_3d;
        tmin[k] = o.min_tension.unwrap_or(nan);
        tmax[k] = o.max_tension.unwrap_or(nan);
        slack[k] = o.slack_time;
        intervals[k] = o.slack_intervals.len() as i64;
        steps[k] = o.steps as i64;
        if let Some(s) = &r.summary.stopped {
            stopped[k] = true;
            stop_time[k] = s.time;
        }
        final_time[k] = r.final_time;
        if let Some(e) = &r.elastic {
            let s = &e.summary;
            (max_roll[k], max_pitch[k]) = (s.max_roll, s.max_pitch);
            lowest[k] = s.lowest_frequency.map_or(nan, |w| w.frequency);
            cable_slack[k] = s.cable_slack.len() as i64;
        }
        if logs {
            log_list.append(Py::new(py, PySimResult::new(py, r)?)?)?;
        }
    }
    let d = PyDict::new(py);
    d.set_item("max_error", max_error.into_pyarray(py))?;
    for (key, v) in [
        ("max_error_3d", e3),
        ("min_tension", tmin),
        ("max_tension", tmax),
        ("slack_time", slack),
        ("stop_time", stop_time),
        ("final_time", final_time),
        ("max_roll", max_roll),
        ("max_pitch", max_pitch),
        ("lowest_frequency", lowest),
    ] {
        d.set_item(key, v.into_pyarray(py))?;
    }
    d.set_item("slack_intervals", intervals.into_pyarray(py))?;
    d.set_item("steps", steps.into_pyarray(py))?;
    d.set_item("stopped", stopped.into_pyarray(py))?;
    d.set_item("cable_slack_intervals", cable_slack.into_pyarray(py))?;
    d.set_item(
        "plant",
        py.import("numpy")?.call_method1("array", (plant, "U"))?,
    )?;
    d.set_item(
        "error",
        py.import("numpy")?.call_method1("array", (errors, "U"))?,
    )?;
    if logs {
        d.set_item("logs", log_list)?;
    }
    Ok(d)
}

/// Runs many closed-loop simulations of `robot` (the plant) in parallel and
/// returns a dict of numpy arrays, one row per run.
///
/// Each run is a dict of simulate() keyword arguments (scenario: a Scenario
/// or a Plan, default the paper's; controller; dt; substeps; on_slack;
/// tension_min; planner options) and variations: payloads (kg, one per
/// object of the scenario), model_error ({"mass", "inertia", "friction"}:
/// relative errors of the controller's model), the controller options kp,
/// kd, crossover, phase_margin_deg, feedforward, damping, mass (instead of
/// controller), q0_offset (4,) added to the initial pose. `{}` is
/// simulate(robot, Scenario.paper()).
///
/// threads: worker threads (None: one per core). progress: True (a line on
/// stderr), False, or a callable taking (finished, total). logs: also
/// return "logs", a list of SimResult (None for a failed run). lanes: True
/// (default) advances four runs at once per thread, one per SIMD lane
/// (runs on the rigid plant; elastic runs go one at a time beside them);
/// False one run at a time. The results are the same bit for bit.
///
/// Keys of the result: max_error (N, 4: x, y, z m, delta rad),
/// max_error_3d (m), min_tension and max_tension (N), slack_time (s),
/// slack_intervals, steps, stopped (on_slack="stop"), stop_time (s),
/// final_time (s), error (the message of a failed run, else ""). NaN
/// where a run failed. The results do not depend on `threads`.
///
/// plant: "cspr" (the rigid model, default) or "elastic" (the 6-DOF
/// elastic-cable plant, from the elastic equilibrium of the first
/// reference pose: no q0_offset), for the runs without their own "plant"
/// key. Keys of the elastic runs: plant ("cspr" or "elastic" per run),
/// max_roll and max_pitch (rad), lowest_frequency (Hz, over the
/// waypoints), cable_slack_intervals (slack intervals of single cables);
/// NaN and 0 for the other runs. Their logs have roll_pitch and
/// cable_tension.
///
/// A bad run dict raises before anything runs, naming `runs[i]` and the key.
/// Ctrl-C stops the batch after the runs under way and raises
/// KeyboardInterrupt saying how many runs finished.
#[pyfunction]
#[pyo3(signature = (robot, runs, threads = None, progress = Some(ProgressArg::Flag(true)), logs = false, plant = None, lanes = true),
       text_signature = "(robot, runs, threads=None, progress=True, logs=False, plant='cspr', lanes=True)")]
#[allow(clippy::too_many_arguments)]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    robot: PyRef<'_, PyRobot>,
    runs: &Obj<'py>,
    threads: Option<Obj<'py>>,
    progress: Option<ProgressArg>,
    logs: bool,
    plant: Option<Obj<'py>>,
    lanes: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let plant = plant
        .filter(|p| !p.is_none())
        .map(|p| plant_kind(&p))
        .transpose()?
        .unwrap_or_default();
    let threads = match threads.filter(|t| !t.is_none()) {
        None => None,
        Some(t) => {
            let n = crate::convert::Integer::parse("threads", &t)?;
            Some(usize::try_from(n).ok().filter(|&n| n >= 1).ok_or_else(|| {
                invalid_input(
                    "threads",
                    format!("`threads` must be an integer >= 1 or None, got {n}"),
                )
            })?)
        }
    };
    if runs.is_instance_of::<PyDict>() || runs.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "runs must be a list (or another iterable) of run dicts, got {}; for one run pass [{{...}}]",
            repr(runs).chars().take(80).collect::<String>()
        )));
    }
    let progress = match progress {
        None => Progress::Quiet,
        Some(ProgressArg::Flag(f)) => {
            Progress::parse("simulate_batch", Some(PyBool::new(py, f).as_any()))?
        }
        Some(ProgressArg::Other(f)) => Progress::parse("simulate_batch", Some(f.bind(py)))?,
    };
    let robot = robot.robot();
    let mut parser = RunParser::new(robot, logs, plant);
    let mut core = Vec::new();
    for (i, ob) in runs.try_iter()?.enumerate() {
        core.push(parser.parse(py, i, &ob?)?);
    }
    let outcomes = run_all(py, robot, &core, threads, &progress, lanes)?;
    let plants: Vec<PlantKind> = core.iter().map(|r| r.plant).collect();
    results(py, outcomes, &plants, logs)
}
