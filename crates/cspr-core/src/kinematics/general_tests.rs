use super::*;
use crate::model::Robot;
use nalgebra::{UnitQuaternion, Vector4};
use proptest::prelude::*;

const WIREX_HOME_LENGTH: f64 = 2.6148040079516472;
const WIREX_LENGTHS: [f64; 4] = [
    2.5882812830138846,
    2.433762519228201,
    2.659924810967408,
    2.8019992862240346,
];
const WIREX_COLUMN: [f64; 6] = [
    -0.7881678136715315,
    0.4790823965454407,
    0.3863567714076135,
    0.023181406284456807,
    0.023181406284456807,
    0.018545125027565453,
];

fn ipanemas() -> Vec<(&'static str, CableRobot)> {
    vec![
        ("builtin", CableRobot::builtin("ipanema1").unwrap()),
        (
            "caspr",
            CableRobot::from_caspr_str(
                include_str!("../../data/caspr/IPAnema_1_bodies.xml"),
                include_str!("../../data/caspr/IPAnema_1_cables.xml"),
                None,
            )
            .unwrap(),
        ),
        (
            "wirex",
            CableRobot::from_wirex_str(include_str!("../../data/wirex/IPAnema.wcrfx")).unwrap(),
        ),
    ]
}

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose::spatial(Vector3::new(x, y, z), UnitQuaternion::identity())
}

#[test]
fn ipanema_matches_wirex_published_values_from_every_source() {
    for (source, r) in ipanemas() {
        let home = r.cable_lengths(&at(0.0, 0.0, 1.0)).unwrap();
        for l in home.iter() {
            assert!((l - WIREX_HOME_LENGTH).abs() < 1e-15, "{source}: {l}");
        }
        let pose = at(0.1, 0.2, 1.0);
        let lengths = r.cable_lengths(&pose).unwrap();
        for (i, l) in lengths.iter().enumerate() {
            let expected = WIREX_LENGTHS[i % 4];
            assert!(
                (l - expected).abs() < 1e-15,
                "{source} cable {i}: {l} vs {expected}"
            );
        }
        let w = r.wrench_matrix(&pose).unwrap();
        for (k, expected) in WIREX_COLUMN.iter().enumerate() {
            assert!(
                (w[(k, 0)] - expected).abs() < 1e-15,
                "{source} W[{k}, 0] = {} vs {expected}",
                w[(k, 0)]
            );
        }
    }
}

#[test]
fn point4_forward_kinematics_matches_the_published_case() {
    let r = CableRobot::builtin("point4").unwrap();
    let lengths: Vec<f64> = [1362.0603, 1421.83276, 1223.78845, 1153.80164]
        .iter()
        .map(|l| l * 1e-3)
        .collect();
    // The published lengths carry 1e-8 m of rounding: four equations,
    // three unknowns, so no pose fits them better than that.
    let opts = FkOptions {
        tolerance: 1e-7,
        ..Default::default()
    };
    let p = r.forward_kinematics(&lengths, None, &opts).unwrap();
    let expected = Vector3::new(-100.000, 184.880, 471.622) * 1e-3;
    // Published to 1e-3 mm.
    assert!(
        (p.position() - expected).amax() < 0.6e-6,
        "{:?}",
        p.position() * 1e3
    );
    // The same lengths at 1e-12 m are inconsistent: refused, not returned.
    match r.forward_kinematics(&lengths, None, &FkOptions::default()) {
        Err(Error::PoseNoConvergence { residual, .. }) => {
            assert!(residual > 1e-12 && residual < 1e-7)
        }
        other => panic!("{other:?}"),
    }
}

/// A spatial pose near IPAnema's home.
fn spatial_pose() -> impl Strategy<Value = Pose> {
    (
        prop::array::uniform3(-0.8..0.8f64),
        prop::array::uniform3(-0.3..0.3f64),
    )
        .prop_map(|(p, a)| {
            Pose::spatial(
                Vector3::new(p[0], p[1], 1.0 + p[2]),
                UnitQuaternion::from_scaled_axis(Vector3::from(a)),
            )
        })
}

