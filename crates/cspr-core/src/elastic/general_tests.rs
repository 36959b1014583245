use nalgebra::{DVector, Vector3, Vector4};

use super::*;
use crate::dynamics::Payload;
use crate::elastic::body::{exp_rotation, quaternion};
use crate::elastic::plant::{ElasticModel, ElasticPlant, ElasticState};
use crate::model::robot::Robot;

/// Largest relative difference of `a` against `b`, block by block (each
/// block relative to its own largest entry), over the blocks of the paper
/// layout: p', q', v', ω', α', α''.
fn block_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let blocks = [0..3, 3..7, 7..10, 10..13, 13..17, 17..21];
    blocks
        .iter()
        .map(|r| {
            let scale = b[r.clone()]
                .iter()
                .fold(0.0f64, |s, v| s.max(v.abs()))
                .max(1e-300);
            r.clone()
                .map(|i| (a[i] - b[i]).abs() / scale)
                .fold(0.0f64, f64::max)
        })
        .fold(0.0, f64::max)
}

fn relative(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).abs() / scale)
        .fold(0.0, f64::max)
}

/// A paper state at `(p, turn)` moving with `v`, `omega`, the drums at
/// IK of the level pose plus `dalpha`, turning at `alpha_d`.
fn paper_state(
    robot: &Robot,
    p: Vector3<f64>,
    turn: Vector3<f64>,
    v: Vector3<f64>,
    omega: Vector3<f64>,
    dalpha: Vector4<f64>,
    alpha_d: Vector4<f64>,
) -> ElasticState {
    let r = exp_rotation(&turn);
    let q = quaternion("r", &[0.0; 4], &r).unwrap();
    let alpha = robot.motor_angles(&Vector4::new(p.x, p.y, p.z, turn.z)) + dalpha;
    let mut x = ElasticState::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&p);
    x.fixed_rows_mut::<4>(3).copy_from(&q);
    x.fixed_rows_mut::<3>(7).copy_from(&v);
    x.fixed_rows_mut::<3>(10).copy_from(&omega);
    x.fixed_rows_mut::<4>(13).copy_from(&alpha);
    x.fixed_rows_mut::<4>(17).copy_from(&alpha_d);
    x
}

fn paper_states(robot: &Robot) -> Vec<ElasticState> {
    let h = robot.home();
    vec![
        // At home, drums reeled in: every cable taut.
        paper_state(
            robot,
            h.xyz(),
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            Vector4::repeat(-0.02),
            Vector4::zeros(),
        ),
        // Moving, tilted, drums turning; all taut.
        paper_state(
            robot,
            Vector3::new(0.55, 0.62, 0.58),
            Vector3::new(0.03, -0.02, 0.4),
            Vector3::new(0.2, -0.1, 0.3),
            Vector3::new(0.5, -0.4, 0.9),
            Vector4::new(-0.03, -0.02, -0.025, -0.01),
            Vector4::new(1.0, -2.0, 0.5, 3.0),
        ),
        // Some drums paid out: their cables slack.
        paper_state(
            robot,
            Vector3::new(0.5, 0.7, 0.4),
            Vector3::new(-0.01, 0.02, -0.3),
            Vector3::new(-0.05, 0.1, 0.0),
            Vector3::new(0.1, 0.2, -0.3),
            Vector4::new(0.05, -0.02, 0.03, -0.01),
            Vector4::new(0.0, 0.5, -0.5, 0.2),
        ),
        // Damping at its clamp: fast drums.
        paper_state(
            robot,
            Vector3::new(0.6, 0.5, 0.7),
            Vector3::new(0.05, 0.05, 0.1),
            Vector3::new(1.0, -1.0, 0.5),
            Vector3::new(2.0, -1.0, 1.0),
            Vector4::new(-0.001, -0.002, -0.001, -0.003),
            Vector4::new(50.0, -40.0, 30.0, -60.0),
        ),
    ]
}

