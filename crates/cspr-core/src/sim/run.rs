//! A whole run: the step count, the start state and the closed loop.

use super::book::Book;
use super::log::{Log, SimResult};
use super::options::SimOptions;
use super::period::tick_plant;
use crate::control::{CascadePd, ControlLoop};
use crate::error::{check_non_negative, Result};
use crate::integrate::State;
use crate::model::robot::Robot;
use crate::plant::{Plant, RigidPlant};
use crate::reference::Reference;

/// Number of control steps [`simulate`] runs on a reference of `duration`
/// (s): one per control instant `k dt` in `[0, duration]`, so a
/// [`crate::SampledReference`] of `n` samples at `dt` gives `n` rows.
///
/// Errors: [`Error::TooLarge`](crate::error::Error::TooLarge) above [`crate::limits::MAX_STEPS`] steps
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
/// [`Reference::segments`], and any error of [`tick`](crate::sim::tick).
///
/// ```
/// use cspr_core::model::PoseVector;
/// use cspr_core::{control::CascadePd, sim, ControllerConfig, RefSample, Robot, SampledReference};
/// let robot = Robot::paper();
/// let hold = RefSample { q: PoseVector::new(0.6, 0.6, 0.6, 0.0), ..Default::default() };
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
            book: Book::new(x, options, steps, n_seg),
        })
    }
}
