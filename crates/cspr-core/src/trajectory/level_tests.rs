//! Rule `level`: the time-optimal law under the eight cable tensions of the
//! rigid level motion, checked by brute force along the planned reference.

use nalgebra::{SMatrix, SVector, Vector4, Vector6};

use super::testing::*;
use super::{DurationRule, Path, PlannerOptions, Segment, TimeLaw};
use crate::dynamics::Payload;
use crate::error::Error;
use crate::model::robot::{Robot, CABLES};
use crate::reference::RefSample;

/// A move near the centre whose path has a static level margin above 0.2 N.
fn central() -> (Vector4<f64>, Vector4<f64>) {
    (v(0.5, 0.55, 0.5, 0.0), v(0.7, 0.65, 0.55, 0.0))
}

fn level_opts(tension_min: f64) -> PlannerOptions {
    PlannerOptions {
        rule: DurationRule::Level,
        tension_min,
        ..opts()
    }
}

/// The eight tensions of the rigid level motion at a reference sample,
/// computed from scratch: `T = K W^T (W K W^T)^-1 w` with `w = (m (a + g
/// e_z); I_z delta'' e_z)`.
fn brute_tensions(robot: &Robot, r: &RefSample, p: Payload) -> SVector<f64, CABLES> {
    let st = robot.level_statics(&r.q, p).unwrap();
    let ea = robot.cable_elasticity().ea.values();
    let k =
        SMatrix::<f64, CABLES, CABLES>::from_fn(
            |i, j| {
                if i == j {
                    ea[j] / st.lengths[j]
                } else {
                    0.0
                }
            },
        );
    let w_mat = st.wrench_matrix;
    let m = robot.mass() + p.mass;
    let iz = robot.inertia_z() + p.inertia_z;
    let w = Vector6::new(
        m * r.qdd.x,
        m * r.qdd.y,
        m * (r.qdd.z + robot.gravity()),
        0.0,
        0.0,
        iz * r.qdd.w,
    );
    let g = w_mat * k * w_mat.transpose();
    k * w_mat.transpose() * g.try_inverse().unwrap() * w
}

/// Lowest and highest cable tension along the segment sampled at `n + 1` times.
fn extremes(robot: &Robot, seg: &Segment, n: usize) -> (f64, f64) {
    (0..=n)
        .map(|i| {
            let t = brute_tensions(
                robot,
                &seg.sample(seg.duration() * i as f64 / n as f64),
                seg.payload(),
            );
            (t.min(), t.max())
        })
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, b| {
            (a.0.min(b.0), a.1.max(b.1))
        })
}

#[test]
fn brute_force_tensions_stay_in_bounds_along_the_reference() {
    let robot = Robot::paper();
    let (a, b) = central();
    let p = Payload::point(0.1);
    let mut lows = Vec::new();
    for samples in [250, 1000] {
        let o = PlannerOptions {
            samples,
            tension_max: Some(6.0),
            ..level_opts(0.2)
        };
        let seg = Segment::plan(&robot, &a, &b, p, &o).unwrap();
        assert_eq!(seg.rule(), DurationRule::Level);
        let (lo, hi) = extremes(&robot, &seg, 20_000);
        eprintln!(
            "level, {samples} intervals: T = {:.4} s, cable tensions in [{lo:.5}, {hi:.5}] N",
            seg.duration()
        );
        // The bounds hold at the grid points; between them the tensions
        // leave the chord by at most ds^2/8 max|d2T/ds2|, which shrinks 16x
        // from 250 to 1000 intervals (measured: 6.8e-4 N and 4e-5 N below
        // the floor).
        let tol = if samples == 1000 { 5e-4 } else { 5e-3 };
        assert!(lo >= 0.2 - tol && hi <= 6.0 + tol, "{lo} {hi}");
        lows.push(lo);
    }
    // The floor is active: the law is not just slow.
    assert!((lows[1] - 0.2).abs() < 2e-3, "{lows:?}");
    assert!(
        (lows[1] - 0.2).abs() <= (lows[0] - 0.2).abs() + 1e-12,
        "{lows:?}"
    );
}

#[test]
fn level_profile_is_consistent() {
    let robot = Robot::paper();
    let (a, b) = central();
    let seg = Segment::plan(&robot, &a, &b, Payload::point(0.1), &level_opts(0.2)).unwrap();
    let prof = seg.profile().expect("rule level has a profile");
    assert!((prof.duration() - seg.duration()).abs() < 1e-15);
    assert!((seg.sample(0.0).q - a).amax() < 1e-12);
    let end = seg.sample(seg.duration());
    assert!(
        (end.q - b).amax() < 1e-12 && end.qd.amax() < 1e-9,
        "{end:?}"
    );
    let h = 1e-7;
    for i in 1..200 {
        let t = seg.duration() * i as f64 / 200.0;
        let [_, sd, _] = prof.eval(t);
        let fd = (prof.eval(t + h)[0] - prof.eval(t - h)[0]) / (2.0 * h);
        assert!((fd - sd).abs() < 1e-6, "{t}");
        let r = seg.sample(t);
        let fq = (seg.sample(t + h).q - seg.sample(t - h).q) / (2.0 * h);
        assert!((fq - r.qd).amax() < 1e-6, "{t}");
    }
}

