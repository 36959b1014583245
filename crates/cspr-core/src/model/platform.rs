//! The platform of a general cable robot ([`crate::model::CableRobot`]):
//! its kind, mass data and pose (docs/robots.md, "Conventions").
//!
//! | kind | DOF | pose layout | wrench |
//! |---|---|---|---|
//! | [`PlatformKind::Spatial`] | 6 | `(x, y, z, qw, qx, qy, qz)` | `(fx, fy, fz, mx, my, mz)` |
//! | [`PlatformKind::Point`] | 3 | `(x, y, z)` | `(fx, fy, fz)` |
//! | [`PlatformKind::Planar`] | 2 | `(x, z)` | `(fx, fz)` |
//!
//! Positions are of the platform's reference point (the origin of its
//! frame) in the world frame, m; the quaternion turns platform axes into
//! world axes.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{check_all_finite, Error, Result};

/// Degrees of freedom of a rigid body in space.
pub const SPATIAL_DOF: usize = 6;
/// Degrees of freedom of a point mass in space.
pub const POINT_DOF: usize = 3;
/// Degrees of freedom of a point mass in the x-z plane.
pub const PLANAR_DOF: usize = 2;
/// Entries of a spatial pose: position and unit quaternion.
pub const SPATIAL_POSE_SIZE: usize = 7;
/// Entries of a point pose: position.
pub const POINT_POSE_SIZE: usize = 3;
/// Entries of a planar pose: x and z.
pub const PLANAR_POSE_SIZE: usize = 2;

/// Largest |‖q‖ - 1| of a quaternion that [`Pose::from_slice`] normalises;
/// one further from unit length is refused.
pub const QUATERNION_TOLERANCE: f64 = 1e-6;

/// What moves: a rigid body, a point mass in space, or a point mass in the
/// x-z plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlatformKind {
    /// A rigid body with 6 DOF (CASPR `SPATIAL_EULER_XYZ`, WireX `3R3T`).
    Spatial,
    /// A point mass with 3 DOF: translation only, orientation fixed at the
    /// identity (attachment offsets allowed; CASPR `T_XYZ`).
    Point,
    /// A point mass in the x-z plane with 2 DOF (CASPR `P_XZ`).
    Planar,
}

impl PlatformKind {
    /// Every kind, in the order of the table above.
    pub const ALL: [PlatformKind; 3] = [
        PlatformKind::Spatial,
        PlatformKind::Point,
        PlatformKind::Planar,
    ];

    /// Degrees of freedom n: the rows of the wrench matrix.
    pub fn dof(self) -> usize {
        match self {
            PlatformKind::Spatial => SPATIAL_DOF,
            PlatformKind::Point => POINT_DOF,
            PlatformKind::Planar => PLANAR_DOF,
        }
    }

    /// Entries of a pose.
    pub fn pose_size(self) -> usize {
        match self {
            PlatformKind::Spatial => SPATIAL_POSE_SIZE,
            PlatformKind::Point => POINT_POSE_SIZE,
            PlatformKind::Planar => PLANAR_POSE_SIZE,
        }
    }

    /// `"spatial"`, `"point"` or `"planar"`.
    pub fn name(self) -> &'static str {
        match self {
            PlatformKind::Spatial => "spatial",
            PlatformKind::Point => "point",
            PlatformKind::Planar => "planar",
        }
    }
}

impl fmt::Display for PlatformKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for PlatformKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        PlatformKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| Error::invalid("kind", s, "one of \"spatial\", \"point\", \"planar\""))
    }
}

/// The platform's kind and mass data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Platform {
    /// What moves.
    pub kind: PlatformKind,
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Centre of mass in the platform frame, m. Default `[0, 0, 0]`.
    /// Only a spatial platform has a lever to it; a point or planar
    /// platform's weight acts at its reference point.
    #[serde(default)]
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass in platform axes, kg m^2,
    /// rows of a symmetric positive semi-definite matrix. Default zero
    /// (a point mass); a point or planar platform does not use it.
    #[serde(default)]
    pub inertia: [[f64; 3]; 3],
}

