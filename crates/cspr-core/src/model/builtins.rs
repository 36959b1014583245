//! The built-in cable robots (docs/robots.md, "Built-in models"):
//!
//! - `"paper"`: the paper's 8-cable, 4-winch robot as a 6-DOF body, from
//!   [`RobotParams::paper`](crate::RobotParams::paper) through
//!   [`CableRobot::from_robot`];
//! - `"ipanema1"`: IPAnema 1 (Fraunhofer IPA), from CASPR's model files
//!   shipped in `crates/cspr-core/data/caspr/` (BSD 3-Clause, its
//!   `LICENSE` beside them);
//! - `"point4"`: the 4-cable suspended point-mass prototype of the RMA3
//!   group (Vigo), with the published geometry and cspr's choice of mass
//!   and force limits ([`POINT4_MASS`], [`POINT4_F_MIN`], [`POINT4_F_MAX`]);
//! - `"example_point_xz"` and `"example_point_xz_4_cables"`: CASPR's
//!   planar point mass `Example_point_XZ` with its cable sets `3_cables`
//!   (the file's default) and `4_cables`;
//! - `"robocrane"`: a 6-cable, 6-DOF suspended robot with the octahedral
//!   layout of NIST's RoboCrane (three frame points, three platform
//!   points, two cables from each frame point), one winch per cable. Its
//!   numbers are cspr's choice ([`ROBOCRANE_FRAME_RADIUS`] and the
//!   constants after it): no published robot of this kind has its data in
//!   the model files cspr ships. With as many cables as DOF it is the
//!   robot of the rigid-cable plant ([`crate::dynamics::rigid_cables`]);
//!   it is in [`CableRobot::SQUARE_BUILTINS`], not in
//!   [`CableRobot::BUILTINS`].

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::model::cable_robot::{Cable, CableRobot, CableRobotSpec, Winch};
use crate::model::io::caspr::{caspr_spec, DEFAULT_WINCH_RADIUS, IMPORT_GRAVITY};
use crate::model::platform::{Platform, PlatformKind, Pose};
use crate::model::robot::{Robot, CABLES};

const IPANEMA_BODIES: &str = include_str!("../../data/caspr/IPAnema_1_bodies.xml");
const IPANEMA_CABLES: &str = include_str!("../../data/caspr/IPAnema_1_cables.xml");
const POINT_XZ_BODIES: &str = include_str!("../../data/caspr/Example_point_XZ_bodies.xml");
const POINT_XZ_CABLES: &str = include_str!("../../data/caspr/Example_point_XZ_cables.xml");

/// Cables (and winches) of the 4-cable prototype.
pub const POINT4_CABLES: usize = 4;

/// Frame exits of the 4-cable prototype, world frame, mm (published).
pub const POINT4_EXITS_MM: [[f64; 3]; POINT4_CABLES] = [
    [-445.0, -760.0, 1450.0],
    [445.0, -760.0, 1450.0],
    [445.0, 760.0, 1450.0],
    [-445.0, 760.0, 1450.0],
];

/// Platform attachment offsets of the 4-cable prototype, mm (published).
pub const POINT4_ATTACHMENTS_MM: [[f64; 3]; POINT4_CABLES] = [
    [-29.0, -51.5, 0.0],
    [29.0, -51.5, 0.0],
    [29.0, 51.5, 0.0],
    [-29.0, 51.5, 0.0],
];

/// Mass of the 4-cable prototype's platform, kg: cspr's choice (none is
/// published).
pub const POINT4_MASS: f64 = 0.5;

/// Smallest cable tension of the 4-cable prototype, N: cspr's choice.
pub const POINT4_F_MIN: f64 = 1.0;

/// Largest cable tension of the 4-cable prototype, N: cspr's choice.
pub const POINT4_F_MAX: f64 = 100.0;

/// Home of the 4-cable prototype, m: centred, 0.95 m below the exits.
pub const POINT4_HOME: [f64; 3] = [0.0, 0.0, 0.5];

const MM: f64 = 1e-3;

/// Cables (and winches, one per cable) of `"robocrane"`.
pub const ROBOCRANE_CABLES: usize = 6;

