//! The robot description (the immutable model): frame, end-effector box, the
//! four cable pairs, the four drums and gravity.
//!
//! Conventions (docs/model.md): world frame at frame corner 1, Z up, gravity
//! `(0, 0, -g)`. Pair `i` leaves the frame at `exit_upper` / `exit_lower`
//! (world coordinates) and is attached to the end-effector at `attach_upper`
//! / `attach_lower` (end-effector coordinates, origin at the box centre).
//! The geometry is data: any anchor layout that forms four vertical
//! parallelograms can be loaded.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, check_positive, Error, Result};
use crate::model::elasticity::CableElasticity;
use crate::model::io::text::{json_error, read_text, toml_error};
use crate::model::sizes::{PairVector, PoseVector};

pub use crate::model::sizes::{CABLES, PAIRS};

/// Frame box `W x L x H`, from corner 1 at the origin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frame {
    /// W, extent along X, m. Paper: 1.2.
    pub width: f64,
    /// L, extent along Y, m. Paper: 1.2.
    pub length: f64,
    /// H, extent along Z, m. Paper: 1.2.
    pub height: f64,
}

/// End-effector box `w x l x h` and its rigid-body data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndEffector {
    /// w, extent along the EE x axis, m. Paper: 0.1.
    pub width: f64,
    /// l, extent along the EE y axis, m. Paper: 0.2.
    pub length: f64,
    /// h, extent along Z, m. Paper: 0.2.
    pub height: f64,
    /// m_e, mass without payload, kg. Paper: 1.0.
    pub mass: f64,
    /// I_z, moment of inertia about the vertical axis through the centre,
    /// kg m^2. Default: the box value m_e (w^2 + l^2) / 12 = 4.1667e-3.
    pub inertia_z: f64,
}

/// One pair of parallel cables (upper and lower), wound on one drum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CablePair {
    /// Frame exit point of the upper cable, world frame, m.
    #[serde(deserialize_with = "exact")]
    pub exit_upper: [f64; 3],
    /// Frame exit point of the lower cable, world frame, m.
    #[serde(deserialize_with = "exact")]
    pub exit_lower: [f64; 3],
    /// Attachment of the upper cable, end-effector frame, m.
    #[serde(deserialize_with = "exact")]
    pub attach_upper: [f64; 3],
    /// Attachment of the lower cable, end-effector frame, m.
    #[serde(deserialize_with = "exact")]
    pub attach_lower: [f64; 3],
}

/// A motor/gearbox/drum set, seen at the drum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drum {
    /// J, rotational inertia, kg m^2. Paper: 2.6e-4.
    pub inertia: f64,
    /// nu, viscous friction, N m s/rad. Paper: 2.1e-2.
    pub friction: f64,
    /// r, drum radius, m. Paper: 0.075.
    pub radius: f64,
}

/// Serialisable description of a robot. Turn it into a validated
/// [`Robot`] with [`Robot::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotParams {
    /// The frame.
    pub frame: Frame,
    /// The end-effector.
    pub end_effector: EndEffector,
    /// The four cable pairs, in drum order.
    #[serde(deserialize_with = "exact")]
    pub pairs: [CablePair; PAIRS],
    /// The four drums.
    #[serde(deserialize_with = "exact")]
    pub drums: [Drum; PAIRS],
    /// g, gravity, m/s^2 (acts along -Z). Paper: 9.81.
    pub gravity: f64,
    /// Elasticity of the eight cables (the `[cables]` table), used by the
    /// elastic plant. Default `None`: [`crate::model::elasticity::CableElasticity::default`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cables: Option<crate::model::elasticity::CableElasticity>,
}