#[test]
fn a_looser_bound_is_faster() {
    let robot = Robot::paper();
    let (a, b) = central();
    let dur = |o: PlannerOptions| {
        Segment::plan(&robot, &a, &b, Payload::point(0.1), &o)
            .unwrap()
            .duration()
    };
    let (d1, d2, d3) = (
        dur(level_opts(0.1)),
        dur(level_opts(0.2)),
        dur(level_opts(0.3)),
    );
    eprintln!("level T by floor 0.1 / 0.2 / 0.3 N: {d1:.4} {d2:.4} {d3:.4} s");
    assert!(d1 < d2 && d2 < d3, "{d1} {d2} {d3}");
    let tight = dur(PlannerOptions {
        tension_max: Some(5.0),
        ..level_opts(0.2)
    });
    assert!(tight > d2, "{tight} {d2}");
    // Drum torques bound it as in rule `optimal`: 70 % of the free plan's
    // largest drum torque.
    let p = Payload::point(0.1);
    let free = Segment::plan(&robot, &a, &b, p, &level_opts(0.2)).unwrap();
    let max_tau = |seg: &Segment| {
        (0..=2000)
            .map(|i| {
                let r = seg.sample(seg.duration() * i as f64 / 2000.0);
                robot
                    .inverse_dynamics(&r.q, &r.qd, &r.qdd, p)
                    .unwrap()
                    .amax()
            })
            .fold(0.0, f64::max)
    };
    let limit = 0.7 * max_tau(&free);
    let o = PlannerOptions {
        torque_max: Some(limit),
        ..level_opts(0.2)
    };
    let slow = Segment::plan(&robot, &a, &b, p, &o).unwrap();
    assert!(slow.duration() > d2, "{} {d2}", slow.duration());
    assert!(
        max_tau(&slow) < limit * 1.02,
        "{} vs {limit}",
        max_tau(&slow)
    );
}

#[test]
fn level_is_no_slower_than_the_cubic_law_with_the_cable_floor() {
    let robot = Robot::paper();
    let (a, b) = central();
    let p = Payload::point(0.1);
    let o = level_opts(0.2);
    let level = Segment::plan(&robot, &a, &b, p, &o).unwrap();
    // The paper's cubic law with the shortest duration on the 1 ms grid
    // whose 8-cable split stays >= 0.2 N at 1001 times: each sampled
    // tension is static + dynamic / T^2, so the check is monotone in T.
    let path = Path::new(&a, &b, &o).unwrap();
    let ok = |n: u64| {
        let seg =
            Segment::with_duration(path.clone(), TimeLaw::Cubic, n as f64 * 1e-3, p, 1000).unwrap();
        extremes(&robot, &seg, 1000).0 >= 0.2
    };
    let (mut lo, mut hi) = (1u64, 2u64);
    while !ok(hi) {
        lo = hi;
        hi *= 2;
    }
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if ok(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let cubic = hi as f64 * 1e-3;
    let optimal = Segment::plan(
        &robot,
        &a,
        &b,
        p,
        &PlannerOptions {
            rule: DurationRule::Optimal,
            ..o
        },
    )
    .unwrap()
    .duration();
    eprintln!(
        "central move, 0.1 kg, floor 0.2 N: level {:.4} s, cubic 8-cable {cubic:.3} s, optimal (pair floor) {optimal:.4} s",
        level.duration()
    );
    assert!(level.duration() <= cubic, "{} > {cubic}", level.duration());
}

#[test]
fn an_unreachable_floor_names_the_segment_and_the_cable() {
    let robot = Robot::paper();
    let (a, b) = central();
    let e = Segment::plan(&robot, &a, &b, Payload::point(0.1), &level_opts(3.0)).unwrap_err();
    assert!(
        matches!(e, Error::InvalidArgument { ref field, .. } if field == "planner.tension_min"),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("rule `level` on the segment from [0.5, 0.55, 0.5, 0.0]")
            && msg.contains("cable")
            && msg.contains("static level tension")
            && msg.contains("s = "),
        "{msg}"
    );
    // The paper's corner waypoint 1a has a slack cable at rest: refused.
    let corner = v(0.16, 0.86, 0.25, (-9f64).to_radians());
    let e = Segment::plan(&robot, &a, &corner, Payload::NONE, &level_opts(0.0)).unwrap_err();
    assert!(e.to_string().contains("cable"), "{e}");
    // The option checks of the time-optimal rules apply.
    let o = PlannerOptions {
        tension_max: None,
        ..level_opts(0.2)
    };
    assert!(o.validate().unwrap_err().to_string().contains("`level`"));
}
