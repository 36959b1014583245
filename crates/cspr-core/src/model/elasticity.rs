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
use crate::model::sizes::CABLES;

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
    Each([f64; CABLES]),
}

impl PerCable {
    /// The eight values.
    pub fn values(&self) -> [f64; CABLES] {
        match *self {
            PerCable::All(v) => [v; CABLES],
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
