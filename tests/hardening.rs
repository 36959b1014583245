//! Bounds checked before the work, interruption and leaving the frame, on
//! the whole closed loop (docs/robustness.md).

use std::sync::Arc;

use cspr::limits::{MAX_LOG_BYTES, MAX_STEPS, MAX_SUBSTEPS, MAX_THREADS};
use cspr::nalgebra::Vector4;
use cspr::sim::{self, Log};
use cspr::{
    interrupt, simulate_batch, BatchControl, CascadePd, ControllerConfig, Error, RefSample, Robot,
    Run, SampledReference, Scenario, SimOptions, Source, State,
};

const CENTRE: Vector4<f64> = Vector4::new(0.6, 0.6, 0.6, 0.0);

/// A reference holding the centre for `seconds` (sampled at 10 ms).
fn hold(seconds: f64) -> SampledReference {
    let n = (seconds / 1e-2).round() as usize + 1;
    let s = RefSample {
        q: CENTRE,
        ..Default::default()
    };
    SampledReference::new(1e-2, vec![s; n]).unwrap()
}

fn run(reference: &SampledReference, options: &SimOptions) -> cspr::Result<sim::SimResult> {
    let robot = Robot::paper();
    let pd = CascadePd::new(&robot, &ControllerConfig::default()).unwrap();
    sim::simulate(&robot, reference, &pd, options, None)
}

#[test]
fn a_log_too_large_is_refused_before_allocating() {
    // 1e-9 s over 1 s: 1e9 rows of 312 bytes, far above the limit.
    for (seconds, dt) in [(1.0, 1e-9), (30.0, 3e-7), (5.0, 1e-8)] {
        let options = SimOptions {
            dt,
            ..Default::default()
        };
        match run(&hold(seconds), &options) {
            Err(Error::TooLarge {
                field, size, limit, ..
            }) => {
                assert_eq!(field, "dt");
                assert!(size > limit && limit <= MAX_LOG_BYTES as f64);
            }
            other => panic!("dt = {dt}: {:?}", other.map(|r| r.final_time)),
        }
    }
}

#[test]
fn a_step_count_that_would_wrap_is_refused() {
    // Without a log too: no wrap-around to an empty run.
    for dt in [1e-17, 1e-18, 1e-19, 1e-300, 5e-324] {
        let options = SimOptions {
            dt,
            keep_log: false,
            ..Default::default()
        };
        match run(&hold(0.5), &options) {
            Err(Error::TooLarge { unit, size, .. }) => {
                assert_eq!(unit, "control steps");
                assert!(size > MAX_STEPS as f64);
            }
            other => panic!("dt = {dt}: {:?}", other.map(|r| r.final_time)),
        }
    }
}

#[test]
fn a_log_row_is_what_the_limit_counts() {
    let r = run(&hold(0.1), &SimOptions::default()).unwrap();
    let log = r.log.unwrap();
    let floats = log.t.len()
        + log.q.len()
        + log.qd.len()
        + log.q_ref.len()
        + log.alpha.len()
        + log.alpha_ref.len()
        + log.tau.len()
        + log.tau_ff.len()
        + log.tau_fb.len()
        + log.tension.len()
        + log.payload.len();
    let bytes = floats * 8 + log.segment.len() * std::mem::size_of::<usize>();
    assert_eq!(bytes, log.len() * Log::ROW_BYTES);
}

#[test]
fn substeps_are_bounded() {
    let options = SimOptions {
        substeps: MAX_SUBSTEPS + 1,
        ..Default::default()
    };
    assert!(matches!(
        run(&hold(0.1), &options),
        Err(Error::TooLarge { ref field, .. }) if field == "substeps"
    ));
}

#[test]
fn a_run_is_interrupted_by_its_hook() {
    let stop = || true;
    let r = interrupt::with_hook(&stop, || run(&hold(1.0), &SimOptions::default()));
    assert!(matches!(r, Err(Error::Interrupted { what: "simulate" })));
    // Asked late: the run stops at the next poll, not at the end.
    let calls = std::cell::Cell::new(0);
    let later = || {
        calls.set(calls.get() + 1);
        calls.get() > 2
    };
    let r = interrupt::with_hook(&later, || run(&hold(10.0), &SimOptions::default()));
    assert!(matches!(r, Err(Error::Interrupted { .. })));
    assert_eq!(calls.get(), 3);
}

