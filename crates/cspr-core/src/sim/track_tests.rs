//! Closed-loop runs of the general controllers on the elastic plant.

use nalgebra::{DMatrix, UnitQuaternion, Vector3};

use super::*;
use crate::control::{
    ComputedTorque, ComputedTorqueOptions, Measure, TaskGains, WinchGains, WinchPd, WinchPdOptions,
};
use crate::trajectory::pose_move::{pose_move, MoveLaw, PoseMove};

/// Steel cable of CoGiRo, EA (N).
const STEEL_EA: f64 = 8.2e5;
/// CoGiRo's drum radius (m) and inertia at the drum (kg m^2).
const COGIRO_RADIUS: f64 = 0.0675;
const COGIRO_INERTIA: f64 = 0.27;

fn cogiro() -> CableRobot {
    CableRobot::from_caspr_str(
        include_str!("../../data/caspr/CoGiRo_bodies.xml"),
        include_str!("../../data/caspr/CoGiRo_cables.xml"),
        None,
    )
    .unwrap()
    .with_cable_elasticity(STEEL_EA, 0.0)
    .unwrap()
    .with_winches(COGIRO_RADIUS, COGIRO_INERTIA, 0.0)
    .unwrap()
}

fn spatial(x: f64, y: f64, z: f64) -> Vec<f64> {
    Pose::spatial(Vector3::new(x, y, z), UnitQuaternion::identity()).to_vec()
}

/// A reference that holds `pose` for `seconds`.
fn hold(robot: &CableRobot, pose: &[f64], seconds: f64) -> PoseMove {
    let mut m = pose_move(
        robot,
        pose,
        pose,
        seconds,
        MoveLaw::Quintic,
        DEFAULT_TRACK_DT,
    )
    .unwrap();
    m.qd.fill(0.0);
    m.qdd.fill(0.0);
    m
}

fn run(robot: &CableRobot, m: &PoseMove, ctl: &mut dyn TorqueController) -> TrackResult {
    track(
        robot,
        &m.q,
        &m.qd,
        &m.qdd,
        0.0,
        ctl,
        &TrackOptions::default(),
    )
    .unwrap()
}

fn ct(robot: &CableRobot, measure: Measure) -> ComputedTorque {
    let options = ComputedTorqueOptions {
        measure,
        ..Default::default()
    };
    ComputedTorque::new(robot, &options).unwrap()
}

#[test]
fn at_rest_the_torque_is_the_holding_torque_and_holds_the_winches() {
    // The state at the reference pose with each winch at the angle whose
    // rest length the min-norm force stretches to the cable's length.
    let r = cogiro();
    let pose = r.pose("q", &spatial(0.0, 0.0, 2.0)).unwrap();
    let mut ctl = ct(&r, Measure::Pose);
    let model = GeneralElasticModel::new(&r).unwrap();
    let target_pose = pose.to_vec();
    let target = Target {
        pose: &target_pose,
        twist: &[0.0; 6],
        accel: &[0.0; 6],
    };
    let x0 = model.state_at_rest(&pose, &[0.0; 8]).unwrap();
    let mut tau = [0.0; 8];
    ctl.torques_into(x0.as_slice(), &target, &mut tau).unwrap();
    let f = ctl.forces().to_vec();
    let lengths = r.cable_lengths(&pose).unwrap();
    let angles: Vec<f64> = (0..8)
        .map(|i| (lengths[i] / (1.0 + f[i] / STEEL_EA) - r.home_lengths()[i]) / COGIRO_RADIUS)
        .collect();
    let x = model.state_at_rest(&pose, &angles).unwrap();
    ctl.torques_into(x.as_slice(), &target, &mut tau).unwrap();
    for (i, &t) in tau.iter().enumerate() {
        let holding = COGIRO_RADIUS * ctl.forces()[i];
        assert!(holding > 0.0);
        assert!(
            (t - holding).abs() < 1e-9 * holding,
            "winch {i}: {t} vs {holding}"
        );
    }
    // The plant agrees on the sign: the winches do not turn, the cables
    // carry f, and the platform does not accelerate.
    let (d, t) = model.derivative(x.as_slice(), &tau, 0.0, false).unwrap();
    for i in 0..8 {
        assert!((t[i] - ctl.forces()[i]).abs() < 1e-8 * t[i]);
        assert!(
            d[7 + 6 + 8 + i].abs() < 1e-6,
            "winch {i} accelerates at {}",
            d[13 + 8 + i]
        );
    }
    assert!(d.rows(7, 6).amax() < 1e-6);
    // With the torque of the unstretched state (too much cable paid out)
    // the winches reel in: a larger torque.
    let mut tau0 = [0.0; 8];
    ctl.torques_into(x0.as_slice(), &target, &mut tau0).unwrap();
    assert!((0..8).all(|i| tau0[i] > tau[i]));
}

