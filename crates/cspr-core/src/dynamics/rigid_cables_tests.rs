use nalgebra::{DVector, UnitQuaternion, Vector3};

use super::*;
use crate::dynamics::platform::ExternalLoad;
use crate::elastic::general::{GeneralElasticModel, GeneralElasticPlant};
use crate::kinematics::FkOptions;
use crate::statics::distribution::Method;
use crate::statics::robot::Load;

fn robocrane() -> CableRobot {
    CableRobot::builtin("robocrane").unwrap()
}

/// `robot` with no winch friction.
fn frictionless(robot: &CableRobot) -> CableRobot {
    let mut spec = robot.spec().clone();
    spec.winches.iter_mut().for_each(|w| w.friction = 0.0);
    CableRobot::new(spec).unwrap()
}

/// The first `m` cables and winches of built-in `name`, each winch of
/// inertia `inertia` (kg m^2) and friction 0.02 N m s/rad.
fn first_cables(name: &str, m: usize, inertia: f64) -> CableRobot {
    let mut spec = CableRobot::builtin(name).unwrap().spec().clone();
    spec.cables.truncate(m);
    spec.winches.truncate(m);
    spec.winches.iter_mut().for_each(|w| {
        w.inertia = inertia;
        w.friction = 0.02;
    });
    CableRobot::new(spec).unwrap()
}

/// A pose of robocrane off its symmetric home: moved and turned.
fn tilted() -> Pose {
    Pose::spatial(
        Vector3::new(0.12, -0.07, 1.15),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.06, -0.04, 0.25)),
    )
}

/// One robot of each platform kind with m = n = k, a pose and a twist.
fn square_robots() -> Vec<(CableRobot, Pose, Vec<f64>)> {
    vec![
        (robocrane(), tilted(), vec![0.2, -0.1, 0.15, 0.4, -0.3, 0.8]),
        (
            first_cables("point4", 3, 2e-3),
            Pose::point(Vector3::new(0.1, -0.2, 0.5)),
            vec![0.3, 0.2, -0.1],
        ),
        // Massless winches: the forces are the torques over the radius.
        (
            first_cables("point4", 3, 0.0),
            Pose::point(Vector3::new(0.1, -0.2, 0.5)),
            vec![0.3, 0.2, -0.1],
        ),
        (
            first_cables("example_point_xz", 2, 1e-2),
            Pose::planar(0.9, 1.1),
            vec![-0.2, 0.3],
        ),
    ]
}

