use nalgebra::DVector;
use proptest::prelude::*;

use super::*;
use crate::dynamics::inverse::Motion;
use crate::model::robot::Robot;

/// IPAnema 1 with its centre of mass off the reference point and a full
/// inertia tensor, so that every term of Newton-Euler is at work.
fn offset_robot() -> CableRobot {
    let mut spec = CableRobot::builtin("ipanema1").unwrap().spec().clone();
    spec.platform.com = [0.03, -0.02, 0.05];
    spec.platform.inertia = [[0.9, 0.1, -0.05], [0.1, 0.7, 0.08], [-0.05, 0.08, 1.1]];
    CableRobot::new(spec).unwrap()
}

fn tilted(r: &CableRobot) -> Pose {
    r.home().moved(&[0.05, -0.03, 0.02, 0.1, -0.2, 0.3])
}

const TWIST: [f64; 6] = [0.3, -0.2, 0.1, 1.5, -2.0, 2.5];

/// Total energy `T + V` after `steps` RK4 steps of `h` from `pose`, `twist`
/// with no cable force.
fn energy_drift(r: &CableRobot, h: f64, steps: usize) -> f64 {
    let zero = vec![0.0; r.cable_count()];
    let load = ExternalLoad::default();
    let (mut pose, mut twist) = (tilted(r), TWIST.to_vec());
    let energy = |p: &Pose, t: &[f64]| {
        r.kinetic_energy(p, t, 0.0).unwrap() + r.potential_energy(p, 0.0).unwrap()
    };
    let e0 = energy(&pose, &twist);
    let mut next = twist.clone();
    for _ in 0..steps {
        pose = r
            .platform_step(&pose, &twist, &zero, &load, h, &mut next)
            .unwrap();
        twist.copy_from_slice(&next);
    }
    (energy(&pose, &twist) - e0).abs()
}

#[test]
fn free_flight_conserves_energy_to_fourth_order() {
    let r = offset_robot();
    let coarse = energy_drift(&r, 4e-3, 250);
    let fine = energy_drift(&r, 2e-3, 500);
    // A 1 s tumbling free flight: RK4's error falls as h^4.
    assert!(coarse < 1e-6, "drift {coarse:e} J");
    assert!(coarse / fine > 12.0, "drift ratio {}", coarse / fine);
}

#[test]
fn kinetic_energy_changes_at_the_power_of_the_applied_forces() {
    let r = offset_robot();
    let forces: Vec<f64> = (0..r.cable_count())
        .map(|i| 50.0 + 10.0 * i as f64)
        .collect();
    let ext = [1.0, -2.0, 3.0, 0.4, -0.5, 0.6];
    let load = ExternalLoad {
        wrench: Some(&ext),
        payload: 1.5,
    };
    let h = 1e-4;
    let (pose, twist) = (tilted(&r), TWIST.to_vec());
    // One step forwards and one backwards (negative time through the
    // reversed twist of the same state is not the same motion, so step
    // from an earlier state instead).
    let mut mid = vec![0.0; 6];
    let start = pose;
    let pose_mid = r
        .platform_step(&start, &twist, &forces, &load, h, &mut mid)
        .unwrap();
    let mut end = vec![0.0; 6];
    let pose_end = r
        .platform_step(&pose_mid, &mid, &forces, &load, h, &mut end)
        .unwrap();
    let t = |p: &Pose, v: &[f64]| r.kinetic_energy(p, v, load.payload).unwrap();
    let rate = (t(&pose_end, &end) - t(&start, &twist)) / (2.0 * h);
    let mut applied = vec![0.0; 6];
    r.cable_wrench_into(&pose_mid, &forces, &mut applied)
        .unwrap();
    let mut g = vec![0.0; 6];
    r.gravity_terms_into(&pose_mid, load.payload, &mut g)
        .unwrap();
    let power: f64 = (0..6).map(|i| mid[i] * (applied[i] + ext[i] - g[i])).sum();
    assert!(
        (rate - power).abs() < 1e-6 * power.abs(),
        "{rate} vs {power}"
    );
}

