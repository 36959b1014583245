//! A general cable robot: one platform, m cables and k winches
//! (docs/robots.md). Its kinematics are in
//! [`crate::kinematics::general`], its files in [`crate::model::io`].
//!
//! Cable `i` goes from its exit point `e_i` (world frame) to its
//! attachment `b_i` (platform frame) and is wound on winch `winch`;
//! several cables may share a winch, as the paper's pairs do.

use nalgebra::{DVector, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{check_all_finite, check_at_most, check_non_negative, check_positive};
use crate::error::{Error, Result};
use crate::limits::{MAX_CABLES, MIN_CABLE_LENGTH};
use crate::model::platform::{Platform, PlatformKind, Pose};

/// One cable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cable {
    /// Exit point on the frame (where the cable leaves its guide), world
    /// frame, m.
    pub exit: [f64; 3],
    /// Attachment point on the platform, platform frame, m.
    pub attachment: [f64; 3],
    /// Smallest allowed tension, N (>= 0). Default 0.
    #[serde(default)]
    pub f_min: f64,
    /// Largest allowed tension, N (>= `f_min`; may be +inf: no limit).
    /// Default, and absent from a file: +inf.
    #[serde(default = "unbounded", skip_serializing_if = "is_unbounded")]
    pub f_max: f64,
    /// Axial stiffness EA, N (> 0). Default `None`: rigid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ea: Option<f64>,
    /// Axial damping CA, N s (>= 0). Default `None`: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ca: Option<f64>,
    /// Index of the winch the cable is wound on, 0-based.
    pub winch: usize,
}

fn unbounded() -> f64 {
    f64::INFINITY
}

fn is_unbounded(v: &f64) -> bool {
    *v == f64::INFINITY
}

/// A winch: motor, gearbox and drum, seen at the drum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Winch {
    /// Drum radius, m (> 0).
    pub radius: f64,
    /// Rotational inertia at the drum, kg m^2 (>= 0). Default 0.
    #[serde(default)]
    pub inertia: f64,
    /// Viscous friction at the drum, N m s/rad (>= 0). Default 0.
    #[serde(default)]
    pub friction: f64,
}

/// The serialisable description of a [`CableRobot`] (cspr's own TOML and
/// JSON form). Turn it into a validated robot with [`CableRobot::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CableRobotSpec {
    /// A name for reports. Default empty.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// Gravity g, m/s^2 (>= 0), acting along -Z. Default 9.81.
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// The home pose, where every winch angle is zero, in the layout of
    /// the platform (see [`Pose`]).
    pub home: Vec<f64>,
    /// The platform.
    pub platform: Platform,
    /// The winches.
    pub winches: Vec<Winch>,
    /// The cables.
    pub cables: Vec<Cable>,
}

fn default_gravity() -> f64 {
    9.81
}

/// A validated cable robot. Immutable; cheap to share between threads.
///
/// ```
/// use cspr_core::model::CableRobot;
/// let r = CableRobot::builtin("ipanema1").unwrap();
/// assert_eq!((r.dof(), r.cable_count(), r.winch_count()), (6, 8, 8));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CableRobotSpec", into = "CableRobotSpec")]
pub struct CableRobot {
    spec: CableRobotSpec,
    pub(crate) exits: Vec<Vector3<f64>>,
    pub(crate) attachments: Vec<Vector3<f64>>,
    home: Pose,
    home_lengths: DVector<f64>,
}

impl TryFrom<CableRobotSpec> for CableRobot {
    type Error = Error;
    fn try_from(s: CableRobotSpec) -> Result<Self> {
        CableRobot::new(s)
    }
}

impl From<CableRobot> for CableRobotSpec {
    fn from(r: CableRobot) -> Self {
        r.spec
    }
}

