//! Tests of the closed loop.

use super::testing::{pd, Wave};
use super::*;
use crate::error::Error;
use crate::error::Result;
use crate::integrate::State;
use crate::model::robot::Robot;
use crate::reference::{RefSample, Reference};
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
