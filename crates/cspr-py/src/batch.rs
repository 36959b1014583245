//! `cspr.simulate_batch`: many closed-loop runs in parallel on the rigid
//! plant, without the GIL, with progress and Ctrl-C.
//!
//! Each run is a dict of `cspr.simulate` keyword arguments plus the
//! variations of [`cspr_core::batch::Run`]. `RunParser` turns the list
//! into core runs; runs that name the same scenario object (or none: the
//! paper's) with the same planner options share one scenario, and so one
//! plan.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use cspr_core::batch::{simulate_batch as run_batch, BatchControl, ControllerSpec, Outcome};
use cspr_core::control::CascadePd;
use cspr_core::sim::{SimOptions, DEFAULT_DT, DEFAULT_SUBSTEPS};
use cspr_core::{ControllerConfig, ModelError, Reference, Robot, Run, Scenario, Source};
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyKeyboardInterrupt, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::control::{
    choice, float_option, pose, repr, str_option, Obj, PyCascadePd, DAMPING, FEEDFORWARD, MASS,
};
use crate::errors::{invalid_input, to_py};
use crate::robot::PyRobot;
use crate::scenario::PyScenario;
use crate::sim::{PySimResult, ON_SLACK};
use crate::trajectory::{with_planner_options, PyPlan, PLANNER_OPTIONS};

/// Run keys besides the planner options and the controller options.
const RUN_KEYS: [&str; 8] = [
    "scenario",
    "controller",
    "dt",
    "substeps",
    "on_slack",
    "payloads",
    "model_error",
    "q0_offset",
];

/// Controller option keys: `cspr.CascadePD`'s options, exclusive with
/// `controller`.
const CONTROLLER_KEYS: [&str; 7] = [
    "kp",
    "kd",
    "crossover",
    "phase_margin_deg",
    "feedforward",
    "damping",
    "mass",
];

/// Keys of `model_error`.
const MODEL_ERROR_KEYS: [&str; 3] = ["mass", "inertia", "friction"];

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

/// Every allowed run key, for messages.
fn allowed_keys() -> String {
    let mut keys: Vec<&str> = RUN_KEYS
        .iter()
        .chain(&CONTROLLER_KEYS)
        .chain(&PLANNER_OPTIONS)
        .copied()
        .collect();
    keys.sort_unstable();
    keys.dedup();
    keys.join(", ")
}

