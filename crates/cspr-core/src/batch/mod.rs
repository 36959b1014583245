//! Many closed-loop runs in parallel: Monte Carlo studies, parameter sweeps.
//!
//! A [`Run`] describes one [`simulate`] call and what it varies: the
//! reference ([`Source`]: a scenario or a sampled reference), the payload
//! masses of the scenario's objects, relative errors in the controller's
//! model ([`ModelError`]), the controller options (gains or their tuning,
//! modes), an offset of the initial pose, and the [`SimOptions`].
//! [`simulate_batch`] runs a list of them on a dedicated rayon pool of a
//! given size and returns one outcome per run, in input order.
//!
//! Every run is computed by one thread from its own inputs, and plans are
//! deterministic, so the results are bit-identical whatever the thread
//! count. A run's error is that run's outcome; it does not stop the batch.
//! A [`BatchControl`] lets another thread follow the progress (runs
//! finished) and cancel: runs not started when the flag is set are skipped,
//! runs under way finish.
//!
//! ```
//! use std::sync::Arc;
//! use cspr_core::batch::{simulate_batch, BatchControl, Run, Source};
//! use cspr_core::{RefSample, Robot, SampledReference};
//! use nalgebra::Vector4;
//! let robot = Robot::paper();
//! let hold = RefSample { q: Vector4::new(0.6, 0.6, 0.6, 0.0), ..Default::default() };
//! let source = Source::Reference(Arc::new(SampledReference::new(1e-3, vec![hold; 50]).unwrap()));
//! let runs: Vec<Run> = [0.0, 0.01]
//!     .iter()
//!     .map(|&dz| Run { source: source.clone(), q0_offset: Vector4::new(0.0, 0.0, dz, 0.0), ..Default::default() })
//!     .collect();
//! let out = simulate_batch(&robot, &runs, Some(2), &BatchControl::default()).unwrap();
//! let err: Vec<f64> = out.iter().map(|o| o.as_ref().unwrap().as_ref().unwrap().summary.overall.max_error_z).collect();
//! assert!(err[0] < 1e-12 && (err[1] - 0.01).abs() < 1e-12);
//! ```
//!
//! [`lanes`] is the driver that advances four rigid runs at once, one per
//! SIMD lane.

pub mod lanes;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

use nalgebra::Vector4;
use rayon::prelude::*;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::control::{CascadePd, ControllerConfig};
use crate::error::{check_all_finite, check_finite, check_non_negative, Error, Result};
use crate::integrate::State;
use crate::model::robot::Robot;
use crate::reference::Reference;
use crate::scenario::Scenario;
use crate::sim::{simulate, SimOptions, SimResult};
use crate::trajectory::{DurationRule, Plan, Segment};

/// Relative errors of the controller's robot model: each parameter of the
/// controller's model is the plant's times `1 + error`. The plant keeps the
/// true values. Gains tuned by eq (26) are tuned on the controller's model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ModelError {
    /// End-effector mass error (> -1), dimensionless. Default 0. With mass
    /// model `known` the payload itself is known exactly.
    pub mass: f64,
    /// Drum inertia J error, all drums (> -1), dimensionless. Default 0.
    pub inertia: f64,
    /// Drum friction nu error, all drums (>= -1), dimensionless. Default 0.
    pub friction: f64,
}

impl ModelError {
    /// No error.
    pub const NONE: ModelError = ModelError {
        mass: 0.0,
        inertia: 0.0,
        friction: 0.0,
    };

    /// The scales `1 + error` of the mass, the inertia and the friction.
    ///
    /// Errors: a non-finite error, a mass or inertia error <= -1, or a
    /// friction error < -1, named `model_error.<field>`.
    fn scales(&self) -> Result<(f64, f64, f64)> {
        let scale = |field: &str, e: f64, allow_zero: bool| -> Result<f64> {
            let s = 1.0 + check_finite(field, e)?;
            if s > 0.0 || (allow_zero && s == 0.0) {
                Ok(s)
            } else {
                let bound = if allow_zero { ">= -1" } else { "> -1" };
                Err(Error::invalid(
                    field,
                    e,
                    format!("a relative model error must be {bound}"),
                ))
            }
        };
        Ok((
            scale("model_error.mass", self.mass, false)?,
            scale("model_error.inertia", self.inertia, false)?,
            scale("model_error.friction", self.friction, true)?,
        ))
    }

    /// Checks the errors (as [`ModelError::apply`] does).
    pub fn validate(&self) -> Result<()> {
        self.scales().map(|_| ())
    }

    /// The controller's model: `robot` with the scaled parameters.
    ///
    /// Errors: those of [`ModelError::validate`].
    pub fn apply(&self, robot: &Robot) -> Result<Robot> {
        if *self == ModelError::NONE {
            return Ok(robot.clone());
        }
        let (m, j, nu) = self.scales()?;
        let mut p = robot.params().clone();
        p.end_effector.mass *= m;
        for d in p.drums.iter_mut() {
            d.inertia *= j;
            d.friction *= nu;
        }
        Robot::new(p)
    }
}

/// What a run tracks.
#[derive(Clone)]
pub enum Source {
    /// A scenario, planned on the plant robot. Runs that hold the same
    /// `Arc` share one plan when the plan does not depend on the payloads
    /// (duration rule `az`).
    Scenario(Arc<Scenario>),
    /// A given reference: a [`Plan`], a [`crate::SampledReference`] or any
    /// other.
    Reference(Arc<dyn Reference + Send + Sync>),
}