fn point_pose() -> impl Strategy<Value = Pose> {
    prop::array::uniform3(-0.3..0.3f64)
        .prop_map(|p| Pose::point(Vector3::new(p[0], p[1], 0.5 + p[2])))
}

fn planar_pose() -> impl Strategy<Value = Pose> {
    (0.3..1.7f64, 0.2..1.5f64).prop_map(|(x, z)| Pose::planar(x, z))
}

/// Rows of `-dL/dx` by central differences along each DOF.
fn length_jacobian_fd(r: &CableRobot, pose: &Pose) -> DMatrix<f64> {
    let (n, m) = (r.dof(), r.cable_count());
    let h = 1e-6;
    let mut j = DMatrix::zeros(n, m);
    for k in 0..n {
        let mut e = vec![0.0; n];
        e[k] = h;
        let plus = r.cable_lengths(&pose.moved(&e)).unwrap();
        e[k] = -h;
        let minus = r.cable_lengths(&pose.moved(&e)).unwrap();
        j.row_mut(k)
            .copy_from(&(-(plus - minus) / (2.0 * h)).transpose());
    }
    j
}

fn check_duality(r: &CableRobot, pose: &Pose) -> std::result::Result<(), TestCaseError> {
    let w = r.wrench_matrix(pose).unwrap();
    let fd = length_jacobian_fd(r, pose);
    prop_assert!((&w - &fd).amax() < 1e-8, "W {w} vs -dL/dx {fd}");
    Ok(())
}

fn check_wdot(r: &CableRobot, pose: &Pose, xd: &[f64]) -> std::result::Result<(), TestCaseError> {
    let h = 1e-6;
    let step = |s: f64| xd.iter().map(|v| v * s).collect::<Vec<_>>();
    let plus = r.wrench_matrix(&pose.moved(&step(h))).unwrap();
    let minus = r.wrench_matrix(&pose.moved(&step(-h))).unwrap();
    let fd = (plus - minus) / (2.0 * h);
    let wd = r.wrench_matrix_dot(pose, xd).unwrap();
    prop_assert!((&wd - &fd).amax() < 1e-7, "dW/dt {wd} vs {fd}");
    let rates = r.cable_length_rates(pose, xd).unwrap();
    let fd_rates = (r.cable_lengths(&pose.moved(&step(h))).unwrap()
        - r.cable_lengths(&pose.moved(&step(-h))).unwrap())
        / (2.0 * h);
    prop_assert!((rates - fd_rates).amax() < 1e-8);
    Ok(())
}

fn check_fk(r: &CableRobot, pose: &Pose) -> std::result::Result<(), TestCaseError> {
    let lengths = r.cable_lengths(pose).unwrap();
    let back = r
        .forward_kinematics(lengths.as_slice(), None, &FkOptions::default())
        .unwrap();
    prop_assert!((back.position() - pose.position()).amax() < 1e-9);
    prop_assert!(back.rotation().angle_to(&pose.rotation()) < 1e-9);
    Ok(())
}

#[test]
fn fk_leaves_a_local_minimum_of_the_residual() {
    // From home, Levenberg-Marquardt stalls at a pose whose lengths are
    // 8.6 mm off; a restart from a turned seed finds the pose.
    let r = CableRobot::builtin("ipanema1").unwrap();
    let pose = Pose::spatial(
        Vector3::new(-0.11279544431237165, 0.5902471008939856, 1.0),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            0.9699025768269138,
            -0.14017056773958353,
            0.13751338584559494,
            -0.14398358280497042,
        )),
    );
    let lengths = r.cable_lengths(&pose).unwrap();
    let back = r
        .forward_kinematics(lengths.as_slice(), None, &FkOptions::default())
        .unwrap();
    assert!((back.position() - pose.position()).amax() < 1e-9);
    assert!(back.rotation().angle_to(&pose.rotation()) < 1e-9);
}

