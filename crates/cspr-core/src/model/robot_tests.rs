//! Tests of the paper robot's model and files.

use super::*;
use crate::model::io::text::line_at;
use nalgebra::Vector4;

fn expect_err(p: RobotParams) -> Error {
    Robot::new(p).expect_err("must be rejected")
}

#[test]
fn paper_home_lengths_equal_eq3() {
    let r = Robot::paper();
    let p = RobotParams::paper();
    let (f, e) = (p.frame, p.end_effector);
    let eq3 = 0.5
        * ((f.width - e.width).powi(2)
            + (f.length - e.length).powi(2)
            + (f.height - e.height).powi(2))
        .sqrt();
    for i in 0..4 {
        assert!((r.home_lengths()[i] - eq3).abs() < 1e-12);
        assert!((r.home_lengths()[i] - 0.8958236).abs() < 5e-8);
    }
}

#[test]
fn crossed_table1_attachments_give_unequal_home_lengths() {
    // Erratum pin: Table 1 as printed crosses the cables; the home lengths
    // then differ per cable and contradict eq (3).
    let mut p = RobotParams::paper();
    let (w, l) = (0.1, 0.2);
    let dx = [w / 2.0, w / 2.0, -w / 2.0, -w / 2.0];
    let dy = [-l / 2.0, l / 2.0, l / 2.0, -l / 2.0];
    for i in 0..4 {
        p.pairs[i].attach_upper[0] = dx[i];
        p.pairs[i].attach_upper[1] = dy[i];
        p.pairs[i].attach_lower[0] = dx[i];
        p.pairs[i].attach_lower[1] = dy[i];
    }
    let home = Vector3::new(0.6, 0.6, 0.6);
    let l0: Vec<f64> = p
        .pairs
        .iter()
        .map(|c| (v3(c.exit_upper) - home - v3(c.attach_upper)).norm())
        .collect();
    assert!((l0[0] - l0[1]).abs() > 1e-2, "{l0:?}");
    assert!((l0[0] - 0.8958236).abs() > 1e-2);
    // Its structure matrix is also singular at home: rejected at load.
    assert!(matches!(Robot::new(p), Err(Error::Singular { .. })));
}

#[test]
fn toml_and_json_round_trip() {
    let r = Robot::paper();
    assert_eq!(Robot::from_toml_str(&r.to_toml()).unwrap(), r);
    assert_eq!(Robot::from_json_str(&r.to_json()).unwrap(), r);
}

/// The line and the message of a parse error.
fn parse_error(r: Result<Robot>) -> (Option<usize>, String) {
    match r {
        Err(Error::Parse { line, message, .. }) => (line, message),
        other => panic!("{other:?}"),
    }
}

#[test]
fn toml_rejects_extra_data_like_json() {
    let good = Robot::paper().to_toml();
    let line_of = |text: &str, pat: &str| text.find(pat).map(|i| line_at(text, i));
    // A fifth pair, a third drum too many.
    let pair = good.split("[[pairs]]").nth(1).unwrap();
    for (name, extra) in [
        ("pairs", pair),
        ("drums", good.split("[[drums]]").nth(1).unwrap()),
    ] {
        let text = format!("{good}\n[[{name}]]{extra}");
        let (line, msg) = parse_error(Robot::from_toml_str(&text));
        assert!(
            msg.contains("5") && msg.contains(&format!("`{name}`")),
            "{msg}"
        );
        assert!(line.is_some(), "{msg}");
    }
    // A 4-element exit and a 2-element attachment, in either format.
    for (from, to) in [
        (
            "exit_upper = [0.0, 0.0, 1.2]",
            "exit_upper = [0.0, 0.0, 1.2, 7.0]",
        ),
        (
            "attach_lower = [-0.05, -0.1, -0.1]",
            "attach_lower = [-0.05, -0.1]",
        ),
    ] {
        assert!(good.contains(from), "{from} in {good}");
        let text = good.replacen(from, to, 1);
        let (line, msg) = parse_error(Robot::from_toml_str(&text));
        assert_eq!(line, line_of(&text, to), "{msg}");
        let key = from.split(' ').next().unwrap();
        assert!(msg.contains(&format!("pairs[0].{key}")), "{msg}");
        let mut json: serde_json::Value = serde_json::from_str(&Robot::paper().to_json()).unwrap();
        let value: Vec<f64> = serde_json::from_str(to.split(" = ").nth(1).unwrap()).unwrap();
        json["pairs"][0][key] = value.into();
        let (_, msg) = parse_error(Robot::from_json_str(&json.to_string()));
        assert!(msg.contains("exactly 3"), "{msg}");
    }
    // An unknown key, at the top and in a table: named, with its line.
    for (after, extra) in [
        ("gravity = 9.81\n", "colour = 3\n"),
        ("[frame]\n", "depth = 1.0\n"),
    ] {
        let text = good.replacen(after, &format!("{after}{extra}"), 1);
        let (line, msg) = parse_error(Robot::from_toml_str(&text));
        assert_eq!(line, line_of(&text, extra), "{msg}");
        assert!(msg.contains(extra.split(' ').next().unwrap()), "{msg}");
    }
}