fn relative(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn only_square_robots_with_one_winch_per_cable_are_taken() {
    let refused = |r: &CableRobot| match RigidCableModel::new(r) {
        Err(Error::RigidCablesNotSquare {
            dof,
            cables,
            winches,
            winches_used,
        }) => (dof, cables, winches, winches_used),
        other => panic!("{other:?}"),
    };
    for (name, counts) in [
        ("paper", (6, 8, 4, 4)),
        ("ipanema1", (6, 8, 8, 8)),
        ("point4", (3, 4, 4, 4)),
        ("example_point_xz", (2, 3, 3, 3)),
        ("example_point_xz_4_cables", (2, 4, 4, 4)),
    ] {
        assert_eq!(
            refused(&CableRobot::builtin(name).unwrap()),
            counts,
            "{name}"
        );
    }
    // Six cables and six winches, but two cables on winch 0.
    let mut spec = robocrane().spec().clone();
    spec.cables[1].winch = 0;
    let shared = CableRobot::new(spec).unwrap();
    assert_eq!(refused(&shared), (6, 6, 6, 5));
    let e = RigidCableModel::new(&shared).unwrap_err().to_string();
    assert!(
        e.contains("6 DOF and 6 cables on 5 of its 6 winches"),
        "{e}"
    );
    // A seventh winch without a cable.
    let mut spec = robocrane().spec().clone();
    spec.winches.push(spec.winches[0]);
    assert_eq!(refused(&CableRobot::new(spec).unwrap()), (6, 6, 7, 6));
    for (r, _, _) in square_robots() {
        assert!(RigidCableModel::new(&r).is_ok());
    }
}

#[test]
fn the_state_puts_the_winches_where_the_cables_are() {
    for (robot, pose, twist) in square_robots() {
        let model = RigidCableModel::new(&robot).unwrap();
        let x = model.state(&pose, &twist).unwrap();
        let drift = model.constraint_drift(x.as_slice()).unwrap();
        assert!(drift.length < 1e-15 && drift.rate < 1e-15, "{drift:?}");
        let l = model.layout();
        let lengths = robot.cable_lengths(&pose).unwrap();
        let rates = robot.cable_length_rates(&pose, &twist).unwrap();
        for (i, c) in robot.cables().iter().enumerate() {
            let r = robot.winches()[c.winch].radius;
            let rest = robot.home_lengths()[i] + r * x[l.angles() + c.winch];
            assert!((rest - lengths[i]).abs() < 1e-15);
            assert!((r * x[l.rates() + c.winch] - rates[i]).abs() < 1e-14);
        }
        // The same pose, its quaternion normalised again.
        let back = model.pose(x.as_slice()).unwrap();
        assert_eq!(back.position(), pose.position());
        assert!(back.rotation().angle_to(&pose.rotation()) < 1e-15);
    }
}

/// The derivative satisfies each of the three equations, checked with
/// the crate's own platform dynamics, winch law and winch kinematics.
#[test]
fn the_derivative_solves_platform_winch_and_constraint_equations() {
    for (robot, pose, twist) in square_robots() {
        let model = RigidCableModel::new(&robot).unwrap();
        let l = model.layout();
        let x = model.state(&pose, &twist).unwrap();
        let hold = model.holding(&pose, 0.0).unwrap();
        let n = l.dof;
        for payload in [0.0, 0.7] {
            let tau: Vec<f64> = (0..n)
                .map(|w| hold.torques[w] * (1.0 + 0.2 * (w as f64 - 1.5)))
                .collect();
            let (d, f) = model.derivative(x.as_slice(), &tau, payload).unwrap();
            let accel = &d.as_slice()[l.twist()..l.angles()];
            let alpha_dd = &d.as_slice()[l.rates()..];
            // The platform: M ẍ + C + G = W f.
            let load = ExternalLoad {
                wrench: None,
                payload,
            };
            let fd = robot
                .forward_dynamics(&pose, &twist, f.as_slice(), &load)
                .unwrap();
            assert!(relative(accel, &fd) < 1e-12, "{accel:?} {fd:?}");
            // The winches: τ = r f − J α'' − ν α'.
            let mut back = vec![0.0; n];
            robot
                .winch_torques_into(
                    f.as_slice(),
                    &x.as_slice()[l.rates()..],
                    alpha_dd,
                    &mut back,
                )
                .unwrap();
            assert!(relative(&back, &tau) < 1e-12, "{back:?} {tau:?}");
            // The constraint, twice differentiated: r α'' = L''.
            let (mut rates, mut follow) = (vec![0.0; n], vec![0.0; n]);
            robot
                .winch_motion_into(&pose, &twist, accel, &mut rates, &mut follow)
                .unwrap();
            assert!(
                relative(alpha_dd, &follow) < 1e-12,
                "{alpha_dd:?} {follow:?}"
            );
            // And the first: α'' of the state is its rate.
            assert_eq!(
                &d.as_slice()[l.angles()..l.rates()],
                &x.as_slice()[l.rates()..]
            );
        }
    }
}

#[test]
fn holding_torques_keep_the_platform_still_at_the_statics_forces() {
    let robot = robocrane();
    let pose = tilted();
    let model = RigidCableModel::new(&robot).unwrap();
    let payload = 1.5;
    let hold = model.holding(&pose, payload).unwrap();
    // The unique tension distribution of a square robot, by the statics.
    let d = robot
        .tension_distribution(
            &pose,
            &Load {
                payload,
                ..Load::default()
            },
            Method::MinNorm,
        )
        .unwrap();
    eprintln!("holding forces {} (statics {})", hold.forces, d.tensions);
    assert!(hold.forces.iter().all(|&f| f > robot.cables()[0].f_min));
    assert!(
        relative(hold.forces.as_slice(), d.tensions.as_slice()) < 1e-9,
        "{} {}",
        hold.forces,
        d.tensions
    );
    for (w, c) in robot.cables().iter().enumerate() {
        assert_eq!(c.winch, w);
        assert_eq!(hold.torques[w], robot.winches()[w].radius * hold.forces[w]);
    }
    let mut plant = RigidCablePlant::new(&robot, &pose, payload).unwrap();
    let x0 = plant.state().clone();
    for _ in 0..1000 {
        plant.step(hold.torques.as_slice(), 1e-3).unwrap();
        let gap = relative(plant.step_forces().as_slice(), hold.forces.as_slice());
        assert!(gap < 1e-12, "{gap:e}");
    }
    let moved = (plant.state() - &x0).amax();
    eprintln!("held for 1 s: state moved {moved:e}");
    // The net wrench at the start is rounding, ~1e-15 of the weight: over
    // 1 s it moves the platform by ~0.5 1e-15 g t^2.
    assert!(moved < 1e-12, "{moved:e}");
    let low = plant.lowest_force().unwrap();
    assert!(low.force > 0.0);
    assert!(plant.negative_force_steps().iter().all(|&s| s == 0));
}

/// Torques that vary about the holding torques `hold` (N m): winch `w`
/// gets `1 + a_w (1 − cos(2π f_w t))` times its holding torque, so that
/// the motion starts smoothly from rest and moves every DOF.
fn wobble(hold: &DVector<f64>, t: f64, amplitude: f64) -> Vec<f64> {
    hold.iter()
        .enumerate()
        .map(|(w, h)| {
            let a = amplitude * [1.0, -0.6, 0.8, -1.0, 0.4, -0.3][w % 6];
            let f = 1.0 + 0.37 * w as f64;
            h * (1.0 + a * (1.0 - (std::f64::consts::TAU * f * t).cos()))
        })
        .collect()
}

/// Largest constraint drift over `seconds` of wobbling from rest at the
/// tilted pose, at step `h`; and the plant at the end.
fn drift_run(h: f64, seconds: f64) -> (ConstraintDrift, RigidCablePlant) {
    let robot = robocrane();
    let mut plant = RigidCablePlant::new(&robot, &tilted(), 0.0).unwrap();
    let hold = plant.model().holding(&tilted(), 0.0).unwrap();
    let steps = (seconds / h).round() as usize;
    let mut worst = ConstraintDrift {
        length: 0.0,
        rate: 0.0,
    };
    for s in 0..steps {
        let tau = wobble(&hold.torques, s as f64 * h, 0.1);
        plant.step(&tau, h).unwrap();
        let d = plant
            .model()
            .constraint_drift(plant.state().as_slice())
            .unwrap();
        worst.length = worst.length.max(d.length);
        worst.rate = worst.rate.max(d.rate);
    }
    (worst, plant)
}

#[test]
fn constraint_drift_is_small_and_falls_at_fourth_order() {
    let (coarse, _) = drift_run(2e-3, 2.0);
    let (fine, plant) = drift_run(1e-3, 2.0);
    let moved = (plant.pose().unwrap().position() - tilted().position()).norm();
    eprintln!(
        "constraint drift over 2 s: {coarse:?} at h = 2e-3, {fine:?} at 1e-3; moved {moved} m"
    );
    assert!(moved > 1e-2, "the platform must move: {moved}");
    assert!(fine.length < 1e-10 && fine.rate < 1e-9, "{fine:?}");
    // RK4's local error is O(h^5) and the drift sums it: O(h^4), a ratio of
    // 16 when h halves.
    let (rl, rr) = (coarse.length / fine.length, coarse.rate / fine.rate);
    assert!((12.0..20.0).contains(&rl), "{rl}");
    assert!((12.0..20.0).contains(&rr), "{rr}");
}

#[test]
fn forward_kinematics_of_the_winch_angles_gives_the_pose() {
    let (drift, plant) = drift_run(1e-3, 1.0);
    let model = plant.model();
    let robot = model.robot();
    let l = model.layout();
    let x = plant.state();
    let lengths: Vec<f64> = robot
        .cables()
        .iter()
        .enumerate()
        .map(|(i, c)| {
            robot.home_lengths()[i] + robot.winches()[c.winch].radius * x[l.angles() + c.winch]
        })
        .collect();
    let pose = plant.pose().unwrap();
    let fk = robot
        .forward_kinematics(&lengths, Some(&tilted()), &FkOptions::default())
        .unwrap();
    let dp = (fk.position() - pose.position()).norm();
    let dr = fk.rotation().angle_to(&pose.rotation());
    eprintln!("FK of the winch angles after 1 s: {dp:e} m, {dr:e} rad (drift {drift:?})");
    // The lengths differ from the pose's by the drift, or by FK's own
    // tolerance; W⁻ᵀ maps a length error to the pose with a gain of
    // 1 / σ_min(W), below 3 (robocrane's smallest singular value at home
    // is 0.36, and per radian the lever is 0.3 m).
    let bound = drift.length.max(FkOptions::default().tolerance);
    assert!(dp < 5.0 * bound && dr < 20.0 * bound, "{dp:e} {dr:e}");
}

#[test]
fn the_energy_changes_at_the_power_of_the_motors_and_the_friction() {
    // At moving states, d/dt E along x' (central difference) against
    // −τ · α' − Σ ν α'².
    for (robot, pose, twist) in square_robots() {
        let model = RigidCableModel::new(&robot).unwrap();
        let l = model.layout();
        let x = model.state(&pose, &twist).unwrap();
        let hold = model.holding(&pose, 0.0).unwrap();
        let tau: Vec<f64> = hold.torques.iter().map(|t| 1.3 * t - 0.05).collect();
        let (d, _) = model.derivative(x.as_slice(), &tau, 0.4).unwrap();
        let eps = 1e-5;
        let e = |s: f64| model.energy((&x + &d * s).as_slice(), 0.4).unwrap();
        let de = (e(eps) - e(-eps)) / (2.0 * eps);
        let rates = &x.as_slice()[l.rates()..];
        let power: f64 = robot
            .winches()
            .iter()
            .enumerate()
            .map(|(w, winch)| -tau[w] * rates[w] - winch.friction * rates[w] * rates[w])
            .sum();
        eprintln!(
            "{}: dE/dt {de} W, motors and friction {power} W",
            robot.name()
        );
        assert!(
            (de - power).abs() < 1e-6 * power.abs().max(1.0),
            "{de} {power}"
        );
    }
}

/// Largest |E + τ · (α − α0) − E0| (J) over `seconds` at step `h`:
/// frictionless robocrane started at the tilted pose with a twist, under
/// the constant torques that hold it at home. The torques' work is
/// `−τ · (α − α0)`.
fn energy_drift(h: f64, seconds: f64) -> (f64, f64) {
    let robot = frictionless(&robocrane());
    let model = RigidCableModel::new(&robot).unwrap();
    let x = model
        .state(&tilted(), &[0.1, -0.2, 0.05, 0.3, 0.2, -0.5])
        .unwrap();
    let tau = model.holding(&robot.home(), 0.0).unwrap().torques;
    let l = model.layout();
    let mut plant = RigidCablePlant::from_state(model, x.as_slice(), 0.0).unwrap();
    let total = |p: &RigidCablePlant| {
        let work: f64 = (0..l.winches)
            .map(|w| -tau[w] * (p.state()[l.angles() + w] - x[l.angles() + w]))
            .sum();
        p.energy().unwrap() - work
    };
    let (e0, energy0) = (total(&plant), plant.energy().unwrap());
    let mut worst: f64 = 0.0;
    let mut swing: f64 = 0.0;
    for _ in 0..(seconds / h).round() as usize {
        plant.step(tau.as_slice(), h).unwrap();
        worst = worst.max((total(&plant) - e0).abs());
        swing = swing.max((plant.energy().unwrap() - energy0).abs());
    }
    (worst, swing)
}

#[test]
fn with_no_friction_the_energy_balance_holds_to_fourth_order() {
    let (coarse, swing) = energy_drift(4e-3, 2.0);
    let (fine, _) = energy_drift(2e-3, 2.0);
    let ratio = coarse / fine;
    eprintln!(
        "energy balance over 2 s: {coarse:e} J at h = 4e-3, {fine:e} J at 2e-3, ratio {ratio}; \
         the energy itself swings by {swing} J"
    );
    assert!(fine < 1e-6, "{fine:e}");
    // RK4 is fourth order (ratio 16); on a near-harmonic oscillation its
    // energy error is one order better (32).
    assert!((12.0..40.0).contains(&ratio), "ratio {ratio}");
}

#[test]
fn negative_forces_are_reported_not_hidden() {
    // Motors paying out as hard as they would hold: the winches run out
    // faster than gravity lets the platform fall, so rigid cables must
    // push it down.
    let robot = robocrane();
    let pose = tilted();
    let mut plant = RigidCablePlant::new(&robot, &pose, 0.0).unwrap();
    let hold = plant.model().holding(&pose, 0.0).unwrap();
    let tau: Vec<f64> = hold.torques.iter().map(|t| -t).collect();
    for _ in 0..10 {
        plant.step(&tau, 1e-3).unwrap();
    }
    let low = plant.lowest_force().unwrap();
    eprintln!(
        "paying out: forces {} N, lowest {low:?}, negative steps {:?}",
        plant.step_forces(),
        plant.negative_force_steps()
    );
    assert!(plant.step_forces().iter().all(|&f| f < 0.0));
    assert!(plant.negative_force_steps().iter().all(|&s| s == 10));
    assert!(low.force < 0.0 && low.cable < 6 && low.time < 1e-2);
    let now = plant.forces(&tau).unwrap().clone();
    assert!(now.iter().all(|&f| f < 0.0), "{now}");
    // The platform falls faster than g.
    let l = plant.model().layout();
    assert!(plant.state()[l.twist() + 2] < -robot.gravity() * 1e-2);
}

#[test]
fn bad_input_is_a_typed_error() {
    let robot = robocrane();
    let model = RigidCableModel::new(&robot).unwrap();
    let x = model.state_at_rest(&robot.home()).unwrap();
    let tau = [1.0; 6];
    let field_of = |e: Error| match e {
        Error::WrongSize { field, .. }
        | Error::NonFinite { field, .. }
        | Error::Negative { field, .. }
        | Error::NonPositive { field, .. }
        | Error::InvalidArgument { field, .. }
        | Error::NonUnitQuaternion { field, .. } => field,
        e => panic!("unexpected {e:?}"),
    };
    let deriv =
        |x: &[f64], tau: &[f64], payload: f64| model.derivative(x, tau, payload).unwrap_err();
    assert_eq!(field_of(deriv(&x.as_slice()[..20], &tau, 0.0)), "state");
    let mut nan = x.clone();
    nan[2] = f64::NAN;
    assert_eq!(field_of(deriv(nan.as_slice(), &tau, 0.0)), "state[2]");
    assert_eq!(field_of(deriv(x.as_slice(), &tau[..5], 0.0)), "tau");
    let mut inf = tau;
    inf[4] = f64::INFINITY;
    assert_eq!(field_of(deriv(x.as_slice(), &inf, 0.0)), "tau[4]");
    assert_eq!(field_of(deriv(x.as_slice(), &tau, -1.0)), "payload");
    let mut tilted = x.clone();
    tilted[3] = 2.0;
    assert_eq!(field_of(deriv(tilted.as_slice(), &tau, 0.0)), "state[3..7]");
    let huge = [f64::MAX; 6];
    assert_eq!(field_of(deriv(x.as_slice(), &huge, 0.0)), "tau");
    // A cable of zero length.
    let at_exit = Pose::spatial(
        Vector3::from(robot.cables()[0].exit) - Vector3::from(robot.cables()[0].attachment),
        UnitQuaternion::identity(),
    );
    assert!(matches!(
        model.state_at_rest(&at_exit),
        Err(Error::CableTooShort { cable: 0, .. })
    ));
    // The plant.
    let mut plant = RigidCablePlant::new(&robot, &robot.home(), 0.0).unwrap();
    let before = plant.state().clone();
    assert_eq!(field_of(plant.step(&tau, 0.0).unwrap_err()), "h");
    assert_eq!(field_of(plant.step(&tau, f64::NAN).unwrap_err()), "h");
    assert_eq!(field_of(plant.step(&tau[..3], 1e-3).unwrap_err()), "tau");
    assert_eq!(field_of(plant.step(&huge, 1e-3).unwrap_err()), "tau");
    assert_eq!(plant.state(), &before, "a failed step leaves the state");
    assert!(plant.lowest_force().is_none(), "and records nothing");
    assert_eq!(field_of(plant.set_state(&[0.0; 3]).unwrap_err()), "state");
    assert_eq!(
        field_of(RigidCablePlant::new(&robot, &robot.home(), -1.0).unwrap_err()),
        "payload"
    );
    let point = Pose::point(Vector3::new(0.0, 0.0, 1.0));
    assert_eq!(
        field_of(RigidCablePlant::new(&robot, &point, 0.0).unwrap_err()),
        "pose"
    );
    assert_eq!(
        field_of(model.state(&robot.home(), &[0.0; 5]).unwrap_err()),
        "twist"
    );
    // Statics where the wrench matrix is singular: every cable from one
    // frame point to one platform point.
    let mut spec = robot.spec().clone();
    for c in &mut spec.cables {
        c.exit = [0.0, 0.0, 2.5];
        c.attachment = [0.0, 0.0, 0.0];
    }
    let degenerate = RigidCableModel::new(&CableRobot::new(spec).unwrap()).unwrap();
    assert!(matches!(
        degenerate.holding(&robot.home(), 0.0),
        Err(Error::RankDeficient {
            rows: 6,
            cols: 6,
            ..
        })
    ));
}

/// The elastic plant of `robot` (EA `ea`, N, CA = 0) at rest at `pose`
/// in the equilibrium of the rigid plant's holding forces `forces` (N):
/// each winch where its cable, stretched by its force, reaches its
/// length at `pose`, rest length `L_i / (1 + f_i / EA)`.
fn elastic_at(
    robot: &CableRobot,
    ea: f64,
    pose: &Pose,
    forces: &DVector<f64>,
) -> GeneralElasticPlant {
    let robot = robot.with_cable_elasticity(ea, 0.0).unwrap();
    let model = GeneralElasticModel::new(&robot).unwrap();
    let lengths = robot.cable_lengths(pose).unwrap();
    let mut angles = vec![0.0; robot.winch_count()];
    for (i, c) in robot.cables().iter().enumerate() {
        let rest = lengths[i] / (1.0 + forces[i] / ea);
        angles[c.winch] = (rest - robot.home_lengths()[i]) / robot.winches()[c.winch].radius;
    }
    let x = model.state_at_rest(pose, &angles).unwrap();
    GeneralElasticPlant::from_state(model, x.as_slice(), 0.0).unwrap()
}

/// Position (m) and orientation (rad) gap between the elastic plant of
/// stiffness `ea` and the rigid plant after `seconds` of the same
/// torques, at step `h`.
fn rigid_limit_gap(ea: f64, h: f64, seconds: f64) -> (f64, f64) {
    let robot = robocrane();
    let pose = tilted();
    let mut rigid = RigidCablePlant::new(&robot, &pose, 0.0).unwrap();
    let hold = rigid.model().holding(&pose, 0.0).unwrap();
    let mut elastic = elastic_at(&robot, ea, &pose, &hold.forces);
    // Both start at rest at the same pose with the same forces.
    let start = elastic.tensions().unwrap();
    assert!(
        relative(start.as_slice(), hold.forces.as_slice()) < 1e-9,
        "{start}"
    );
    for s in 0..(seconds / h).round() as usize {
        let tau = wobble(&hold.torques, s as f64 * h, 0.1);
        rigid.step(&tau, h).unwrap();
        elastic.step(&tau, h).unwrap();
    }
    assert!(rigid.lowest_force().unwrap().force > 0.0, "taut throughout");
    let (a, b) = (elastic.pose().unwrap(), rigid.pose().unwrap());
    (
        (a.position() - b.position()).norm(),
        a.rotation().angle_to(&b.rotation()),
    )
}

#[test]
fn the_elastic_plant_converges_to_the_rigid_plant_like_one_over_ea() {
    let eas = [1e5, 2e5, 4e5, 8e5, 1.6e6, 3.2e6];
    let gaps: Vec<(f64, f64)> = eas
        .iter()
        .map(|&ea| rigid_limit_gap(ea, 1e-4, 0.5))
        .collect();
    let ratios: Vec<(f64, f64)> = gaps
        .windows(2)
        .map(|g| (g[0].0 / g[1].0, g[0].1 / g[1].1))
        .collect();
    eprintln!("gap to the rigid plant at 0.5 s (m, rad) for EA {eas:?} N: {gaps:?}");
    eprintln!("ratios between successive EA: {ratios:?}");
    // The gap is c / EA plus terms of higher order in 1 / EA: the stretch
    // f L / EA moves the geometry by O(1 / EA), which changes the forces
    // by a further O(f / EA) relative (the strain, 2.2e-4 at EA = 1e5 N
    // and 22 N). Both plants start at rest in the same equilibrium and
    // the torques leave it smoothly (1 − cos), so the cables' fast axial
    // modes are hardly excited and add no oscillating term of their own.
    // The ratios measured depart from 2 by at most 1.4e-3; the band,
    // ±0.02, is ten times that, and far from the ratios of other laws
    // (1.41 for 1 / √EA, 4 for 1 / EA²).
    for (&(p, r), &ea) in ratios.iter().zip(&eas) {
        assert!((p - 2.0).abs() < 0.02, "EA {ea}: position ratio {p}");
        assert!((r - 2.0).abs() < 0.02, "EA {ea}: orientation ratio {r}");
    }
}