#[test]
fn the_momentum_changes_at_the_applied_force() {
    let r = offset_robot();
    let forces: Vec<f64> = (0..r.cable_count())
        .map(|i| 80.0 - 5.0 * i as f64)
        .collect();
    let load = ExternalLoad::default();
    let h = 1e-4;
    let momentum = |p: &Pose, v: &[f64]| {
        let b = r.body(p, 0.0).unwrap();
        let (lin, w) = r.twist_vectors(v);
        (lin + w.cross(&b.com)) * b.mass
    };
    let (start, twist) = (tilted(&r), TWIST.to_vec());
    let (mut mid, mut end) = (vec![0.0; 6], vec![0.0; 6]);
    let pose_mid = r
        .platform_step(&start, &twist, &forces, &load, h, &mut mid)
        .unwrap();
    let pose_end = r
        .platform_step(&pose_mid, &mid, &forces, &load, h, &mut end)
        .unwrap();
    let rate = (momentum(&pose_end, &end) - momentum(&start, &twist)) / (2.0 * h);
    let mut applied = vec![0.0; 6];
    r.cable_wrench_into(&pose_mid, &forces, &mut applied)
        .unwrap();
    let weight = r.gravity_wrench(&pose_mid, 0.0).unwrap();
    for i in 0..3 {
        let force = applied[i] + weight[i];
        assert!(
            (rate[i] - force).abs() < 1e-6 * force.abs().max(1.0),
            "{i}: {} vs {force}",
            rate[i]
        );
    }
}

