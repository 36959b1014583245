//! The batch driver: four runs of a batch at once, one per lane of
//! [`F64x4`], each lane refilled with the next run when its run ends.
//!
//! Per control step, each lane's run does its scalar part on its own: the
//! interrupt poll, the control loop's checks and reference sample
//! (`ControlLoop::due`) and, after the plant step, its figures, slack
//! record and log (`sim::Book`), exactly as [`crate::sim::simulate`] does.
//! The drum measurement, the controller step
//! ([`crate::control::CascadePd::compute`], at [`F64x4`]: each lane with
//! its own controller, model and reference sample) and the plant step,
//! the RK4 substeps of the rigid dynamics (`Robot::rk4_in` at [`F64x4`]),
//! run on the four lanes at once, each lane with its own state, torques,
//! payload, step size and number of substeps. A lane whose controller
//! step fails, or whose controller has a geometry other than the plant's,
//! takes the scalar step (the same code at `f64`), which gives the failed
//! lane's error. A lane whose run fails, stops on slack or ends leaves;
//! the others are not disturbed, since every lane operation reads only
//! its own lane. Each run's outcome is therefore the one
//! [`crate::sim::simulate`] gives it, bit for bit, whatever runs share its
//! lanes.

use std::cell::OnceCell;

use nalgebra::SVector;
use num_traits::{One, Zero};

use super::run::{Outcome, Prepared, RunReference};
use crate::control::cascade_lanes::{step_lanes, Cascade, StepInput};
use crate::control::ControlOutput;
use crate::error::{Error, Result};
use crate::integrate::{Rk4, State};
use crate::math::{F64x4, Lane, Mask4};
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PoseVector, StateVector};
use crate::reference::RefSample;
use crate::sim::{check_plant_state, initial_state, RunState, SimResult, Tick};

/// Chunks of a batch per thread, for balance.
const CHUNKS_PER_THREAD: usize = 4;

/// Runs per chunk of a batch of `runs` runs on `threads` threads: about
/// [`CHUNKS_PER_THREAD`] chunks per thread (for balance), at least one
/// lane-full.
pub(crate) fn chunk_len(runs: usize, threads: usize) -> usize {
    runs.div_ceil(CHUNKS_PER_THREAD * threads.max(1))
        .max(F64x4::LANES)
}

/// A run in a lane.
struct InLane<'j, 'a> {
    /// Its position in the chunk.
    index: usize,
    run: RunState<'j, RunReference<'a>>,
}

/// The control step a lane's run has begun.
#[derive(Clone, Copy)]
struct Begun {
    t: f64,
    dt: f64,
    substeps: usize,
    out: ControlOutput,
    alpha: PairVector,
}

/// The control step of `run` begun at `t` with controller output `out`
/// and measured drum angles `alpha`.
#[inline(always)]
fn begin(
    run: &RunState<'_, RunReference<'_>>,
    t: f64,
    out: ControlOutput,
    alpha: PairVector,
) -> Begun {
    Begun {
        t,
        dt: run.book.dt(),
        substeps: run.book.substeps(),
        out,
        alpha,
    }
}