/// CoGiRo holds (0, 0, 2) (CASPR's `q_initial`) from the sagged elastic
/// equilibrium with the winches at the unstretched angles.
#[test]
fn cogiro_holds_its_pose_with_the_min_norm_tensions() {
    let r = cogiro();
    let q = spatial(0.0, 0.0, 2.0);
    let m = hold(&r, &q, 3.0);
    let res = run(&r, &m, &mut ct(&r, Measure::Pose));
    let last = res.time.len() - 1;
    let pose = r.pose("q", &q).unwrap();
    let w = r.wrench_matrix(&pose).unwrap();
    let g = r.gravity_wrench(&pose, 0.0).unwrap();
    let (f_min, f_max) = (r.f_min(), r.f_max());
    let problem = Problem::new(
        w.as_view(),
        g.as_slice(),
        f_min.as_slice(),
        f_max.as_slice(),
    )
    .unwrap();
    let f = TensionSolver::new(Method::MinNorm)
        .solve(&problem)
        .unwrap()
        .tensions;
    let mut worst = 0.0f64;
    for i in 0..8 {
        worst = worst.max((res.cable_tension[(last, i)] - f[i]).abs() / f[i]);
    }
    let err = res.position_error[last].max(res.orientation_error[last]);
    eprintln!(
        "hold: start error {:.3e} m, final error {err:.3e}, tension {worst:.3e} relative",
        res.position_error[0]
    );
    assert!(res.position_error[0] > 1e-3, "the run starts sagged");
    assert!(worst < 1e-3, "tensions {worst:e} from min-norm");
    assert!(err < 1e-5, "pose error {err:e}");
}

/// A 1 m diagonal move in 3 s through (0, 0, 2), measure = pose.
#[test]
fn cogiro_tracks_a_diagonal_move_within_a_millimetre() {
    let r = cogiro();
    let d = 0.5 / 3f64.sqrt();
    let (a, b) = (spatial(-d, -d, 2.0 - d), spatial(d, d, 2.0 + d));
    let mut m = pose_move(&r, &a, &b, 3.0, MoveLaw::Quintic, DEFAULT_TRACK_DT).unwrap();
    // Start after 0.5 s of hold at a, so the settling is not counted.
    let settle = hold(&r, &a, 0.5);
    m = concat(&settle, &m);
    let res = run(&r, &m, &mut ct(&r, Measure::Pose));
    let start = 500;
    let moving = res.position_error[start..]
        .iter()
        .fold(0.0f64, |a, &e| a.max(e));
    let turning = res.orientation_error[start..]
        .iter()
        .fold(0.0f64, |a, &e| a.max(e));
    eprintln!("cogiro diagonal: max position error {moving:.3e} m, orientation {turning:.3e} rad, min tension {:.1} N", res.summary.min_tension);
    assert!(moving < 1e-3, "max position error {moving:e} m");
    assert!(res.slack.is_empty(), "{:?}", res.slack.first());
}

