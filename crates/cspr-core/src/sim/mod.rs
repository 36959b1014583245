//! Closed-loop simulation: a [`CascadePd`] in a [`ControlLoop`] at the
//! control period (zero-order hold on the torques), driving the rigid-cable
//! plant of [`crate::dynamics`] integrated by RK4 with `substeps` steps per
//! control period.
//!
//! The plant carries the true payload of the reference at each control
//! instant ([`RefSample::payload`]): an object is picked at the start of its
//! segment and released at its end, as the reference says. Like the torque,
//! the payload is sampled at the control instants and held over each
//! period, so a switch between two instants takes effect at the next one.
//! The controller's mass model is its own ([`crate::MassModel`]).
//!
//! Pair tensions are evaluated at the start of every substep (the first
//! stage of each RK4 step, so at no extra cost). A pair whose tension is at
//! or below [`SimOptions::slack_threshold`] is slack: the rigid model no longer
//! holds there, and the run either records it and goes on
//! ([`OnSlack::Flag`]) or stops ([`OnSlack::Stop`]).
//!
//! Measurements are exact: the controller reads the plant's drum angles and
//! rates (eq 6 and `alpha' = -A^T Q' / r`) at each control instant.
//!
//! The loop runs over the [`Plant`] trait: [`simulate`] and [`tick`] drive
//! the rigid model ([`RigidPlant`]); [`simulate_plant`] and [`tick_plant`]
//! drive any other plant with the same controller, log and summary.

use nalgebra::Vector4;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::control::{CascadePd, ControlLoop, ControlOutput};
use crate::dynamics::{slack_mask, Payload};
use crate::error::{check_all_finite, check_non_negative, check_positive, Error, Result};
use crate::integrate::State;
use crate::model::robot::Robot;
use crate::reference::{RefSample, Reference};

/// Default control period, s (the paper's 1 kHz).
pub const DEFAULT_DT: f64 = 1e-3;

/// Default number of RK4 substeps per control period, from the convergence
/// study in `examples/substeps.rs` (docs/substeps.md).
pub const DEFAULT_SUBSTEPS: usize = 1;

/// What a run does when a pair goes slack.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum OnSlack {
    /// Go on, recording every slack interval.
    #[default]
    Flag,
    /// Stop at the first slack substep, returning its time and pair.
    Stop,
}

/// Options of [`simulate`]. The serde form (the options a user sets by
/// name) leaves out `initial` and `keep_log`, which the caller sets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SimOptions {
    /// Control period, s (> 0). Default 1e-3 ([`DEFAULT_DT`]).
    pub dt: f64,
    /// RK4 substeps per control period (>= 1). Default 1 ([`DEFAULT_SUBSTEPS`],
    /// from the convergence study).
    pub substeps: usize,
    /// What a run does when a pair goes slack: `flag` (record every slack
    /// interval and go on) or `stop` (at the first slack substep). Default `flag`.
    pub on_slack: OnSlack,
    /// A pair is slack when its tension is at or below this, N (>= 0). Default 0.
    pub slack_threshold: f64,
    /// Initial plant state (m, rad, m/s, rad/s). Default `None`: at rest on
    /// the first reference pose.
    #[serde(skip)]
    pub initial: Option<State>,
    /// Whether to keep the per-step [`Log`]. Default `true`.
    #[serde(skip)]
    pub keep_log: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            dt: DEFAULT_DT,
            substeps: DEFAULT_SUBSTEPS,
            on_slack: OnSlack::Flag,
            slack_threshold: 0.0,
            initial: None,
            keep_log: true,
        }
    }
}

impl SimOptions {
    /// Checks the options: `dt` finite and > 0, `substeps` >= 1,
    /// `slack_threshold` finite and >= 0, a finite initial state.
    pub fn validate(&self) -> Result<()> {
        check_positive("dt", self.dt)?;
        if self.substeps == 0 {
            return Err(Error::invalid("substeps", 0, "must be >= 1"));
        }
        crate::error::check_at_most(
            "substeps",
            self.substeps,
            crate::limits::MAX_SUBSTEPS,
            "substeps per control period",
        )?;
        check_non_negative("slack_threshold", self.slack_threshold)?;
        if let Some(x) = &self.initial {
            check_all_finite("initial.q", x.q.as_slice())?;
            check_all_finite("initial.qd", x.qd.as_slice())?;
        }
        Ok(())
    }
}

/// The per-step log of a run: one row per control step, taken at the
/// control instant `t_k = k dt`. Vector quantities are flat, row-major, four
/// values per row. Storage is allocated once, before the run.
///
/// `tension` is, per pair, the minimum over the substep starts of the step
/// (each evaluated under the step's held torque); with one substep it is the
/// tension at the control instant just after the new torque is applied.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Log {
    /// Time t_k, s.
    pub t: Vec<f64>,
    /// Plant pose Q, m and rad.
    pub q: Vec<f64>,
    /// Plant pose rate Q', m/s and rad/s.
    pub qd: Vec<f64>,
    /// Reference pose Q*, m and rad.
    pub q_ref: Vec<f64>,
    /// Measured drum angles alpha, rad.
    pub alpha: Vec<f64>,
    /// Reference drum angles alpha* = IK(Q*) of the controller's model, rad.
    pub alpha_ref: Vec<f64>,
    /// Torques tau held over the step, N m.
    pub tau: Vec<f64>,
    /// Feedforward part of tau, N m.
    pub tau_ff: Vec<f64>,
    /// Feedback part of tau, N m.
    pub tau_fb: Vec<f64>,
    /// Pair tensions (minimum over the step's substep starts), N.
    pub tension: Vec<f64>,
    /// Payload mass carried by the plant, kg.
    pub payload: Vec<f64>,
    /// Segment index of the reference.
    pub segment: Vec<usize>,
}

impl Log {
    /// Bytes of one row: 38 floats and a segment index.
    pub const ROW_BYTES: usize = 38 * 8 + std::mem::size_of::<usize>();