#[test]
fn the_plant_leaving_the_frame_stops_the_run() {
    // Thrown down from 5 cm above the floor at 10 m/s: the controller cannot
    // stop it before z = 0 (within 0.1 s).
    let options = SimOptions {
        initial: Some(State {
            q: Vector4::new(0.6, 0.6, 0.05, 0.0),
            qd: Vector4::new(0.0, 0.0, -10.0, 0.0),
        }),
        ..Default::default()
    };
    match run(&hold(1.0), &options) {
        Err(Error::LeftFrame {
            time, q, height, ..
        }) => {
            assert!(time > 0.0 && time < 0.1, "t = {time}");
            assert!(q[2] < 0.0 || q[2] > height, "{q:?}");
        }
        other => panic!("{:?}", other.map(|r| r.final_time)),
    }
}

fn paper_runs(n: usize, keep_log: bool) -> Vec<Run> {
    let scenario = Arc::new(Scenario::paper());
    (0..n)
        .map(|_| {
            let mut r = Run {
                source: Source::Scenario(scenario.clone()),
                ..Default::default()
            };
            r.options.keep_log = keep_log;
            r
        })
        .collect()
}

#[test]
fn batch_threads_are_bounded() {
    let e = simulate_batch(
        &Robot::paper(),
        &paper_runs(1, false),
        Some(MAX_THREADS + 1),
        &BatchControl::default(),
    )
    .unwrap_err();
    assert!(matches!(e, Error::TooLarge { ref field, .. } if field == "threads"));
}

#[test]
fn batch_logs_share_one_limit() {
    // Each logged run of the paper scenario at 0.1 ms needs tens of MB; 400
    // of them are above the shared 2 GiB: every run is refused, whatever the
    // thread count, and nothing is allocated.
    let mut runs = paper_runs(400, true);
    for r in &mut runs {
        r.options.dt = 1e-4;
    }
    for threads in [1, 2] {
        let out = simulate_batch(
            &Robot::paper(),
            &runs,
            Some(threads),
            &BatchControl::default(),
        )
        .unwrap();
        assert!(out.iter().all(|o| matches!(
            o,
            Some(Err(Error::TooLarge {
                unit: "bytes of log",
                ..
            }))
        )));
    }
}

#[test]
fn a_cancelled_batch_stops_its_runs_under_way() {
    // One long run (100 s at 10 us): cancelled while it runs, it ends early
    // with Interrupted rather than after its 1e7 steps.
    let reference: Arc<dyn cspr::Reference + Send + Sync> = Arc::new(hold(100.0));
    let mut r = Run {
        source: Source::Reference(reference),
        ..Default::default()
    };
    r.options.dt = 1e-5;
    r.options.keep_log = false;
    let control = BatchControl::default();
    let start = std::time::Instant::now();
    let out = std::thread::scope(|s| {
        let h = s.spawn(|| simulate_batch(&Robot::paper(), &[r], Some(1), &control));
        std::thread::sleep(std::time::Duration::from_millis(50));
        control.cancel();
        h.join().unwrap()
    })
    .unwrap();
    assert!(matches!(out[0], Some(Err(Error::Interrupted { .. }))));
    assert!(start.elapsed().as_secs_f64() < 30.0);
}

#[test]
fn tuning_out_of_the_float_range_is_an_error() {
    use cspr::control::tune_cascade_pd;
    // kp = w_c^2 J / cos(phi) overflows, or underflows to 0.
    for (j, nu, wc) in [
        (2.6e-4, 2.1e-2, 1e160),
        (1.0, 0.0, 1e200),
        (0.9, 7e-304, 4.8e-299),
        (1e-300, 0.0, 1e-10),
    ] {
        let e = tune_cascade_pd(j, nu, wc, 72.0).unwrap_err();
        assert!(
            matches!(e, Error::InvalidArgument { ref field, .. } if field == "crossover"),
            "J = {j}, w_c = {wc}: {e}"
        );
    }
}
