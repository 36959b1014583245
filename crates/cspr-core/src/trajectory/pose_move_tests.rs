use nalgebra::{UnitQuaternion, Vector3};

use super::*;

fn spatial_move(law: MoveLaw, dt: f64) -> (PoseMove, Pose, Pose) {
    let r = CableRobot::builtin("ipanema1").unwrap();
    let a = Pose::spatial(
        Vector3::new(-0.2, 0.1, 0.9),
        UnitQuaternion::from_euler_angles(0.1, -0.05, 0.2),
    );
    let b = Pose::spatial(
        Vector3::new(0.3, -0.2, 1.1),
        UnitQuaternion::from_euler_angles(-0.1, 0.15, -0.3),
    );
    let m = pose_move(&r, &a.to_vec(), &b.to_vec(), 1.5, law, dt).unwrap();
    (m, a, b)
}

/// The twist between two poses `dt` apart by the rotation vector of the
/// orientation change (world axes), at their midpoint.
fn finite_twist(m: &PoseMove, k: usize, dt: f64) -> [f64; 6] {
    let row = |k: usize| {
        let q = m.q.row(k);
        let p = Vector3::new(q[0], q[1], q[2]);
        let rot =
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[4], q[5], q[6]));
        (p, rot)
    };
    let (p0, r0) = row(k);
    let (p1, r1) = row(k + 1);
    let v = (p1 - p0) / dt;
    let w = (r1 * r0.inverse()).scaled_axis() / dt;
    [v.x, v.y, v.z, w.x, w.y, w.z]
}

#[test]
fn samples_hold_the_ends_and_the_quaternion_stays_unit() {
    for law in MoveLaw::ALL {
        let (m, a, b) = spatial_move(law, 1e-3);
        assert_eq!(m.len(), 1501);
        assert_eq!(m.t[1500], 1.5);
        let first: Vec<f64> = m.q.row(0).iter().copied().collect();
        let last: Vec<f64> = m.q.row(1500).iter().copied().collect();
        for (x, y) in first.iter().zip(a.to_vec()) {
            assert!((x - y).abs() < 1e-15, "{law}: start {first:?}");
        }
        for (x, y) in last.iter().zip(b.to_vec()) {
            assert!((x - y).abs() < 1e-15, "{law}: end {last:?}");
        }
        for k in 0..m.len() {
            let q = m.q.row(k);
            let norm = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
            assert!((norm - 1.0).abs() < 1e-14);
        }
        // At rest at both ends, except the linear law which starts moving.
        let (v0, v1) = (m.qd.row(0).amax(), m.qd.row(1500).amax());
        assert_eq!(v1, 0.0);
        if law == MoveLaw::Linear {
            assert!(v0 > 0.1);
        } else {
            assert_eq!(v0, 0.0);
        }
        if law == MoveLaw::Quintic {
            assert_eq!(m.qdd.row(0).amax(), 0.0);
            // The quintic's acceleration falls linearly to zero at the end.
            assert!(m.qdd.row(1499).amax() < 1e-2 * m.qdd.amax());
        }
    }
}

#[test]
fn finite_differences_of_the_poses_are_the_twists_and_of_the_twists_the_rates() {
    let dt = 1e-4;
    for law in [MoveLaw::Quintic, MoveLaw::Cubic] {
        let (m, _, _) = spatial_move(law, dt);
        let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
        for k in 0..m.len() - 2 {
            // Central at the midpoint: compare with the mean of the two rows.
            let fd = finite_twist(&m, k, dt);
            for (c, &f) in fd.iter().enumerate() {
                let mid = 0.5 * (m.qd[(k, c)] + m.qd[(k + 1, c)]);
                worst_v = worst_v.max((f - mid).abs());
                let fa = (m.qd[(k + 1, c)] - m.qd[(k, c)]) / dt;
                let amid = 0.5 * (m.qdd[(k, c)] + m.qdd[(k + 1, c)]);
                worst_a = worst_a.max((fa - amid).abs());
            }
        }
        // O(dt²) of speeds ~ 1 m/s and rates ~ 10 m/s² over 1.5 s.
        assert!(
            worst_v < 1e-6,
            "{law}: twist vs difference of poses {worst_v:e}"
        );
        assert!(
            worst_a < 1e-5,
            "{law}: rate vs difference of twists {worst_a:e}"
        );
    }
}

#[test]
fn point_and_planar_layouts() {
    let r = CableRobot::builtin("example_point_xz").unwrap();
    let h = r.home().to_vec();
    let b = [h[0] + 0.1, h[1] - 0.1];
    let m = pose_move(&r, &h, &b, 0.5, MoveLaw::Cubic, 0.1).unwrap();
    assert_eq!((m.len(), m.q.ncols(), m.qd.ncols()), (6, 2, 2));
    // Peak speed 1.5 S / T at mid time.
    let mid = pose_move(&r, &h, &b, 0.5, MoveLaw::Cubic, 0.25).unwrap();
    assert!((mid.qd[(1, 0)] - 1.5 * 0.1 / 0.5).abs() < 1e-12);
    assert!((mid.qd[(1, 1)] + 1.5 * 0.1 / 0.5).abs() < 1e-12);
}

#[test]
fn bad_arguments_are_named() {
    let r = CableRobot::builtin("point4").unwrap();
    let a = [0.0, 0.0, 0.5];
    let e = pose_move(&r, &a, &[0.0, 0.0], 1.0, MoveLaw::Quintic, 1e-3).unwrap_err();
    assert!(matches!(e, Error::WrongSize { ref field, .. } if field == "pose_b"));
    let e = pose_move(&r, &a, &a, 0.0, MoveLaw::Quintic, 1e-3).unwrap_err();
    assert!(matches!(e, Error::NonPositive { ref field, .. } if field == "duration"));
    let e = pose_move(&r, &a, &a, 1.0, MoveLaw::Quintic, f64::NAN).unwrap_err();
    assert!(matches!(e, Error::NonFinite { ref field, .. } if field == "dt"));
    let e = pose_move(&r, &a, &a, 1e9, MoveLaw::Quintic, 1e-9).unwrap_err();
    assert!(matches!(e, Error::TooLarge { .. }));
    assert_eq!("cubic".parse::<MoveLaw>().unwrap(), MoveLaw::Cubic);
    assert!("septic".parse::<MoveLaw>().is_err());
}