    fn with_capacity(rows: usize) -> Self {
        let v = || Vec::with_capacity(4 * rows);
        Log {
            t: Vec::with_capacity(rows),
            q: v(),
            qd: v(),
            q_ref: v(),
            alpha: v(),
            alpha_ref: v(),
            tau: v(),
            tau_ff: v(),
            tau_fb: v(),
            tension: v(),
            payload: Vec::with_capacity(rows),
            segment: Vec::with_capacity(rows),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the log has no rows.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    fn push(&mut self, t: f64, x: &State, tick: &Tick) {
        let c = &tick.control;
        self.t.push(t);
        for (dst, src) in [
            (&mut self.q, &x.q),
            (&mut self.qd, &x.qd),
            (&mut self.q_ref, &c.reference.q),
            (&mut self.alpha, &tick.alpha),
            (&mut self.alpha_ref, &c.alpha_ref),
            (&mut self.tau, &c.tau),
            (&mut self.tau_ff, &c.tau_ff),
            (&mut self.tau_fb, &c.tau_fb),
            (&mut self.tension, &tick.min_tension),
        ] {
            dst.extend_from_slice(src.as_slice());
        }
        self.payload.push(c.reference.payload.mass);
        self.segment.push(c.reference.segment);
    }
}

/// A time interval during which one pair was slack.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlackInterval {
    /// Pair index, 0-based.
    pub pair: usize,
    /// First substep start at which the pair was slack, s.
    pub start: f64,
    /// First later substep start at which it was taut again, or the end of
    /// the run, s.
    pub end: f64,
    /// Lowest tension seen in the interval, N.
    pub min_tension: f64,
    /// Segment of the reference at `start`.
    pub segment: usize,
}

/// Where a run stopped on slack ([`OnSlack::Stop`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlackStop {
    /// Time of the first slack substep start, s.
    pub time: f64,
    /// The slack pair (the lowest, if several), 0-based.
    pub pair: usize,
    /// Its tension, N.
    pub tension: f64,
    /// Segment of the reference at that time.
    pub segment: usize,
}

/// Figures of one segment of a run, or of the whole run.
///
/// Tracking errors are `Q - Q*` at the control instants; tensions are the
/// substep-start evaluations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentSummary {
    /// Control steps run in the segment.
    pub steps: usize,
    /// Time spent in the segment, s (`steps * dt`).
    pub duration: f64,
    /// max |e_x|, m.
    pub max_error_x: f64,
    /// max |e_y|, m.
    pub max_error_y: f64,
    /// max |e_z|, m.
    pub max_error_z: f64,
    /// max |e_delta|, rad.
    pub max_error_delta: f64,
    /// max |(e_x, e_y, e_z)|, m.
    pub max_error_3d: f64,
    /// Lowest pair tension, N (`None` when no step ran).
    pub min_tension: Option<f64>,
    /// Highest pair tension, N (`None` when no step ran).
    pub max_tension: Option<f64>,
    /// Time with at least one pair slack, s (substeps counted).
    pub slack_time: f64,
    /// Lowest reference Z acceleration, m/s^2 (`None` when no step ran).
    pub min_ref_accel_z: Option<f64>,
    /// Slack intervals that start in the segment (all of them for the run).
    pub slack_intervals: Vec<SlackInterval>,
}

/// Summary of a run: per segment and overall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The whole run.
    pub overall: SegmentSummary,
    /// One entry per segment of the reference.
    pub segments: Vec<SegmentSummary>,
    /// Where the run stopped on slack, if it did.
    pub stopped: Option<SlackStop>,
    /// Control period, s.
    pub dt: f64,
    /// RK4 substeps per control period.
    pub substeps: usize,
    /// Slack threshold, N.
    pub slack_threshold: f64,
}

/// What [`simulate`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult {
    /// Figures per segment and overall.
    pub summary: Summary,
    /// The per-step log, when [`SimOptions::keep_log`] is set.
    pub log: Option<Log>,
    /// Plant state at `final_time`.
    pub final_state: State,
    /// End of the last control step run, s.
    pub final_time: f64,
    /// What a run on the elastic plant adds (roll, pitch, cable tensions,
    /// slack per cable); `None` on other plants.
    pub elastic: Option<Box<crate::elastic::ElasticParts>>,
}

/// One control period, as [`tick`] returns it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// The controller's output at the control instant (with its reference sample).
    pub control: ControlOutput,
    /// Drum angles measured at the control instant, rad.
    pub alpha: Vector4<f64>,
    /// Plant state at the end of the period.
    pub next: State,
    /// Per pair, the lowest tension observed over the substep starts, N.
    pub min_tension: Vector4<f64>,
}

/// A plant the closed loop drives: anything that reports its pose and its
/// drum angles and rates, and advances over a control period under held
/// torques and a carried payload.
///
/// [`RigidPlant`] is the rigid-cable model of `docs/model.md` integrated by RK4; other
/// plants (another multibody engine, hardware in the loop) implement the
/// same four methods and run in [`simulate_plant`] with the same log and
/// summary.
pub trait Plant {
    /// The pose Q and pose rate Q' now (m, rad, m/s, rad/s).
    fn state(&self) -> Result<State>;
    /// Drum angles alpha (rad) and rates alpha' (rad/s) now, as the
    /// controller measures them.
    fn drums(&self) -> Result<(Vector4<f64>, Vector4<f64>)>;
    /// Advances the plant by `dt` (s) in `substeps` equal steps with the
    /// drum torques `tau` (N m) held and `payload` carried. Calls
    /// `observe(j, tension)` once per substep `j` (in order) with the pair
    /// tensions of that substep (N); [`RigidPlant`] gives them at the
    /// substep's start, under `tau`.
    fn advance<F: FnMut(usize, &Vector4<f64>)>(
        &mut self,
        tau: &Vector4<f64>,
        payload: Payload,
        dt: f64,
        substeps: usize,
        observe: F,
    ) -> Result<()>;
    /// Per-cable tensions now: pair `i`, `[upper, lower]`, N. Default
    /// `None`: the plant knows pair tensions only (the rigid model).
    fn cable_tensions(&self) -> Result<Option<[[f64; 2]; 4]>> {
        Ok(None)
    }
    /// Roll and pitch of the end-effector now, rad. Default `None`: the
    /// plant holds them at zero (the rigid model).
    fn roll_pitch(&self) -> Result<Option<[f64; 2]>> {
        Ok(None)
    }
}

/// The rigid-cable dynamics (`docs/model.md`) of `robot` with the true mass, integrated
/// by RK4: the default plant. Exact measurements (eq 6 and
/// `alpha' = -A^T Q' / r`). Does not allocate.
#[derive(Debug, Clone, Copy)]
pub struct RigidPlant<'a> {
    robot: &'a Robot,
    x: State,
}

impl<'a> RigidPlant<'a> {
    /// The plant `robot` in state `x`.
    pub fn new(robot: &'a Robot, x: State) -> Self {
        RigidPlant { robot, x }
    }

    /// The robot model.
    pub fn robot(&self) -> &'a Robot {
        self.robot
    }
}