impl CableRobot {
    /// Validates `spec` and builds the robot.
    ///
    /// Errors, each naming the field and the value: more than
    /// [`MAX_CABLES`] cables or winches ([`Error::TooLarge`]), no cable or
    /// no winch, a non-finite number ([`Error::NonFinite`]), a
    /// non-positive mass or radius, a negative inertia, friction, gravity
    /// or force limit, `f_min > f_max`, a winch index out of range, a
    /// planar robot with an anchor off the plane y = 0, a bad home pose
    /// ([`Pose::from_slice`]) and a cable shorter than
    /// [`MIN_CABLE_LENGTH`] at home ([`Error::CableTooShort`]). Fewer
    /// cables than DOF is allowed (the statics report it).
    pub fn new(spec: CableRobotSpec) -> Result<Self> {
        check_at_most("cables", spec.cables.len(), MAX_CABLES, "cables")?;
        check_at_most("winches", spec.winches.len(), MAX_CABLES, "winches")?;
        if spec.cables.is_empty() {
            return Err(Error::invalid("cables", "[]", "at least one cable"));
        }
        if spec.winches.is_empty() {
            return Err(Error::invalid("winches", "[]", "at least one winch"));
        }
        check_non_negative("gravity", spec.gravity)?;
        spec.platform.validate()?;
        let kind = spec.platform.kind;
        for (i, w) in spec.winches.iter().enumerate() {
            check_positive(&format!("winches[{i}].radius"), w.radius)?;
            check_non_negative(&format!("winches[{i}].inertia"), w.inertia)?;
            check_non_negative(&format!("winches[{i}].friction"), w.friction)?;
        }
        for (i, c) in spec.cables.iter().enumerate() {
            validate_cable(i, c, kind, spec.winches.len())?;
        }
        let home = Pose::from_slice_named("home", kind, &spec.home)?;
        let mut robot = CableRobot {
            exits: spec.cables.iter().map(|c| Vector3::from(c.exit)).collect(),
            attachments: spec
                .cables
                .iter()
                .map(|c| Vector3::from(c.attachment))
                .collect(),
            home,
            home_lengths: DVector::zeros(spec.cables.len()),
            spec,
        };
        let rot = home.rotation().to_rotation_matrix().into_inner();
        for i in 0..robot.cable_count() {
            let length = robot.cable_vector(&rot, &home.position(), i).norm();
            if length.is_nan() || length < MIN_CABLE_LENGTH {
                return Err(Error::CableTooShort {
                    cable: i,
                    length,
                    min: MIN_CABLE_LENGTH,
                    pose: home.to_vec(),
                });
            }
            robot.home_lengths[i] = length;
        }
        Ok(robot)
    }

    /// The description this robot was built from.
    pub fn spec(&self) -> &CableRobotSpec {
        &self.spec
    }

    /// The name (may be empty).
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// What moves.
    pub fn kind(&self) -> PlatformKind {
        self.spec.platform.kind
    }

    /// Degrees of freedom n (6, 3 or 2): the rows of the wrench matrix.
    pub fn dof(&self) -> usize {
        self.kind().dof()
    }

    /// Number of cables m: the columns of the wrench matrix.
    pub fn cable_count(&self) -> usize {
        self.spec.cables.len()
    }

    /// Number of winches k.
    pub fn winch_count(&self) -> usize {
        self.spec.winches.len()
    }

    /// Redundancy m - n (negative: fewer cables than DOF).
    pub fn redundancy(&self) -> isize {
        self.cable_count() as isize - self.dof() as isize
    }

    /// The platform.
    pub fn platform(&self) -> &Platform {
        &self.spec.platform
    }

    /// The cables.
    pub fn cables(&self) -> &[Cable] {
        &self.spec.cables
    }

    /// The winches.
    pub fn winches(&self) -> &[Winch] {
        &self.spec.winches
    }

    /// Home pose, where every winch angle is zero.
    pub fn home(&self) -> Pose {
        self.home
    }

    /// Cable lengths at home, m.
    pub fn home_lengths(&self) -> &DVector<f64> {
        &self.home_lengths
    }

    /// Gravity g, m/s^2, acting along -Z.
    pub fn gravity(&self) -> f64 {
        self.spec.gravity
    }

    /// Smallest allowed tension of each cable, N.
    pub fn f_min(&self) -> DVector<f64> {
        DVector::from_iterator(self.cable_count(), self.cables().iter().map(|c| c.f_min))
    }

    /// Largest allowed tension of each cable, N (+inf: no limit).
    pub fn f_max(&self) -> DVector<f64> {
        DVector::from_iterator(self.cable_count(), self.cables().iter().map(|c| c.f_max))
    }

    /// Exit points `e_i`, world frame, m.
    pub fn exits(&self) -> &[Vector3<f64>] {
        &self.exits
    }