/// Turns run dicts into core runs, sharing scenarios, plans and
/// controllers by Python object.
struct RunParser<'r> {
    robot: &'r Robot,
    keep_log: bool,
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
    fn new(robot: &'r Robot, keep_log: bool) -> Self {
        RunParser {
            robot,
            keep_log,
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
        // Split the keys; a key set to None counts as absent.
        let planner = PyDict::new(py);
        let mut keys: HashMap<String, Obj<'py>> = HashMap::new();
        for (k, v) in dict.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("run keys must be strings, got {}", repr(&k)))
            })?;
            let known = RUN_KEYS.contains(&key.as_str())
                || CONTROLLER_KEYS.contains(&key.as_str())
                || PLANNER_OPTIONS.contains(&key.as_str());
            if !known {
                return Err(PyTypeError::new_err(format!(
                    "unknown key '{key}' (allowed: {})",
                    allowed_keys()
                )));
            }
            if v.is_none() {
                continue;
            }
            // tension_min is both the slack threshold and a planner option.
            if PLANNER_OPTIONS.contains(&key.as_str()) {
                planner.set_item(&key, &v)?;
            }
            if !PLANNER_OPTIONS.contains(&key.as_str()) || key == "tension_min" {
                keys.insert(key, v);
            }
        }
        let tension_min = keys
            .get("tension_min")
            .map(|v| float_option("tension_min", v))
            .transpose()?;
        let options = self.options(&keys, tension_min)?;
        let (source, config) = self.source(keys.get("scenario"), &planner)?;
        let controller = self.controller(&keys, config)?;
        let payloads = keys
            .get("payloads")
            .map(|v| {
                v.extract::<Vec<f64>>().map_err(|_| {
                    invalid_input(
                        "payloads",
                        format!(
                            "`payloads` must be a list of masses in kg, one per object of the scenario, got {}",
                            repr(v)
                        ),
                    )
                })
            })
            .transpose()?;
        let model_error = keys
            .get("model_error")
            .map(model_error)
            .transpose()?
            .unwrap_or(ModelError::NONE);
        let q0_offset = keys
            .get("q0_offset")
            .map(|v| pose("q0_offset", v))
            .transpose()?
            .unwrap_or_default();
        let run = Run {
            source,
            payloads,
            model_error,
            controller,
            q0_offset,
            options,
        };
        run.validate(self.robot).map_err(to_py)?;
        Ok(run)
    }

    /// dt, substeps, on_slack, tension_min; the log on request.
    fn options(
        &self,
        keys: &HashMap<String, Obj<'_>>,
        tension_min: Option<f64>,
    ) -> PyResult<SimOptions> {
        let substeps = match keys.get("substeps") {
            None => DEFAULT_SUBSTEPS,
            Some(v) => v.extract::<usize>().map_err(|_| {
                invalid_input(
                    "substeps",
                    format!("`substeps` must be an integer >= 1, got {}", repr(v)),
                )
            })?,
        };
        let on_slack = match keys.get("on_slack") {
            None => Default::default(),
            Some(v) => choice("on_slack", &str_option("on_slack", v)?, &ON_SLACK)?,
        };
        Ok(SimOptions {
            dt: keys
                .get("dt")
                .map(|v| float_option("dt", v))
                .transpose()?
                .unwrap_or(DEFAULT_DT),
            substeps,
            on_slack,
            tension_min: tension_min.unwrap_or(0.0),
            initial: None,
            keep_log: self.keep_log,
        })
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

    /// `controller` (a CascadePD), or the controller option keys over
    /// `base`, or the scenario's options.
    fn controller(
        &mut self,
        keys: &HashMap<String, Obj<'_>>,
        base: ControllerConfig,
    ) -> PyResult<ControllerSpec> {
        let options: Vec<&str> = CONTROLLER_KEYS
            .iter()
            .copied()
            .filter(|k| keys.contains_key(*k))
            .collect();
        if let Some(ob) = keys.get("controller") {
            if !options.is_empty() {
                return Err(invalid_input(
                    "controller",
                    format!(
                        "give either `controller` or the controller options, not both (got {})",
                        options.join(", ")
                    ),
                ));
            }
            let c = ob.extract::<PyRef<'_, PyCascadePd>>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "controller must be a cspr.CascadePD or None, got {}",
                    repr(ob)
                ))
            })?;
            let id = self.hold(ob);
            let c = match self.controllers.get(&id) {
                Some(c) => Arc::clone(c),
                None => {
                    let c = Arc::new(c.build(self.robot)?);
                    self.controllers.insert(id, Arc::clone(&c));
                    c
                }
            };
            return Ok(ControllerSpec::Given(c));
        }
        if options.is_empty() {
            return Ok(ControllerSpec::Scenario);
        }
        let mut config = base;
        for key in options {
            let v = &keys[key];
            match key {
                "kp" => config.kp = Some(float_option("kp", v)?),
                "kd" => config.kd = Some(float_option("kd", v)?),
                "crossover" => config.crossover = float_option("crossover", v)?,
                "phase_margin_deg" => {
                    config.phase_margin_deg = float_option("phase_margin_deg", v)?
                }
                "feedforward" => {
                    config.feedforward =
                        choice("feedforward", &str_option("feedforward", v)?, &FEEDFORWARD)?
                }
                "damping" => {
                    config.damping = choice("damping", &str_option("damping", v)?, &DAMPING)?
                }
                _ => config.mass = choice("mass", &str_option("mass", v)?, &MASS)?,
            }
        }
        Ok(ControllerSpec::Config(config))
    }
}

/// `model_error`: a dict of relative errors `mass`, `inertia`, `friction`.
fn model_error(ob: &Obj<'_>) -> PyResult<ModelError> {
    let dict = ob.cast::<PyDict>().map_err(|_| {
        invalid_input(
            "model_error",
            format!(
                "`model_error` must be a dict with the relative errors {}, got {}",
                MODEL_ERROR_KEYS.join(", "),
                repr(ob)
            ),
        )
    })?;
    let mut e = ModelError::NONE;
    for (k, v) in dict.iter() {
        let key: String = k.extract().unwrap_or_else(|_| repr(&k));
        let field = format!("model_error.{key}");
        let slot = match key.as_str() {
            "mass" => &mut e.mass,
            "inertia" => &mut e.inertia,
            "friction" => &mut e.friction,
            _ => {
                return Err(invalid_input(
                    &field,
                    format!(
                        "unknown key '{field}' (allowed in model_error: {})",
                        MODEL_ERROR_KEYS.join(", ")
                    ),
                ))
            }
        };
        *slot = float_option(&field, &v)?;
    }
    Ok(e)
}