/// Circumradius of the triangle of `"robocrane"`'s three frame points, m
/// (cspr's choice). Frame point `k` (k = 0, 1, 2) is at the angle
/// 90° + 120° k about Z, at height [`ROBOCRANE_FRAME_HEIGHT`].
pub const ROBOCRANE_FRAME_RADIUS: f64 = 1.5;

/// Height of `"robocrane"`'s frame points, m (cspr's choice).
pub const ROBOCRANE_FRAME_HEIGHT: f64 = 2.5;

/// Circumradius of the triangle of `"robocrane"`'s three platform
/// points, m (cspr's choice). Platform point `k` is at the angle
/// 30° + 120° k about the platform's z axis, in its plane z = 0: turned
/// by 60° against the frame points, as in an octahedron. Cables `2k` and
/// `2k + 1` run from frame point `k` to platform points `k` and
/// `(k + 1) mod 3`, the two nearest to it.
pub const ROBOCRANE_PLATFORM_RADIUS: f64 = 0.3;

/// Home of `"robocrane"`, m: the platform level and centred, 1.5 m below
/// the frame points. Every cable is 2.0347 m long there.
pub const ROBOCRANE_HOME: [f64; 3] = [0.0, 0.0, 1.0];

/// Mass of `"robocrane"`'s platform, kg (cspr's choice).
pub const ROBOCRANE_MASS: f64 = 10.0;

/// Centre of mass of `"robocrane"`'s platform in its frame, m (cspr's
/// choice): 0.1 m below the plane of the attachments, as a hook would be.
pub const ROBOCRANE_COM: [f64; 3] = [0.0, 0.0, -0.1];

/// Inertia tensor of `"robocrane"`'s platform at its centre of mass, in
/// platform axes, kg m^2 (cspr's choice).
pub const ROBOCRANE_INERTIA: [[f64; 3]; 3] = [[0.3, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 0.0, 0.45]];

/// Drum radius of `"robocrane"`'s winches, m (cspr's choice).
pub const ROBOCRANE_WINCH_RADIUS: f64 = 0.05;

/// Inertia of `"robocrane"`'s winches at the drum, kg m^2 (cspr's
/// choice): `J / r² = 2 kg` of cable-side mass per winch.
pub const ROBOCRANE_WINCH_INERTIA: f64 = 5e-3;

/// Viscous friction of `"robocrane"`'s winches at the drum, N m s/rad
/// (cspr's choice).
pub const ROBOCRANE_WINCH_FRICTION: f64 = 0.01;

/// Smallest cable tension of `"robocrane"`, N (cspr's choice).
pub const ROBOCRANE_F_MIN: f64 = 1.0;

/// Largest cable tension of `"robocrane"`, N (cspr's choice).
pub const ROBOCRANE_F_MAX: f64 = 500.0;

impl CableRobot {
    /// The names [`CableRobot::builtin`] knows.
    pub const BUILTINS: [&'static str; 5] = [
        "paper",
        "ipanema1",
        "point4",
        "example_point_xz",
        "example_point_xz_4_cables",
    ];