/// Runs the `n` runs `prepare(i)` four at a time and returns their
/// outcomes in order, each passed through `settle`. A run not started when
/// `cancelled()` turns true is `None`. `log_share` is each run's log limit.
pub(crate) fn simulate_lanes<'a>(
    robot: &Robot,
    n: usize,
    prepare: impl Fn(usize) -> Result<Prepared<'a>>,
    log_share: usize,
    cancelled: &dyn Fn() -> bool,
    settle: &dyn Fn(Result<SimResult>) -> Outcome,
) -> Vec<Outcome> {
    crate::math::simd::dispatch! {{
    let jobs: Vec<OnceCell<Prepared<'a>>> = (0..n).map(|_| OnceCell::new()).collect();
    let mut out: Vec<Outcome> = (0..n).map(|_| None).collect();
    let mut lanes: [Option<InLane<'_, 'a>>; F64x4::LANES] = [None, None, None, None];
    let mut next = 0;
    let mut state = StateVector::<F64x4>::zeros();
    // The controllers of the lanes, and which of them share the plant's
    // geometry (those step in the lanes; see `control::cascade_lanes`).
    let mut params = Cascade::<F64x4>::default();
    let mut shared = [false; F64x4::LANES];
    let mut inputs = StepInput::<F64x4>::default();
    loop {
        // 1. Each lane begins the next control step of its run, or takes
        //    the next run of the chunk when its run is over.
        let mut starts: [Option<f64>; F64x4::LANES] = [None; F64x4::LANES];
        for (l, slot) in lanes.iter_mut().enumerate() {
            loop {
                if slot.is_none() {
                    if next == n {
                        break;
                    }
                    let i = next;
                    next += 1;
                    if cancelled() {
                        continue;
                    }
                    match start(robot, &jobs[i], || prepare(i), log_share) {
                        Ok(run) => {
                            let x = run.book.x.to_vector();
                            for (s, v) in state.iter_mut().zip(x.iter()) {
                                s.set_lane(l, *v);
                            }
                            let controller = run.control.controller();
                            params.set_lane(l, &Cascade::of(controller));
                            shared[l] = Cascade::matches(controller.model(), robot);
                            *slot = Some(InLane { index: i, run });
                        }
                        Err(e) => {
                            out[i] = settle(Err(e));
                            continue;
                        }
                    }
                }
                let lane = slot.as_mut().expect("filled above");
                match lane.run.book.next_step() {
                    Ok(Some(t)) => {
                        starts[l] = Some(t);
                        break;
                    }
                    Ok(None) => {
                        let lane = slot.take().expect("filled above");
                        out[lane.index] = settle(Ok(lane.run.book.finish()));
                    }
                    Err(e) => {
                        out[slot.take().expect("filled above").index] = settle(Err(e));
                    }
                }
            }
        }
        // The drums of the four lanes at once (as `RigidPlant::drums`),
        // then the controllers: each lane's checks and reference sample,
        // and the controller step of the four lanes at once.
        let (alpha, alpha_d) = lane_drums(robot, &state);
        let mut begun: [Option<Begun>; F64x4::LANES] = [None; F64x4::LANES];
        let mut due: [Option<(RefSample, u64)>; F64x4::LANES] = [None; F64x4::LANES];
        for (l, slot) in lanes.iter_mut().enumerate() {
            let (Some(t), Some(lane)) = (starts[l], slot.as_mut()) else {
                continue;
            };
            let (a, ad) = (lane_of(&alpha, l), lane_of(&alpha_d, l));
            match lane.run.control.due(t, &a, &ad) {
                Ok(Some((r, next))) => {
                    if shared[l] {
                        inputs.set_lane(l, &StepInput::of(&r, &a, &ad));
                    }
                    due[l] = Some((r, next));
                }
                Ok(None) => begun[l] = Some(begin(&lane.run, t, *lane.run.control.held(), a)),
                Err(e) => out[slot.take().expect("matched Some").index] = settle(Err(e)),
            }
        }
        let stepped = (0..F64x4::LANES)
            .any(|l| shared[l] && due[l].is_some())
            .then(|| step_lanes(robot, &params, &inputs));
        for (l, slot) in lanes.iter_mut().enumerate() {
            let (Some((r, next)), Some(lane)) = (due[l], slot.as_mut()) else {
                continue;
            };
            let (a, ad) = (lane_of(&alpha, l), lane_of(&alpha_d, l));
            // A lane whose step failed, or whose controller has a geometry
            // of its own, takes the scalar step: the same step at `f64`,
            // which gives the failed lane's error.
            let computed = match &stepped {
                Some(s) if shared[l] && !s.failed.get(l) => Ok(s.lane(l, &r)),
                _ => lane.run.control.controller().compute(&r, &a, &ad),
            };
            match computed {
                Ok(o) => {
                    lane.run.control.hold(next, o);
                    begun[l] = Some(begin(&lane.run, starts[l].expect("due"), o, a));
                }
                Err(e) => out[slot.take().expect("matched Some").index] = settle(Err(e)),
            }
        }
        if begun.iter().all(Option::is_none) {
            break;
        }
        // 2. The plant step, the four lanes at once.
        let mut tau = PairVector::<F64x4>::zeros();
        let (mut mass, mut inertia_z, mut h) = (F64x4::zero(), F64x4::zero(), F64x4::one());
        let mut substeps = 0;
        for (l, b) in begun.iter().enumerate() {
            if let Some(b) = b {
                for (v, &w) in tau.iter_mut().zip(b.out.tau.iter()) {
                    v.set_lane(l, w);
                }
                mass.set_lane(l, b.out.reference.payload.mass);
                inertia_z.set_lane(l, b.out.reference.payload.inertia_z);
                h.set_lane(l, b.dt / b.substeps as f64);
                substeps = substeps.max(b.substeps);
            }
        }
        let mut min_tension = [PairVector::repeat(f64::INFINITY); F64x4::LANES];
        let mut failed: [Option<Error>; F64x4::LANES] = [None, None, None, None];
        for j in 0..substeps {
            let advancing =
                Mask4::from_bools(std::array::from_fn(|l| begun[l].is_some_and(|b| j < b.substeps) && failed[l].is_none()));
            let step = lane_step(robot, &state, &tau, mass, inertia_z, h);
            for l in (0..F64x4::LANES).filter(|&l| advancing.get(l)) {
                let (Some(b), Some(lane)) = (&begun[l], &mut lanes[l]) else {
                    continue;
                };
                if step.failed.get(l) {
                    failed[l] = Some(robot.accel_error(&lane_of(&step.failed_at, l)));
                    continue;
                }
                let tension = lane_of(&step.tension, l);
                let ts = b.t + j as f64 * h.lane(l);
                lane.run.book.observe(ts, &tension, b.out.reference.segment);
                min_tension[l] = min_tension[l].inf(&tension);
            }
            let keep = advancing & !step.failed;
            state = state.zip_map(&step.next, |old, new| F64x4::select(keep, new, old));
        }
        // 3. Each lane ends its control step.
        for (l, slot) in lanes.iter_mut().enumerate() {
            let (Some(b), Some(lane)) = (&begun[l], slot.as_mut()) else {
                continue;
            };
            let ended = match failed[l].take() {
                Some(e) => Err(e),
                None => {
                    let x = StateVector::from_fn(|r, _| state[r].lane(l));
                    let tick = Tick {
                        control: b.out,
                        alpha: b.alpha,
                        next: State::from_vector(&x),
                        min_tension: min_tension[l],
                    };
                    check_plant_state(&tick.next, b.t + b.dt).and_then(|()| {
                        let model = lane.run.control.controller().model();
                        lane.run.book.end_step(&tick, model)
                    })
                }
            };
            if let Err(e) = ended {
                out[slot.take().expect("matched Some").index] = settle(Err(e));
            }
        }
    }
    out
    }}
}