impl Platform {
    /// The inertia tensor at the centre of mass, kg m^2.
    pub fn inertia_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.inertia[i][j])
    }

    /// Checks the numbers: finite, mass > 0, inertia symmetric and
    /// positive semi-definite.
    pub fn validate(&self) -> Result<()> {
        crate::error::check_positive("platform.mass", self.mass)?;
        check_all_finite("platform.com", &self.com)?;
        for (i, row) in self.inertia.iter().enumerate() {
            check_all_finite(&format!("platform.inertia[{i}]"), row)?;
        }
        let j = self.inertia_matrix();
        let scale = j.amax().max(f64::MIN_POSITIVE);
        for (r, c) in [(0, 1), (0, 2), (1, 2)] {
            if (j[(r, c)] - j[(c, r)]).abs() > 1e-12 * scale {
                return Err(Error::invalid(
                    format!("platform.inertia[{r}][{c}]"),
                    j[(r, c)],
                    format!("must equal platform.inertia[{c}][{r}] = {}", j[(c, r)]),
                ));
            }
        }
        let smallest = j.symmetric_eigenvalues().min();
        if smallest < -1e-12 * scale {
            return Err(Error::invalid(
                "platform.inertia",
                format!("{:?}", self.inertia),
                format!("must be positive semi-definite (smallest eigenvalue {smallest:e})"),
            ));
        }
        Ok(())
    }
}

/// A pose of a platform: position of the reference point in the world
/// frame (m) and orientation (platform axes to world axes). A point pose
/// has the identity orientation; a planar pose has `y = 0` too.
///
/// ```
/// use cspr_core::model::{PlatformKind, Pose};
/// let p = Pose::from_slice(PlatformKind::Spatial, &[0.1, 0.2, 1.0, 1.0, 0.0, 0.0, 0.0]).unwrap();
/// assert_eq!(p.to_vec(), vec![0.1, 0.2, 1.0, 1.0, 0.0, 0.0, 0.0]);
/// assert!(Pose::from_slice(PlatformKind::Planar, &[0.1, 0.2, 1.0]).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    kind: PlatformKind,
    position: Vector3<f64>,
    rotation: UnitQuaternion<f64>,
}

impl Pose {
    /// The pose of layout `kind` from its entries (see the module table).
    ///
    /// Errors: [`Error::WrongSize`] for the wrong number of entries,
    /// [`Error::NonFinite`] for a NaN or infinite entry (named
    /// `pose[i]`), [`Error::NonUnitQuaternion`] for a quaternion whose
    /// norm is zero or further than [`QUATERNION_TOLERANCE`] from 1. A
    /// quaternion within the tolerance is normalised.
    pub fn from_slice(kind: PlatformKind, values: &[f64]) -> Result<Pose> {
        Pose::from_slice_named("pose", kind, values)
    }