#[test]
fn paper_layout_is_the_layout_of_the_paper_plant() {
    let m = GeneralElasticModel::new(&CableRobot::paper()).unwrap();
    let l = m.layout();
    assert_eq!(l.len(), crate::elastic::STATE_LEN);
    assert_eq!((l.twist(), l.angles(), l.rates()), (7, 13, 17));
}

#[test]
fn paper_derivative_matches_the_paper_plant() {
    let robot = Robot::paper();
    let old = ElasticModel::new(&robot);
    let new = GeneralElasticModel::new(&CableRobot::paper()).unwrap();
    let tau = Vector4::new(1.5, -0.5, 2.0, 0.7);
    let mut worst: f64 = 0.0;
    let mut slack = 0;
    for x in paper_states(&robot) {
        for (payload, hold) in [(0.0, false), (0.3, false), (0.3, true)] {
            let (d0, t0) = old
                .derivative(&x, &tau, Payload::point(payload), hold)
                .unwrap();
            let (d1, t1) = new
                .derivative(x.as_slice(), tau.as_slice(), payload, hold)
                .unwrap();
            worst = worst.max(block_difference(d1.as_slice(), d0.as_slice()));
            worst = worst.max(relative(t1.as_slice(), &t0));
            for (a, b) in t1.iter().zip(&t0) {
                // A slack cable is exactly slack in both.
                assert_eq!(*a == 0.0, *b == 0.0, "{t1} {t0:?}");
            }
            slack += t0.iter().filter(|&&t| t == 0.0).count();
            let e0 = old.energy(&x, Payload::point(payload)).unwrap();
            let e1 = new.energy(x.as_slice(), payload).unwrap();
            worst = worst.max((e1 - e0).abs() / e0.abs());
        }
    }
    assert!(slack > 0, "some state must have a slack cable");
    eprintln!("paper derivative: max relative difference {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
}

#[test]
fn paper_rk4_matches_the_paper_plant_over_1000_steps() {
    let robot = Robot::paper();
    let general = CableRobot::paper();
    let payload = 0.25;
    let (mut worst, mut worst_t): (f64, f64) = (0.0, 0.0);
    for x0 in &paper_states(&robot)[..3] {
        let mut old =
            ElasticPlant::new(&robot, &robot.home(), Payload::point(payload), false).unwrap();
        old.set_state(x0).unwrap();
        let model = GeneralElasticModel::new(&general).unwrap();
        let mut new = GeneralElasticPlant::from_state(model, x0.as_slice(), payload).unwrap();
        let h = 1e-4;
        for s in 0..1000 {
            let phase = s as f64 * 0.01;
            let tau = Vector4::new(
                0.5 + phase.sin(),
                0.4 * phase.cos(),
                -0.3 + 0.2 * (2.0 * phase).sin(),
                0.6,
            );
            let t0 = old.step(&tau, h).unwrap();
            new.step(tau.as_slice(), h).unwrap();
            worst_t = worst_t.max(relative(new.step_tensions().as_slice(), &t0));
            worst = worst.max(block_difference(
                new.state().as_slice(),
                old.state_vector().as_slice(),
            ));
        }
    }
    eprintln!("paper RK4, 1000 steps: max relative difference {worst:e} (tensions {worst_t:e})");
    assert!(worst < 1e-12, "{worst:e}");
    // A tension is k (len - s): a difference of ~1 m lengths of ~1e-3 m,
    // which magnifies the states' rounding a thousandfold.
    assert!(worst_t < 1e-11, "{worst_t:e}");
}

/// The paper robot with no damping and no friction.
fn lossless_paper() -> CableRobot {
    let mut spec = CableRobot::paper()
        .with_cable_elasticity(1e4, 0.0)
        .unwrap()
        .spec()
        .clone();
    spec.winches.iter_mut().for_each(|w| w.friction = 0.0);
    CableRobot::new(spec).unwrap()
}

/// Largest |E - E0| over `steps` steps of `h` from the elastic
/// equilibrium of home (winches held at zero), set moving, no torque.
fn energy_drift(robot: &CableRobot, h: f64, steps: usize) -> f64 {
    let model = GeneralElasticModel::new(robot).unwrap();
    let angles = vec![0.0; robot.winch_count()];
    let eq = model.equilibrium(&robot.home(), &angles, 0.1).unwrap();
    let mut x = model.state_at_rest(&eq.pose, &angles).unwrap();
    let l = model.layout();
    let twist = [0.01, -0.01, 0.005, 0.02, -0.01, 0.03];
    x.as_mut_slice()[l.twist()..l.angles()].copy_from_slice(&twist[..l.dof]);
    let mut plant = GeneralElasticPlant::from_state(model, x.as_slice(), 0.1).unwrap();
    plant.set_hold_winches(true);
    let e0 = plant.energy().unwrap();
    let tau = vec![0.0; robot.winch_count()];
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        plant.step(&tau, h).unwrap();
        assert!(
            plant.step_tensions().iter().all(|&t| t > 0.0),
            "{} at {}",
            plant.step_tensions(),
            plant.time()
        );
        worst = worst.max((plant.energy().unwrap() - e0).abs());
    }
    worst
}

