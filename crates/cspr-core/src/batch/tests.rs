//! Tests of the batch drivers.

use nalgebra::Vector4;

use super::run::{carrying, objects, with_payloads};
use super::*;
use crate::control::Gains;
use crate::control::{CascadePd, ControllerConfig};
use crate::dynamics::Payload;
use crate::integrate::State;
use crate::reference::{RefSample, SampledReference};
use crate::scenario::{Object, Waypoint};
use crate::sim::SimOptions;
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
            Err(Error::InvalidArgument { field: f, .. } | Error::NonFinite { field: f, .. }) => {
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
    let direct: SimResult =
        crate::sim::elastic::simulate_elastic(&robot, &plan, &c, &options, None)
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