/// [`Robot::rk4_in`] on four lanes, compiled for the instruction-set
/// level in use ([`crate::math::simd`]): AVX2 (one instruction per lane
/// operation) at x86-64-v3, SSE2 (two) at the baseline. Each copy is a
/// function of its own with the whole step inlined in it.
#[inline]
fn lane_step(
    robot: &Robot,
    x: &StateVector<F64x4>,
    tau: &PairVector<F64x4>,
    mass: F64x4,
    inertia_z: F64x4,
    h: F64x4,
) -> Rk4<F64x4> {
    #[cfg(target_arch = "x86_64")]
    if crate::math::simd::use_v3() {
        // SAFETY: `use_v3` is true only when the CPU supports x86-64-v3.
        return unsafe { lane_step_v3(robot, x, tau, mass, inertia_z, h) };
    }
    lane_step_baseline(robot, x, tau, mass, inertia_z, h)
}

#[inline(never)]
fn lane_step_baseline(
    robot: &Robot,
    x: &StateVector<F64x4>,
    tau: &PairVector<F64x4>,
    mass: F64x4,
    inertia_z: F64x4,
    h: F64x4,
) -> Rk4<F64x4> {
    robot.rk4_in(x, tau, mass, inertia_z, h)
}

/// # Safety
///
/// The CPU must support x86-64-v3.
#[cfg(target_arch = "x86_64")]
#[target_feature(
    enable = "avx,avx2,fma,bmi1,bmi2,f16c,lzcnt,movbe,popcnt,sse3,ssse3,sse4.1,sse4.2"
)]
#[inline(never)]
unsafe fn lane_step_v3(
    robot: &Robot,
    x: &StateVector<F64x4>,
    tau: &PairVector<F64x4>,
    mass: F64x4,
    inertia_z: F64x4,
    h: F64x4,
) -> Rk4<F64x4> {
    robot.rk4_in(x, tau, mass, inertia_z, h)
}