/// `a` then `b`, with the times of `b` shifted to follow.
fn concat(a: &PoseMove, b: &PoseMove) -> PoseMove {
    let stack = |x: &DMatrix<f64>, y: &DMatrix<f64>| {
        let mut out = DMatrix::zeros(x.nrows() + y.nrows() - 1, x.ncols());
        out.rows_mut(0, x.nrows()).copy_from(x);
        out.rows_mut(x.nrows() - 1, y.nrows()).copy_from(y);
        out
    };
    let t0 = *a.t.last().unwrap();
    let mut t = a.t.clone();
    t.extend(b.t[1..].iter().map(|s| s + t0));
    PoseMove {
        t,
        q: stack(&a.q, &b.q),
        qd: stack(&a.qd, &b.qd),
        qdd: stack(&a.qdd, &b.qdd),
    }
}

/// Hold time of the winch-measured run, s: after 2 s the compensated
/// error was still 6.6e-5 m (a slow mode still settling), after 4 s
/// 9.3e-7 m; the uncompensated one stays at the stretch, 2.3e-3 m.
const HOLD: f64 = 4.0;

/// With measure = winches, cable stretch is a pose error (the estimate
/// takes the rest lengths for the lengths); compensating the stretch of
/// the commanded tensions removes it at rest.
#[test]
fn cogiro_with_the_winches_measured_sags_without_compensation() {
    let r = cogiro();
    let q = spatial(0.0, 0.0, 2.0);
    let m = hold(&r, &q, HOLD);
    let mut errors = Vec::new();
    for compensate in [false, true] {
        let options = ComputedTorqueOptions {
            measure: Measure::Winches,
            stretch_compensation: compensate,
            ..Default::default()
        };
        let mut ctl = ComputedTorque::new(&r, &options).unwrap();
        let res = run(&r, &m, &mut ctl);
        errors.push(*res.position_error.last().unwrap());
    }
    eprintln!(
        "winches measured: final error {:.3e} m without, {:.3e} m with compensation",
        errors[0], errors[1]
    );
    assert!(
        errors[0] > 1e-3,
        "the stretch shows as sag: {:e}",
        errors[0]
    );
    assert!(errors[1] < 1e-2 * errors[0], "compensated {:e}", errors[1]);
}

fn ipanema() -> CableRobot {
    CableRobot::builtin("ipanema1")
        .unwrap()
        .with_cable_elasticity(2e5, 50.0)
        .unwrap()
        .with_winches(0.05, 0.05, 0.0)
        .unwrap()
}

/// IPAnema 1 starts pretensioned ([`TrackOptions::pretension`]): from the
/// sagged start with unstretched cables (EA 2e5 N) its fully constrained
/// platform hangs turned by 0.035 rad on its upper cables, and the
/// computed-torque command there has no feasible distribution (measured
/// max-min margin −132 N with f in [0, 720] N). With f_min = 0 the
/// min-norm distribution puts cables at 0 N, slack on the elastic plant
/// (measured: min tension 0.00 N, cable 5); the closed form, for the
/// controller and the pretension, keeps them near the middle of the range
/// (measured: min tension 201 N, errors 3.1e-5 m and 4.0e-5 rad).
#[test]
fn ipanema_tracks_a_move_with_its_orientation_held_and_every_cable_taut() {
    let r = ipanema();
    let h = r.home().position();
    let a = spatial(h.x - 0.2, h.y - 0.1, h.z);
    let b = spatial(h.x + 0.2, h.y + 0.1, h.z + 0.1);
    let m = concat(
        &hold(&r, &a, 0.5),
        &pose_move(&r, &a, &b, 2.0, MoveLaw::Quintic, DEFAULT_TRACK_DT).unwrap(),
    );
    let options = TrackOptions {
        pretension: true,
        ..Default::default()
    };
    let mut ctl = ComputedTorque::new(
        &r,
        &ComputedTorqueOptions {
            method: Method::ClosedForm,
            ..Default::default()
        },
    )
    .unwrap();
    let res = track(&r, &m.q, &m.qd, &m.qdd, 0.0, &mut ctl, &options).unwrap();
    let ep = res.position_error[500..]
        .iter()
        .fold(0.0f64, |a, &e| a.max(e));
    let er = res.orientation_error[500..]
        .iter()
        .fold(0.0f64, |a, &e| a.max(e));
    eprintln!("ipanema: max position error {ep:.3e} m, orientation {er:.3e} rad, min tension {:.2} N (cable {})", res.summary.min_tension, res.summary.min_tension_cable);
    assert!(ep < 1e-3 && er < 1e-3, "{ep:e} m, {er:e} rad");
    assert!(res.slack.is_empty(), "{:?}", res.slack.first());
    assert!(res.summary.min_tension > r.f_min().max() + 10.0);
}