impl Plant for RigidPlant<'_> {
    #[inline]
    fn state(&self) -> Result<State> {
        Ok(self.x)
    }

    #[inline]
    fn drums(&self) -> Result<(Vector4<f64>, Vector4<f64>)> {
        // One cable geometry for both measurements.
        let c = self.robot.cables(&self.x.q);
        Ok((
            self.robot.motor_angles_from(&c),
            self.robot.motor_rates_from(&c, &self.x.qd),
        ))
    }

    #[inline]
    fn advance<F: FnMut(usize, &Vector4<f64>)>(
        &mut self,
        tau: &Vector4<f64>,
        payload: Payload,
        dt: f64,
        substeps: usize,
        mut observe: F,
    ) -> Result<()> {
        let h = dt / substeps as f64;
        let mut s = self.x.to_vector();
        for j in 0..substeps {
            let step = self
                .robot
                .rk4_in(&s, tau, payload.mass, payload.inertia_z, h);
            if step.failed {
                return Err(self.robot.accel_error(&step.failed_at));
            }
            s = step.next;
            observe(j, &step.tension);
        }
        self.x = State::from_vector(&s);
        Ok(())
    }
}

/// One control period: measure the drums of state `x` at time `t`, run the
/// controller, then integrate the rigid plant `plant` over `dt` (s) with
/// `substeps` RK4 steps, the torque and the reference's payload held
/// ([`tick_plant`] on a [`RigidPlant`]).
///
/// `observe(t_s, tension, segment)` is called at every substep start with
/// the pair tensions there (N). Does not allocate. Options are not checked
/// here (see [`SimOptions::validate`]).
///
/// Errors: a singular matrix in the controller or the plant, a non-finite
/// state.
#[inline]
pub fn tick<R, F>(
    plant: &Robot,
    control: &mut ControlLoop<'_, R>,
    t: f64,
    x: &State,
    dt: f64,
    substeps: usize,
    observe: F,
) -> Result<Tick>
where
    R: Reference + ?Sized,
    F: FnMut(f64, &Vector4<f64>, usize),
{
    crate::math::simd::dispatch! {{
    tick_plant(
        &mut RigidPlant::new(plant, *x),
        control,
        t,
        dt,
        substeps,
        observe,
    )
    }}
}

/// One control period on any [`Plant`]: measure its drums at time `t`, run
/// the controller, then advance the plant over `dt` (s) in `substeps`
/// steps with the torque and the reference's payload held.
///
/// `observe(t_s, tension, segment)` is called once per substep with the
/// plant's pair tensions (N) and `t_s = t + j dt / substeps`. Allocates
/// nothing itself. Errors: those of the controller and the plant, a
/// non-finite plant state at the end of the period.
#[inline(always)]
pub fn tick_plant<P, R, F>(
    plant: &mut P,
    control: &mut ControlLoop<'_, R>,
    t: f64,
    dt: f64,
    substeps: usize,
    mut observe: F,
) -> Result<Tick>
where
    P: Plant,
    R: Reference + ?Sized,
    F: FnMut(f64, &Vector4<f64>, usize),
{
    let (alpha, alpha_d) = plant.drums()?;
    let out = *control.update(t, &alpha, &alpha_d)?;
    let h = dt / substeps as f64;
    let segment = out.reference.segment;
    let mut min_tension = Vector4::repeat(f64::INFINITY);
    plant.advance(
        &out.tau,
        out.reference.payload,
        dt,
        substeps,
        |j, tension| {
            observe(t + j as f64 * h, tension, segment);
            min_tension = min_tension.inf(tension);
        },
    )?;
    let next = plant.state()?;
    check_plant_state(&next, t + dt)?;
    Ok(Tick {
        control: out,
        alpha,
        next,
        min_tension,
    })
}

/// [`Error::NonFinite`] when the plant state `x` at time `t` (s) has a
/// non-finite entry.
#[inline]
pub(crate) fn check_plant_state(x: &State, t: f64) -> Result<()> {
    match x.q.iter().chain(x.qd.iter()).find(|v| !v.is_finite()) {
        Some(v) => Err(Error::NonFinite {
            field: format!("plant state at t = {t} s"),
            value: *v,
        }),
        None => Ok(()),
    }
}

/// Running figures of one segment.
#[derive(Debug, Clone, Copy)]
struct Acc {
    steps: usize,
    max_err: Vector4<f64>,
    max_err_3d: f64,
    min_t: f64,
    max_t: f64,
    slack_substeps: usize,
    min_az: f64,
}

impl Default for Acc {
    fn default() -> Self {
        Acc {
            steps: 0,
            max_err: Vector4::zeros(),
            max_err_3d: 0.0,
            min_t: f64::INFINITY,
            max_t: f64::NEG_INFINITY,
            slack_substeps: 0,
            min_az: f64::INFINITY,
        }
    }
}

impl Acc {
    fn step(&mut self, x: &State, r: &RefSample) {
        let e = x.q - r.q;
        self.steps += 1;
        self.max_err = self.max_err.sup(&e.abs());
        self.max_err_3d = self.max_err_3d.max(e.xyz().norm());
        self.min_az = self.min_az.min(r.qdd.z);
    }

    fn merge(&mut self, o: &Acc) {
        self.steps += o.steps;
        self.max_err = self.max_err.sup(&o.max_err);
        self.max_err_3d = self.max_err_3d.max(o.max_err_3d);
        self.min_t = self.min_t.min(o.min_t);
        self.max_t = self.max_t.max(o.max_t);
        self.slack_substeps += o.slack_substeps;
        self.min_az = self.min_az.min(o.min_az);
    }

    fn finish(
        &self,
        dt: f64,
        substeps: usize,
        slack_intervals: Vec<SlackInterval>,
    ) -> SegmentSummary {
        let ran = |v: f64| (self.steps > 0).then_some(v);
        SegmentSummary {
            steps: self.steps,
            duration: self.steps as f64 * dt,
            max_error_x: self.max_err.x,
            max_error_y: self.max_err.y,
            max_error_z: self.max_err.z,
            max_error_delta: self.max_err.w,
            max_error_3d: self.max_err_3d,
            min_tension: ran(self.min_t),
            max_tension: ran(self.max_t),
            slack_time: self.slack_substeps as f64 * dt / substeps as f64,
            min_ref_accel_z: ran(self.min_az),
            slack_intervals,
        }
    }
}

/// Open slack intervals and the closed ones.
#[derive(Debug)]
struct SlackTracker {
    min: f64,
    open: [Option<SlackInterval>; 4],
    closed: Vec<SlackInterval>,
    first: Option<SlackStop>,
}