impl RobotParams {
    /// Table 2 of the paper with the same-side attachments of docs/model.md.
    pub fn paper() -> Self {
        let (big_w, big_l, big_h) = (1.2, 1.2, 1.2);
        let (w, l, h) = (0.1, 0.2, 0.2);
        let m = 1.0;
        let corners = [(0.0, 0.0), (big_w, 0.0), (big_w, big_l), (0.0, big_l)];
        let dx = [-w / 2.0, w / 2.0, w / 2.0, -w / 2.0];
        let dy = [-l / 2.0, -l / 2.0, l / 2.0, l / 2.0];
        let pairs = std::array::from_fn(|i| CablePair {
            exit_upper: [corners[i].0, corners[i].1, big_h],
            exit_lower: [corners[i].0, corners[i].1, big_h - h],
            attach_upper: [dx[i], dy[i], h / 2.0],
            attach_lower: [dx[i], dy[i], -h / 2.0],
        });
        let drum = Drum {
            inertia: 2.6e-4,
            friction: 2.1e-2,
            radius: 0.075,
        };
        RobotParams {
            frame: Frame {
                width: big_w,
                length: big_l,
                height: big_h,
            },
            end_effector: EndEffector {
                width: w,
                length: l,
                height: h,
                mass: m,
                inertia_z: m * (w * w + l * l) / 12.0,
            },
            pairs,
            drums: [drum; PAIRS],
            gravity: 9.81,
            cables: None,
        }
    }
}

/// Distance below which two anchors count as coincident, m.
const ANCHOR_EPS: f64 = 1e-9;

/// A validated robot model. Immutable; cheap to share between threads.
///
/// ```
/// let robot = cspr_core::Robot::paper();
/// let l0 = robot.home_lengths();
/// assert!((l0[0] - 0.8958236).abs() < 1e-7);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RobotParams", into = "RobotParams")]
pub struct Robot {
    params: RobotParams,
    /// Upper exit of each pair, world frame.
    pub(crate) exits: [Vector3<f64>; PAIRS],
    /// Upper attachment of each pair, EE frame.
    pub(crate) attach: [Vector3<f64>; PAIRS],
    /// Drum radius r_i.
    pub(crate) radius: PairVector,
    /// Drum inertia J_i.
    pub(crate) inertia: PairVector,
    /// Drum friction nu_i.
    pub(crate) friction: PairVector,
    pub(crate) home: PairVector,
    pub(crate) home_lengths: PairVector,
}

impl TryFrom<RobotParams> for Robot {
    type Error = Error;
    fn try_from(p: RobotParams) -> Result<Self> {
        Robot::new(p)
    }
}