/// The `progress` argument: a flag or a callable.
#[derive(FromPyObject)]
pub enum ProgressArg {
    /// True: a line on stderr; False: nothing.
    Flag(bool),
    /// A callable taking (finished, total).
    Call(Py<PyAny>),
}

/// How progress is shown.
enum Progress<'py> {
    Quiet,
    /// A line on sys.stderr, rewritten in place.
    Stderr,
    /// A callable taking (finished, total).
    Call(Obj<'py>),
}

impl<'py> Progress<'py> {
    fn parse(py: Python<'py>, arg: Option<ProgressArg>) -> PyResult<Self> {
        match arg {
            None | Some(ProgressArg::Flag(false)) => Ok(Progress::Quiet),
            Some(ProgressArg::Flag(true)) => Ok(Progress::Stderr),
            Some(ProgressArg::Call(f)) => {
                let f = f.into_bound(py);
                if f.is_callable() {
                    Ok(Progress::Call(f))
                } else {
                    Err(PyTypeError::new_err(format!(
                        "progress must be True, False, None or a callable taking (finished, total), got {}",
                        repr(&f)
                    )))
                }
            }
        }
    }

    fn report(
        &self,
        py: Python<'py>,
        done: usize,
        total: usize,
        start: Instant,
        end: bool,
    ) -> PyResult<()> {
        match self {
            Progress::Quiet => Ok(()),
            Progress::Call(f) => f.call1((done, total)).map(|_| ()),
            Progress::Stderr => {
                let s = start.elapsed().as_secs_f64();
                let line = format!(
                    "\rsimulate_batch: {done}/{total} runs, {:.1} s, {:.0} runs/s{}",
                    s,
                    done as f64 / s.max(1e-9),
                    if end { "\n" } else { "" }
                );
                let err = py.import("sys")?.getattr("stderr")?;
                err.call_method1("write", (line,))?;
                err.call_method0("flush").map(|_| ())
            }
        }
    }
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
    progress: &Progress<'_>,
) -> PyResult<Vec<Outcome>> {
    let control = BatchControl::default();
    let total = runs.len();
    let start = Instant::now();
    let (outcomes, stop) = std::thread::scope(|s| {
        let worker = s.spawn(|| run_batch(robot, runs, threads, &control));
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
                    progress.report(py, control.finished(), total, start, false)?;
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
            progress.report(py, done, total, start, true)?;
            Ok(outcomes)
        }
    }
}

/// The figures of every run as arrays, one row per run.
fn results<'py>(
    py: Python<'py>,
    outcomes: Vec<Outcome>,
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
    ] {
        d.set_item(key, v.into_pyarray(py))?;
    }
    d.set_item("slack_intervals", intervals.into_pyarray(py))?;
    d.set_item("steps", steps.into_pyarray(py))?;
    d.set_item("stopped", stopped.into_pyarray(py))?;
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
/// return "logs", a list of SimResult (None for a failed run).
///
/// Keys of the result: max_error (N, 4: x, y, z m, delta rad),
/// max_error_3d (m), min_tension and max_tension (N), slack_time (s),
/// slack_intervals, steps, stopped (on_slack="stop"), stop_time (s),
/// final_time (s), error (the message of a failed run, else ""). NaN
/// where a run failed. The results do not depend on `threads`.
///
/// A bad run dict raises before anything runs, naming `runs[i]` and the key.
/// Ctrl-C stops the batch after the runs under way and raises
/// KeyboardInterrupt saying how many runs finished.
#[pyfunction]
#[pyo3(signature = (robot, runs, threads = None, progress = Some(ProgressArg::Flag(true)), logs = false),
       text_signature = "(robot, runs, threads=None, progress=True, logs=False)")]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    robot: PyRef<'_, PyRobot>,
    runs: &Obj<'py>,
    threads: Option<Obj<'py>>,
    progress: Option<ProgressArg>,
    logs: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let threads = match threads.filter(|t| !t.is_none()) {
        None => None,
        Some(t) => Some(
            t.extract::<usize>()
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| {
                    invalid_input(
                        "threads",
                        format!(
                            "`threads` must be an integer >= 1 or None, got {}",
                            repr(&t)
                        ),
                    )
                })?,
        ),
    };
    let progress = Progress::parse(py, progress)?;
    let robot = robot.robot();
    let mut parser = RunParser::new(robot, logs);
    let mut core = Vec::new();
    for (i, ob) in runs.try_iter()?.enumerate() {
        core.push(parser.parse(py, i, &ob?)?);
    }
    let outcomes = run_all(py, robot, &core, threads, &progress)?;
    results(py, outcomes, logs)
}