impl SlackTracker {
    fn new(min: f64) -> Self {
        SlackTracker {
            min,
            open: [None; 4],
            // Room for the usual few; more grows the list, only on slack.
            closed: Vec::with_capacity(64),
            first: None,
        }
    }

    /// Records the tensions at one substep start; returns whether any pair is slack.
    fn observe(&mut self, t: f64, tension: &Vector4<f64>, segment: usize) -> bool {
        let slack = slack_mask(tension, self.min);
        for (i, &is_slack) in slack.iter().enumerate() {
            match (&mut self.open[i], is_slack) {
                (Some(iv), true) => iv.min_tension = iv.min_tension.min(tension[i]),
                (None, true) => {
                    self.open[i] = Some(SlackInterval {
                        pair: i,
                        start: t,
                        end: t,
                        min_tension: tension[i],
                        segment,
                    })
                }
                (open @ Some(_), false) => {
                    let mut iv = open.take().expect("matched Some");
                    iv.end = t;
                    self.closed.push(iv);
                }
                (None, false) => {}
            }
        }
        let any = slack.iter().any(|&s| s);
        if any && self.first.is_none() {
            let (pair, tension) = crate::dynamics::min_tension(tension);
            self.first = Some(SlackStop {
                time: t,
                pair,
                tension,
                segment,
            });
        }
        any
    }

    /// Closes the open intervals at `t_end` and returns all, by start time then pair.
    fn finish(mut self, t_end: f64) -> (Vec<SlackInterval>, Option<SlackStop>) {
        for iv in self.open.iter_mut().filter_map(Option::take) {
            self.closed.push(SlackInterval { end: t_end, ..iv });
        }
        self.closed
            .sort_by(|a, b| a.start.total_cmp(&b.start).then(a.pair.cmp(&b.pair)));
        (self.closed, self.first)
    }
}

/// Number of control steps [`simulate`] runs on a reference of `duration`
/// (s): one per control instant `k dt` in `[0, duration]`, so a
/// [`crate::SampledReference`] of `n` samples at `dt` gives `n` rows.
///
/// Errors: [`Error::TooLarge`] above [`crate::limits::MAX_STEPS`] steps
/// (see [`crate::limits::sample_count`]).
pub fn step_count(duration: f64, dt: f64) -> Result<usize> {
    crate::limits::sample_count(duration, dt)
}

/// Simulates `controller` tracking `reference` on `plant` in closed loop.
///
/// The run has [`step_count`] control steps; step `k` starts at `k dt`,
/// samples the reference there, and lasts `dt`. The plant starts at
/// `options.initial` (default: at rest on the first reference pose) and
/// carries the reference's payload. `progress`, when given, is called with
/// the fraction done, at most about every 1 % of the steps and at the end.
///
/// Errors: bad options ([`SimOptions::validate`]), a non-finite or negative
/// reference duration, a reference sample naming a segment beyond
/// [`Reference::segments`], and any error of [`tick`].
///
/// ```
/// use nalgebra::Vector4;
/// use cspr_core::{control::CascadePd, sim, ControllerConfig, RefSample, Robot, SampledReference};
/// let robot = Robot::paper();
/// let hold = RefSample { q: Vector4::new(0.6, 0.6, 0.6, 0.0), ..Default::default() };
/// let reference = SampledReference::new(1e-3, vec![hold; 100]).unwrap();
/// let pd = CascadePd::new(&robot, &ControllerConfig::default()).unwrap();
/// let run = sim::simulate(&robot, &reference, &pd, &Default::default(), None).unwrap();
/// assert_eq!(run.log.unwrap().len(), 100);
/// assert!(run.summary.overall.max_error_3d < 1e-12);
/// ```
pub fn simulate<R: Reference + ?Sized>(
    plant: &Robot,
    reference: &R,
    controller: &CascadePd,
    options: &SimOptions,
    progress: Option<&mut dyn FnMut(f64)>,
) -> Result<SimResult> {
    let x = initial_state(plant, reference, options)?;
    simulate_plant(
        &mut RigidPlant::new(plant, x),
        reference,
        controller,
        options,
        progress,
    )
}

/// The plant state a run of [`simulate`] starts from, checked; the options
/// checked first.
pub(crate) fn initial_state<R: Reference + ?Sized>(
    plant: &Robot,
    reference: &R,
    options: &SimOptions,
) -> Result<State> {
    options.validate()?;
    let x = options
        .initial
        .unwrap_or_else(|| State::at_rest(reference.sample(0.0).q));
    plant.check_pose("initial.q", &x.q)?;
    Ok(x)
}

/// [`simulate`] on any [`Plant`], which starts in the state it is in
/// (`options.initial` is not used). The log, the summary and the errors
/// are those of [`simulate`]; the plant's pair tensions are those its
/// [`Plant::advance`] reports.
pub fn simulate_plant<P: Plant, R: Reference + ?Sized>(
    plant: &mut P,
    reference: &R,
    controller: &CascadePd,
    options: &SimOptions,
    mut progress: Option<&mut dyn FnMut(f64)>,
) -> Result<SimResult> {
    crate::math::simd::dispatch! {{
    let mut run = RunState::new(plant.state()?, reference, controller, options)?;
    let (dt, substeps) = (options.dt, options.substeps);
    let steps = run.book.steps;
    let stride = steps.div_ceil(100);
    while let Some(t) = run.book.next_step()? {
        let book = &mut run.book;
        let out = tick_plant(plant, &mut run.control, t, dt, substeps, |ts, tension, seg| {
            book.observe(ts, tension, seg)
        })?;
        run.book.end_step(&out, controller.model())?;
        let k = run.book.k;
        if let Some(p) = progress.as_mut() {
            if k % stride == 0 && k < steps {
                p(k as f64 / steps as f64);
            }
        }
    }
    if let Some(p) = progress.as_mut() {
        p(1.0);
    }
    Ok(run.book.finish())
    }}
}

/// One run of [`simulate_plant`] under way: its control loop and its
/// bookkeeping ([`Book`]), apart so that a plant can be advanced between
/// the two. The lane driver ([`crate::batch::lanes`]) holds one per lane.
pub(crate) struct RunState<'a, R: Reference + ?Sized> {
    /// The controller at its control period on the run's reference.
    pub control: ControlLoop<'a, R>,
    /// Everything else the run keeps.
    pub book: Book,
}