/// Drum angles and rates of the four lanes of `x = (Q, Q')`, as
/// `RigidPlant::drums` measures them; compiled per instruction-set level
/// as [`lane_step`].
#[inline]
fn lane_drums(robot: &Robot, x: &StateVector<F64x4>) -> (PairVector<F64x4>, PairVector<F64x4>) {
    #[cfg(target_arch = "x86_64")]
    if crate::math::simd::use_v3() {
        // SAFETY: `use_v3` is true only when the CPU supports x86-64-v3.
        return unsafe { lane_drums_v3(robot, x) };
    }
    lane_drums_baseline(robot, x)
}

#[inline(always)]
fn drums_in<T: Lane>(robot: &Robot, x: &StateVector<T>) -> (PairVector<T>, PairVector<T>) {
    let q = PoseVector::new(x[0], x[1], x[2], x[3]);
    let qd = PoseVector::new(x[4], x[5], x[6], x[7]);
    let c = robot.cables(&q);
    (robot.motor_angles_from(&c), robot.motor_rates_from(&c, &qd))
}

#[inline(never)]
fn lane_drums_baseline(
    robot: &Robot,
    x: &StateVector<F64x4>,
) -> (PairVector<F64x4>, PairVector<F64x4>) {
    drums_in(robot, x)
}

/// # Safety
///
/// The CPU must support x86-64-v3.
#[cfg(target_arch = "x86_64")]
#[target_feature(
    enable = "avx,avx2,fma,bmi1,bmi2,f16c,lzcnt,movbe,popcnt,sse3,ssse3,sse4.1,sse4.2"
)]
#[inline(never)]
unsafe fn lane_drums_v3(
    robot: &Robot,
    x: &StateVector<F64x4>,
) -> (PairVector<F64x4>, PairVector<F64x4>) {
    drums_in(robot, x)
}

/// Lane `l` of a vector of lanes.
#[inline(always)]
fn lane_of<const N: usize>(v: &SVector<F64x4, N>, l: usize) -> SVector<f64, N> {
    v.map(|x| x.lane(l))
}