proptest! {
    #[test]
    fn spatial_duality_rate_and_fk(pose in spatial_pose(), xd in prop::array::uniform6(-1.0..1.0f64)) {
        for name in ["ipanema1", "paper"] {
            let r = CableRobot::builtin(name).unwrap();
            let pose = if name == "paper" {
                let p = pose.position() * 0.2 + Vector3::new(0.6, 0.6, 0.4);
                Pose::spatial(p, pose.rotation().powf(0.3))
            } else {
                pose
            };
            check_duality(&r, &pose)?;
            check_wdot(&r, &pose, &xd)?;
            check_fk(&r, &pose)?;
        }
    }

    #[test]
    fn point_and_planar_duality_rate_and_fk(
        p in point_pose(), q in planar_pose(), xd in prop::array::uniform3(-1.0..1.0f64)
    ) {
        let r = CableRobot::builtin("point4").unwrap();
        check_duality(&r, &p)?;
        check_wdot(&r, &p, &xd)?;
        check_fk(&r, &p)?;
        for name in ["example_point_xz", "example_point_xz_4_cables"] {
            let r = CableRobot::builtin(name).unwrap();
            let q = if name == "example_point_xz" { q } else { Pose::planar((q.position().x - 1.0) * 0.5, (q.position().z - 0.85) * 0.6) };
            check_duality(&r, &q)?;
            check_wdot(&r, &q, &xd[..2])?;
            check_fk(&r, &q)?;
        }
    }

    #[test]
    fn gravity_wrench_is_minus_the_gradient_of_the_potential(
        pose in spatial_pose(), payload in 0.0..5.0f64
    ) {
        // The CoGiRo platform's centre of mass is off its reference point.
        let r = CableRobot::from_caspr_str(
            include_str!("../../data/caspr/CoGiRo_bodies.xml"),
            include_str!("../../data/caspr/CoGiRo_cables.xml"),
            None,
        ).unwrap();
        let pose = Pose::spatial(pose.position() + Vector3::new(0.0, 0.0, 1.0), pose.rotation());
        let p = r.platform();
        let energy = |x: &Pose| {
            let com = x.position() + x.rotation() * Vector3::from(p.com);
            r.gravity() * (p.mass + payload) * com.z
        };
        let w = r.gravity_wrench(&pose, payload).unwrap();
        let h = 1e-5;
        for k in 0..6 {
            let mut e = [0.0; 6];
            e[k] = h;
            let up = energy(&pose.moved(&e));
            e[k] = -h;
            let down = energy(&pose.moved(&e));
            let fd = -(up - down) / (2.0 * h);
            prop_assert!((w[k] - fd).abs() < 1e-6 * (1.0 + fd.abs()), "w[{}] = {} vs {}", k, w[k], fd);
        }
    }
}

#[test]
fn paper_robot_at_level_poses_has_the_reduced_models_geometry() {
    let robot = Robot::paper();
    let r = CableRobot::paper();
    for q in [
        Vector4::new(0.6, 0.6, 0.6, 0.0),
        Vector4::new(0.3, 0.8, 0.4, 0.2),
        Vector4::new(0.9, 0.25, 0.2, -0.5),
    ] {
        let a = robot.structure_matrix(&q);
        let w = r.wrench_matrix(&Pose::level(q.x, q.y, q.z, q.w)).unwrap();
        for pair in 0..4 {
            for cable in [2 * pair, 2 * pair + 1] {
                for row in 0..3 {
                    assert!((w[(row, cable)] - a[(row, pair)]).abs() < 1e-14);
                }
                assert!(
                    (w[(5, cable)] - a[(3, pair)]).abs() < 1e-14,
                    "{q}: cable {cable}"
                );
            }
        }
        // Any split of a pair's tension between its two cables gives the
        // reduced model's x, y, z force and z moment.
        let t = Vector4::new(3.0, 5.0, 2.0, 7.0);
        let mut f = DVector::zeros(8);
        for pair in 0..4 {
            f[2 * pair] = t[pair] * 0.3;
            f[2 * pair + 1] = t[pair] * 0.7;
        }
        let (wf, at) = (&w * f, a * t);
        for (row, reduced) in [(0, 0), (1, 1), (2, 2), (5, 3)] {
            assert!((wf[row] - at[reduced]).abs() < 1e-12);
        }
        let lengths = r.cable_lengths(&Pose::level(q.x, q.y, q.z, q.w)).unwrap();
        let reduced = robot.cable_lengths(&q);
        for j in 0..8 {
            assert!((lengths[j] - reduced[j / 2]).abs() < 1e-14);
        }
    }
}