impl<'a, R: Reference + ?Sized> RunState<'a, R> {
    /// A run from plant state `x`. Errors: bad options, a bad reference
    /// duration, a log over the limit.
    pub fn new(
        x: State,
        reference: &'a R,
        controller: &'a CascadePd,
        options: &SimOptions,
    ) -> Result<Self> {
        options.validate()?;
        let duration = check_non_negative("reference.duration", reference.duration())?;
        let dt = options.dt;
        let steps = step_count(duration, dt)?;
        if options.keep_log {
            crate::limits::check_log("dt", dt, steps, Log::ROW_BYTES)?;
        }
        let control = ControlLoop::new(controller, reference, dt)?;
        let n_seg = reference.segments().max(1);
        Ok(RunState {
            control,
            book: Book {
                options: *options,
                steps,
                k: 0,
                t: 0.0,
                x,
                log: options.keep_log.then(|| Log::with_capacity(steps)),
                acc: vec![Acc::default(); n_seg],
                slack: SlackTracker::new(options.slack_threshold),
                bad_segment: None,
                poller: crate::interrupt::Poller::default(),
            },
        })
    }
}

/// The running figures, slack record and log of one run, step by step.
pub(crate) struct Book {
    options: SimOptions,
    /// Control steps of the run.
    pub steps: usize,
    /// Control steps done.
    pub k: usize,
    /// End of the last step done, s.
    t: f64,
    /// Plant state now.
    pub x: State,
    log: Option<Log>,
    acc: Vec<Acc>,
    slack: SlackTracker,
    bad_segment: Option<usize>,
    poller: crate::interrupt::Poller,
}

impl Book {
    /// Control period, s.
    #[inline]
    pub fn dt(&self) -> f64 {
        self.options.dt
    }

    /// RK4 substeps per control period.
    #[inline]
    pub fn substeps(&self) -> usize {
        self.options.substeps
    }

    /// The start time of the next control step, or `None` when the run is
    /// over (every step done, or stopped on slack). Polls the interrupt hook.
    #[inline]
    pub fn next_step(&mut self) -> Result<Option<f64>> {
        let stopped = self.options.on_slack == OnSlack::Stop && self.slack.first.is_some();
        if self.k == self.steps || stopped {
            return Ok(None);
        }
        self.poller.tick(self.options.substeps, "simulate")?;
        Ok(Some(self.k as f64 * self.options.dt))
    }

    /// Records the pair tensions at one substep start `ts` (s) of segment `seg`.
    #[inline]
    pub fn observe(&mut self, ts: f64, tension: &Vector4<f64>, seg: usize) {
        let Some(a) = self.acc.get_mut(seg) else {
            self.bad_segment = Some(seg);
            return;
        };
        a.min_t = a.min_t.min(tension.min());
        a.max_t = a.max_t.max(tension.max());
        if self.slack.observe(ts, tension, seg) {
            a.slack_substeps += 1;
        }
    }

    /// Closes the step `out` of [`tick_plant`]: its figures, its log row,
    /// the new state, which must lie inside the frame of `model`.
    #[inline]
    pub fn end_step(&mut self, out: &Tick, model: &Robot) -> Result<()> {
        let t = self.k as f64 * self.options.dt;
        if let Some(seg) = self.bad_segment {
            return Err(Error::invalid(
                "reference.segment",
                seg,
                format!(
                    "the sample at t = {t} s names a segment beyond the reference's {}",
                    self.acc.len()
                ),
            ));
        }
        self.acc[out.control.reference.segment].step(&self.x, &out.control.reference);
        if let Some(log) = self.log.as_mut() {
            log.push(t, &self.x, out);
        }
        self.x = out.next;
        self.k += 1;
        self.t = self.k as f64 * self.options.dt;
        model.check_inside(self.t, &self.x.q)
    }

    /// The result of the run so far.
    pub fn finish(self) -> SimResult {
        let (dt, substeps) = (self.options.dt, self.options.substeps);
        let (intervals, first) = self.slack.finish(self.t);
        let mut overall = Acc::default();
        let segments = self
            .acc
            .iter()
            .enumerate()
            .map(|(s, a)| {
                overall.merge(a);
                let own = intervals
                    .iter()
                    .filter(|iv| iv.segment == s)
                    .copied()
                    .collect();
                a.finish(dt, substeps, own)
            })
            .collect();
        let summary = Summary {
            overall: overall.finish(dt, substeps, intervals),
            segments,
            stopped: if self.options.on_slack == OnSlack::Stop {
                first
            } else {
                None
            },
            dt,
            substeps,
            slack_threshold: self.options.slack_threshold,
        };
        SimResult {
            summary,
            log: self.log,
            final_state: self.x,
            final_time: self.t,
            elastic: None,
        }
    }
}

/// Small analytic references for tests.
#[cfg(test)]
pub(crate) mod testing {
    use nalgebra::Vector4;

    use crate::control::{CascadePd, Gains};
    use crate::reference::{RefSample, Reference};
    use crate::{Damping, Feedforward, MassModel, Payload, Robot};

    /// The paper robot's controller with the gains of eq (26) (260 rad/s, 72 deg).
    pub fn pd(ff: Feedforward, damping: Damping, mass: MassModel) -> CascadePd {
        let robot = Robot::paper();
        let gains = Gains::tuned(&robot, 260.0, 72.0).unwrap();
        CascadePd::with_gains(&robot, gains, ff, damping, mass).unwrap()
    }

    /// `Q*(t) = q0 + amp (1 - cos(w t)) / 2`: starts at rest on `q0`.
    pub struct Wave {
        pub q0: Vector4<f64>,
        pub amp: Vector4<f64>,
        pub w: f64,
        pub duration: f64,
        pub payload: Payload,
    }

    impl Wave {
        /// One period of 1 s through much of the workspace, peak accelerations
        /// of about 4 m/s^2 and 6 rad/s^2.
        pub fn demo(payload: Payload) -> Self {
            Wave {
                q0: Vector4::new(0.6, 0.6, 0.5, 0.0),
                amp: Vector4::new(0.2, -0.15, 0.2, 0.3),
                w: std::f64::consts::TAU,
                duration: 1.0,
                payload,
            }
        }
    }

    impl Reference for Wave {
        fn duration(&self) -> f64 {
            self.duration
        }

