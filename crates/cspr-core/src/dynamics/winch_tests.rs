use crate::dynamics::inverse::Motion;
use crate::dynamics::platform::ExternalLoad;
use crate::error::Error;
use crate::model::{CableRobot, Pose};
use crate::statics::distribution::{Method, TensionSolver};

/// The mean cable length of each winch at `pose`, m, over its radius:
/// the winch angle up to a constant.
fn winch_angles(r: &CableRobot, pose: &Pose) -> Vec<f64> {
    let lengths = r.cable_lengths(pose).unwrap();
    (0..r.winch_count())
        .map(|j| {
            let on: Vec<f64> = (0..r.cable_count())
                .filter(|&i| r.cables()[i].winch == j)
                .map(|i| lengths[i])
                .collect();
            on.iter().sum::<f64>() / (on.len() as f64 * r.winches()[j].radius)
        })
        .collect()
}

#[test]
fn winch_motion_is_the_derivative_of_the_winch_angles() {
    // A motion with constant acceleration whose rotation keeps its axis:
    // x(t) = x0 + v t + a t²/2 exactly, pose.moved applying it.
    let twist = [0.2, -0.1, 0.15, 0.3, -0.6, 0.9];
    let accel = [0.5, 0.4, -0.3, -0.5, 1.0, -1.5];
    let theta = |t: f64| -> Vec<f64> {
        (0..6)
            .map(|i| twist[i] * t + 0.5 * accel[i] * t * t)
            .collect()
    };
    let h = 1e-3;
    for name in ["paper", "ipanema1"] {
        let r = CableRobot::builtin(name).unwrap();
        let at = |t: f64| winch_angles(&r, &r.home().moved(&theta(t)));
        let (before, now, after) = (at(-h), at(0.0), at(h));
        let k = r.winch_count();
        let (mut rates, mut accels) = (vec![0.0; k], vec![0.0; k]);
        r.winch_motion_into(&r.home(), &twist, &accel, &mut rates, &mut accels)
            .unwrap();
        for j in 0..k {
            let rate = (after[j] - before[j]) / (2.0 * h);
            let acc = (after[j] - 2.0 * now[j] + before[j]) / (h * h);
            assert!(
                (rates[j] - rate).abs() < 1e-6 * (1.0 + rate.abs()),
                "{name} {j}: {} vs {rate}",
                rates[j]
            );
            assert!(
                (accels[j] - acc).abs() < 1e-4 * (1.0 + acc.abs()),
                "{name} {j}: {} vs {acc}",
                accels[j]
            );
        }
    }
}

#[test]
fn winch_torques_and_accelerations_are_one_law() {
    // The paper's robot: two cables on each of its four winches.
    let r = CableRobot::builtin("paper").unwrap();
    let k = r.winch_count();
    let forces: Vec<f64> = (0..r.cable_count())
        .map(|i| 20.0 + 3.0 * i as f64)
        .collect();
    let rates: Vec<f64> = (0..k).map(|j| 0.5 - 0.3 * j as f64).collect();
    let accels: Vec<f64> = (0..k).map(|j| -2.0 + 1.1 * j as f64).collect();
    let mut torques = vec![0.0; k];
    r.winch_torques_into(&forces, &rates, &accels, &mut torques)
        .unwrap();
    let mut back = vec![0.0; k];
    r.winch_accelerations_into(&forces, &rates, &torques, &mut back)
        .unwrap();
    for j in 0..k {
        let w = r.winches()[j];
        let pull = w.radius * (forces[2 * j] + forces[2 * j + 1]);
        let expected = pull - w.inertia * accels[j] - w.friction * rates[j];
        assert!((torques[j] - expected).abs() < 1e-14 * pull, "{j}");
        assert!(
            (back[j] - accels[j]).abs() < 1e-9 * (1.0 + accels[j].abs()),
            "{j}: {} vs {}",
            back[j],
            accels[j]
        );
    }
    // At rest the torque holds the two cables' pull.
    r.winch_torques_into(&forces, &[0.0; 4], &[0.0; 4], &mut torques)
        .unwrap();
    assert_eq!(torques[1], r.winches()[1].radius * (forces[2] + forces[3]));
}

#[test]
fn winch_input_errors_name_the_field() {
    let r = CableRobot::builtin("ipanema1").unwrap();
    let (m, k) = (r.cable_count(), r.winch_count());
    let mut out = vec![0.0; k];
    let e = r.winch_torques_into(&vec![1.0; m], &vec![0.0; k - 1], &vec![0.0; k], &mut out);
    assert!(
        matches!(e, Err(Error::WrongSize { ref field, .. }) if field == "rates"),
        "{e:?}"
    );
    let mut torques = vec![0.0; k];
    torques[2] = f64::NAN;
    let e = r.winch_accelerations_into(&vec![1.0; m], &vec![0.0; k], &torques, &mut out);
    assert!(
        matches!(e, Err(Error::NonFinite { ref field, .. }) if field == "torques[2]"),
        "{e:?}"
    );
    // IPAnema's winches have no inertia: their acceleration is undefined.
    let e = r.winch_accelerations_into(&vec![1.0; m], &vec![0.0; k], &vec![0.0; k], &mut out);
    assert!(
        matches!(e, Err(Error::InvalidArgument { ref field, .. }) if field == "winches[0].inertia"),
        "{e:?}"
    );
}

#[test]
fn inverse_dynamics_gives_forces_that_make_the_motion() {
    let r = CableRobot::builtin("paper").unwrap();
    let pose = r.home().moved(&[0.02, -0.01, 0.03, 0.0, 0.0, 0.05]);
    let twist = [0.1, 0.05, -0.05, 0.0, 0.0, 0.2];
    let accel = [0.3, -0.2, 0.4, 0.0, 0.0, -0.5];
    let motion = Motion {
        pose,
        twist: &twist,
        accel: &accel,
    };
    let load = ExternalLoad {
        wrench: None,
        payload: 0.2,
    };
    let mut solver = TensionSolver::new(Method::MinNorm);
    let d = r
        .inverse_dynamics(&mut solver, &motion, &load, None, None)
        .unwrap();
    assert!(d.forces.iter().all(|&f| f >= 0.0), "{:?}", d.forces);
    // The forces give back the acceleration.
    let a = r.forward_dynamics(&pose, &twist, &d.forces, &load).unwrap();
    for i in 0..r.dof() {
        assert!(
            (a[i] - accel[i]).abs() < 1e-9,
            "{i}: {} vs {}",
            a[i],
            accel[i]
        );
    }
    let mut torques = vec![0.0; r.winch_count()];
    r.winch_torques_into(&d.forces, &d.winch_rates, &d.winch_accels, &mut torques)
        .unwrap();
    assert_eq!(torques, d.winch_torques);
    // Bounds of the wrong size are named.
    let e = r.inverse_dynamics(&mut solver, &motion, &load, Some(&[0.0; 3]), None);
    assert!(
        matches!(e, Err(Error::WrongSize { ref field, .. }) if field == "f_min"),
        "{e:?}"
    );
}