impl Default for Source {
    /// The paper scenario ([`Scenario::paper`]).
    fn default() -> Self {
        Source::Scenario(Arc::new(Scenario::paper()))
    }
}

impl std::fmt::Debug for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::Scenario(s) => f.debug_tuple("Scenario").field(s).finish(),
            Source::Reference(r) => write!(
                f,
                "Reference({} s, {} segments)",
                r.duration(),
                r.segments()
            ),
        }
    }
}

/// The controller of a run.
#[derive(Debug, Clone, Default)]
pub enum ControllerSpec {
    /// The scenario's options ([`Scenario::controller`]), or the defaults
    /// for a given reference; gains tuned on the controller's model unless
    /// the options give them.
    #[default]
    Scenario,
    /// These options; gains tuned on the controller's model unless given.
    Config(ControllerConfig),
    /// This controller's gains and modes, with the model errors applied to
    /// its model.
    Given(Arc<CascadePd>),
}

/// The plant a run drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// The rigid-cable model ([`simulate`]).
    #[default]
    Rigid,
    /// The 6-DOF elastic-cable plant ([`crate::elastic::simulate_elastic`]):
    /// it starts at the elastic equilibrium of the first reference pose, so
    /// `q0_offset` must be zero and `options.initial` `None`; the result
    /// carries [`SimResult::elastic`].
    Elastic,
}

/// One run of a batch.
#[derive(Debug, Clone)]
pub struct Run {
    /// The reference. Default: the paper scenario.
    pub source: Source,
    /// Payload mass of each object of the scenario, kg (>= 0), in the
    /// order of the moves that carry one (payload mass > 0 in the
    /// scenario); a payload's yaw inertia is kept. Default `None`: the
    /// scenario's. Only for a scenario source.
    pub payloads: Option<Vec<f64>>,
    /// Errors of the controller's model. Default none.
    pub model_error: ModelError,
    /// The controller. Default [`ControllerSpec::Scenario`].
    pub controller: ControllerSpec,
    /// Added to the initial pose (the first reference pose at rest, or
    /// `options.initial`), m and rad. Default zero.
    pub q0_offset: Vector4<f64>,
    /// Simulation options. Default [`SimOptions::default`] without the log
    /// (`keep_log: false`).
    pub options: SimOptions,
    /// The plant. Default [`PlantKind::Rigid`].
    pub plant: PlantKind,
}

impl Default for Run {
    fn default() -> Self {
        Run {
            source: Source::default(),
            payloads: None,
            model_error: ModelError::NONE,
            controller: ControllerSpec::Scenario,
            q0_offset: Vector4::zeros(),
            options: SimOptions {
                keep_log: false,
                ..SimOptions::default()
            },
            plant: PlantKind::Rigid,
        }
    }
}

impl Run {
    /// Runs it alone, planning its scenario if it has one. The same as its
    /// outcome in [`simulate_batch`].
    pub fn simulate(&self, robot: &Robot) -> Result<SimResult> {
        self.simulate_with(robot, None)
    }

    /// Checks what can be checked before planning and simulating on
    /// `robot`: the offset, the options, the payloads against the
    /// scenario's objects, the model errors and the controller.
    pub fn validate(&self, robot: &Robot) -> Result<()> {
        self.prepare(robot).map(|_| ())
    }

    /// The checks of [`Run::validate`]; returns the run's controller.
    fn prepare(&self, robot: &Robot) -> Result<CascadePd> {
        check_all_finite("q0_offset", self.q0_offset.as_slice())?;
        self.options.validate()?;
        if self.plant == PlantKind::Elastic {
            let why =
                "the elastic plant starts at the elastic equilibrium of the first reference pose";
            if self.q0_offset != Vector4::zeros() {
                return Err(Error::invalid(
                    "q0_offset",
                    format!("{:?}", self.q0_offset.as_slice()),
                    why,
                ));
            }
            if self.options.initial.is_some() {
                return Err(Error::invalid("initial", "given", why));
            }
        }
        let scenario =
            match (&self.source, &self.payloads) {
                (Source::Scenario(s), Some(m)) => {
                    check_payloads(s, m)?;
                    Some(s)
                }
                (Source::Scenario(s), None) => Some(s),
                (Source::Reference(_), Some(_)) => return Err(Error::invalid(
                    "payloads",
                    "[...]",
                    "payloads vary the objects of a scenario; a given reference carries its own",
                )),
                (Source::Reference(_), None) => None,
            };
        match &self.controller {
            ControllerSpec::Given(c) => CascadePd::with_gains(
                &self.model_error.apply(c.model())?,
                *c.gains(),
                c.feedforward_mode(),
                c.damping(),
                c.mass_model(),
            ),
            spec => {
                let config = match spec {
                    ControllerSpec::Config(c) => *c,
                    _ => scenario.map_or_else(ControllerConfig::default, |s| s.controller),
                };
                CascadePd::new(&self.model_error.apply(robot)?, &config)
            }
        }
    }

    /// Whether the run can use the plan of its scenario with the
    /// scenario's own payloads: always, but for varied payloads under a
    /// duration rule that depends on them.
    fn uses_shared_plan(&self, scenario: &Scenario) -> bool {
        self.payloads.is_none() || scenario.planner.rule == DurationRule::Az
    }

