//! cspr's own file form of a [`CableRobot`]: TOML or JSON of its
//! [`CableRobotSpec`], with unknown keys refused, validated on load, and
//! an exact round trip (docs/robots.md, "File format").

use crate::error::Result;
use crate::model::cable_robot::{CableRobot, CableRobotSpec};
use crate::model::io::text::{json_error, read_text, toml_error};

impl CableRobot {
    /// Parses a robot from cspr TOML and validates it. A parse error
    /// names the key and its line.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let spec: CableRobotSpec = toml::from_str(text).map_err(|e| toml_error(text, &e))?;
        CableRobot::new(spec)
    }

    /// Parses a robot from cspr JSON and validates it.
    pub fn from_json_str(text: &str) -> Result<Self> {
        let spec: CableRobotSpec = serde_json::from_str(text).map_err(json_error)?;
        CableRobot::new(spec)
    }

    /// The description as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self.spec()).expect("a cable robot serialises to TOML")
    }

    /// The description as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self.spec()).expect("a cable robot serialises to JSON")
    }

    /// Reads a robot from a cspr `.toml` or `.json` file (by extension),
    /// of at most [`MAX_FILE_BYTES`](crate::limits::MAX_FILE_BYTES).
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = read_text(path)?;
        match path.extension().and_then(|e| e.to_str()) {
            Some("json") => CableRobot::from_json_str(&text),
            _ => CableRobot::from_toml_str(&text),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::error::Error;
    use crate::model::cable_robot::{Cable, CableRobot, CableRobotSpec, Winch};
    use crate::model::platform::{Platform, PlatformKind};
    use proptest::prelude::*;

    #[test]
    fn builtins_round_trip_in_both_forms() {
        for name in CableRobot::BUILTINS {
            let r = CableRobot::builtin(name).unwrap();
            assert_eq!(
                CableRobot::from_toml_str(&r.to_toml()).unwrap(),
                r,
                "{name}"
            );
            assert_eq!(
                CableRobot::from_json_str(&r.to_json()).unwrap(),
                r,
                "{name}"
            );
        }
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let good = CableRobot::builtin("point4").unwrap().to_toml();
        let text = good.replacen("[platform]\n", "[platform]\ncolour = 3\n", 1);
        match CableRobot::from_toml_str(&text) {
            Err(Error::Parse { line, message, .. }) => {
                assert!(message.contains("colour"), "{message}");
                assert_eq!(
                    line,
                    Some(text.lines().position(|l| l == "colour = 3").unwrap() + 1)
                );
            }
            other => panic!("{other:?}"),
        }
        let text = good.replacen("f_min = 1.0", "f_min = 180.0", 1);
        assert!(
            matches!(
                CableRobot::from_toml_str(&text),
                Err(Error::InvalidArgument { ref field, .. }) if field == "cables[0].f_min"
            ),
            "{text}"
        );
        assert!(matches!(
            CableRobot::from_toml_str(&good[..good.len() / 2]),
            Err(Error::Parse { .. })
        ));
    }

    fn any_spec() -> impl Strategy<Value = CableRobotSpec> {
        let point = || prop::array::uniform3(-5.0..5.0f64);
        let cable = (
            point(),
            prop::array::uniform3(-0.3..0.3f64),
            0.0..10.0f64,
            1.0..1e3f64,
            prop::option::of(1.0..1e7f64),
            0..4usize,
        )
            .prop_map(|(e, b, lo, span, ea, w)| Cable {
                exit: [e[0], e[1], e[2] + 12.0],
                attachment: b,
                f_min: lo,
                f_max: lo + span,
                ea,
                ca: ea.map(|v| v * 1e-4),
                winch: w,
            });
        (
            prop::collection::vec(cable, 1..12),
            0.1..50.0f64,
            prop::array::uniform3(-0.1..0.1f64),
            0.01..0.3f64,
            1.0..20.0f64,
            (0.0..1.0f64, -1.0..1.0f64),
        )
            .prop_map(|(cables, mass, com, r, g, (a, c))| {
                let s = (1.0 - a * a).sqrt();
                CableRobotSpec {
                    name: String::new(),
                    gravity: g,
                    home: vec![0.1, -0.2, 1.0, a, 0.0, 0.0, s * c.signum()],
                    platform: Platform {
                        kind: PlatformKind::Spatial,
                        mass,
                        com,
                        inertia: [
                            [mass * r, 0.0, 0.0],
                            [0.0, mass * r * 1.5, 0.0],
                            [0.0, 0.0, mass],
                        ],
                    },
                    winches: (0..4)
                        .map(|i| Winch {
                            radius: r * (1.0 + i as f64),
                            inertia: r * r,
                            friction: r / 7.0,
                        })
                        .collect(),
                    cables,
                }
            })
    }

    proptest! {
        #[test]
        fn text_round_trips_are_exact(spec in any_spec()) {
            let r = CableRobot::new(spec).unwrap();
            let bits = |r: &CableRobot| serde_json::to_value(r.spec()).unwrap().to_string();
            let from_toml = CableRobot::from_toml_str(&r.to_toml()).unwrap();
            let from_json = CableRobot::from_json_str(&r.to_json()).unwrap();
            prop_assert_eq!(&from_toml, &r);
            prop_assert_eq!(&from_json, &r);
            prop_assert_eq!(bits(&from_toml), bits(&r));
        }
    }
}