        fn sample(&self, t: f64) -> RefSample {
            let (s, c) = (self.w * t.clamp(0.0, self.duration)).sin_cos();
            RefSample {
                q: self.q0 + self.amp * (0.5 * (1.0 - c)),
                qd: self.amp * (0.5 * self.w * s),
                qdd: self.amp * (0.5 * self.w * self.w * c),
                payload: self.payload,
                segment: 0,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testing::{pd, Wave};
    use super::*;
    use crate::{Damping, Feedforward, MassModel, Payload, SampledReference};
    use nalgebra::Vector4;

    fn opts(dt: f64) -> SimOptions {
        SimOptions {
            dt,
            ..Default::default()
        }
    }

    #[test]
    fn exact_inverse_dynamics_error_shrinks_with_dt() {
        // Feedforward full, damping error, mass known: the controller is the
        // plant's inverse dynamics at the reference, and the plant starts on
        // the reference, so what error remains comes from the zero-order hold
        // (and the integration).
        let robot = Robot::paper();
        let wave = Wave::demo(Payload::point(0.1));
        let c = pd(Feedforward::Full, Damping::Error, MassModel::Known);
        let err: Vec<f64> = [2e-3, 1e-3, 5e-4]
            .iter()
            .map(|&dt| {
                simulate(&robot, &wave, &c, &opts(dt), None)
                    .unwrap()
                    .summary
                    .overall
                    .max_error_3d
            })
            .collect();
        // The paper's feedforward leaves a far larger error at 1 ms.
        let paper = simulate(
            &robot,
            &wave,
            &pd(Feedforward::Paper, Damping::Measured, MassModel::Known),
            &opts(1e-3),
            None,
        )
        .unwrap()
        .summary
        .overall
        .max_error_3d;
        eprintln!("exact inverse dynamics: max 3D error {err:?} for dt 2, 1, 0.5 ms; paper feedforward {paper:e}");
        assert!(err[1] < 0.1 * paper, "{err:?} vs {paper}");
        for w in err.windows(2) {
            let ratio = w[0] / w[1];
            assert!((1.8..2.2).contains(&ratio), "errors {err:?}: ratio {ratio}");
        }
    }

    fn sampled(dt: f64, n: usize, f: impl Fn(f64) -> RefSample) -> SampledReference {
        SampledReference::new(dt, (0..n).map(|k| f(k as f64 * dt)).collect()).unwrap()
    }

    const CENTRE: Vector4<f64> = Vector4::new(0.6, 0.6, 0.6, 0.0);

    /// Hold 0.1 s, fall with Z acceleration -1.5 g for 50 ms, brake at +1.5 g
    /// for 50 ms, hold 0.1 s; one segment each.
    fn drop_reference() -> SampledReference {
        let a = 1.5 * 9.81;
        sampled(1e-3, 301, |t| {
            let (z, zd, zdd, segment) = if t < 0.1 - 1e-12 {
                (0.0, 0.0, 0.0, 0)
            } else if t < 0.15 - 1e-12 {
                let s = t - 0.1;
                (-0.5 * a * s * s, -a * s, -a, 1)
            } else if t < 0.2 - 1e-12 {
                let s = 0.2 - t;
                (-a * 0.05 * 0.05 + 0.5 * a * s * s, -a * s, a, 2)
            } else {
                (-a * 0.05 * 0.05, 0.0, 0.0, 3)
            };
            RefSample {
                q: CENTRE + Vector4::new(0.0, 0.0, z, 0.0),
                qd: Vector4::new(0.0, 0.0, zd, 0.0),
                qdd: Vector4::new(0.0, 0.0, zdd, 0.0),
                payload: Payload::NONE,
                segment,
            }
        })
    }

    #[test]
    fn slack_is_flagged_and_the_run_goes_on() {
        let robot = Robot::paper();
        let c = pd(Feedforward::Full, Damping::Measured, MassModel::Known);
        let run = simulate(&robot, &drop_reference(), &c, &opts(1e-3), None).unwrap();
        let s = &run.summary;
        assert_eq!(run.log.as_ref().unwrap().len(), 301);
        assert!(s.stopped.is_none());
        let iv = &s.overall.slack_intervals;
        // By symmetry every pair goes slack, once, while the reference falls faster than g.
        assert_eq!(iv.len(), 4, "{iv:?}");
        for (i, v) in iv.iter().enumerate() {
            assert_eq!(v.pair, i);
            assert_eq!(v.segment, 1);
            assert!((0.1..=0.102).contains(&v.start), "{v:?}");
            assert!((0.145..=0.16).contains(&v.end), "{v:?}");
            assert!(v.min_tension < 0.0);
        }
        assert_eq!(s.segments[1].slack_intervals.len(), 4);
        assert!(
            (s.segments[1].slack_time - 0.05).abs() < 3e-3,
            "{}",
            s.segments[1].slack_time
        );
        assert!(s.segments[1].min_tension.unwrap() < 0.0);
        assert!((s.segments[1].min_ref_accel_z.unwrap() + 1.5 * 9.81).abs() < 1e-9);
        for k in [0, 3] {
            assert_eq!(s.segments[k].slack_time, 0.0);
            assert!(s.segments[k].min_tension.unwrap() > 0.0);
        }
        assert_eq!(
            s.overall.slack_time,
            s.segments.iter().map(|g| g.slack_time).sum::<f64>()
        );
        // The log shows the same: negative tensions in the fall.
        let log = run.log.unwrap();
        let row = 120;
        assert!(log.tension[4 * row..4 * row + 4].iter().all(|&t| t < 0.0));
        assert_eq!(log.segment[row], 1);
    }

    #[test]
    fn slack_stops_the_run() {
        let robot = Robot::paper();
        let c = pd(Feedforward::Full, Damping::Measured, MassModel::Known);
        let o = SimOptions {
            on_slack: OnSlack::Stop,
            ..opts(1e-3)
        };
        let run = simulate(&robot, &drop_reference(), &c, &o, None).unwrap();
        let stop = run.summary.stopped.expect("the run must stop");
        assert!((0.1..=0.102).contains(&stop.time), "{stop:?}");
        assert_eq!(stop.segment, 1);
        assert!(stop.tension <= 0.0 && stop.pair < 4);
        assert!(run.final_time <= stop.time + 1e-3 + 1e-12);
        assert_eq!(run.log.unwrap().len(), run.summary.overall.steps);
        assert!(run.summary.overall.steps < 110);
    }

    #[test]
    fn tension_threshold_counts_as_slack() {
        // At rest in the centre every pair holds 4.394 N: below a 5 N minimum.
        let robot = Robot::paper();
        let hold = sampled(1e-3, 51, |_| RefSample {
            q: CENTRE,
            ..Default::default()
        });
        let c = pd(Feedforward::Paper, Damping::Measured, MassModel::Known);
        let o = SimOptions {
            slack_threshold: 5.0,
            substeps: 3,
            ..opts(1e-3)
        };
        let s = simulate(&robot, &hold, &c, &o, None).unwrap().summary;
        assert_eq!(s.overall.slack_intervals.len(), 4);
        for v in &s.overall.slack_intervals {
            assert_eq!(v.start, 0.0);
            assert!((v.end - 0.051).abs() < 1e-12, "{v:?}");
            assert!((v.min_tension - 4.394).abs() < 1e-3);
        }
        assert!((s.overall.slack_time - 0.051).abs() < 1e-12);
        let relaxed = simulate(&robot, &hold, &c, &opts(1e-3), None)
            .unwrap()
            .summary;
        assert!(relaxed.overall.slack_intervals.is_empty());
        assert_eq!(relaxed.overall.slack_time, 0.0);
    }

    #[test]
    fn payload_follows_the_reference() {
        // Hold the centre; a 0.2 kg object rides in segment 1 only.
        let robot = Robot::paper();
        let carried = Payload::point(0.2);
        let reference = sampled(1e-3, 700, |t| {
            let segment = if t < 0.2 - 1e-12 {
                0
            } else if t < 0.5 - 1e-12 {
                1
            } else {
                2
            };
            RefSample {
                q: CENTRE,
                payload: if segment == 1 { carried } else { Payload::NONE },
                segment,
                ..Default::default()
            }
        });
        let nominal = pd(Feedforward::Paper, Damping::Measured, MassModel::Nominal);
        let run = simulate(&robot, &reference, &nominal, &opts(1e-3), None).unwrap();
        let log = run.log.unwrap();
        for (k, s) in reference.samples().iter().enumerate() {
            assert_eq!(log.payload[k], s.payload.mass);
            assert_eq!(log.segment[k], s.segment);
        }
        let seg = &run.summary.segments;
        assert_eq!(
            seg.iter().map(|s| s.steps).collect::<Vec<_>>(),
            [200, 300, 200]
        );
        assert!(seg[0].max_error_3d < 1e-12, "{}", seg[0].max_error_3d);
        // A nominal-mass controller lets the plant sag under the payload until
        // the PD takes the weight: dq = -(r / Kp) A^-T (tau_hold(m + 0.2) - tau_hold(m)).
        let dtau = robot.holding_torques(&CENTRE, carried).unwrap()
            - robot.holding_torques(&CENTRE, Payload::NONE).unwrap();
        let r = robot.drum_radius()[0];
        let kp = nominal.gains().kp[0];
        let at_inv = robot
            .structure_matrix(&CENTRE)
            .transpose()
            .try_inverse()
            .unwrap();
        let dq = -(at_inv * dtau) * (r / kp);
        let last = 499;
        let ez = log.q[4 * last + 2] - CENTRE.z;
        assert!(dq.z < -1e-4, "{dq:?}");
        assert!(
            (ez - dq.z).abs() < 0.01 * dq.z.abs(),
            "sag {ez:e}, predicted {:e}",
            dq.z
        );
        // A known-mass controller holds the pose exactly (statics is exact under the hold).
        let known = pd(Feedforward::Paper, Damping::Measured, MassModel::Known);
        let s = simulate(&robot, &reference, &known, &opts(1e-3), None)
            .unwrap()
            .summary;
        assert!(s.overall.max_error_3d < 1e-12, "{}", s.overall.max_error_3d);
        assert!(s.segments[1].min_tension.unwrap() > s.segments[0].max_tension.unwrap() + 0.5);
    }

    #[test]
    fn options_serde_form_names_the_user_options_only() {
        // Missing keys take the defaults; the fields the caller sets
        // (initial state, log) are not part of the serde form.
        let o: SimOptions = serde_json::from_str(r#"{"dt": 0.002, "on_slack": "stop"}"#).unwrap();
        assert_eq!(
            o,
            SimOptions {
                dt: 0.002,
                on_slack: OnSlack::Stop,
                ..SimOptions::default()
            }
        );
        assert!(o.keep_log && o.initial.is_none());
        let json = serde_json::to_value(SimOptions::default()).unwrap();
        let mut keys: Vec<&String> = json.as_object().unwrap().keys().collect();
        keys.sort();
        assert_eq!(keys, ["dt", "on_slack", "slack_threshold", "substeps"]);
        for bad in [
            r#"{"keep_log": false}"#,
            r#"{"tension_min": 1.0}"#,
            r#"{"on_slack": "Stop"}"#,
        ] {
            assert!(serde_json::from_str::<SimOptions>(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn bad_options_are_named() {
        let robot = Robot::paper();
        let wave = Wave::demo(Payload::NONE);
        let c = pd(Feedforward::Paper, Damping::Measured, MassModel::Known);
        let run = |o: SimOptions| simulate(&robot, &wave, &c, &o, None).unwrap_err();
        let field = |e: Error| match e {
            Error::NonPositive { field, .. }
            | Error::NonFinite { field, .. }
            | Error::Negative { field, .. }
            | Error::InvalidArgument { field, .. }
            | Error::OutsideFrame { field, .. } => field,
            other => panic!("unexpected {other:?}"),
        };
        assert!(matches!(run(opts(0.0)), Error::NonPositive { .. }));
        assert_eq!(field(run(opts(-1e-3))), "dt");
        assert!(matches!(run(opts(f64::NAN)), Error::NonFinite { ref field, .. } if field == "dt"));
        let o = SimOptions::default();
        assert!(matches!(
            run(SimOptions { substeps: 0, ..o }),
            Error::InvalidArgument { ref field, .. } if field == "substeps"
        ));
        assert!(matches!(
            run(SimOptions {
                slack_threshold: -1.0,
                ..o
            }),
            Error::Negative { .. }
        ));
        assert_eq!(
            field(run(SimOptions {
                slack_threshold: f64::NAN,
                ..o
            })),
            "slack_threshold"
        );
        let mut x = State::at_rest(CENTRE);
        x.qd[3] = f64::INFINITY;
        assert_eq!(
            field(run(SimOptions {
                initial: Some(x),
                ..o
            })),
            "initial.qd[3]"
        );
        let outside = State::at_rest(Vector4::new(0.6, 0.6, 1.5, 0.0));
        assert_eq!(
            field(run(SimOptions {
                initial: Some(outside),
                ..o
            })),
            "initial.q"
        );
    }

    /// A plant that delegates to the rigid one and counts the calls.
    struct Counting<'a> {
        inner: RigidPlant<'a>,
        advances: usize,
        observed: usize,
    }

    impl Plant for Counting<'_> {
        fn state(&self) -> Result<State> {
            self.inner.state()
        }
        fn drums(&self) -> Result<(Vector4<f64>, Vector4<f64>)> {
            self.inner.drums()
        }
        fn advance<F: FnMut(usize, &Vector4<f64>)>(
            &mut self,
            tau: &Vector4<f64>,
            payload: Payload,
            dt: f64,
            substeps: usize,
            mut observe: F,
        ) -> Result<()> {
            self.advances += 1;
            let seen = &mut self.observed;
            self.inner.advance(tau, payload, dt, substeps, |j, t| {
                *seen += 1;
                observe(j, t)
            })
        }
    }

    #[test]
    fn any_plant_runs_the_same_loop() {
        let robot = Robot::paper();
        let wave = Wave::demo(Payload::point(0.1));
        let c = pd(Feedforward::Paper, Damping::Measured, MassModel::Known);
        let o = SimOptions {
            substeps: 3,
            ..opts(1e-3)
        };
        let rigid = simulate(&robot, &wave, &c, &o, None).unwrap();
        let mut plant = Counting {
            inner: RigidPlant::new(&robot, State::at_rest(wave.sample(0.0).q)),
            advances: 0,
            observed: 0,
        };
        let other = simulate_plant(&mut plant, &wave, &c, &o, None).unwrap();
        assert_eq!(other, rigid);
        assert_eq!(plant.advances, 1001);
        assert_eq!(plant.observed, 3 * 1001);
        // A plant whose state turns non-finite is an error naming the time.
        struct Broken;
        impl Plant for Broken {
            fn state(&self) -> Result<State> {
                Ok(State::at_rest(Vector4::new(f64::NAN, 0.6, 0.6, 0.0)))
            }
            fn drums(&self) -> Result<(Vector4<f64>, Vector4<f64>)> {
                Ok((Vector4::zeros(), Vector4::zeros()))
            }
            fn advance<F: FnMut(usize, &Vector4<f64>)>(
                &mut self,
                _: &Vector4<f64>,
                _: Payload,
                _: f64,
                _: usize,
                _: F,
            ) -> Result<()> {
                Ok(())
            }
        }
        assert!(matches!(
            simulate_plant(&mut Broken, &wave, &c, &o, None),
            Err(Error::NonFinite { ref field, .. }) if field == "plant state at t = 0.001 s"
        ));
    }

    #[test]
    fn step_count_survives_rounding() {
        // (k * 0.7 ms) / 0.7 ms rounds below k for k = 100000002.
        for k in [0usize, 1, 1000, 100_000_002, 100_000_009] {
            assert_eq!(step_count(k as f64 * 7e-4, 7e-4).unwrap(), k + 1);
        }
    }

    #[test]
    fn segment_beyond_the_reference_is_an_error() {
        // A reference whose samples name segment 2 while it has 1 (a
        // SampledReference refuses such indices itself).
        struct Beyond(SampledReference);
        impl Reference for Beyond {
            fn duration(&self) -> f64 {
                self.0.duration()
            }
            fn sample(&self, t: f64) -> RefSample {
                RefSample {
                    segment: if t < 4e-3 { 2 } else { 0 },
                    ..self.0.sample(t)
                }
            }
        }
        let robot = Robot::paper();
        let bad = Beyond(sampled(1e-3, 10, |_| RefSample {
            q: CENTRE,
            ..Default::default()
        }));
        let c = pd(Feedforward::Paper, Damping::Measured, MassModel::Known);
        assert!(matches!(
            simulate(&robot, &bad, &c, &opts(1e-3), None),
            Err(Error::InvalidArgument { ref field, .. }) if field == "reference.segment"
        ));
    }

    #[test]
    fn progress_log_and_determinism() {
        let robot = Robot::paper();
        let wave = Wave::demo(Payload::point(0.05));
        let c = pd(Feedforward::Paper, Damping::Measured, MassModel::Known);
        let mut seen = Vec::new();
        let mut record = |f: f64| seen.push(f);
        let full = simulate(&robot, &wave, &c, &opts(1e-3), Some(&mut record)).unwrap();
        assert!(
            seen.len() <= 101 && seen.len() >= 50,
            "{} calls",
            seen.len()
        );
        assert!(seen.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(*seen.last().unwrap(), 1.0);
        let log = full.log.as_ref().unwrap();
        assert_eq!(log.len(), 1001);
        assert_eq!(log.q.len(), 4 * 1001);
        assert_eq!(
            log.tau,
            log.tau_ff
                .iter()
                .zip(&log.tau_fb)
                .map(|(a, b)| a + b)
                .collect::<Vec<_>>()
        );
        let no_log = simulate(
            &robot,
            &wave,
            &c,
            &SimOptions {
                keep_log: false,
                ..opts(1e-3)
            },
            None,
        )
        .unwrap();
        assert!(no_log.log.is_none());
        assert_eq!(no_log.summary, full.summary);
        assert_eq!(no_log.final_state, full.final_state);
        assert!((full.final_time - 1.001).abs() < 1e-12);
        let json: serde_json::Value = serde_json::to_value(&full.summary).unwrap();
        assert_eq!(json["overall"]["steps"], 1001);
        assert_eq!(json["segments"].as_array().unwrap().len(), 1);
        assert_eq!(
            json["overall"]["max_error_3d"],
            full.summary.overall.max_error_3d
        );
        assert!(json["stopped"].is_null());
    }

    #[test]
    fn substeps_converge_at_fourth_order() {
        // Per control period the torque is held, so the substeps integrate a
        // smooth ODE: the final-state difference to a fine run falls ~16x per halving.
        let robot = Robot::paper();
        let wave = Wave {
            duration: 0.3,
            ..Wave::demo(Payload::point(0.1))
        };
        let c = pd(Feedforward::Paper, Damping::Measured, MassModel::Known);
        // dt = 10 ms so that the integration error stands above rounding.
        let end = |n: usize| {
            let o = SimOptions {
                dt: 1e-2,
                substeps: n,
                ..Default::default()
            };
            simulate(&robot, &wave, &c, &o, None)
                .unwrap()
                .final_state
                .to_vector()
        };
        let fine = end(64);
        let d: Vec<f64> = [1, 2, 4].iter().map(|&n| (end(n) - fine).amax()).collect();
        for w in d.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (12.0..20.0).contains(&ratio),
                "differences {d:?}: ratio {ratio}"
            );
        }
    }
}