fn point4() -> CableRobot {
    CableRobot::builtin("point4")
        .unwrap()
        .with_cable_elasticity(1e4, 1.0)
        .unwrap()
        .with_winches(0.02, 1e-4, 0.0)
        .unwrap()
}

fn point4_move() -> PoseMove {
    let r = point4();
    let (a, b) = ([-0.1, -0.1, 0.5], [0.1, 0.15, 0.7]);
    concat(
        &hold(&r, &a, 0.5),
        &pose_move(&r, &a, &b, 1.5, MoveLaw::Quintic, DEFAULT_TRACK_DT).unwrap(),
    )
}

#[test]
fn point4_tracks_a_move_with_either_controller() {
    let r = point4();
    let m = point4_move();
    let res = run(&r, &m, &mut ct(&r, Measure::Pose));
    let e = res.position_error[500..]
        .iter()
        .fold(0.0f64, |a, &e| a.max(e));
    let mut pd = WinchPd::new(&r, &WinchPdOptions::default()).unwrap();
    let res_pd = run(&r, &m, &mut pd);
    let e_pd = res_pd.position_error[500..]
        .iter()
        .fold(0.0f64, |a, &e| a.max(e));
    eprintln!("point4: computed torque {e:.3e} m, winch PD {e_pd:.3e} m");
    assert!(e < 1e-3, "computed torque {e:e}");
    assert!(e_pd < 2e-3, "winch PD {e_pd:e}");
    assert!(res.slack.is_empty());
}

#[test]
fn the_tracking_error_falls_with_the_gains() {
    let r = point4();
    let m = point4_move();
    let mut errors = Vec::new();
    for omega in [5.0, 10.0, 20.0] {
        let options = ComputedTorqueOptions {
            gains: Some(TaskGains::tuned(&r, omega, 1.0).unwrap()),
            winch_gains: Some(WinchGains::tuned(&r, 5.0 * omega, 1.0, 0.0).unwrap()),
            ..Default::default()
        };
        let mut ctl = ComputedTorque::new(&r, &options).unwrap();
        let res = run(&r, &m, &mut ctl);
        errors.push(
            res.position_error[500..]
                .iter()
                .fold(0.0f64, |a, &e| a.max(e)),
        );
    }
    eprintln!("errors at 5, 10, 20 rad/s: {errors:?}");
    assert!(errors[1] < errors[0] && errors[2] < errors[1], "{errors:?}");
}

#[test]
fn a_reference_outside_the_workspace_is_refused_before_the_run() {
    let r = point4();
    // Up to the exits' height: the cables cannot hold the weight there.
    let (a, b) = ([0.0, 0.0, 0.5], [0.0, 0.0, 1.449]);
    let m = pose_move(&r, &a, &b, 1.0, MoveLaw::Quintic, DEFAULT_TRACK_DT).unwrap();
    let mut ctl = ct(&r, Measure::Pose);
    let e = track(
        &r,
        &m.q,
        &m.qd,
        &m.qdd,
        0.0,
        &mut ctl,
        &TrackOptions::default(),
    )
    .unwrap_err();
    match e {
        Error::WrenchInfeasible { what, pose, margin } => {
            eprintln!("refused: {what} at {pose:?}, margin {margin}");
            assert!(what.starts_with("reference sample "));
            assert!(margin < 0.0 && pose.len() == 3 && pose[2] > 0.5);
        }
        e => panic!("{e}"),
    }
}