    /// The built-in robots with as many cables as DOF, each on its own
    /// winch, which [`CableRobot::builtin`] knows besides
    /// [`CableRobot::BUILTINS`].
    pub const SQUARE_BUILTINS: [&'static str; 1] = ["robocrane"];

    /// A built-in robot by name (one of [`CableRobot::BUILTINS`] or
    /// [`CableRobot::SQUARE_BUILTINS`]).
    pub fn builtin(name: &str) -> Result<Self> {
        let caspr = |bodies: &str, cables: &str, set: Option<&str>, label: &str| {
            let mut spec = caspr_spec(name, bodies, name, cables, set)?;
            spec.name = label.to_string();
            CableRobot::new(spec)
        };
        match name {
            "paper" => CableRobot::from_robot(&Robot::paper()),
            "ipanema1" => caspr(IPANEMA_BODIES, IPANEMA_CABLES, None, "IPAnema 1"),
            "point4" => CableRobot::new(point4()),
            "example_point_xz" => caspr(POINT_XZ_BODIES, POINT_XZ_CABLES, None, "Example_point_XZ"),
            "example_point_xz_4_cables" => caspr(
                POINT_XZ_BODIES,
                POINT_XZ_CABLES,
                Some("4_cables"),
                "Example_point_XZ (4_cables)",
            ),
            "robocrane" => CableRobot::new(robocrane()),
            _ => Err(Error::invalid(
                "name",
                name,
                format!(
                    "one of {:?} or {:?}",
                    CableRobot::BUILTINS,
                    CableRobot::SQUARE_BUILTINS
                ),
            )),
        }
    }

    /// The paper's robot.
    pub fn paper() -> Self {
        CableRobot::from_robot(&Robot::paper()).expect("the paper robot is valid")
    }

    /// A robot of today's 8-cable, 4-drum file format as a general robot:
    /// a spatial platform, its eight cables
    /// ([`Robot::cable_anchors`]: pair 1 upper, pair 1 lower, ...) with
    /// the EA and CA of its `[cables]` table, cable `j` on winch `j / 2`
    /// (the drums), `f_min = 0` and no upper limit (the paper gives
    /// none), the home pose of the reduced model, and a box inertia
    /// `Ixx = m (l² + h²) / 12`, `Iyy = m (w² + h²) / 12`, `Izz` the
    /// file's `inertia_z`.
    pub fn from_robot(robot: &Robot) -> Result<Self> {
        let p = robot.params();
        let (exits, attachments) = robot.cable_anchors();
        let elastic = robot.cable_elasticity();
        let (ea, ca) = (elastic.ea.values(), elastic.ca.values());
        let cables = (0..CABLES)
            .map(|j| Cable {
                exit: exits[j].into(),
                attachment: attachments[j].into(),
                f_min: 0.0,
                f_max: f64::INFINITY,
                ea: Some(ea[j]),
                ca: Some(ca[j]),
                winch: j / 2,
            })
            .collect();
        let winches = p
            .drums
            .iter()
            .map(|d| Winch {
                radius: d.radius,
                inertia: d.inertia,
                friction: d.friction,
            })
            .collect();
        let e = &p.end_effector;
        let (w2, l2, h2) = (e.width.powi(2), e.length.powi(2), e.height.powi(2));
        let h = robot.home();
        CableRobot::new(CableRobotSpec {
            name: "paper".into(),
            gravity: robot.gravity(),
            home: Pose::level(h.x, h.y, h.z, h.w).to_vec(),
            platform: Platform {
                kind: PlatformKind::Spatial,
                mass: e.mass,
                com: [0.0; 3],
                inertia: [
                    [e.mass * (l2 + h2) / 12.0, 0.0, 0.0],
                    [0.0, e.mass * (w2 + h2) / 12.0, 0.0],
                    [0.0, 0.0, e.inertia_z],
                ],
            },
            winches,
            cables,
        })
    }
}

fn point4() -> CableRobotSpec {
    let m = |v: [f64; 3]| (Vector3::from(v) * MM).into();
    CableRobotSpec {
        name: "4-cable point-mass prototype".into(),
        gravity: IMPORT_GRAVITY,
        home: POINT4_HOME.to_vec(),
        platform: Platform {
            kind: PlatformKind::Point,
            mass: POINT4_MASS,
            com: [0.0; 3],
            inertia: [[0.0; 3]; 3],
        },
        winches: vec![
            Winch {
                radius: DEFAULT_WINCH_RADIUS,
                inertia: 0.0,
                friction: 0.0,
            };
            POINT4_CABLES
        ],
        cables: (0..POINT4_CABLES)
            .map(|i| Cable {
                exit: m(POINT4_EXITS_MM[i]),
                attachment: m(POINT4_ATTACHMENTS_MM[i]),
                f_min: POINT4_F_MIN,
                f_max: POINT4_F_MAX,
                ea: None,
                ca: None,
                winch: i,
            })
            .collect(),
    }
}

fn robocrane() -> CableRobotSpec {
    let at = |radius: f64, degrees: f64, z: f64| {
        let (s, c) = degrees.to_radians().sin_cos();
        [radius * c, radius * s, z]
    };
    let frame = |k: usize| {
        at(
            ROBOCRANE_FRAME_RADIUS,
            90.0 + 120.0 * k as f64,
            ROBOCRANE_FRAME_HEIGHT,
        )
    };
    let platform = |k: usize| at(ROBOCRANE_PLATFORM_RADIUS, 30.0 + 120.0 * k as f64, 0.0);
    CableRobotSpec {
        name: "RoboCrane-like 6-cable robot".into(),
        gravity: IMPORT_GRAVITY,
        home: Pose::level(ROBOCRANE_HOME[0], ROBOCRANE_HOME[1], ROBOCRANE_HOME[2], 0.0).to_vec(),
        platform: Platform {
            kind: PlatformKind::Spatial,
            mass: ROBOCRANE_MASS,
            com: ROBOCRANE_COM,
            inertia: ROBOCRANE_INERTIA,
        },
        winches: vec![
            Winch {
                radius: ROBOCRANE_WINCH_RADIUS,
                inertia: ROBOCRANE_WINCH_INERTIA,
                friction: ROBOCRANE_WINCH_FRICTION,
            };
            ROBOCRANE_CABLES
        ],
        cables: (0..ROBOCRANE_CABLES)
            .map(|i| Cable {
                exit: frame(i / 2),
                attachment: platform((i / 2 + i % 2) % 3),
                f_min: ROBOCRANE_F_MIN,
                f_max: ROBOCRANE_F_MAX,
                ea: None,
                ca: None,
                winch: i,
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_loads_with_its_sizes() {
        let sizes = [(6, 8, 4), (6, 8, 8), (3, 4, 4), (2, 3, 3), (2, 4, 4)];
        for (name, (n, m, k)) in CableRobot::BUILTINS.iter().zip(sizes) {
            let r = CableRobot::builtin(name).unwrap();
            assert_eq!(
                (r.dof(), r.cable_count(), r.winch_count()),
                (n, m, k),
                "{name}"
            );
        }
        assert!(matches!(
            CableRobot::builtin("cogiro"),
            Err(Error::InvalidArgument { ref field, .. }) if field == "name"
        ));
    }

    #[test]
    fn robocrane_is_square_and_hangs_on_equal_cables_at_home() {
        let r = CableRobot::builtin("robocrane").unwrap();
        assert_eq!(CableRobot::SQUARE_BUILTINS, ["robocrane"]);
        assert_eq!((r.dof(), r.cable_count(), r.winch_count()), (6, 6, 6));
        for (i, c) in r.cables().iter().enumerate() {
            assert_eq!(c.winch, i);
        }
        // The octahedral layout is symmetric: at home every cable has the
        // same length, sqrt(dz^2 + d^2) with dz = 2.5 - 1.0 = 1.5 m the
        // drop and d the horizontal distance between a frame point at
        // 90 deg (radius 1.5 m) and a platform point at 30 deg (radius
        // 0.3 m), and the weight splits equally.
        let d =
            (1.5f64.powi(2) + 0.3f64.powi(2) - 2.0 * 1.5 * 0.3 * 60f64.to_radians().cos()).sqrt();
        let length = (1.5f64.powi(2) + d * d).sqrt();
        for l in r.home_lengths().iter() {
            assert!((l - length).abs() < 1e-15, "{l} {length}");
        }
        assert!((length - 2.0347).abs() < 5e-5);
        let w = r.wrench_matrix(&r.home()).unwrap();
        let sv = w.clone().svd(false, false).singular_values;
        assert!(sv.min() > 0.3, "{sv}");
        let g = r.gravity_wrench(&r.home(), 0.0).unwrap();
        let f = w.lu().solve(&(-g)).unwrap();
        let each = ROBOCRANE_MASS * r.gravity() / (6.0 * 1.5 / length);
        for v in f.iter() {
            assert!((v - each).abs() < 1e-12 * each, "{f}");
        }
    }

    #[test]
    fn the_paper_robot_keeps_the_numbers_of_its_file() {
        let robot = Robot::paper();
        let r = CableRobot::paper();
        let (exits, attachments) = robot.cable_anchors();
        for j in 0..CABLES {
            assert_eq!(r.exits()[j], exits[j]);
            assert_eq!(r.attachments()[j], attachments[j]);
            assert_eq!(r.winches()[j / 2].radius, robot.drum_radius()[j / 2]);
            assert_eq!(r.home_lengths()[j], robot.home_lengths()[j / 2]);
        }
        assert_eq!(r.platform().mass, robot.mass());
        assert_eq!(r.platform().inertia[2][2], robot.inertia_z());
    }
}