fn any_robot() -> impl proptest::strategy::Strategy<Value = Robot> {
    use proptest::prelude::*;
    // Paper geometry scaled, with arbitrary (full-precision) masses,
    // inertias and drums: every float a random 53-bit value.
    (
        0.5..3.0f64,
        0.2..5.0f64,
        1e-5..1e-2f64,
        1e-4..1e-1f64,
        0.01..0.2f64,
        5.0..20.0f64,
    )
        .prop_map(|(scale, mass, j, nu, r, g)| {
            let mut p = RobotParams::paper();
            p.frame.width *= scale;
            p.frame.length *= scale * 1.1;
            p.frame.height *= scale;
            for pair in &mut p.pairs {
                pair.exit_upper[0] *= scale;
                pair.exit_lower[0] *= scale;
                pair.exit_upper[1] *= scale * 1.1;
                pair.exit_lower[1] *= scale * 1.1;
                pair.exit_upper[2] *= scale;
                pair.exit_lower[2] = pair.exit_upper[2] - p.end_effector.height;
            }
            p.end_effector.mass = mass;
            p.end_effector.inertia_z = mass * j;
            for (i, d) in p.drums.iter_mut().enumerate() {
                d.inertia = j * (1.0 + i as f64 / 3.0);
                d.friction = nu / (1.0 + i as f64);
                d.radius = r * (1.0 + i as f64 / 7.0);
            }
            p.gravity = g;
            Robot::new(p).expect("a valid robot")
        })
}

proptest::proptest! {
    #[test]
    fn text_round_trips_are_bit_exact(robot in any_robot()) {
        // serde_json's float_roundtrip: every float read back bit for bit.
        let from_json = Robot::from_json_str(&robot.to_json()).unwrap();
        let from_toml = Robot::from_toml_str(&robot.to_toml()).unwrap();
        let bits = |r: &Robot| serde_json::to_value(r.params()).unwrap().to_string();
        proptest::prop_assert_eq!(&from_json, &robot);
        proptest::prop_assert_eq!(&from_toml, &robot);
        proptest::prop_assert_eq!(bits(&from_json), bits(&robot));
        proptest::prop_assert_eq!(from_json.home_lengths(), robot.home_lengths());
    }
}