impl From<Robot> for RobotParams {
    fn from(r: Robot) -> Self {
        r.params
    }
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl Robot {
    /// Validates `params` and builds the model.
    ///
    /// Errors: a non-finite number ([`Error::NonFinite`]), a non-positive
    /// dimension, mass, inertia or radius ([`Error::NonPositive`]), negative
    /// friction, coincident or degenerate anchors
    /// ([`Error::CoincidentAnchors`]), pairs that are not vertical
    /// parallelograms ([`Error::NotParallelogram`]), no yaw authority at home
    /// ([`Error::YawUncontrollable`]) and a singular structure matrix at home.
    pub fn new(params: RobotParams) -> Result<Self> {
        validate_numbers(&params)?;
        let p = &params;
        for (i, pair) in p.pairs.iter().enumerate() {
            let d_exit = v3(pair.exit_upper) - v3(pair.exit_lower);
            let d_att = v3(pair.attach_upper) - v3(pair.attach_lower);
            if d_exit.norm() < ANCHOR_EPS {
                return Err(Error::CoincidentAnchors {
                    first: format!("pairs[{i}].exit_upper"),
                    second: format!("pairs[{i}].exit_lower"),
                    distance: d_exit.norm(),
                });
            }
            if d_att.norm() < ANCHOR_EPS {
                return Err(Error::CoincidentAnchors {
                    first: format!("pairs[{i}].attach_upper"),
                    second: format!("pairs[{i}].attach_lower"),
                    distance: d_att.norm(),
                });
            }
            let tol = 1e-9 * (1.0 + d_exit.norm());
            let horizontal = d_exit.xy().norm().max(d_att.xy().norm());
            if (d_exit - d_att).norm() > tol || horizontal > tol {
                return Err(Error::NotParallelogram {
                    pair: i,
                    exit_offset: d_exit.into(),
                    attach_offset: d_att.into(),
                });
            }
        }
        for i in 0..PAIRS {
            for j in (i + 1)..PAIRS {
                for (what, a, b) in [
                    ("exit_upper", p.pairs[i].exit_upper, p.pairs[j].exit_upper),
                    (
                        "attach_upper",
                        p.pairs[i].attach_upper,
                        p.pairs[j].attach_upper,
                    ),
                ] {
                    let d = (v3(a) - v3(b)).norm();
                    if d < ANCHOR_EPS {
                        return Err(Error::CoincidentAnchors {
                            first: format!("pairs[{i}].{what}"),
                            second: format!("pairs[{j}].{what}"),
                            distance: d,
                        });
                    }
                }
            }
        }
        let f = p.frame;
        let home = PoseVector::new(f.width / 2.0, f.length / 2.0, f.height / 2.0, 0.0);
        let mut robot = Robot {
            exits: std::array::from_fn(|i| v3(p.pairs[i].exit_upper)),
            attach: std::array::from_fn(|i| v3(p.pairs[i].attach_upper)),
            radius: PairVector::from_fn(|i, _| p.drums[i].radius),
            inertia: PairVector::from_fn(|i, _| p.drums[i].inertia),
            friction: PairVector::from_fn(|i, _| p.drums[i].friction),
            home_lengths: PairVector::zeros(),
            home,
            params: params.clone(),
        };
        for i in 0..PAIRS {
            let l = robot.exits[i] - home.xyz() - robot.attach[i];
            if l.norm() < ANCHOR_EPS {
                return Err(Error::CoincidentAnchors {
                    first: format!("pairs[{i}].exit_upper"),
                    second: format!("pairs[{i}].attach_upper (at home)"),
                    distance: l.norm(),
                });
            }
        }
        robot.home_lengths = robot.cable_lengths(&home);
        let a = robot.structure_matrix(&home);
        let max_moment = a.row(3).amax();
        let scale = robot.exits.iter().map(|e| e.norm()).fold(0.0, f64::max);
        if max_moment < 1e-9 * scale {
            let ee = &robot.params.end_effector;
            return Err(Error::YawUncontrollable {
                ee_ratio: ee.width / ee.length,
                frame_ratio: f.width / f.length,
                max_moment,
            });
        }
        if a.determinant().abs() < 1e-12 {
            return Err(Error::Singular {
                what: "structure matrix at home",
                q: home.into(),
            });
        }
        Ok(robot)
    }

    /// Table 2 of the paper with the same-side attachments of docs/model.md.
    pub fn paper() -> Self {
        Robot::new(RobotParams::paper()).expect("the paper robot is valid")
    }

    /// The description this model was built from.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// The frame exit `f_j` (world frame, m) and the end-effector
    /// attachment `b_j` (end-effector frame, m) of each of the
    /// [`CABLES`] cables, in the order pair 1 upper, pair 1 lower, pair 2
    /// upper, ... (cable `j` is pair `j / 2`; docs/model.md, "Elastic
    /// cables").
    pub fn cable_anchors(&self) -> ([Vector3<f64>; CABLES], [Vector3<f64>; CABLES]) {
        let v3 = |a: [f64; 3]| Vector3::new(a[0], a[1], a[2]);
        let pair = |j: usize| &self.params.pairs[j / 2];
        let upper = |j: usize| j % 2 == 0;
        (
            std::array::from_fn(|j| {
                v3(if upper(j) {
                    pair(j).exit_upper
                } else {
                    pair(j).exit_lower
                })
            }),
            std::array::from_fn(|j| {
                v3(if upper(j) {
                    pair(j).attach_upper
                } else {
                    pair(j).attach_lower
                })
            }),
        )
    }

    /// Home pose Q0 = (W/2, L/2, H/2, 0): where every motor angle is zero.
    pub fn home(&self) -> PoseVector {
        self.home
    }

    /// Cable lengths at home, L0_i = L_i(Q0), m (eq 3 for the default geometry).
    pub fn home_lengths(&self) -> PairVector {
        self.home_lengths
    }

    /// Drum radii r_i, m.
    pub fn drum_radius(&self) -> PairVector {
        self.radius
    }

    /// Drum inertias J_i, kg m^2.
    pub fn drum_inertia(&self) -> PairVector {
        self.inertia
    }

    /// Drum viscous friction nu_i, N m s/rad.
    pub fn drum_friction(&self) -> PairVector {
        self.friction
    }

    /// Gravity g, m/s^2.
    pub fn gravity(&self) -> f64 {
        self.params.gravity
    }

    /// End-effector mass m_e without payload, kg.
    pub fn mass(&self) -> f64 {
        self.params.end_effector.mass
    }

    /// End-effector I_z without payload, kg m^2.
    pub fn inertia_z(&self) -> f64 {
        self.params.end_effector.inertia_z
    }

    /// Checks that the position of `q` lies inside the frame box and that
    /// every entry is finite. `field` names the pose in the error.
    pub fn check_pose(&self, field: &str, q: &PoseVector) -> Result<()> {
        for (i, name) in ["x", "y", "z", "delta"].iter().enumerate() {
            // Format the field name only for the error.
            if !q[i].is_finite() {
                check_finite(&format!("{field}.{name}"), q[i])?;
            }
        }
        let f = &self.params.frame;
        if self.inside(q) {
            Ok(())
        } else {
            Err(Error::OutsideFrame {
                field: field.to_string(),
                q: (*q).into(),
                width: f.width,
                length: f.length,
                height: f.height,
            })
        }
    }

    /// Whether the position of `q` lies inside the frame box (boundary
    /// included; `false` for NaN).
    #[inline]
    pub fn inside(&self, q: &PoseVector) -> bool {
        let f = &self.params.frame;
        (0.0..=f.width).contains(&q.x)
            && (0.0..=f.length).contains(&q.y)
            && (0.0..=f.height).contains(&q.z)
    }

    /// [`Error::LeftFrame`] at time `t` (s) when the plant pose `q` is not
    /// inside the frame box (or not finite).
    #[inline]
    pub fn check_inside(&self, t: f64, q: &PoseVector) -> Result<()> {
        if self.inside(q) && q.w.is_finite() {
            return Ok(());
        }
        let f = &self.params.frame;
        Err(Error::LeftFrame {
            time: t,
            q: (*q).into(),
            width: f.width,
            length: f.length,
            height: f.height,
        })
    }

    /// Parses a robot from TOML text and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let params: RobotParams = toml::from_str(text).map_err(|e| toml_error(text, &e))?;
        Robot::new(params)
    }

