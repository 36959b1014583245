//! WireX (WireLib) robot files, `.wcrfx` (docs/robots.md, "Importers").
//!
//! Read: the robot's `motionpattern` (`3R3T`: spatial, `3T`: point), each
//! `<chain>` of `<geometry>` (its `<base>` x, y, z: the exit, world frame;
//! its `<platform>` x, y, z: the attachment, platform frame; its
//! `winchtype`), the platform's `mass`, `<centerofgravity>` and
//! `<inertiatensor>` (attributes `Ixx` .. `Iyz`; a missing diagonal entry
//! takes the value of `Ixx`, as for the isotropic IPAnema file; a missing
//! product is zero), and for each chain's `<winch>`: `f_max` of its
//! `<cable>`, the drum radius `r_drum`, the motor inertia times the gear
//! ratio squared (at the drum) and `dfriction` as the viscous friction at
//! the drum. The `<cable>` type gives EA = `elasticity` (Pa) x pi
//! `radius`^2 and `f_min` = `minimum_load`. The home pose is the centroid
//! of the exits with the identity orientation (a `.wcrfx` has none).
//!
//! Not read: the orientation and `radius` of each `<base>` (WireX's pulley
//! kinematics; cspr's cables leave fixed exit points), the cable's
//! `damping` (no unit given), controller and display data. Refused with
//! [`Error::Import`](crate::Error::Import): other motion patterns, a winch with more than one
//! cable or an unknown winch type, several robots, and more than
//! [`MAX_CABLES`] chains.

use roxmltree::Node;

use super::caspr::IMPORT_GRAVITY;
use super::{at, attribute, child, elements, import_error, number, parse_xml};
use crate::error::Result;
use crate::limits::MAX_CABLES;
use crate::model::cable_robot::{Cable, CableRobot, CableRobotSpec, Winch};
use crate::model::io::text::read_text;
use crate::model::platform::{Platform, PlatformKind, Pose};

fn num_attr(path: &str, node: Node<'_, '_>, name: &str) -> Result<f64> {
    number(path, node, attribute(path, node, name)?)
}

/// The optional number attribute `name` of `node`, `default` when absent.
fn opt_attr(path: &str, node: Node<'_, '_>, name: &str, default: f64) -> Result<f64> {
    node.attribute(name)
        .map_or(Ok(default), |t| number(path, node, t))
}

fn xyz(path: &str, node: Node<'_, '_>) -> Result<[f64; 3]> {
    Ok([
        num_attr(path, node, "x")?,
        num_attr(path, node, "y")?,
        num_attr(path, node, "z")?,
    ])
}