    /// [`Pose::from_slice`] with the argument named `field` in errors.
    pub fn from_slice_named(field: &str, kind: PlatformKind, values: &[f64]) -> Result<Pose> {
        if values.len() != kind.pose_size() {
            return Err(Error::WrongSize {
                field: field.to_string(),
                expected: kind.pose_size(),
                got: values.len(),
            });
        }
        check_all_finite(field, values)?;
        let v = values;
        Ok(match kind {
            PlatformKind::Spatial => {
                let q = Quaternion::new(v[3], v[4], v[5], v[6]);
                let norm = q.norm();
                if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
                    return Err(Error::NonUnitQuaternion {
                        field: format!("{field}[3..7]"),
                        norm,
                        tolerance: QUATERNION_TOLERANCE,
                    });
                }
                Pose::spatial(
                    Vector3::new(v[0], v[1], v[2]),
                    UnitQuaternion::new_normalize(q),
                )
            }
            PlatformKind::Point => Pose::point(Vector3::new(v[0], v[1], v[2])),
            PlatformKind::Planar => Pose::planar(v[0], v[1]),
        })
    }

    /// A spatial pose.
    pub fn spatial(position: Vector3<f64>, rotation: UnitQuaternion<f64>) -> Pose {
        Pose {
            kind: PlatformKind::Spatial,
            position,
            rotation,
        }
    }

    /// A spatial pose level with the world, turned by `yaw` (rad) about Z:
    /// the pose `q = [x, y, z, yaw]` of the paper's reduced model.
    pub fn level(x: f64, y: f64, z: f64, yaw: f64) -> Pose {
        Pose::spatial(
            Vector3::new(x, y, z),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        )
    }

    /// A point pose.
    pub fn point(position: Vector3<f64>) -> Pose {
        Pose {
            kind: PlatformKind::Point,
            position,
            rotation: UnitQuaternion::identity(),
        }
    }

    /// A planar pose at `(x, 0, z)`.
    pub fn planar(x: f64, z: f64) -> Pose {
        Pose {
            kind: PlatformKind::Planar,
            position: Vector3::new(x, 0.0, z),
            rotation: UnitQuaternion::identity(),
        }
    }

    /// The layout.
    pub fn kind(&self) -> PlatformKind {
        self.kind
    }

    /// Position of the reference point, world frame, m.
    pub fn position(&self) -> Vector3<f64> {
        self.position
    }

    /// Orientation, platform axes to world axes (the identity for a point
    /// or planar pose).
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        self.rotation
    }

    /// Writes the entries into `out`, which must have
    /// [`PlatformKind::pose_size`] entries.
    pub fn write_to(&self, out: &mut [f64]) {
        let (p, q) = (&self.position, self.rotation.quaternion());
        match self.kind {
            PlatformKind::Spatial => {
                out.copy_from_slice(&[p.x, p.y, p.z, q.w, q.i, q.j, q.k]);
            }
            PlatformKind::Point => out.copy_from_slice(&[p.x, p.y, p.z]),
            PlatformKind::Planar => out.copy_from_slice(&[p.x, p.z]),
        }
    }

    /// The entries, in the layout of its kind.
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = vec![0.0; self.kind.pose_size()];
        self.write_to(&mut v);
        v
    }

    /// The pose moved by a small step `dx` of the platform's DOF: position
    /// change (m, world frame; x and z for planar) and, for a spatial
    /// pose, rotation vector `(dθx, dθy, dθz)` (rad, world axes) applied
    /// on the left. The dual of the wrench: `dL = -Wᵀ dx`.
    pub fn moved(&self, dx: &[f64]) -> Pose {
        let mut p = *self;
        match self.kind {
            PlatformKind::Spatial => {
                p.position += Vector3::new(dx[0], dx[1], dx[2]);
                let turn = UnitQuaternion::from_scaled_axis(Vector3::new(dx[3], dx[4], dx[5]));
                p.rotation = turn * self.rotation;
            }
            PlatformKind::Point => p.position += Vector3::new(dx[0], dx[1], dx[2]),
            PlatformKind::Planar => {
                p.position.x += dx[0];
                p.position.z += dx[1];
            }
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_round_trip_and_wrong_sizes_are_named() {
        let cases: [(PlatformKind, &[f64]); 3] = [
            (PlatformKind::Spatial, &[0.1, 0.2, 1.0, 0.5, 0.5, 0.5, 0.5]),
            (PlatformKind::Point, &[0.1, -0.2, 0.3]),
            (PlatformKind::Planar, &[0.4, 0.7]),
        ];
        for (kind, v) in cases {
            assert_eq!(Pose::from_slice(kind, v).unwrap().to_vec(), v);
            let long: Vec<f64> = v.iter().chain([&1.0]).copied().collect();
            assert_eq!(
                Pose::from_slice_named("q", kind, &long),
                Err(Error::WrongSize {
                    field: "q".into(),
                    expected: kind.pose_size(),
                    got: v.len() + 1
                })
            );
            assert_eq!(kind.name().parse::<PlatformKind>().unwrap(), kind);
        }
        assert!("cable".parse::<PlatformKind>().is_err());
    }

    #[test]
    fn quaternions_are_normalised_near_unit_and_refused_far_from_it() {
        let near = [0.0, 0.0, 1.0, 1.0 + 1e-7, 0.0, 0.0, 0.0];
        let p = Pose::from_slice(PlatformKind::Spatial, &near).unwrap();
        assert_eq!(p.rotation().quaternion().w, 1.0);
        for q in [[0.0; 4], [2.0, 0.0, 0.0, 0.0], [0.9, 0.0, 0.0, 0.0]] {
            let v = [0.0, 0.0, 1.0, q[0], q[1], q[2], q[3]];
            assert!(matches!(
                Pose::from_slice(PlatformKind::Spatial, &v),
                Err(Error::NonUnitQuaternion { .. })
            ));
        }
        let nan = [0.0, 0.0, f64::NAN, 1.0, 0.0, 0.0, 0.0];
        assert!(matches!(
            Pose::from_slice(PlatformKind::Spatial, &nan),
            Err(Error::NonFinite { ref field, .. }) if field == "pose[2]"
        ));
    }

    #[test]
    fn inertia_must_be_symmetric_and_semi_definite() {
        let mut p = Platform {
            kind: PlatformKind::Spatial,
            mass: 1.0,
            com: [0.0; 3],
            inertia: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        };
        assert!(p.validate().is_ok());
        p.inertia[0][1] = 0.5;
        assert!(
            matches!(p.validate(), Err(Error::InvalidArgument { ref field, .. }) if field == "platform.inertia[0][1]")
        );
        p.inertia[1][0] = 0.5;
        assert!(p.validate().is_ok());
        p.inertia[2][2] = -1.0;
        assert!(p.validate().is_err());
    }
}
