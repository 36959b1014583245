//! Cable elasticity as robot data: axial stiffness EA and axial damping CA
//! of each of the eight cables, the `[cables]` table of a robot file.
//!
//! ```toml
//! [cables]
//! ea = 1.0e4          # N, one value for all eight cables, or eight values
//! ca = [2.5, 2.5, 2.5, 2.5, 2.5, 2.5, 2.5, 2.5]   # N s
//! ```
//! Cable order: pair 1 upper, pair 1 lower, pair 2 upper, ... Absent keys
//! take the defaults [`DEFAULT_EA`] and [`DEFAULT_CA`].

use serde::{Deserialize, Serialize};

use crate::error::{check_non_negative, check_positive, Error, Num, Result};
use crate::limits::MAX_CABLE_EA;
use crate::model::robot::Robot;

/// Default axial stiffness EA of a cable, N (1 mm braided UHMWPE at these loads).
pub const DEFAULT_EA: f64 = 1.0e4;
/// Default axial damping CA of a cable, N s (c = 2.5e-4 s * k).
pub const DEFAULT_CA: f64 = 2.5;

/// One value for all eight cables, or one per cable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a number or a list of 8 numbers (one per cable)"
)]
pub enum PerCable {
    /// The same value for every cable.
    All(f64),
    /// One value per cable: pair 1 upper, pair 1 lower, pair 2 upper, ...
    Each([f64; 8]),
}

impl PerCable {
    /// The eight values.
    pub fn values(&self) -> [f64; 8] {
        match *self {
            PerCable::All(v) => [v; 8],
            PerCable::Each(v) => v,
        }
    }

    fn field(&self, name: &str, j: usize) -> String {
        match self {
            PerCable::All(_) => name.to_string(),
            PerCable::Each(_) => format!("{name}[{j}]"),
        }
    }
}

fn default_ea() -> PerCable {
    PerCable::All(DEFAULT_EA)
}

fn default_ca() -> PerCable {
    PerCable::All(DEFAULT_CA)
}

/// The `[cables]` table: elasticity of the eight cables.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CableElasticity {
    /// EA, axial stiffness, N (> 0). Default [`DEFAULT_EA`] = 1.0e4.
    #[serde(default = "default_ea")]
    pub ea: PerCable,
    /// CA, axial damping, N s (>= 0). Default [`DEFAULT_CA`] = 2.5.
    #[serde(default = "default_ca")]
    pub ca: PerCable,
}

impl Default for CableElasticity {
    fn default() -> Self {
        CableElasticity {
            ea: default_ea(),
            ca: default_ca(),
        }
    }
}

impl CableElasticity {
    /// Every cable with stiffness `ea` (N) and damping `ca` (N s).
    pub fn uniform(ea: f64, ca: f64) -> Self {
        CableElasticity {
            ea: PerCable::All(ea),
            ca: PerCable::All(ca),
        }
    }

    /// Checks EA finite, > 0 and at most [`MAX_CABLE_EA`], CA finite and
    /// non-negative; the error names `cables.ea`, `cables.ea[j]`,
    /// `cables.ca` or `cables.ca[j]` and the value.
    pub fn validate(&self) -> Result<()> {
        for (j, v) in self.ea.values().iter().enumerate() {
            let field = self.ea.field("cables.ea", j);
            check_positive(&field, *v)?;
            if *v > MAX_CABLE_EA {
                return Err(Error::invalid(
                    field,
                    Num(*v),
                    format!(
                        "must be at most {} N (a 10 mm steel wire rope is about 1.6e7 N; \
                         stiffer cables make the elastic equilibrium a difference of forces \
                         lost to rounding)",
                        Num(MAX_CABLE_EA)
                    ),
                ));
            }
        }
        for (j, v) in self.ca.values().iter().enumerate() {
            check_non_negative(&self.ca.field("cables.ca", j), *v)?;
        }
        Ok(())
    }
}

impl Robot {
    /// The cable elasticity of the robot file, or the defaults when it has
    /// no `[cables]` table.
    pub fn cable_elasticity(&self) -> CableElasticity {
        self.params().cables.unwrap_or_default()
    }

    /// This robot with cable elasticity `cables`, validated.
    pub fn with_cable_elasticity(&self, cables: CableElasticity) -> Result<Robot> {
        let mut p = self.params().clone();
        p.cables = Some(cables);
        Robot::new(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Error;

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