#[test]
fn bad_poses_are_typed_errors() {
    let r = CableRobot::builtin("ipanema1").unwrap();
    assert!(matches!(
        r.wrench_matrix(&Pose::point(Vector3::new(0.0, 0.0, 1.0))),
        Err(Error::InvalidArgument { ref field, .. }) if field == "pose"
    ));
    // On an attachment: a cable of zero length.
    let on_exit = at(-2.0 + 0.06, 1.5 - 0.06, 2.0);
    assert!(matches!(
        r.wrench_matrix(&on_exit),
        Err(Error::CableTooShort { cable: 0, .. })
    ));
    let mut w = DMatrix::zeros(6, 7);
    assert!(matches!(
        r.wrench_matrix_into(&r.home(), &mut w),
        Err(Error::WrongSize {
            expected: 8,
            got: 7,
            ..
        })
    ));
    assert!(r.gravity_wrench(&r.home(), -1.0).is_err());
    assert!(matches!(
        r.gravity_wrench(&r.home(), 1e308),
        Err(Error::InvalidArgument { ref field, .. }) if field == "payload"
    ));
    let far = at(1e300, 0.0, 1.0);
    assert!(matches!(
        r.cable_lengths(&far),
        Err(Error::InvalidArgument { ref field, .. }) if field == "pose"
    ));
    assert!(r.wrench_matrix(&far).is_err());
    assert!(matches!(
        r.forward_kinematics(&[1.0; 7], None, &FkOptions::default()),
        Err(Error::WrongSize { .. })
    ));
    assert!(matches!(
        r.forward_kinematics(&[f64::NAN; 8], None, &FkOptions::default()),
        Err(Error::NonFinite { .. })
    ));
    let mut few = r.spec().clone();
    few.cables.truncate(5);
    let few = CableRobot::new(few).unwrap();
    assert!(few
        .forward_kinematics(&[2.6; 5], None, &FkOptions::default())
        .is_err());
}

#[test]
fn gravity_wrench_of_each_kind() {
    let g = 9.81;
    let r = CableRobot::from_wirex_str(include_str!("../../data/wirex/IPAnema.wcrfx")).unwrap();
    let w = r.gravity_wrench(&r.home(), 2.0).unwrap();
    // 25 kg and the 2 kg payload at the centre of mass (0, 1, 0.2).
    let expected = [0.0, 0.0, -27.0 * g, -27.0 * g, 0.0, 0.0];
    for k in 0..6 {
        assert!((w[k] - expected[k]).abs() < 1e-12, "{w}");
    }
    let p = CableRobot::builtin("point4").unwrap();
    assert_eq!(
        p.gravity_wrench(&p.home(), 0.5).unwrap().as_slice(),
        &[0.0, 0.0, -g]
    );
    let q = CableRobot::builtin("example_point_xz").unwrap();
    assert_eq!(
        q.gravity_wrench(&q.home(), 0.0).unwrap().as_slice(),
        &[0.0, -5.0 * g]
    );
}