    /// Runs it, with `shared` the plan of its scenario with the scenario's
    /// own payloads (or its planning error), when known and usable.
    fn simulate_with(&self, robot: &Robot, shared: Option<&Result<Plan>>) -> Result<SimResult> {
        let p = self.prepared(robot, shared)?;
        if self.plant == PlantKind::Elastic {
            // The elastic plant starts at its own equilibrium (`validate`
            // refuses an initial state or offset for it).
            let run = crate::elastic::simulate_elastic(
                robot,
                &p.reference,
                &p.controller,
                &self.options,
                None,
            )?;
            return Ok(run.into());
        }
        simulate(robot, &p.reference, &p.controller, &p.options, None)
    }

    /// Its controller, its reference (planned, or `shared`) and its options
    /// with the initial state set.
    pub(crate) fn prepared<'a>(
        &'a self,
        robot: &Robot,
        shared: Option<&'a Result<Plan>>,
    ) -> Result<Prepared<'a>> {
        let controller = self.prepare(robot)?;
        let reference = match (&self.source, shared, &self.payloads) {
            (Source::Reference(r), _, _) => RunReference::Given(r.as_ref()),
            (Source::Scenario(_), Some(p), None) => {
                RunReference::Shared(p.as_ref().map_err(Error::clone)?)
            }
            (Source::Scenario(s), Some(p), Some(m)) if self.uses_shared_plan(s) => {
                let plan = p.as_ref().map_err(Error::clone)?;
                RunReference::Own(with_payloads(plan, s, m)?)
            }
            (Source::Scenario(s), _, None) => RunReference::Own(s.plan(robot)?),
            (Source::Scenario(s), _, Some(m)) => RunReference::Own(carrying(s, m)?.plan(robot)?),
        };
        let mut options = self.options;
        let mut x = options
            .initial
            .unwrap_or_else(|| State::at_rest(reference.sample(0.0).q));
        x.q += self.q0_offset;
        options.initial = Some(x);
        Ok(Prepared {
            controller,
            reference,
            options,
        })
    }
}

/// A run ready to simulate: what [`Run::prepared`] returns.
pub(crate) struct Prepared<'a> {
    pub controller: CascadePd,
    pub reference: RunReference<'a>,
    /// The run's options, `initial` set.
    pub options: SimOptions,
}

/// The reference of a run: planned for it, the shared plan of its
/// scenario, or given.
pub(crate) enum RunReference<'a> {
    Own(Plan),
    Shared(&'a Plan),
    Given(&'a (dyn Reference + Send + Sync)),
}

impl Reference for RunReference<'_> {
    fn duration(&self) -> f64 {
        match self {
            RunReference::Own(p) => p.duration(),
            RunReference::Shared(p) => p.duration(),
            RunReference::Given(r) => r.duration(),
        }
    }
    #[inline]
    fn sample(&self, t: f64) -> crate::reference::RefSample {
        match self {
            RunReference::Own(p) => p.sample(t),
            RunReference::Shared(p) => p.sample(t),
            RunReference::Given(r) => r.sample(t),
        }
    }
    fn segments(&self) -> usize {
        match self {
            RunReference::Own(p) => Reference::segments(p),
            RunReference::Shared(p) => Reference::segments(*p),
            RunReference::Given(r) => r.segments(),
        }
    }
}

/// Indices of the moves of `scenario` that carry an object.
fn objects(scenario: &Scenario) -> impl Iterator<Item = usize> + '_ {
    scenario
        .moves
        .iter()
        .enumerate()
        .filter(|(_, m)| m.payload.mass > 0.0)
        .map(|(k, _)| k)
}

/// Checks `masses` against the objects of `scenario`.
fn check_payloads(scenario: &Scenario, masses: &[f64]) -> Result<()> {
    let n = objects(scenario).count();
    if masses.len() != n {
        return Err(Error::invalid(
            "payloads",
            format!("{} values", masses.len()),
            format!("the scenario carries {n} objects (moves with a payload)"),
        ));
    }
    for (i, &m) in masses.iter().enumerate() {
        check_non_negative(&format!("payloads[{i}]"), m)?;
    }
    Ok(())
}

/// `scenario` with its objects' masses replaced by `masses`.
fn carrying(scenario: &Scenario, masses: &[f64]) -> Result<Scenario> {
    check_payloads(scenario, masses)?;
    let mut s = scenario.clone();
    let moves: Vec<usize> = objects(scenario).collect();
    for (&k, &m) in moves.iter().zip(masses) {
        s.moves[k].payload.mass = m;
    }
    Ok(s)
}

/// `plan` (of `scenario`, duration rule `az`) with its objects' masses
/// replaced: the same paths and durations, which that rule does not take
/// from the payload, so the result equals planning [`carrying`].
fn with_payloads(plan: &Plan, scenario: &Scenario, masses: &[f64]) -> Result<Plan> {
    check_payloads(scenario, masses)?;
    let mut masses = masses.iter();
    let segments = plan
        .segments()
        .iter()
        .map(|s| {
            let mut payload = s.payload();
            if payload.mass > 0.0 {
                payload.mass = *masses.next().expect("checked: one mass per object");
            }
            Segment::with_duration(
                s.path().clone(),
                s.time_law(),
                s.duration(),
                payload,
                scenario.planner.samples,
            )
        })
        .collect::<Result<Vec<_>>>()?;
    Plan::new(segments, Some(plan.names().to_vec()))
}

/// Progress and cancellation of a running batch, shared with other threads.
#[derive(Debug, Default)]
pub struct BatchControl {
    cancel: AtomicBool,
    finished: AtomicUsize,
}