/// The run of `prepare`, kept in `cell`, at its first step.
fn start<'j, 'a>(
    robot: &Robot,
    cell: &'j OnceCell<Prepared<'a>>,
    prepare: impl FnOnce() -> Result<Prepared<'a>>,
    log_share: usize,
) -> Result<RunState<'j, RunReference<'a>>> {
    if cell.set(prepare()?).is_err() {
        unreachable!("each run of a chunk is started once");
    }
    let p = cell.get().expect("set above");
    let x = initial_state(robot, &p.reference, &p.options)?;
    crate::limits::with_log_limit(log_share, || {
        RunState::new(x, &p.reference, &p.controller, &p.options)
    })
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use nalgebra::Vector4;

    use crate::batch::{
        simulate_batch_with, BatchControl, ControllerSpec, ModelError, Outcome, Run, Source,
    };
    use crate::control::ControllerConfig;
    use crate::model::robot::Robot;
    use crate::scenario::Scenario;
    use crate::sim::OnSlack;

    const SHORT: &str = include_str!("../../../../scenarios/short.toml");

    /// A Monte Carlo batch of `n` runs of the short scenario: payloads,
    /// model errors, gains and initial offsets drawn from a fixed
    /// generator; every fifth run stops on slack (a high slack threshold
    /// makes some stop early), one in seven has two substeps.
    fn monte_carlo(n: usize) -> Vec<Run> {
        let scenario = Arc::new(Scenario::from_toml_str(SHORT).unwrap());
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|k| {
                let mut run = Run {
                    source: Source::Scenario(Arc::clone(&scenario)),
                    payloads: Some(vec![0.4 * uniform()]),
                    model_error: ModelError {
                        mass: 0.2 * uniform() - 0.1,
                        inertia: 0.2 * uniform() - 0.1,
                        friction: 0.4 * uniform() - 0.2,
                    },
                    controller: ControllerSpec::Config(ControllerConfig {
                        crossover: 200.0 + 100.0 * uniform(),
                        phase_margin_deg: 60.0 + 20.0 * uniform(),
                        ..Default::default()
                    }),
                    q0_offset: Vector4::new(0.004 * uniform() - 0.002, 0.0, 0.004 * uniform(), 0.0),
                    ..Default::default()
                };
                if k % 5 == 3 {
                    run.options.on_slack = OnSlack::Stop;
                    run.options.slack_threshold = 2.5 + 2.0 * uniform();
                }
                if k % 7 == 2 {
                    run.options.substeps = 2;
                }
                run
            })
            .collect()
    }

    fn batch(runs: &[Run], threads: usize, lanes: bool) -> Vec<Outcome> {
        simulate_batch_with(
            &Robot::paper(),
            runs,
            Some(threads),
            &BatchControl::default(),
            lanes,
        )
        .unwrap()
    }

    /// The outcomes are equal, every float bit for bit.
    fn assert_same(a: &[Outcome], b: &[Outcome]) {
        assert_eq!(a.len(), b.len());
        for (k, (a, b)) in a.iter().zip(b).enumerate() {
            match (a, b) {
                (Some(Ok(a)), Some(Ok(b))) => {
                    let json = |r: &crate::SimResult| {
                        serde_json::to_string(&(&r.summary, &r.log, r.final_time)).unwrap()
                    };
                    assert_eq!(json(a), json(b), "run {k}");
                    let bits = |r: &crate::SimResult| r.final_state.to_vector().map(f64::to_bits);
                    assert_eq!(bits(a), bits(b), "run {k}");
                }
                (Some(Err(a)), Some(Err(b))) => assert_eq!(a, b, "run {k}"),
                (a, b) => panic!(
                    "run {k}: {:?} against {:?}",
                    a.as_ref().map(|r| r.as_ref().map(|_| ())),
                    b.as_ref().map(|r| r.as_ref().map(|_| ()))
                ),
            }
        }
    }

    #[test]
    fn lanes_equal_the_scalar_path_bit_for_bit() {
        let runs = monte_carlo(11);
        let scalar = batch(&runs, 1, false);
        let stopped = scalar
            .iter()
            .filter(|o| matches!(o, Some(Ok(r)) if r.summary.stopped.is_some()))
            .count();
        assert!(stopped >= 1, "some runs must stop on slack early");
        assert!(scalar.iter().all(|o| matches!(o, Some(Ok(_)))));
        assert_same(&batch(&runs, 1, true), &scalar);
        assert_same(&batch(&runs, 2, true), &scalar);
        // Another order of the runs: the same outcome per run.
        let mut reversed = runs.clone();
        reversed.reverse();
        let mut back = batch(&reversed, 2, true);
        back.reverse();
        assert_same(&back, &scalar);
    }

    #[test]
    fn logs_and_counts_not_a_multiple_of_four() {
        for n in [0, 1, 2, 5] {
            let mut runs = monte_carlo(n);
            for r in runs.iter_mut().step_by(2) {
                r.options.keep_log = true;
            }
            let lanes = batch(&runs, 1, true);
            assert_eq!(lanes.len(), n);
            assert_same(&lanes, &batch(&runs, 1, false));
        }
    }

    #[test]
    fn an_error_in_one_lane_leaves_the_others() {
        let mut runs = monte_carlo(9);
        // Bad options: an error before the run starts.
        runs[1].options.substeps = 0;
        // Starting outside the frame.
        runs[2].q0_offset = Vector4::new(5.0, 0.0, 0.0, 0.0);
        // A kick that throws the end-effector out of the frame mid-run.
        runs[4].options.initial = Some(crate::State {
            q: Vector4::new(0.6, 0.6, 0.5, 0.0),
            qd: Vector4::new(0.0, 0.0, 2000.0, 0.0),
        });
        // A yaw rate that winds the cables round: the lever angle runs
        // far, the run fails later.
        runs[6].options.initial = Some(crate::State {
            q: Vector4::new(0.6, 0.6, 0.5, 0.0),
            qd: Vector4::new(0.0, 0.0, 0.0, 300.0),
        });
        let scalar = batch(&runs, 1, false);
        let errors = scalar.iter().filter(|o| matches!(o, Some(Err(_)))).count();
        assert!(
            errors >= 3,
            "{errors} errors: {:?}",
            scalar
                .iter()
                .map(|o| o.as_ref().map(|r| r.as_ref().err().map(|e| e.to_string())))
                .collect::<Vec<_>>()
        );
        assert!(matches!(scalar[0], Some(Ok(_))) && matches!(scalar[8], Some(Ok(_))));
        assert_same(&batch(&runs, 1, true), &scalar);
        assert_same(&batch(&runs, 2, true), &scalar);
    }

    #[test]
    fn cancel_skips_the_runs_not_started() {
        let runs = monte_carlo(6);
        let control = BatchControl::default();
        control.cancel();
        let out = simulate_batch_with(&Robot::paper(), &runs, Some(1), &control, true).unwrap();
        assert!(out.iter().all(Option::is_none));
        assert_eq!(control.finished(), 0);
    }
}
