//! One run of a batch: what it varies ([`Run`]), how it is prepared for
//! the drivers (one at a time, or in the SIMD lanes of [`super::lanes`]),
//! and its [`Outcome`].

use std::sync::Arc;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::control::{CascadePd, ControllerConfig};
use crate::error::{check_all_finite, check_finite, check_non_negative, Error, Result};
use crate::integrate::State;
use crate::model::robot::Robot;
use crate::model::sizes::PoseVector;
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
    /// The 6-DOF elastic-cable plant ([`crate::sim::elastic::simulate_elastic`]):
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
    pub q0_offset: PoseVector,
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
            q0_offset: PoseVector::zeros(),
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
    /// outcome in [`simulate_batch`](super::simulate_batch).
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
            if self.q0_offset != PoseVector::zeros() {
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
    pub(crate) fn uses_shared_plan(&self, scenario: &Scenario) -> bool {
        self.payloads.is_none() || scenario.planner.rule == DurationRule::Az
    }

    /// Runs it, with `shared` the plan of its scenario with the scenario's
    /// own payloads (or its planning error), when known and usable.
    pub(crate) fn simulate_with(
        &self,
        robot: &Robot,
        shared: Option<&Result<Plan>>,
    ) -> Result<SimResult> {
        let p = self.prepared(robot, shared)?;
        if self.plant == PlantKind::Elastic {
            // The elastic plant starts at its own equilibrium (`validate`
            // refuses an initial state or offset for it).
            let run = crate::sim::elastic::simulate_elastic(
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
pub(crate) fn objects(scenario: &Scenario) -> impl Iterator<Item = usize> + '_ {
    scenario
        .moves
        .iter()
        .enumerate()
        .filter(|(_, m)| m.payload.mass > 0.0)
        .map(|(k, _)| k)
}

/// Checks `masses` against the objects of `scenario`.
pub(crate) fn check_payloads(scenario: &Scenario, masses: &[f64]) -> Result<()> {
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
pub(crate) fn carrying(scenario: &Scenario, masses: &[f64]) -> Result<Scenario> {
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
pub(crate) fn with_payloads(plan: &Plan, scenario: &Scenario, masses: &[f64]) -> Result<Plan> {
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

/// The outcome of one run: `None` when the batch was cancelled before it
/// finished (not started, or stopped partway), otherwise its result or its
/// error.
pub type Outcome = Option<Result<SimResult>>;