#[test]
fn energy_is_conserved_to_fourth_order() {
    let robot = lossless_paper();
    let coarse = energy_drift(&robot, 2e-4, 500);
    let fine = energy_drift(&robot, 1e-4, 1000);
    let ratio = coarse / fine;
    eprintln!(
        "energy drift over 0.1 s: {coarse:e} J at h = 2e-4, {fine:e} J at 1e-4, ratio {ratio}"
    );
    assert!(coarse < 1e-6, "{coarse:e}");
    // RK4 is fourth order (ratio 16); on a near-harmonic oscillation its
    // energy error is one order better (32).
    assert!((12.0..40.0).contains(&ratio), "ratio {ratio}");
}

#[test]
fn damping_and_friction_only_take_energy_out() {
    let robot = CableRobot::paper();
    let pose = robot.home();
    let model = GeneralElasticModel::new(&robot).unwrap();
    let angles = model.unstretched_angles(&pose).unwrap();
    let angles: Vec<f64> = angles.iter().map(|a| a - 0.01).collect();
    let mut plant = GeneralElasticPlant::new(&robot, &pose, &angles, 0.0).unwrap();
    plant.set_hold_winches(true);
    let mut last = plant.energy().unwrap();
    for _ in 0..500 {
        plant.step(&[0.0; 4], 1e-4).unwrap();
        let e = plant.energy().unwrap();
        assert!(e <= last + 1e-12, "{e} > {last}");
        last = e;
    }
}

#[test]
fn tensions_never_push_and_a_slack_cable_gives_exactly_zero() {
    let robot = Robot::paper();
    let model = GeneralElasticModel::new(&CableRobot::paper()).unwrap();
    let mut seen_slack = 0;
    let mut seen_clamp = 0;
    for x in paper_states(&robot) {
        let t = model.tensions(x.as_slice()).unwrap();
        let pose = model.pose(x.as_slice()).unwrap();
        let lengths = model.robot().cable_lengths(&pose).unwrap();
        for (i, c) in model.robot().cables().iter().enumerate() {
            let rest = model.rest_lengths_at_zero()[i]
                + model.robot().winches()[c.winch].radius * x[13 + c.winch];
            let e = lengths[i] - rest;
            let k = model.ea()[i] / rest;
            assert!(t[i] >= 0.0, "{t}");
            if e <= 0.0 {
                assert_eq!(t[i], 0.0);
                seen_slack += 1;
            } else {
                assert!(t[i] <= 2.0 * k * e * (1.0 + 1e-12), "{} {}", t[i], k * e);
                if (t[i] - 2.0 * k * e).abs() < 1e-9 * k * e || t[i] == 0.0 {
                    seen_clamp += 1;
                }
            }
        }
    }
    assert!(
        seen_slack > 0 && seen_clamp > 0,
        "{seen_slack} {seen_clamp}"
    );
    // A platform dropped from unstretched cables: tensions stay >= 0.
    let r = CableRobot::paper();
    let mut plant = GeneralElasticPlant::new(&r, &r.home(), &[0.0; 4], 0.0).unwrap();
    plant.set_hold_winches(true);
    assert!(plant.tensions().unwrap().iter().all(|&t| t == 0.0));
    for _ in 0..300 {
        plant.step(&[0.0; 4], 1e-4).unwrap();
        assert!(plant.step_tensions().iter().all(|&t| t >= 0.0));
    }
}