    /// Attachments `b_i`, platform frame, m.
    pub fn attachments(&self) -> &[Vector3<f64>] {
        &self.attachments
    }

    /// The cable vector `l_i = e_i - p - R b_i` of cable `i` (from the
    /// attachment to the exit, world frame, m) at position `p` and
    /// rotation matrix `rot`: the one definition of the geometry that the
    /// kinematics ([`crate::kinematics::general`]) build on.
    #[inline(always)]
    pub fn cable_vector(&self, rot: &Matrix3<f64>, p: &Vector3<f64>, i: usize) -> Vector3<f64> {
        self.exits[i] - p - rot * self.attachments[i]
    }

    /// The pose of this robot's layout from its entries; `field` names
    /// the argument in errors ([`Pose::from_slice`]).
    pub fn pose(&self, field: &str, values: &[f64]) -> Result<Pose> {
        Pose::from_slice_named(field, self.kind(), values)
    }
}

fn validate_cable(i: usize, c: &Cable, kind: PlatformKind, winches: usize) -> Result<()> {
    let name = |f: &str| format!("cables[{i}].{f}");
    check_all_finite(&name("exit"), &c.exit)?;
    check_all_finite(&name("attachment"), &c.attachment)?;
    check_non_negative(&name("f_min"), c.f_min)?;
    if c.f_max.is_nan() {
        return Err(Error::NonFinite {
            field: name("f_max"),
            value: c.f_max,
        });
    }
    if c.f_min > c.f_max {
        return Err(Error::invalid(
            name("f_min"),
            c.f_min,
            format!("must be <= {} = {}", name("f_max"), c.f_max),
        ));
    }
    if let Some(ea) = c.ea {
        check_positive(&name("ea"), ea)?;
    }
    if let Some(ca) = c.ca {
        check_non_negative(&name("ca"), ca)?;
    }
    if c.winch >= winches {
        return Err(Error::invalid(
            name("winch"),
            c.winch,
            format!("must be a winch index below {winches}"),
        ));
    }
    if kind == PlatformKind::Planar {
        for (f, p) in [("exit", c.exit), ("attachment", c.attachment)] {
            if p[1] != 0.0 {
                return Err(Error::invalid(
                    format!("{}[1]", name(f)),
                    p[1],
                    "a planar robot lies in the plane y = 0",
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> CableRobotSpec {
        CableRobot::builtin("ipanema1").unwrap().spec().clone()
    }

    #[test]
    fn bad_values_are_named() {
        let err = |f: &dyn Fn(&mut CableRobotSpec)| {
            let mut s = spec();
            f(&mut s);
            CableRobot::new(s).expect_err("must be refused")
        };
        assert!(matches!(
            err(&|s| s.cables[2].exit[1] = f64::NAN),
            Error::NonFinite { ref field, .. } if field == "cables[2].exit[1]"
        ));
        assert!(matches!(
            err(&|s| s.cables[3].f_min = 800.0),
            Error::InvalidArgument { ref field, .. } if field == "cables[3].f_min"
        ));
        assert!(matches!(
            err(&|s| s.cables[0].f_min = -1.0),
            Error::Negative { ref field, .. } if field == "cables[0].f_min"
        ));
        assert!(matches!(
            err(&|s| s.cables[1].winch = 8),
            Error::InvalidArgument { ref field, ref value, .. } if field == "cables[1].winch" && value == "8"
        ));
        assert!(matches!(
            err(&|s| s.winches[4].radius = 0.0),
            Error::NonPositive { ref field, .. } if field == "winches[4].radius"
        ));
        assert!(matches!(
            err(&|s| s.home = vec![0.0, 0.0, 1.0]),
            Error::WrongSize { ref field, expected: 7, got: 3 } if field == "home"
        ));
        // A cable of zero length at home.
        assert!(matches!(
            err(&|s| s.cables[5].exit = [0.06, 0.06, 1.0]),
            Error::CableTooShort { cable: 5, .. }
        ));
        let big = err(&|s| s.cables = vec![s.cables[0]; 1_000_000]);
        assert!(matches!(big, Error::TooLarge { ref field, .. } if field == "cables"));
    }

    #[test]
    fn fewer_cables_than_dof_is_allowed() {
        let mut s = spec();
        s.cables.truncate(3);
        let r = CableRobot::new(s).unwrap();
        assert_eq!(r.redundancy(), -3);
    }
}