/// The description of a robot from the text of a `.wcrfx` file (named
/// `path` in errors).
pub fn wirex_spec(path: &str, text: &str) -> Result<CableRobotSpec> {
    let doc = parse_xml(path, text)?;
    let root = doc.root_element();
    if !root.has_tag_name("models") {
        return Err(import_error(path, &at(root), "expected <models>"));
    }
    let robot = child(path, root, "robot")?;
    let kind = match attribute(path, robot, "motionpattern")? {
        "3R3T" => PlatformKind::Spatial,
        "3T" => PlatformKind::Point,
        other => {
            return Err(import_error(
                path,
                &at(robot),
                format!("motion pattern {other:?} is not supported (3R3T, 3T)"),
            ))
        }
    };
    let geometry = child(path, robot, "geometry")?;
    super::only(path, geometry, &["chain"], "chains")?;
    let chains: Vec<Node> = elements(geometry).collect();
    crate::error::check_at_most("cables", chains.len(), MAX_CABLES, "cables")?;
    let cable_type = elements(root).find(|n| n.has_tag_name("cable"));
    let (ea, f_min) = match cable_type {
        Some(c) => {
            let e = num_attr(path, c, "elasticity")?;
            let r = num_attr(path, c, "radius")?;
            let f_min = opt_attr(path, c, "minimum_load", 0.0)?;
            (Some(e * std::f64::consts::PI * r * r), f_min)
        }
        None => (None, 0.0),
    };
    let mut cables = Vec::with_capacity(chains.len());
    let mut winches = Vec::with_capacity(chains.len());
    for (i, chain) in chains.iter().enumerate() {
        let base = child(path, *chain, "base")?;
        let platform = child(path, *chain, "platform")?;
        let (winch, f_max) = read_winch(path, root, *chain)?;
        winches.push(winch);
        cables.push(Cable {
            exit: xyz(path, base)?,
            attachment: xyz(path, platform)?,
            f_min,
            f_max,
            ea,
            ca: None,
            winch: i,
        });
    }
    let body = child(path, robot, "platform")?;
    let mass = num_attr(path, body, "mass")?;
    let com = child(path, body, "centerofgravity")
        .and_then(|c| xyz(path, c))
        .unwrap_or([0.0; 3]);
    let inertia = match elements(body).find(|n| n.has_tag_name("inertiatensor")) {
        Some(t) => {
            let get = |name: &str, default: f64| opt_attr(path, t, name, default);
            let ixx = get("Ixx", 0.0)?;
            let (iyy, izz) = (get("Iyy", ixx)?, get("Izz", ixx)?);
            let (ixy, ixz, iyz) = (get("Ixy", 0.0)?, get("Ixz", 0.0)?, get("Iyz", 0.0)?);
            [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
        }
        None => [[0.0; 3]; 3],
    };
    let n = cables.len().max(1) as f64;
    let centre = cables.iter().fold([0.0; 3], |mut c, cable| {
        (0..3).for_each(|k| c[k] += cable.exit[k] / n);
        c
    });
    let home = match kind {
        PlatformKind::Spatial => Pose::spatial(centre.into(), Default::default()).to_vec(),
        _ => centre.to_vec(),
    };
    Ok(CableRobotSpec {
        name: robot.attribute("name").unwrap_or("").to_string(),
        gravity: IMPORT_GRAVITY,
        home,
        platform: Platform {
            kind,
            mass,
            com,
            inertia,
        },
        winches,
        cables,
    })
}

/// The winch of `chain` (from its `winchtype`) and its cable force limit.
fn read_winch(path: &str, root: Node<'_, '_>, chain: Node<'_, '_>) -> Result<(Winch, f64)> {
    let name = attribute(path, chain, "winchtype")?;
    let Some(w) =
        elements(root).find(|n| n.has_tag_name("winch") && n.attribute("name") == Some(name))
    else {
        return Err(import_error(
            path,
            &at(chain),
            format!("winch type {name:?} is not defined in the file"),
        ));
    };
    let cable = child(path, w, "cable")?;
    if let Some(n) = cable.attribute("nr_cables") {
        if number(path, cable, n)? != 1.0 {
            return Err(import_error(
                path,
                &at(cable),
                format!("nr_cables = {n}: only winches with one cable are supported"),
            ));
        }
    }
    let f_max = num_attr(path, cable, "f_max")?;
    let drum = child(path, w, "drum")?;
    let radius = num_attr(path, drum, "r_drum")?;
    let friction = opt_attr(path, drum, "dfriction", 0.0)?;
    let inertia = match elements(w).find(|n| n.has_tag_name("motor")) {
        Some(m) => {
            let j = num_attr(path, m, "inertia")?;
            let ratio = opt_attr(path, m, "gear_ratio", 1.0)?;
            j * ratio * ratio
        }
        None => 0.0,
    };
    Ok((
        Winch {
            radius,
            inertia,
            friction,
        },
        f_max,
    ))
}

impl CableRobot {
    /// A robot from the text of a WireX `.wcrfx` file (see
    /// [`crate::model::io::wirex`]).
    pub fn from_wirex_str(text: &str) -> Result<Self> {
        CableRobot::new(wirex_spec("robot.wcrfx", text)?)
    }

    /// A robot from a WireX `.wcrfx` file (read up to
    /// [`MAX_FILE_BYTES`](crate::limits::MAX_FILE_BYTES)).
    pub fn from_wirex(path: impl AsRef<std::path::Path>) -> Result<Self> {
        let path = path.as_ref();
        CableRobot::new(wirex_spec(&path.display().to_string(), &read_text(path)?)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;

    fn reason(e: Error) -> String {
        match e {
            Error::Import {
                element, reason, ..
            } => format!("{element}: {reason}"),
            e => panic!("{e:?}"),
        }
    }

    const IPANEMA: &str = include_str!("../../../data/wirex/IPAnema.wcrfx");

    #[test]
    fn ipanema_loads_with_its_platform_and_winches() {
        let r = CableRobot::from_wirex_str(IPANEMA).unwrap();
        assert_eq!(
            (r.kind(), r.cable_count(), r.winch_count()),
            (PlatformKind::Spatial, 8, 8)
        );
        assert_eq!(r.name(), "IPAnema");
        assert_eq!(r.platform().mass, 25.0);
        assert_eq!(r.platform().com, [0.0, 1.0, 0.2]);
        assert_eq!(r.platform().inertia[2][2], 14.0);
        assert_eq!(r.cables()[6].exit, [2.0, -1.5, 0.0]);
        assert_eq!(r.cables()[6].f_max, 720.0);
        assert_eq!(r.winches()[0].radius, 0.1);
        assert!((r.winches()[0].inertia - 0.001527 * 9.0).abs() < 1e-15);
        assert_eq!(r.home().to_vec(), vec![0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn unsupported_and_malformed_files_are_refused() {
        let err = |t: &str| reason(CableRobot::from_wirex_str(t).expect_err("must be refused"));
        assert!(err(&IPANEMA.replace("3R3T", "1R2T")).contains("\"1R2T\""));
        assert!(err(&IPANEMA.replace("nr_cables=\"1\"", "nr_cables=\"2\"")).contains("nr_cables"));
        assert!(
            err(&IPANEMA.replacen("winchtype=\"IPAnema-Winde\"", "winchtype=\"other\"", 1))
                .starts_with("chain (line 4)")
        );
        assert!(err(&IPANEMA[..2000]).contains("malformed XML"));
        assert!(err(&IPANEMA.replace("mass=\"25.000000\"", "mass=\"inf\"")).contains("\"inf\""));
    }
}