impl BatchControl {
    /// Asks the batch to stop: runs not yet started are skipped.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Whether [`BatchControl::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Runs finished so far (with a result or an error).
    pub fn finished(&self) -> usize {
        self.finished.load(Ordering::Relaxed)
    }
}

/// The outcome of one run: `None` when the batch was cancelled before it
/// finished (not started, or stopped partway), otherwise its result or its
/// error.
pub type Outcome = Option<Result<SimResult>>;

/// Runs `runs` on `robot` (the plant) in parallel on a pool of `threads`
/// threads (`None`: as many as the machine has), and returns one
/// [`Outcome`] per run, in input order: [`simulate_batch_with`] with SIMD
/// lanes.
pub fn simulate_batch(
    robot: &Robot,
    runs: &[Run],
    threads: Option<usize>,
    control: &BatchControl,
) -> Result<Vec<Outcome>> {
    simulate_batch_with(robot, runs, threads, control, true)
}

/// Runs `runs` on `robot` (the plant) in parallel on a pool of `threads`
/// threads (`None`: as many as the machine has), and returns one
/// [`Outcome`] per run, in input order.
///
/// With `lanes`, each thread advances four runs at once, one per SIMD
/// lane ([`crate::batch::lanes`]); without, one run at a time. The
/// outcomes are the same bit for bit. Lanes drive the rigid plant: the
/// runs on the elastic plant run each alone, beside the lanes.
///
/// Each distinct scenario (by `Arc`) is planned once, by the first run that
/// needs it. `control` counts the finished runs and carries the
/// cancellation flag; it is checked before each run starts.
///
/// Errors (of the batch, not of a run): `threads` = 0 or a pool that
/// cannot be started.
pub fn simulate_batch_with(
    robot: &Robot,
    runs: &[Run],
    threads: Option<usize>,
    control: &BatchControl,
    lanes: bool,
) -> Result<Vec<Outcome>> {
    let threads = match threads {
        Some(0) => return Err(Error::invalid("threads", 0, "must be >= 1")),
        Some(n) => {
            crate::error::check_at_most("threads", n, crate::limits::MAX_THREADS, "threads")?
        }
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    // The logs of a batch share one log limit; each run is interrupted
    // when the batch is cancelled.
    let logged = runs.iter().filter(|r| r.options.keep_log).count().max(1);
    let log_share = crate::limits::MAX_LOG_BYTES / logged;
    let cancelled = || control.is_cancelled();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("cspr-batch-{i}"))
        .build()
        .map_err(|e| Error::invalid("threads", threads, e.to_string()))?;
    // One plan slot per distinct scenario, filled by the first run that needs it.
    let mut scenarios: Vec<&Arc<Scenario>> = Vec::new();
    let slot: Vec<Option<usize>> = runs
        .iter()
        .map(|r| match &r.source {
            Source::Scenario(s) if r.uses_shared_plan(s) => Some(
                scenarios
                    .iter()
                    .position(|q| Arc::ptr_eq(q, s))
                    .unwrap_or_else(|| {
                        scenarios.push(s);
                        scenarios.len() - 1
                    }),
            ),
            _ => None,
        })
        .collect();
    let plans: Vec<OnceLock<Result<Plan>>> = scenarios.iter().map(|_| OnceLock::new()).collect();
    let shared =
        |slot: &Option<usize>| slot.map(|k| plans[k].get_or_init(|| scenarios[k].plan(robot)));
    // A run stopped by the batch's cancellation did not finish: it is
    // reported as not run, like the runs not started.
    let settle = |out: Result<SimResult>| {
        if matches!(out, Err(Error::Interrupted { .. })) && control.is_cancelled() {
            return None;
        }
        control.finished.fetch_add(1, Ordering::Relaxed);
        Some(out)
    };
    // One run alone, on the scalar path.
    let alone = |i: usize| {
        if control.is_cancelled() {
            return None;
        }
        let out = crate::interrupt::with_hook(&cancelled, || {
            crate::limits::with_log_limit(log_share, || {
                runs[i].simulate_with(robot, shared(&slot[i]))
            })
        });
        settle(out)
    };
    let outcomes = pool.install(|| {
        if !lanes {
            return (0..runs.len()).into_par_iter().map(alone).collect();
        }
        // Lanes advance the rigid plant only: the rigid runs go four at a
        // time, the elastic runs each alone, at the same time on the pool.
        let (rigid, elastic): (Vec<usize>, Vec<usize>) =
            (0..runs.len()).partition(|&i| runs[i].plant == PlantKind::Rigid);
        let chunk = crate::batch::lanes::chunk_len(rigid.len(), threads);
        let (in_lanes, elastic_out): (Vec<Vec<Outcome>>, Vec<Outcome>) = rayon::join(
            || {
                rigid
                    .par_chunks(chunk)
                    .map(|index| {
                        crate::interrupt::with_hook(&cancelled, || {
                            crate::batch::lanes::simulate_lanes(
                                robot,
                                index.len(),
                                |k| runs[index[k]].prepared(robot, shared(&slot[index[k]])),
                                log_share,
                                &cancelled,
                                &settle,
                            )
                        })
                    })
                    .collect()
            },
            || elastic.par_iter().map(|&i| alone(i)).collect(),
        );
        // Back in input order.
        let mut outcomes: Vec<Outcome> = (0..runs.len()).map(|_| None).collect();
        let placed = rigid.iter().zip(in_lanes.into_iter().flatten());
        for (&i, out) in placed.chain(elastic.iter().zip(elastic_out)) {
            outcomes[i] = out;
        }
        outcomes
    });
    Ok(outcomes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Gains;
    use crate::dynamics::Payload;
    use crate::reference::{RefSample, SampledReference};
    use crate::scenario::{Object, Waypoint};
    use crate::sim::Summary;
    use crate::trajectory::DurationRule;

    /// One object moved by about 0.1 m, with short rises and blends (2 s).
    fn short_scenario() -> Arc<Scenario> {
        let q0 = Waypoint::new("Q0", 0.6, 0.6, 0.5, 0.0);
        let object = Object {
            name: "1".into(),
            pick: Vector4::new(0.55, 0.6, 0.45, 0.05),
            place: Vector4::new(0.65, 0.62, 0.47, -0.05),
            payload: Payload::point(0.2),
        };
        let mut s = Scenario::from_objects(q0.clone(), &[object], q0);
        let p = &mut s.planner;
        (p.h0, p.h1, p.b0, p.b1, p.b2) = (0.02, 0.02, 0.02, 0.02, 0.02);
        Arc::new(s)
    }

    const CENTRE: Vector4<f64> = Vector4::new(0.6, 0.6, 0.6, 0.0);

    /// At rest on the centre for `n` control steps of 1 ms.
    fn hold(n: usize) -> Source {
        let r = RefSample {
            q: CENTRE,
            ..Default::default()
        };
        Source::Reference(Arc::new(SampledReference::new(1e-3, vec![r; n]).unwrap()))
    }

    /// Every f64 of a result, as bits: summary, log, final state and time.
    fn bits(r: &SimResult) -> Vec<u64> {
        fn walk(v: &serde_json::Value, out: &mut Vec<u64>) {
            match v {
                serde_json::Value::Number(n) => out.push(n.as_f64().unwrap().to_bits()),
                serde_json::Value::Array(a) => a.iter().for_each(|v| walk(v, out)),
                serde_json::Value::Object(o) => o.values().for_each(|v| walk(v, out)),
                _ => {}
            }
        }
        let mut out = Vec::new();
        walk(&serde_json::to_value(&r.summary).unwrap(), &mut out);
        if let Some(log) = &r.log {
            walk(&serde_json::to_value(log).unwrap(), &mut out);
        }
        out.extend(r.final_state.to_vector().iter().map(|v| v.to_bits()));
        out.push(r.final_time.to_bits());
        out
    }

    fn varied_runs() -> Vec<Run> {
        let scenario = short_scenario();
        let source = Source::Scenario(scenario);
        let mut runs = vec![Run {
            source: source.clone(),
            options: SimOptions {
                dt: 2e-3,
                keep_log: true,
                ..Default::default()
            },
            ..Default::default()
        }];
        for k in 0..4 {
            let f = k as f64;
            runs.push(Run {
                source: source.clone(),
                payloads: Some(vec![0.05 + 0.1 * f]),
                model_error: ModelError {
                    mass: 0.04 * f - 0.05,
                    inertia: 0.05 * (2.0 - f),
                    friction: 0.1 * f - 0.2,
                },
                controller: match k {
                    1 => ControllerSpec::Config(ControllerConfig {
                        crossover: 200.0 + 20.0 * f,
                        phase_margin_deg: 60.0 + f,
                        ..Default::default()
                    }),
                    3 => ControllerSpec::Given(Arc::new(
                        CascadePd::with_gains(
                            &Robot::paper(),
                            Gains::uniform(40.0, 0.15).unwrap(),
                            crate::Feedforward::Full,
                            crate::Damping::Error,
                            crate::MassModel::Nominal,
                        )
                        .unwrap(),
                    )),
                    _ => ControllerSpec::Scenario,
                },
                q0_offset: Vector4::new(1e-3 * f, -5e-4 * f, 2e-4, 0.01 * (f - 2.0)),
                options: SimOptions {
                    dt: 2e-3,
                    substeps: 1 + k % 2,
                    keep_log: k == 2,
                    ..Default::default()
                },
                ..Default::default()
            });
        }
        runs.push(Run {
            source: hold(300),
            q0_offset: Vector4::new(0.0, 0.0, 0.01, 0.0),
            ..Default::default()
        });
        runs
    }

    #[test]
    fn bit_identical_whatever_the_thread_count() {
        let robot = Robot::paper();
        let runs = varied_runs();
        let out: Vec<Vec<Vec<u64>>> = [1, 2, 3]
            .iter()
            .map(|&n| {
                let control = BatchControl::default();
                let out = simulate_batch(&robot, &runs, Some(n), &control).unwrap();
                assert_eq!(control.finished(), runs.len());
                out.iter()
                    .map(|o| bits(o.as_ref().unwrap().as_ref().unwrap()))
                    .collect()
            })
            .collect();
        assert_eq!(out[0], out[1]);
        assert_eq!(out[0], out[2]);
        // And each equals the run alone (which plans its own varied scenario).
        for (run, b) in runs.iter().zip(&out[0]) {
            assert_eq!(&bits(&run.simulate(&robot).unwrap()), b);
        }
        // The variations changed the runs.
        for k in 1..out[0].len() {
            assert_ne!(out[0][0], out[0][k], "run {k}");
        }
    }

    #[test]
    fn shared_plan_with_payloads_equals_planning_them() {
        let robot = Robot::paper();
        for scenario in [short_scenario(), Arc::new(Scenario::paper())] {
            let plan = scenario.plan(&robot).unwrap();
            let n = objects(&scenario).count();
            let masses: Vec<f64> = (0..n).map(|i| 0.07 * (i + 1) as f64).collect();
            let direct = carrying(&scenario, &masses).unwrap().plan(&robot).unwrap();
            assert_eq!(with_payloads(&plan, &scenario, &masses).unwrap(), direct);
            assert_ne!(plan, direct);
        }
    }

    /// One run of `source` per mass of its single object.
    fn carrying_runs(source: &Source, masses: &[f64]) -> Vec<Run> {
        masses
            .iter()
            .map(|&m| Run {
                source: source.clone(),
                payloads: Some(vec![m]),
                ..Default::default()
            })
            .collect()
    }

    /// The summaries of a batch of runs that must all succeed, on 2 threads.
    fn summaries(robot: &Robot, runs: &[Run]) -> Vec<Summary> {
        simulate_batch(robot, runs, Some(2), &BatchControl::default())
            .unwrap()
            .into_iter()
            .map(|o| o.unwrap().unwrap().summary)
            .collect()
    }

    #[test]
    fn payload_rule_tension_replans() {
        // Under rule `tension` the durations depend on the payload. The pair
        // tensions scale about as m (g + a_z) - so with a minimum tension
        // above zero a heavier load may fall faster: the carrying move gets shorter.
        let robot = Robot::paper();
        let mut s = (*short_scenario()).clone();
        s.planner.rule = DurationRule::Tension;
        s.planner.tension_min = 1.0;
        s.planner.samples = 200;
        let runs = carrying_runs(&Source::Scenario(Arc::new(s)), &[0.0, 0.6]);
        let steps: Vec<Vec<usize>> = summaries(&robot, &runs)
            .iter()
            .map(|s| s.segments.iter().map(|g| g.steps).collect())
            .collect();
        assert_eq!(steps[0][0], steps[1][0], "{steps:?}");
        assert!(steps[1][1] < steps[0][1], "{steps:?}");
    }

    #[test]
    fn controller_mass_error_shifts_the_hold_as_statics_predicts() {
        // On a hold the feedforward is the holding torque of the controller's
        // model; the PD takes up the difference with the plant's:
        // dq = -(r / Kp) A^-T (tau_hold(plant) - tau_hold(model)).
        let robot = Robot::paper();
        let e = 0.2;
        let run = Run {
            source: hold(400),
            model_error: ModelError {
                mass: e,
                ..ModelError::NONE
            },
            options: SimOptions {
                keep_log: true,
                ..Default::default()
            },
            ..Default::default()
        };
        let model = run.model_error.apply(&robot).unwrap();
        assert_eq!(model.mass(), robot.mass() * (1.0 + e));
        let result = run.simulate(&robot).unwrap();
        // A given controller with the same gains gets the same model error.
        let gains = Gains::tuned(&model, 260.0, 72.0).unwrap();
        let given = Run {
            controller: ControllerSpec::Given(Arc::new(
                CascadePd::with_gains(
                    &robot,
                    gains,
                    Default::default(),
                    Default::default(),
                    Default::default(),
                )
                .unwrap(),
            )),
            ..run.clone()
        };
        assert_eq!(bits(&given.simulate(&robot).unwrap()), bits(&result));
        let log = result.log.unwrap();
        let dtau = robot.holding_torques(&CENTRE, Payload::NONE).unwrap()
            - model.holding_torques(&CENTRE, Payload::NONE).unwrap();
        let kp = gains.kp[0];
        let at_inv = robot
            .structure_matrix(&CENTRE)
            .transpose()
            .try_inverse()
            .unwrap();
        let dq = -(at_inv * dtau) * (robot.drum_radius()[0] / kp);
        let last = log.len() - 1;
        let ez = log.q[4 * last + 2] - CENTRE.z;
        assert!(dq.z > 1e-4, "{dq:?}");
        assert!(
            (ez - dq.z).abs() < 0.01 * dq.z,
            "rise {ez:e}, predicted {:e}",
            dq.z
        );
        // Without the error the hold is exact.
        let exact = Run {
            model_error: ModelError::NONE,
            ..run
        };
        let s = exact.simulate(&robot).unwrap().summary;
        assert!(s.overall.max_error_3d < 1e-12, "{}", s.overall.max_error_3d);
    }

    #[test]
    fn model_error_scales_the_controller_model() {
        let robot = Robot::paper();
        let m = ModelError {
            mass: 0.1,
            inertia: -0.2,
            friction: -1.0,
        }
        .apply(&robot)
        .unwrap();
        assert_eq!(m.mass(), robot.mass() * 1.1);
        assert_eq!(m.drum_inertia(), robot.drum_inertia() * 0.8);
        assert_eq!(m.drum_friction(), Vector4::zeros());
        assert_eq!(m.inertia_z(), robot.inertia_z());
        assert_eq!(m.home_lengths(), robot.home_lengths());
        for (bad, field) in [
            (
                ModelError {
                    mass: -1.0,
                    ..ModelError::NONE
                },
                "model_error.mass",
            ),
            (
                ModelError {
                    inertia: f64::NAN,
                    ..ModelError::NONE
                },
                "model_error.inertia",
            ),
            (
                ModelError {
                    friction: -1.5,
                    ..ModelError::NONE
                },
                "model_error.friction",
            ),
        ] {
            match bad.apply(&robot) {
                Err(
                    Error::InvalidArgument { field: f, .. } | Error::NonFinite { field: f, .. },
                ) => {
                    assert_eq!(f, field)
                }
                other => panic!("{field}: {other:?}"),
            }
        }
    }

    #[test]
    fn offset_starts_off_the_reference() {
        let robot = Robot::paper();
        let off = Vector4::new(2e-3, -1e-3, 3e-3, 0.02);
        let s = Run {
            source: hold(300),
            q0_offset: off,
            ..Default::default()
        }
        .simulate(&robot)
        .unwrap()
        .summary
        .overall;
        // Up to the rounding of (q* + offset) - q*.
        assert!((s.max_error_x - off.x.abs()).abs() < 1e-15);
        assert!((s.max_error_delta - off.w.abs()).abs() < 1e-15);
        assert!((s.max_error_3d - off.xyz().norm()).abs() < 1e-15);
    }

    #[test]
    fn heavier_payload_changes_the_run() {
        let robot = Robot::paper();
        let source = Source::Scenario(short_scenario());
        let s = summaries(&robot, &carrying_runs(&source, &[0.2, 0.2, 0.5]));
        // 0.2 kg is the scenario's own payload.
        let plain = Run {
            source: source.clone(),
            ..Default::default()
        };
        assert_eq!(plain.simulate(&robot).unwrap().summary, s[0]);
        assert_eq!(s[0], s[1]);
        // The carrying segment (1) pulls harder on the cables.
        let (light, heavy) = (&s[0].segments[1], &s[2].segments[1]);
        assert!(heavy.max_tension.unwrap() > light.max_tension.unwrap() + 1.0);
        assert_ne!(heavy.max_error_3d, light.max_error_3d);
        assert_eq!(s[0].segments[0], s[2].segments[0]);
    }

    #[test]
    fn a_bad_run_is_its_own_outcome() {
        let robot = Robot::paper();
        let good = Run {
            source: hold(20),
            ..Default::default()
        };
        let runs = vec![
            good.clone(),
            Run {
                model_error: ModelError {
                    mass: -2.0,
                    ..ModelError::NONE
                },
                ..good.clone()
            },
            Run {
                payloads: Some(vec![0.1]),
                ..good.clone()
            },
            Run {
                source: Source::Scenario(short_scenario()),
                payloads: Some(vec![0.1, 0.2]),
                ..Default::default()
            },
            Run {
                source: Source::Scenario(short_scenario()),
                payloads: Some(vec![-0.1]),
                ..Default::default()
            },
            Run {
                q0_offset: Vector4::new(0.0, 0.0, 1.0, 0.0),
                ..good.clone()
            },
            Run {
                options: SimOptions {
                    substeps: 0,
                    ..good.options
                },
                ..good.clone()
            },
            Run {
                controller: ControllerSpec::Config(ControllerConfig {
                    kp: Some(10.0),
                    ..Default::default()
                }),
                ..good.clone()
            },
            good,
        ];
        let out = simulate_batch(&robot, &runs, Some(2), &BatchControl::default()).unwrap();
        let field = |k: usize| match out[k].as_ref().unwrap() {
            Err(
                Error::InvalidArgument { field, .. }
                | Error::Negative { field, .. }
                | Error::OutsideFrame { field, .. },
            ) => field.clone(),
            other => panic!("run {k}: {other:?}"),
        };
        assert!(out[0].as_ref().unwrap().is_ok());
        assert_eq!(field(1), "model_error.mass");
        assert_eq!(field(2), "payloads");
        assert_eq!(field(3), "payloads");
        assert_eq!(field(4), "payloads[0]");
        assert_eq!(field(5), "initial.q");
        assert_eq!(field(6), "substeps");
        assert_eq!(field(7), "kd");
        assert!(out[8].as_ref().unwrap().is_ok());
        // A scenario that cannot be planned fails its runs, not the batch.
        let mut bad = Scenario::paper();
        bad.moves[3].to.q.z = 2.0;
        bad.moves[4].from.q.z = 2.0;
        let runs = vec![
            Run {
                source: Source::Scenario(Arc::new(bad)),
                ..Default::default()
            };
            2
        ];
        for o in simulate_batch(&robot, &runs, Some(2), &BatchControl::default()).unwrap() {
            assert!(matches!(o, Some(Err(Error::OutsideFrame { .. }))), "{o:?}");
        }
        assert!(matches!(
            simulate_batch(&robot, &runs, Some(0), &BatchControl::default()),
            Err(Error::InvalidArgument { ref field, .. }) if field == "threads"
        ));
    }

    #[test]
    fn cancel_skips_the_runs_not_started() {
        let robot = Robot::paper();
        let runs = vec![
            Run {
                source: hold(200),
                ..Default::default()
            };
            200
        ];
        let control = BatchControl::default();
        control.cancel();
        let out = simulate_batch(&robot, &runs, Some(2), &control).unwrap();
        assert!(out.iter().all(Option::is_none));
        assert_eq!(control.finished(), 0);
        // Cancelled from another thread while it runs.
        let control = BatchControl::default();
        let out = std::thread::scope(|s| {
            s.spawn(|| {
                while control.finished() < 3 {
                    std::thread::yield_now();
                }
                control.cancel();
            });
            simulate_batch(&robot, &runs, Some(1), &control).unwrap()
        });
        let done = out.iter().filter(|o| o.is_some()).count();
        assert_eq!(done, control.finished());
        assert!(done >= 3 && done < runs.len(), "{done} finished");
        assert!(out.iter().flatten().all(Result::is_ok));
    }

    /// [`bits`] and the elastic log and summary as JSON, whose floats are
    /// written shortest-round-trip (equal text, equal bits).
    fn elastic_bits(r: &SimResult) -> Vec<u64> {
        let e = r.elastic.as_ref().expect("an elastic run");
        let mut out = bits(r);
        let text = serde_json::to_string(&(&e.summary, &e.log)).unwrap();
        out.extend(text.bytes().map(u64::from));
        out
    }

    /// The bits of a result of a run on `plant`: [`elastic_bits`] for the
    /// elastic plant, [`bits`] (and no elastic summary) for the rigid one.
    fn plant_bits(r: &SimResult, plant: PlantKind) -> Vec<u64> {
        match plant {
            PlantKind::Elastic => elastic_bits(r),
            PlantKind::Rigid => {
                assert!(r.elastic.is_none());
                bits(r)
            }
        }
    }

    #[test]
    fn elastic_runs_in_a_batch_equal_simulate_elastic() {
        let robot = Robot::paper();
        let options = SimOptions {
            substeps: 10,
            keep_log: true,
            ..Default::default()
        };
        let elastic = |source: Source, payloads: Option<Vec<f64>>| Run {
            source,
            payloads,
            options,
            plant: PlantKind::Elastic,
            ..Default::default()
        };
        let runs = vec![
            elastic(Source::Scenario(short_scenario()), None),
            elastic(Source::Scenario(short_scenario()), Some(vec![0.5])),
            elastic(hold(200), None),
            Run {
                source: hold(200),
                options,
                ..Default::default()
            },
        ];
        let out: Vec<Vec<Vec<u64>>> = [1, 2, 3]
            .iter()
            .map(|&n| {
                let out = simulate_batch(&robot, &runs, Some(n), &BatchControl::default()).unwrap();
                out.iter()
                    .zip(&runs)
                    .map(|(o, run)| plant_bits(o.as_ref().unwrap().as_ref().unwrap(), run.plant))
                    .collect()
            })
            .collect();
        assert_eq!(out[0], out[1]);
        assert_eq!(out[0], out[2]);
        // Each elastic run equals simulate_elastic on the run's own plan.
        let c = CascadePd::new(&robot, &ControllerConfig::default()).unwrap();
        let plan = carrying(&short_scenario(), &[0.5])
            .unwrap()
            .plan(&robot)
            .unwrap();
        let direct: SimResult = crate::elastic::simulate_elastic(&robot, &plan, &c, &options, None)
            .unwrap()
            .into();
        assert_eq!(elastic_bits(&direct), out[0][1]);
        let e = direct.elastic.as_ref().unwrap();
        let n = direct.log.as_ref().unwrap().len();
        assert_eq!(e.log.as_ref().unwrap().cable_tension.len(), 8 * n);
        // The elastic plant differs from the rigid one on the same hold.
        assert_ne!(bits(&runs[2].simulate(&robot).unwrap()), out[0][3]);
    }

    #[test]
    fn a_mixed_batch_runs_its_rigid_runs_in_lanes_and_keeps_the_order() {
        // Rigid and elastic runs interleaved, of different lengths: the
        // rigid ones go through the lanes, the elastic ones alone, and each
        // outcome lands at its run's index, equal to the run alone.
        let robot = Robot::paper();
        let runs: Vec<Run> = (0..7)
            .map(|i| Run {
                source: hold(30 + 7 * i),
                plant: if i % 3 == 1 {
                    PlantKind::Elastic
                } else {
                    PlantKind::Rigid
                },
                options: SimOptions {
                    keep_log: true,
                    ..Default::default()
                },
                ..Default::default()
            })
            .collect();
        let alone: Vec<Vec<u64>> = runs
            .iter()
            .map(|run| plant_bits(&run.simulate(&robot).unwrap(), run.plant))
            .collect();
        for lanes in [true, false] {
            for threads in [1, 2] {
                let out = simulate_batch_with(
                    &robot,
                    &runs,
                    Some(threads),
                    &BatchControl::default(),
                    lanes,
                )
                .unwrap();
                let got: Vec<Vec<u64>> = out
                    .iter()
                    .zip(&runs)
                    .map(|(o, run)| plant_bits(o.as_ref().unwrap().as_ref().unwrap(), run.plant))
                    .collect();
                assert_eq!(got, alone, "lanes = {lanes}, threads = {threads}");
            }
        }
    }

    #[test]
    fn an_elastic_run_refuses_a_start_off_its_equilibrium() {
        let robot = Robot::paper();
        let run = Run {
            source: hold(20),
            q0_offset: Vector4::new(0.0, 0.0, 1e-3, 0.0),
            plant: PlantKind::Elastic,
            ..Default::default()
        };
        match run.validate(&robot) {
            Err(Error::InvalidArgument { field, .. }) => assert_eq!(field, "q0_offset"),
            other => panic!("{other:?}"),
        }
        let run = Run {
            q0_offset: Vector4::zeros(),
            options: SimOptions {
                initial: Some(State::at_rest(CENTRE)),
                ..run.options
            },
            ..run
        };
        match run.simulate(&robot) {
            Err(Error::InvalidArgument { field, .. }) => assert_eq!(field, "initial"),
            other => panic!("{other:?}"),
        }
    }
}