/// `point4` with elastic cables.
fn point4() -> CableRobot {
    CableRobot::builtin("point4")
        .unwrap()
        .with_cable_elasticity(2e4, 5.0)
        .unwrap()
}

/// Holds a plant at its elastic equilibrium (winches held at `angles`)
/// for `steps` steps and returns how far the pose moved (max entry).
fn stays_put(robot: &CableRobot, angles: &[f64], payload: f64, steps: usize) -> f64 {
    let model = GeneralElasticModel::new(robot).unwrap();
    let eq = model.equilibrium(&robot.home(), angles, payload).unwrap();
    let x = model.state_at_rest(&eq.pose, angles).unwrap();
    let mut plant = GeneralElasticPlant::from_state(model, x.as_slice(), payload).unwrap();
    plant.set_hold_winches(true);
    let tau = eq.torques.as_slice().to_vec();
    let start = eq.pose.to_vec();
    for _ in 0..steps {
        plant.step(&tau, 1e-4).unwrap();
    }
    let now = plant.pose().unwrap().to_vec();
    now.iter()
        .zip(&start)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn point4_hangs_still_at_its_elastic_equilibrium() {
    let robot = point4();
    let model = GeneralElasticModel::new(&robot).unwrap();
    let eq = model.equilibrium(&robot.home(), &[0.0; 4], 0.2).unwrap();
    // It sags below home (the cables stretch under the weight), without
    // moving sideways (the layout is symmetric).
    let sag = robot.home().position().z - eq.pose.position().z;
    assert!(sag > 0.0 && sag < 1e-3, "{sag}");
    assert!(eq.pose.position().xy().amax() < 1e-9);
    assert!(eq.tensions.iter().all(|&t| t > 0.0));
    let weight: f64 = (robot.platform().mass + 0.2) * robot.gravity();
    let lift: f64 = robot
        .cable_states(&eq.pose)
        .unwrap()
        .iter()
        .zip(eq.tensions.iter())
        .map(|(c, t)| c.unit.z * t)
        .sum();
    assert!((lift - weight).abs() < 1e-8 * weight, "{lift} {weight}");
    let moved = stays_put(&robot, &[0.0; 4], 0.2, 1000);
    assert!(moved < 1e-12, "{moved:e}");
}

#[test]
fn ipanema_with_elastic_cables_holds_its_equilibrium_and_its_winches() {
    let base = CableRobot::builtin("ipanema1").unwrap();
    // No EA in CASPR's files: the plant says so.
    let e = GeneralElasticModel::new(&base).unwrap_err();
    assert!(
        matches!(e, Error::InvalidArgument { ref field, .. } if field == "cables[0].ea"),
        "{e}"
    );
    // Set through the model's API, and with the winches given an inertia.
    let mut spec = base
        .with_cable_elasticity(2e5, 50.0)
        .unwrap()
        .spec()
        .clone();
    spec.winches.iter_mut().for_each(|w| {
        w.inertia = 1e-3;
        w.friction = 0.01;
    });
    let robot = CableRobot::new(spec).unwrap();
    let angles: Vec<f64> = robot.winches().iter().map(|w| -1e-2 / w.radius).collect();
    let moved = stays_put(&robot, &angles, 0.5, 300);
    assert!(moved < 1e-12, "{moved:e}");
    // Free winches with the holding torques stay put too.
    let model = GeneralElasticModel::new(&robot).unwrap();
    let eq = model.equilibrium(&robot.home(), &angles, 0.5).unwrap();
    assert!(eq.tensions.iter().all(|&t| t > 0.0), "{}", eq.tensions);
    let x = model.state_at_rest(&eq.pose, &angles).unwrap();
    let mut plant = GeneralElasticPlant::from_state(model, x.as_slice(), 0.5).unwrap();
    for _ in 0..300 {
        plant.step(eq.torques.as_slice(), 1e-4).unwrap();
    }
    let l = plant.model().layout();
    let drift = (plant.state() - &x).amax();
    assert!(drift < 1e-10, "{drift:e} {}", plant.state());
    // More torque on winch 0 reels its cable in: its tension rises.
    let mut tau = eq.torques.as_slice().to_vec();
    tau[0] += 1.0;
    let mut plant =
        GeneralElasticPlant::from_state(plant.model().clone(), x.as_slice(), 0.5).unwrap();
    for _ in 0..100 {
        plant.step(&tau, 1e-4).unwrap();
    }
    assert!(plant.state()[l.rates()] < 0.0);
    assert!(plant.tensions().unwrap()[0] > eq.tensions[0]);
}

#[test]
fn a_planar_robot_hangs_still_and_swings_without_pushing() {
    let robot = CableRobot::builtin("example_point_xz")
        .unwrap()
        .with_cable_elasticity(1e4, 2.0)
        .unwrap();
    let angles: Vec<f64> = robot.winches().iter().map(|w| -2e-2 / w.radius).collect();
    let moved = stays_put(&robot, &angles, 0.0, 500);
    assert!(moved < 1e-10, "{moved:e}");
    let model = GeneralElasticModel::new(&robot).unwrap();
    assert_eq!(model.layout().len(), 2 + 2 + 2 * 3);
    let mut x = model.state_at_rest(&robot.home(), &angles).unwrap();
    x[2] = 0.3;
    let mut plant = GeneralElasticPlant::from_state(model, x.as_slice(), 0.0).unwrap();
    plant.set_hold_winches(true);
    for _ in 0..500 {
        plant.step(&[0.0; 3], 1e-4).unwrap();
        assert!(plant.step_tensions().iter().all(|&t| t >= 0.0));
    }
    assert!(plant.state().iter().all(|v| v.is_finite()));
}

#[test]
fn bad_input_is_a_typed_error() {
    let robot = CableRobot::paper();
    let model = GeneralElasticModel::new(&robot).unwrap();
    let x = model.state_at_rest(&robot.home(), &[-0.01; 4]).unwrap();
    let tau = [0.0; 4];
    let field_of = |e: Error| match e {
        Error::WrongSize { field, .. }
        | Error::NonFinite { field, .. }
        | Error::Negative { field, .. }
        | Error::NonPositive { field, .. }
        | Error::InvalidArgument { field, .. }
        | Error::NonUnitQuaternion { field, .. } => field,
        e => panic!("unexpected {e:?}"),
    };
    let deriv = |x: &[f64], tau: &[f64], payload: f64| {
        model.derivative(x, tau, payload, false).unwrap_err()
    };
    assert_eq!(field_of(deriv(&x.as_slice()[..20], &tau, 0.0)), "state");
    let mut nan = x.clone();
    nan[2] = f64::NAN;
    assert_eq!(field_of(deriv(nan.as_slice(), &tau, 0.0)), "state[2]");
    assert_eq!(field_of(deriv(x.as_slice(), &tau[..3], 0.0)), "tau");
    assert_eq!(
        field_of(deriv(x.as_slice(), &[0.0, f64::INFINITY, 0.0, 0.0], 0.0)),
        "tau[1]"
    );
    assert_eq!(field_of(deriv(x.as_slice(), &tau, -1.0)), "payload");
    let mut tilted = x.clone();
    tilted[3] = 2.0;
    assert_eq!(field_of(deriv(tilted.as_slice(), &tau, 0.0)), "state[3..7]");
    // A winch wound past the exit.
    let wound = model
        .state_at_rest(&robot.home(), &[-1e3, 0.0, 0.0, 0.0])
        .unwrap();
    let e = deriv(wound.as_slice(), &tau, 0.0);
    assert!(
        e.to_string().contains("rest length of cable 0 (winch 0)"),
        "{e}"
    );
    // Free winches of zero inertia have no acceleration.
    let p4 = point4();
    let mut plant = GeneralElasticPlant::new(&p4, &p4.home(), &[0.0; 4], 0.0).unwrap();
    let before = plant.state().clone();
    assert_eq!(
        field_of(plant.step(&[0.0; 4], 1e-4).unwrap_err()),
        "winches[0].inertia"
    );
    assert_eq!(plant.state(), &before, "a failed step leaves the state");
    assert_eq!(field_of(plant.step(&[0.0; 4], 0.0).unwrap_err()), "h");
    assert_eq!(field_of(plant.step(&[0.0; 3], 1e-4).unwrap_err()), "tau");
    assert_eq!(
        field_of(plant.set_payload(f64::NAN).unwrap_err()),
        "payload"
    );
    assert_eq!(field_of(plant.set_state(&[0.0; 3]).unwrap_err()), "state");
    // Missing or out-of-range elasticity.
    let bare = CableRobot::builtin("point4").unwrap();
    assert_eq!(
        field_of(GeneralElasticModel::new(&bare).unwrap_err()),
        "cables[0].ea"
    );
    assert_eq!(
        field_of(bare.with_cable_elasticity(1e11, 0.0).unwrap_err()),
        "ea"
    );
    assert_eq!(
        field_of(bare.with_cable_elasticity(1e4, -1.0).unwrap_err()),
        "ca"
    );
    assert_eq!(
        field_of(GeneralElasticPlant::new(&p4, &robot.home(), &[0.0; 4], 0.0).unwrap_err()),
        "pose"
    );
    assert_eq!(
        field_of(GeneralElasticPlant::new(&p4, &p4.home(), &[0.0; 2], 0.0).unwrap_err()),
        "angles"
    );
    // Bad sizes of the buffers of the allocation-free calls.
    let mut out = DVector::zeros(20);
    let mut t = DVector::zeros(8);
    let e = model
        .derivative_into(
            x.as_slice(),
            &tau,
            0.0,
            false,
            out.as_mut_slice(),
            t.as_mut_slice(),
        )
        .unwrap_err();
    assert_eq!(field_of(e), "derivative");
}

#[test]
fn paper_equilibrium_matches_the_paper_plant() {
    let robot = Robot::paper();
    let model = GeneralElasticModel::new(&CableRobot::paper()).unwrap();
    for (q, payload) in [(robot.home(), 0.0), (Vector4::new(0.5, 0.7, 0.4, 0.2), 0.3)] {
        let old = robot
            .elastic_equilibrium(&q, Payload::point(payload))
            .unwrap();
        let start = crate::model::Pose::level(q.x, q.y, q.z, q.w);
        let angles = model.unstretched_angles(&start).unwrap();
        for (a, b) in angles.iter().zip(old.alpha.iter()) {
            assert!((a - b).abs() < 1e-12, "{angles} {}", old.alpha);
        }
        let eq = model
            .equilibrium(&start, angles.as_slice(), payload)
            .unwrap();
        let r = eq.pose.rotation().to_rotation_matrix().into_inner();
        let dp = (eq.pose.position() - old.position).amax();
        let dr = (r - old.rotation).amax();
        assert!(dp < 1e-10 && dr < 1e-9, "{dp:e} {dr:e}");
        for (i, t) in eq.tensions.iter().enumerate() {
            let t0 = old.tensions[i / 2][i % 2];
            assert!((t - t0).abs() < 1e-6 * t0.max(1.0), "{i}: {t} {t0}");
        }
        for (a, b) in eq.torques.iter().zip(old.torques.iter()) {
            assert!((a - b).abs() < 1e-6 * b.abs().max(1.0), "{a} {b}");
        }
    }
}

/// CoGiRo from CASPR's files with its published winch data (drum radius
/// 0.0675 m, 0.27 kg m^2 at the drum), steel cables (EA = 8.2e5 N) of
/// damping `ca` (N s) and no winch friction.
fn cogiro(ca: f64) -> CableRobot {
    CableRobot::from_caspr_str(
        include_str!("../../data/caspr/CoGiRo_bodies.xml"),
        include_str!("../../data/caspr/CoGiRo_cables.xml"),
        None,
    )
    .unwrap()
    .with_cable_elasticity(8.2e5, ca)
    .unwrap()
    .with_winches(0.0675, 0.27, 0.0)
    .unwrap()
}

/// The energy account of a free-winch run ([`free_winch_balance`]), J.
#[derive(Debug, Clone, Copy)]
struct Balance {
    /// Largest |E + τ·(α − α0) + Q_s + Q_d − E0| over the run: what the
    /// account misses.
    missing: f64,
    /// Largest |Q_s|: the energy the tension law moves out of E as the
    /// winches turn, `∫ Σ ½ k_i e_i² s_i'/s_i dt`.
    moved: f64,
    /// Q_d at the end: the work of the dampers, `∫ Σ D_i e_i' dt`.
    dissipated: f64,
    /// Largest rise of E + τ·(α − α0) + Q_s from one sample to the next
    /// (it must not rise: it falls by the dampers' work).
    rise: f64,
    /// Largest |E − E0|: how much energy the run moves around.
    swing: f64,
}

/// The powers of the cables at state `x` of `model`: `(Σ ½ k_i e_i²
/// s_i'/s_i, Σ D_i e_i')` over the taut cables, W, with `D_i = T_i − k_i
/// e_i` the damper's part of the tension (module docs of `general`).
fn cable_powers(model: &GeneralElasticModel, x: &[f64]) -> (f64, f64) {
    let robot = model.robot();
    let l = model.layout();
    let pose = model.pose(x).unwrap();
    let lengths = robot.cable_lengths(&pose).unwrap();
    let rates = robot
        .cable_length_rates(&pose, &x[l.twist()..l.angles()])
        .unwrap();
    let t = model.tensions(x).unwrap();
    let (mut moved, mut damper) = (0.0, 0.0);
    for (i, c) in robot.cables().iter().enumerate() {
        let r = robot.winches()[c.winch].radius;
        let s = model.rest_lengths_at_zero()[i] + r * x[l.angles() + c.winch];
        let sd = r * x[l.rates() + c.winch];
        let e = lengths[i] - s;
        if e > 0.0 {
            let k = model.ea()[i] / s;
            moved += 0.5 * k * e * e * sd / s;
            damper += (t[i] - k * e) * (rates[i] - sd);
        }
    }
    (moved, damper)
}

/// CoGiRo with free winches on the constant torques that hold its elastic
/// equilibrium at (0, 0, 2), set moving (platform twist and winch rates),
/// for `seconds` at step `h`, no friction. With constant torques the
/// motors' work is `−τ · (α − α0)`. The cables' powers are integrated by
/// Boole's rule over groups of four steps (sixth order), so that what the
/// account misses is RK4's error alone.
fn free_winch_balance(ca: f64, h: f64, seconds: f64) -> Balance {
    let robot = cogiro(ca);
    let model = GeneralElasticModel::new(&robot).unwrap();
    let l = model.layout();
    let start = robot.home();
    let angles = model.unstretched_angles(&start).unwrap();
    let eq = model.equilibrium(&start, angles.as_slice(), 0.0).unwrap();
    let mut x = model.state_at_rest(&eq.pose, angles.as_slice()).unwrap();
    let twist = [0.01, -0.008, 0.006, 0.004, -0.006, 0.01];
    x.as_mut_slice()[l.twist()..l.angles()].copy_from_slice(&twist);
    for w in 0..l.winches {
        x[l.rates() + w] = 0.1 * [1.0, -0.5, 0.7, -1.0, 0.3, -0.8, 0.6, -0.2][w];
    }
    let tau = eq.torques.clone();
    let mut plant = GeneralElasticPlant::from_state(model, x.as_slice(), 0.0).unwrap();
    let e0 = plant.energy().unwrap();
    let account = |p: &GeneralElasticPlant| {
        let work: f64 = (0..l.winches)
            .map(|w| -tau[w] * (p.state()[l.angles() + w] - x[l.angles() + w]))
            .sum();
        p.energy().unwrap() - work
    };
    let groups = (seconds / (4.0 * h)).round() as usize;
    let mut b = Balance {
        missing: 0.0,
        moved: 0.0,
        dissipated: 0.0,
        rise: 0.0,
        swing: 0.0,
    };
    let (mut q_moved, mut q_damper) = (0.0, 0.0);
    let mut p = [(0.0, 0.0); 5];
    p[0] = cable_powers(plant.model(), plant.state().as_slice());
    let mut last = account(&plant);
    for _ in 0..groups {
        for sample in p.iter_mut().skip(1) {
            plant.step(tau.as_slice(), h).unwrap();
            assert!(
                plant.step_tensions().iter().all(|&t| t > 0.0),
                "taut throughout"
            );
            *sample = cable_powers(plant.model(), plant.state().as_slice());
        }
        let boole = |f: &dyn Fn(&(f64, f64)) -> f64| {
            2.0 * h / 45.0
                * (7.0 * f(&p[0])
                    + 32.0 * f(&p[1])
                    + 12.0 * f(&p[2])
                    + 32.0 * f(&p[3])
                    + 7.0 * f(&p[4]))
        };
        q_moved += boole(&|v| v.0);
        q_damper += boole(&|v| v.1);
        p[0] = p[4];
        let kept = account(&plant) + q_moved;
        b.missing = b.missing.max((kept + q_damper - e0).abs());
        b.rise = b.rise.max(kept - last);
        last = kept;
        b.moved = b.moved.max(q_moved.abs());
        b.swing = b.swing.max((plant.energy().unwrap() - e0).abs());
    }
    b.dissipated = q_damper;
    b
}

#[test]
fn free_winches_on_constant_torques_keep_the_energy_account_to_rk4_order() {
    // The highest natural frequency is 16.2 Hz (ω h = 0.1 at h = 1e-3).
    let coarse = free_winch_balance(0.0, 1e-3, 1.0);
    let fine = free_winch_balance(0.0, 5e-4, 1.0);
    let ratio = coarse.missing / fine.missing;
    eprintln!(
        "CoGiRo, free winches, CA = 0, 1 s: {coarse:?} at h = 1e-3, {fine:?} at 5e-4; ratio {ratio}"
    );
    // No damper: D = T − k e is the rounding of k e computed two ways.
    assert!(fine.dissipated.abs() < 1e-12, "{fine:?}");
    // RK4 is fourth order (ratio 16); on a near-harmonic oscillation its
    // energy error is one order better (32).
    assert!((12.0..40.0).contains(&ratio), "ratio {ratio}");
    assert!(fine.missing < 1e-9 * fine.swing, "{fine:?}");
    // The law's term is no rounding: without it the account would miss by
    // far more than the integration error.
    assert!(fine.moved > 1e3 * fine.missing, "{fine:?}");
}

#[test]
fn with_damping_the_energy_falls_by_the_work_of_the_dampers() {
    // CA = 5000 N s (c = CA / s, about 550 N s/m on CoGiRo's 9 m cables):
    // the winch-cable modes decay within the run, and the error is RK4's
    // fourth order. With light damping (CA = 500 N s) the fourth-order
    // term, which the damping brings, and the fifth-order term of the
    // undamped oscillation are of one size and partly cancel, so that the
    // ratio wanders (3 to 200 between successive halvings).
    let coarse = free_winch_balance(5000.0, 1e-3, 1.0);
    let fine = free_winch_balance(5000.0, 5e-4, 1.0);
    let ratio = coarse.missing / fine.missing;
    eprintln!(
        "CoGiRo, free winches, CA = 5000 N s, 1 s: {coarse:?} at h = 1e-3, {fine:?} at 5e-4; \
         ratio {ratio}"
    );
    assert!(fine.dissipated > 0.0);
    // E + τ·(α − α0) + Q_s never rises from one group of steps to the next.
    assert!(
        coarse.rise <= 0.0 && fine.rise <= 0.0,
        "{coarse:?} {fine:?}"
    );
    assert!(fine.missing < 1e-7 * fine.dissipated, "{fine:?}");
    assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
}