#[test]
fn the_cable_wrench_is_the_wrench_matrix_times_the_forces() {
    for name in CableRobot::BUILTINS {
        let r = CableRobot::builtin(name).unwrap();
        let pose = r.home();
        let f = DVector::from_fn(r.cable_count(), |i, _| 10.0 + i as f64);
        let mut out = vec![0.0; r.dof()];
        r.cable_wrench_into(&pose, f.as_slice(), &mut out).unwrap();
        let expected = r.wrench_matrix(&pose).unwrap() * &f;
        for (a, b) in out.iter().zip(expected.iter()) {
            assert!(
                (a - b).abs() < 1e-12 * b.abs().max(1.0),
                "{name}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn a_level_motion_of_the_paper_robot_needs_the_wrench_of_its_level_statics() {
    let r = CableRobot::builtin("paper").unwrap();
    let paper = Robot::paper();
    let q = paper.home() + nalgebra::Vector4::new(0.05, -0.04, 0.03, 0.1);
    let pose = Pose::level(q.x, q.y, q.z, q.w);
    let (a, yaw_rate, yaw_acc) = ([0.4, -0.3, 0.7], 0.8, -1.2);
    let twist = [0.2, 0.1, -0.3, 0.0, 0.0, yaw_rate];
    let accel = [a[0], a[1], a[2], 0.0, 0.0, yaw_acc];
    let motion = Motion {
        pose,
        twist: &twist,
        accel: &accel,
    };
    let mut w = [0.0; 6];
    r.required_wrench_into(&motion, &ExternalLoad::default(), &mut w)
        .unwrap();
    let level = paper
        .level_statics(&q, crate::dynamics::Payload::NONE)
        .unwrap()
        .wrench;
    let (m, iz) = (paper.mass(), paper.inertia_z());
    let expected = [
        m * a[0] - level[0],
        m * a[1] - level[1],
        m * a[2] - level[2],
        -level[3],
        -level[4],
        iz * yaw_acc - level[5],
    ];
    for i in 0..6 {
        assert!(
            (w[i] - expected[i]).abs() <= 1e-12 * m * r.gravity(),
            "{i}: {} vs {}",
            w[i],
            expected[i]
        );
    }
    assert!((w[2] - m * (a[2] + r.gravity())).abs() < 1e-12 * m * r.gravity());
}

#[test]
fn a_point_mass_accelerates_at_the_force_over_its_mass() {
    for name in ["point4", "example_point_xz", "example_point_xz_4_cables"] {
        let r = CableRobot::builtin(name).unwrap();
        let n = r.dof();
        let pose = r.home();
        let f: Vec<f64> = (0..r.cable_count()).map(|i| 3.0 + i as f64).collect();
        let acc = r
            .forward_dynamics(
                &pose,
                &vec![0.1; n],
                &f,
                &ExternalLoad {
                    wrench: None,
                    payload: 0.5,
                },
            )
            .unwrap();
        let wf = r.wrench_matrix(&pose).unwrap() * DVector::from_vec(f.clone());
        let m = r.platform().mass + 0.5;
        for i in 0..n {
            let g = if i == n - 1 { -r.gravity() } else { 0.0 };
            assert!(
                (acc[i] - (wf[i] / m + g)).abs() < 1e-12 * (1.0 + acc[i].abs()),
                "{name} {i}"
            );
        }
    }
}

#[test]
fn rk4_keeps_the_quaternion_unit() {
    let r = offset_robot();
    let zero = vec![0.0; r.cable_count()];
    let (mut pose, mut twist) = (r.home(), vec![0.0, 0.0, 0.0, 20.0, -15.0, 30.0]);
    let mut next = twist.clone();
    for _ in 0..2000 {
        pose = r
            .platform_step(
                &pose,
                &twist,
                &zero,
                &ExternalLoad::default(),
                1e-3,
                &mut next,
            )
            .unwrap();
        twist.copy_from_slice(&next);
        assert!((pose.rotation().quaternion().norm() - 1.0).abs() < 4.0 * f64::EPSILON);
    }
}

#[test]
fn bad_input_is_a_typed_error_naming_the_field() {
    let r = offset_robot();
    let pose = r.home();
    let load = ExternalLoad::default();
    let f = vec![1.0; r.cable_count()];
    let named = |e: Error, name: &str| match e {
        Error::WrongSize { field, .. } | Error::NonFinite { field, .. } => field == name,
        Error::InvalidArgument { field, .. } | Error::Negative { field, .. } => field == name,
        _ => false,
    };
    let fd = |twist: &[f64], forces: &[f64], load: &ExternalLoad<'_>| {
        r.forward_dynamics(&pose, twist, forces, load).unwrap_err()
    };
    assert!(named(fd(&[0.0; 5], &f, &load), "twist"));
    assert!(named(fd(&[0.0; 6], &f[1..], &load), "forces"));
    let mut nan = f.clone();
    nan[3] = f64::NAN;
    assert!(named(fd(&[0.0; 6], &nan, &load), "forces[3]"));
    assert!(named(
        fd(&[0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0], &f, &load),
        "twist[1]"
    ));
    let short = [0.0; 3];
    assert!(named(
        fd(
            &[0.0; 6],
            &f,
            &ExternalLoad {
                wrench: Some(&short),
                payload: 0.0
            }
        ),
        "wrench"
    ));
    assert!(named(
        fd(
            &[0.0; 6],
            &f,
            &ExternalLoad {
                wrench: None,
                payload: -1.0
            }
        ),
        "payload"
    ));
    assert!(named(
        fd(
            &[0.0; 6],
            &f,
            &ExternalLoad {
                wrench: None,
                payload: f64::NAN
            }
        ),
        "payload"
    ));
    let point = Pose::point(pose.position());
    assert!(named(
        r.forward_dynamics(&point, &[0.0; 6], &f, &load)
            .unwrap_err(),
        "pose"
    ));
    let mut out = vec![0.0; 6];
    let e = r
        .platform_step(&pose, &[0.0; 6], &f, &load, 0.0, &mut out)
        .unwrap_err();
    assert!(
        matches!(e, Error::NonPositive { ref field, .. } if field == "h"),
        "{e:?}"
    );
    let e = r
        .platform_step(&pose, &[0.0; 6], &f, &load, f64::NAN, &mut out)
        .unwrap_err();
    assert!(
        matches!(e, Error::NonFinite { ref field, .. } if field == "h"),
        "{e:?}"
    );
    let motion = Motion {
        pose,
        twist: &[0.0; 6],
        accel: &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0],
    };
    let e = r
        .required_wrench_into(&motion, &load, &mut out)
        .unwrap_err();
    assert!(named(e, "accel[2]"));
    // A spatial platform without inertia has a singular mass matrix.
    let mut spec = r.spec().clone();
    spec.platform.inertia = [[0.0; 3]; 3];
    let flat = CableRobot::new(spec).unwrap();
    let e = flat
        .forward_dynamics(&pose, &[0.0; 6], &f, &load)
        .unwrap_err();
    assert!(named(e, "platform.inertia"));
}

fn any_state() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>, f64)> {
    (
        proptest::collection::vec(-0.3..0.3f64, 6),
        proptest::collection::vec(-3.0..3.0f64, 6),
        proptest::collection::vec(0.0..500.0f64, 8),
        0.0..20.0f64,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_mass_matrix_is_symmetric_positive_definite((dx, _v, _f, payload) in any_state()) {
        let r = offset_robot();
        let pose = r.home().moved(&dx);
        let m = r.mass_matrix(&pose, payload).unwrap();
        prop_assert_eq!(&m, &m.transpose());
        prop_assert!(m.clone().cholesky().is_some());
        prop_assert!(m.symmetric_eigenvalues().min() > 0.0);
    }

    #[test]
    fn inverse_dynamics_of_forward_dynamics_is_the_cable_wrench(
        (dx, twist, forces, payload) in any_state()
    ) {
        let r = offset_robot();
        let pose = r.home().moved(&dx);
        let ext = [1.0, 2.0, -3.0, 0.1, -0.2, 0.3];
        let load = ExternalLoad { wrench: Some(&ext), payload };
        let accel = r.forward_dynamics(&pose, &twist, &forces, &load).unwrap();
        let mut w = [0.0; 6];
        r.required_wrench_into(&Motion { pose, twist: &twist, accel: &accel }, &load, &mut w).unwrap();
        let wf = r.wrench_matrix(&pose).unwrap() * DVector::from_vec(forces.clone());
        let scale = forces.iter().sum::<f64>().max(1.0) + (r.platform().mass + payload) * r.gravity();
        for i in 0..6 {
            prop_assert!((w[i] - wf[i]).abs() < 1e-11 * scale, "{}: {} vs {}", i, w[i], wf[i]);
        }
    }
}

#[test]
fn the_angular_momentum_about_the_centre_of_mass_changes_at_the_moment_about_it() {
    let r = offset_robot();
    let forces: Vec<f64> = (0..r.cable_count())
        .map(|i| 60.0 + 7.0 * i as f64)
        .collect();
    let load = ExternalLoad::default();
    let h = 1e-4;
    let spin = |p: &Pose, v: &[f64]| {
        let b = r.body(p, 0.0).unwrap();
        b.inertia * r.twist_vectors(v).1
    };
    let (start, twist) = (tilted(&r), TWIST.to_vec());
    let (mut mid, mut end) = (vec![0.0; 6], vec![0.0; 6]);
    let pose_mid = r
        .platform_step(&start, &twist, &forces, &load, h, &mut mid)
        .unwrap();
    let pose_end = r
        .platform_step(&pose_mid, &mid, &forces, &load, h, &mut end)
        .unwrap();
    let rate = (spin(&pose_end, &end) - spin(&start, &twist)) / (2.0 * h);
    let mut applied = vec![0.0; 6];
    r.cable_wrench_into(&pose_mid, &forces, &mut applied)
        .unwrap();
    let c = r.body(&pose_mid, 0.0).unwrap().com;
    let force = Vector3::new(applied[0], applied[1], applied[2]);
    // Gravity acts at the centre of mass: no moment about it.
    let moment = Vector3::new(applied[3], applied[4], applied[5]) - c.cross(&force);
    for i in 0..3 {
        assert!(
            (rate[i] - moment[i]).abs() < 1e-6 * moment.norm(),
            "{i}: {} vs {}",
            rate[i],
            moment[i]
        );
    }
}