#[test]
fn files_are_read_up_to_the_limit() {
    let dir = std::env::temp_dir().join(format!("cspr-read-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let big = dir.join("big.toml");
    let limit = crate::limits::MAX_FILE_BYTES as usize;
    std::fs::write(&big, vec![b'#'; limit + 1]).unwrap();
    assert!(matches!(
        Robot::load(&big),
        Err(Error::TooLarge { ref field, unit: "bytes", .. }) if field == "path"
    ));
    let small = dir.join("paper.toml");
    std::fs::write(&small, Robot::paper().to_toml()).unwrap();
    assert_eq!(Robot::load(&small).unwrap(), Robot::paper());
    std::fs::remove_dir_all(&dir).unwrap();
    #[cfg(unix)]
    assert!(matches!(
        read_text(std::path::Path::new("/dev/zero")),
        Err(Error::TooLarge { .. })
    ));
}

#[test]
fn bad_toml_names_line() {
    let good = Robot::paper().to_toml();
    let expected_line = good.lines().position(|l| l.starts_with("mass = ")).unwrap() + 1;
    let text = good.replacen("mass = 1.0", "mass = \"heavy\"", 1);
    match Robot::from_toml_str(&text).unwrap_err() {
        Error::Parse { line, .. } => assert_eq!(line, Some(expected_line)),
        e => panic!("{e:?}"),
    }
    let missing = good.replace("gravity = 9.81\n", "");
    let e = Robot::from_toml_str(&missing).unwrap_err();
    assert!(e.to_string().contains("gravity"), "{e}");
}

#[test]
fn non_finite_and_non_positive_are_named() {
    let mut p = RobotParams::paper();
    p.end_effector.mass = f64::NAN;
    assert!(
        matches!(expect_err(p), Error::NonFinite { ref field, .. } if field == "end_effector.mass")
    );
    let mut p = RobotParams::paper();
    p.end_effector.mass = 0.0;
    assert!(
        matches!(expect_err(p), Error::NonPositive { ref field, value } if field == "end_effector.mass" && value == 0.0)
    );
    let mut p = RobotParams::paper();
    p.drums[2].radius = -0.1;
    assert!(
        matches!(expect_err(p), Error::NonPositive { ref field, .. } if field == "drums[2].radius")
    );
    let mut p = RobotParams::paper();
    p.drums[1].inertia = 0.0;
    assert!(
        matches!(expect_err(p), Error::NonPositive { ref field, .. } if field == "drums[1].inertia")
    );
    let mut p = RobotParams::paper();
    p.end_effector.inertia_z = -1.0;
    assert!(
        matches!(expect_err(p), Error::NonPositive { ref field, .. } if field == "end_effector.inertia_z")
    );
    let mut p = RobotParams::paper();
    p.pairs[3].exit_lower[1] = f64::INFINITY;
    assert!(
        matches!(expect_err(p), Error::NonFinite { ref field, .. } if field == "pairs[3].exit_lower[1]")
    );
    let mut p = RobotParams::paper();
    p.drums[0].friction = -1e-3;
    assert!(
        matches!(expect_err(p), Error::Negative { ref field, .. } if field == "drums[0].friction")
    );
}

#[test]
fn degenerate_anchors_are_rejected() {
    let mut p = RobotParams::paper();
    p.pairs[1].exit_lower = p.pairs[1].exit_upper;
    p.pairs[1].attach_lower = p.pairs[1].attach_upper;
    assert!(matches!(expect_err(p), Error::CoincidentAnchors { .. }));
    let mut p = RobotParams::paper();
    p.pairs[2].exit_upper = p.pairs[1].exit_upper;
    p.pairs[2].exit_lower = p.pairs[1].exit_lower;
    match expect_err(p) {
        Error::CoincidentAnchors { first, second, .. } => {
            assert_eq!(first, "pairs[1].exit_upper");
            assert_eq!(second, "pairs[2].exit_upper");
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn non_parallelogram_is_rejected() {
    let mut p = RobotParams::paper();
    p.pairs[0].attach_lower[2] = -0.05;
    assert!(matches!(
        expect_err(p),
        Error::NotParallelogram { pair: 0, .. }
    ));
    let mut p = RobotParams::paper();
    p.pairs[2].exit_lower[0] -= 0.01;
    p.pairs[2].attach_lower[0] -= 0.01;
    assert!(matches!(
        expect_err(p),
        Error::NotParallelogram { pair: 2, .. }
    ));
}

#[test]
fn square_ratio_has_no_yaw() {
    let mut p = RobotParams::paper();
    // w/l = W/L = 1: make the EE square.
    p.end_effector.length = 0.1;
    for pair in &mut p.pairs {
        pair.attach_upper[1] = pair.attach_upper[1].signum() * 0.05;
        pair.attach_lower[1] = pair.attach_lower[1].signum() * 0.05;
    }
    match expect_err(p) {
        Error::YawUncontrollable {
            ee_ratio,
            frame_ratio,
            ..
        } => {
            assert_eq!(ee_ratio, 1.0);
            assert_eq!(frame_ratio, 1.0);
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn serde_load_validates() {
    let text = Robot::paper()
        .to_json()
        .replace("\"mass\": 1.0", "\"mass\": -2.0");
    assert!(matches!(
        Robot::from_json_str(&text).unwrap_err(),
        Error::NonPositive { ref field, value } if field == "end_effector.mass" && value == -2.0
    ));
}

#[test]
fn check_pose_rejects_outside_and_nan() {
    let r = Robot::paper();
    assert!(r.check_pose("q", &Vector4::new(0.6, 0.6, 0.6, 0.0)).is_ok());
    assert!(matches!(
        r.check_pose("q", &Vector4::new(1.3, 0.6, 0.6, 0.0)),
        Err(Error::OutsideFrame { .. })
    ));
    assert!(matches!(
        r.check_pose("q", &Vector4::new(0.6, f64::NAN, 0.6, 0.0)),
        Err(Error::NonFinite { ref field, .. }) if field == "q.y"
    ));
}

/// The `[cables]` table: EA and CA as robot data.
mod elasticity {
    use super::*;
    use crate::limits::MAX_CABLE_EA;
    use crate::model::elasticity::*;

    #[test]
    fn toml_table_scalar_or_eight_with_defaults() {
        let base = Robot::paper().to_toml();
        assert!(!base.contains("[cables]"), "the paper robot has no table");
        assert_eq!(
            Robot::paper().cable_elasticity(),
            CableElasticity::default()
        );
        let r = Robot::from_toml_str(&format!("{base}\n[cables]\nea = 2.0e4\n")).unwrap();
        let c = r.cable_elasticity();
        assert_eq!(c.ea.values(), [2.0e4; 8]);
        assert_eq!(c.ca.values(), [DEFAULT_CA; 8]);
        let r = Robot::from_toml_str(&format!(
            "{base}\n[cables]\nca = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]\n"
        ))
        .unwrap();
        assert_eq!(r.cable_elasticity().ca.values()[7], 7.0);
        assert_eq!(Robot::from_toml_str(&r.to_toml()).unwrap(), r);
        assert_eq!(Robot::from_json_str(&r.to_json()).unwrap(), r);
    }

    #[test]
    fn bad_values_are_named() {
        let r = Robot::paper();
        for (c, field, value) in [
            (CableElasticity::uniform(0.0, 1.0), "cables.ea", 0.0),
            (CableElasticity::uniform(-5.0, 1.0), "cables.ea", -5.0),
            (CableElasticity::uniform(1e4, -1.0), "cables.ca", -1.0),
        ] {
            let e = r.with_cable_elasticity(c).unwrap_err();
            match e {
                Error::NonPositive { field: f, value: v }
                | Error::Negative { field: f, value: v } => {
                    assert_eq!((f.as_str(), v), (field, value))
                }
                e => panic!("{e:?}"),
            }
        }
        let mut each = [1e4; 8];
        each[5] = f64::NAN;
        let e = r
            .with_cable_elasticity(CableElasticity {
                ea: PerCable::Each(each),
                ca: PerCable::All(0.0),
            })
            .unwrap_err();
        assert!(
            matches!(e, Error::NonFinite { ref field, .. } if field == "cables.ea[5]"),
            "{e:?}"
        );
        for ea in [2e10, 1e15, 1e300] {
            let e = r
                .with_cable_elasticity(CableElasticity::uniform(ea, 1.0))
                .unwrap_err();
            assert!(
                matches!(e, Error::InvalidArgument { ref field, .. } if field == "cables.ea"),
                "{e:?}"
            );
        }
        assert!(r
            .with_cable_elasticity(CableElasticity::uniform(MAX_CABLE_EA, 1.0))
            .is_ok());
        let base = Robot::paper().to_toml();
        let e = Robot::from_toml_str(&format!("{base}\n[cables]\nea = [1.0, 2.0]\n")).unwrap_err();
        assert!(e.to_string().contains("8 numbers"), "{e}");
        let e = Robot::from_toml_str(&format!("{base}\n[cables]\nstiffness = 1.0\n")).unwrap_err();
        assert!(e.to_string().contains("stiffness"), "{e}");
    }
}