    /// Parses a robot from JSON text and validates it.
    pub fn from_json_str(text: &str) -> Result<Self> {
        let params: RobotParams = serde_json::from_str(text).map_err(json_error)?;
        Robot::new(params)
    }

    /// The description as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.params).expect("robot parameters serialise to TOML")
    }

    /// The description as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.params).expect("robot parameters serialise to JSON")
    }

    /// Reads a robot from a `.toml` or `.json` file (by extension).
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = read_text(path)?;
        match path.extension().and_then(|e| e.to_str()) {
            Some("json") => Robot::from_json_str(&text),
            _ => Robot::from_toml_str(&text),
        }
    }
}

/// Deserializes a fixed-size array that must have exactly `N` entries: a
/// longer or shorter list is an error in every format (serde's own arrays
/// ignore extra entries in TOML).
fn exact<'de, D, T, const N: usize>(d: D) -> std::result::Result<[T; N], D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    let v = Vec::<T>::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| serde::de::Error::invalid_length(n, &format!("exactly {N} entries").as_str()))
}

fn validate_numbers(p: &RobotParams) -> Result<()> {
    let positive = [
        ("frame.width", p.frame.width),
        ("frame.length", p.frame.length),
        ("frame.height", p.frame.height),
        ("end_effector.width", p.end_effector.width),
        ("end_effector.length", p.end_effector.length),
        ("end_effector.height", p.end_effector.height),
        ("end_effector.mass", p.end_effector.mass),
        ("end_effector.inertia_z", p.end_effector.inertia_z),
        ("gravity", p.gravity),
    ];
    for (field, v) in positive {
        check_positive(field, v)?;
    }
    if let Some(c) = &p.cables {
        c.validate()?;
    }
    for (i, d) in p.drums.iter().enumerate() {
        check_positive(&format!("drums[{i}].inertia"), d.inertia)?;
        check_positive(&format!("drums[{i}].radius"), d.radius)?;
        crate::error::check_non_negative(&format!("drums[{i}].friction"), d.friction)?;
    }
    for (i, pair) in p.pairs.iter().enumerate() {
        for (name, pt) in [
            ("exit_upper", pair.exit_upper),
            ("exit_lower", pair.exit_lower),
            ("attach_upper", pair.attach_upper),
            ("attach_lower", pair.attach_lower),
        ] {
            crate::error::check_all_finite(&format!("pairs[{i}].{name}"), &pt)?;
        }
    }
    Ok(())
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
#[path = "robot_tests.rs"]
mod tests;
