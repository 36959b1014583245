//! CASPR's XML model files (`*_bodies.xml` and `*_cables.xml`), for
//! single-link robots (docs/robots.md, "Importers").
//!
//! Read: one `<link_rigid>` with joint type `SPATIAL_EULER_XYZ`
//! (spatial; `q_initial = x y z a b c`, rotation `Rx(a) Ry(b) Rz(c)`),
//! `T_XYZ` (point) or `P_XZ` (planar); its mass, `com_location` and
//! inertia (`ref="com"`: the entries `Ixx` .. `Iyz` of the tensor at the
//! centre of mass, as CASPR builds it); one cable set (the file's
//! `default_cable_set` unless one is named) of `<cable_ideal>` cables, each
//! with two attachments (link 0: the exit; link 1: the attachment,
//! `attachment_reference="joint"` from the joint frame, `"com"` from the
//! centre of mass) and its force limits.
//!
//! Refused with [`Error::Import`]: several links, a parent other than the
//! base or at a non-zero location, another joint type, inertia about
//! another point, cable kinds other than `cable_ideal` (springs, passive
//! cables, ...), cables with more than two attachments (pulleys, routed
//! cables), and more than [`MAX_CABLES`] cables. CASPR has no winch data:
//! each cable gets its own winch of radius [`DEFAULT_WINCH_RADIUS`], with
//! zero inertia and friction. `display_range`, `view_angle`, `q_min`,
//! `q_max` and `end_location` are display and planning data and are not
//! read.

use nalgebra::{UnitQuaternion, Vector3};
use roxmltree::Node;

use super::{at, attribute, child, child_numbers, elements, import_error, number, only, parse_xml};
use crate::error::{Error, Result};
use crate::limits::MAX_CABLES;
use crate::model::cable_robot::{Cable, CableRobot, CableRobotSpec, Winch};
use crate::model::io::text::read_text;
use crate::model::platform::{Platform, PlatformKind, Pose};

/// Radius of the winch an importer gives a cable when its file has no
/// winch data, m: it sets winch angles only, never a length, a wrench or a
/// tension.
pub const DEFAULT_WINCH_RADIUS: f64 = 0.1;

/// Gravity of imported models, m/s^2 (CASPR's and WireX's value).
pub const IMPORT_GRAVITY: f64 = 9.81;

/// The body of a CASPR model: platform and home pose.
struct Body {
    platform: Platform,
    home: Vec<f64>,
}

fn read_body(path: &str, text: &str) -> Result<Body> {
    let doc = parse_xml(path, text)?;
    let root = doc.root_element();
    if !root.has_tag_name("bodies_system") {
        return Err(import_error(path, &at(root), "expected <bodies_system>"));
    }
    only(path, root, &["links"], "a single-link body")?;
    let links = child(path, root, "links")?;
    let mut rigid = elements(links);
    let link = match (rigid.next(), rigid.next()) {
        (Some(l), None) if l.has_tag_name("link_rigid") => l,
        (Some(l), None) => {
            return Err(import_error(path, &at(l), "only <link_rigid> is supported"))
        }
        (None, _) => return Err(import_error(path, &at(links), "no <link_rigid>")),
        (Some(_), Some(second)) => {
            return Err(import_error(
                path,
                &at(second),
                "multi-link bodies are not supported: one <link_rigid> only",
            ))
        }
    };
    only(path, link, &["joint", "physical", "parent"], "a link")?;
    let joint = child(path, link, "joint")?;
    let kind = match attribute(path, joint, "type")? {
        "SPATIAL_EULER_XYZ" => PlatformKind::Spatial,
        "T_XYZ" => PlatformKind::Point,
        "P_XZ" => PlatformKind::Planar,
        other => {
            return Err(import_error(
                path,
                &at(joint),
                format!("joint type {other:?} is not supported (SPATIAL_EULER_XYZ, T_XYZ, P_XZ)"),
            ))
        }
    };
    let q_size = match kind {
        PlatformKind::Spatial => 6,
        _ => kind.pose_size(),
    };
    let q = super::numbers(path, joint, attribute(path, joint, "q_initial")?, q_size)?;
    let home = match kind {
        PlatformKind::Spatial => {
            let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), q[3])
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), q[4])
                * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[5]);
            Pose::spatial(Vector3::new(q[0], q[1], q[2]), r).to_vec()
        }
        _ => q,
    };
    let parent = child(path, link, "parent")?;
    let num = child(path, parent, "num")?;
    if num.text().map(str::trim) != Some("0") {
        return Err(import_error(
            path,
            &at(num),
            "the parent must be the base, link 0",
        ));
    }
    if child_numbers(path, parent, "location", 3)? != [0.0; 3] {
        return Err(import_error(
            path,
            &at(child(path, parent, "location")?),
            "a joint away from the base origin is not supported: location must be 0 0 0",
        ));
    }
    let physical = child(path, link, "physical")?;
    let mass_node = child(path, physical, "mass")?;
    let mass = number(path, mass_node, mass_node.text().unwrap_or(""))?;
    let com = child_numbers(path, physical, "com_location", 3)?;
    let inertia = child(path, physical, "inertia")?;
    if inertia.attribute("ref") != Some("com") {
        return Err(import_error(
            path,
            &at(inertia),
            "only inertia about the centre of mass (ref=\"com\") is supported",
        ));
    }
    let entry = |name: &str| -> Result<f64> {
        let n = child(path, inertia, name)?;
        number(path, n, n.text().unwrap_or(""))
    };
    let (ixx, iyy, izz) = (entry("Ixx")?, entry("Iyy")?, entry("Izz")?);
    let (ixy, ixz, iyz) = (entry("Ixy")?, entry("Ixz")?, entry("Iyz")?);
    Ok(Body {
        platform: Platform {
            kind,
            mass,
            com: [com[0], com[1], com[2]],
            inertia: [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]],
        },
        home,
    })
}

/// The names of the cable sets of a CASPR cables file, and its default.
pub fn caspr_cable_sets(path: &str, text: &str) -> Result<(Vec<String>, Option<String>)> {
    let doc = parse_xml(path, text)?;
    let root = doc.root_element();
    let sets = elements(root)
        .filter(|n| n.has_tag_name("cable_set"))
        .filter_map(|n| n.attribute("id").map(str::to_string))
        .collect();
    Ok((
        sets,
        root.attribute("default_cable_set").map(str::to_string),
    ))
}

fn read_cables(path: &str, text: &str, set: Option<&str>, com: [f64; 3]) -> Result<Vec<Cable>> {
    let doc = parse_xml(path, text)?;
    let root = doc.root_element();
    if !root.has_tag_name("cables") {
        return Err(import_error(path, &at(root), "expected <cables>"));
    }
    only(path, root, &["cable_set"], "cable sets")?;
    let wanted = match set {
        Some(s) => s.to_string(),
        None => attribute(path, root, "default_cable_set")?.to_string(),
    };
    let Some(set_node) = elements(root).find(|n| n.attribute("id") == Some(wanted.as_str())) else {
        let (names, _) = caspr_cable_sets(path, text)?;
        return Err(Error::invalid(
            "cable_set",
            &wanted,
            format!("{path} has the cable sets {names:?}"),
        ));
    };
    let count = elements(set_node).count();
    crate::error::check_at_most("cables", count, MAX_CABLES, "cables")?;
    elements(set_node)
        .enumerate()
        .map(|(i, c)| read_cable(path, c, i, com))
        .collect()
}

fn read_cable(path: &str, c: Node<'_, '_>, i: usize, com: [f64; 3]) -> Result<Cable> {
    if !c.has_tag_name("cable_ideal") {
        return Err(import_error(
            path,
            &at(c),
            "only <cable_ideal> cables are supported (no springs, passive or actuated-pulley cables)",
        ));
    }
    let from_com = match attribute(path, c, "attachment_reference")? {
        "joint" => false,
        "com" => true,
        other => {
            return Err(import_error(
                path,
                &at(c),
                format!("attachment_reference {other:?} is not supported (joint, com)"),
            ))
        }
    };
    only(path, c, &["properties", "attachments"], "a cable")?;
    let props = child(path, c, "properties")?;
    let limit = |name: &str| -> Result<f64> {
        let n = child(path, props, name)?;
        number(path, n, n.text().unwrap_or(""))
    };
    let (f_min, f_max) = (limit("force_min")?, limit("force_max")?);
    let attachments = child(path, c, "attachments")?;
    only(path, attachments, &["attachment"], "attachments")?;
    let points: Vec<Node> = elements(attachments).collect();
    if points.len() != 2 {
        return Err(import_error(
            path,
            &at(attachments),
            format!(
                "{} attachments: only two (base and platform) are supported, no pulleys or routed cables",
                points.len()
            ),
        ));
    }
    let mut exit = None;
    let mut attachment = None;
    for p in points {
        let link = child(path, p, "link")?;
        let loc = child_numbers(path, p, "location", 3)?;
        match link.text().map(str::trim) {
            Some("0") => exit = Some([loc[0], loc[1], loc[2]]),
            Some("1") => {
                let o = if from_com { com } else { [0.0; 3] };
                attachment = Some([loc[0] + o[0], loc[1] + o[1], loc[2] + o[2]]);
            }
            other => {
                return Err(import_error(
                    path,
                    &at(link),
                    format!("link {other:?}: a cable must join link 0 and link 1"),
                ))
            }
        }
    }
    let (Some(exit), Some(attachment)) = (exit, attachment) else {
        return Err(import_error(
            path,
            &at(attachments),
            "a cable must join link 0 and link 1",
        ));
    };
    Ok(Cable {
        exit,
        attachment,
        f_min,
        f_max,
        ea: None,
        ca: None,
        winch: i,
    })
}

/// The description of a robot from the text of CASPR's bodies and cables
/// files (named `bodies_path` and `cables_path` in errors), with the
/// cable set `cable_set` (`None`: the file's default).
pub fn caspr_spec(
    bodies_path: &str,
    bodies: &str,
    cables_path: &str,
    cables: &str,
    cable_set: Option<&str>,
) -> Result<CableRobotSpec> {
    let body = read_body(bodies_path, bodies)?;
    let cables = read_cables(cables_path, cables, cable_set, body.platform.com)?;
    let winch = Winch {
        radius: DEFAULT_WINCH_RADIUS,
        inertia: 0.0,
        friction: 0.0,
    };
    Ok(CableRobotSpec {
        name: String::new(),
        gravity: IMPORT_GRAVITY,
        home: body.home,
        platform: body.platform,
        winches: vec![winch; cables.len()],
        cables,
    })
}

impl CableRobot {
    /// A robot from the text of CASPR's `*_bodies.xml` and `*_cables.xml`
    /// (see [`crate::model::io::caspr`]), with the cable set `cable_set`
    /// (`None`: the file's default).
    pub fn from_caspr_str(bodies: &str, cables: &str, cable_set: Option<&str>) -> Result<Self> {
        CableRobot::new(caspr_spec(
            "bodies.xml",
            bodies,
            "cables.xml",
            cables,
            cable_set,
        )?)
    }

    /// A robot from CASPR's bodies and cables files (each read up to
    /// [`MAX_FILE_BYTES`](crate::limits::MAX_FILE_BYTES)).
    pub fn from_caspr(
        bodies: impl AsRef<std::path::Path>,
        cables: impl AsRef<std::path::Path>,
        cable_set: Option<&str>,
    ) -> Result<Self> {
        let (b, c) = (bodies.as_ref(), cables.as_ref());
        let (bt, ct) = (read_text(b)?, read_text(c)?);
        CableRobot::new(caspr_spec(
            &b.display().to_string(),
            &bt,
            &c.display().to_string(),
            &ct,
            cable_set,
        )?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BODIES: &str = include_str!("../../../data/caspr/IPAnema_1_bodies.xml");
    const CABLES: &str = include_str!("../../../data/caspr/IPAnema_1_cables.xml");

    fn import(bodies: &str, cables: &str) -> Error {
        CableRobot::from_caspr_str(bodies, cables, None).expect_err("must be refused")
    }

    #[test]
    fn ipanema_cable_sets_load() {
        let r = CableRobot::from_caspr_str(BODIES, CABLES, None).unwrap();
        assert_eq!((r.kind(), r.cable_count()), (PlatformKind::Spatial, 8));
        assert_eq!(r.cables()[0].exit, [-2.0, 1.5, 2.0]);
        assert_eq!(r.cables()[0].f_max, 720.0);
        assert_eq!(r.home().to_vec(), vec![0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
        assert_eq!(r.platform().inertia[1][1], 14.0);
        let other = CableRobot::from_caspr_str(BODIES, CABLES, Some("IROS_CASPR_2016")).unwrap();
        assert_eq!(other.cables()[5].f_max, 200.0);
        assert!(matches!(
            CableRobot::from_caspr_str(BODIES, CABLES, Some("nine")),
            Err(Error::InvalidArgument { ref field, .. }) if field == "cable_set"
        ));
    }

    #[test]
    fn cogiro_reads_its_inertia_and_com_as_given() {
        let r = CableRobot::from_caspr_str(
            include_str!("../../../data/caspr/CoGiRo_bodies.xml"),
            include_str!("../../../data/caspr/CoGiRo_cables.xml"),
            None,
        )
        .unwrap();
        let p = r.platform();
        assert_eq!(p.com, [-0.034, -0.013, 0.264]);
        assert_eq!(p.inertia[0], [36.598, -0.453, 3.012]);
        assert_eq!(p.inertia[2][1], -1.539);
        assert_eq!(r.cables()[0].f_min, 100.0);
    }

    #[test]
    fn com_references_add_the_com_location() {
        let bodies = BODIES.replace(
            "<com_location>0.0 0.0 0.0</com_location>",
            "<com_location>0.0 0.0 0.5</com_location>",
        );
        let cables = CABLES.replacen(
            "name=\"cable 1\" attachment_reference=\"joint\"",
            "name=\"cable 1\" attachment_reference=\"com\"",
            1,
        );
        let r = CableRobot::from_caspr_str(&bodies, &cables, None).unwrap();
        assert_eq!(r.cables()[0].attachment, [-0.06, 0.06, 0.5]);
        assert_eq!(r.cables()[1].attachment, [0.06, 0.06, 0.0]);
    }

    #[test]
    fn unsupported_models_are_refused_by_element() {
        let element = |e: Error| match e {
            Error::Import {
                element, reason, ..
            } => format!("{element}: {reason}"),
            e => panic!("{e:?}"),
        };
        let two_links = BODIES.replace("</links>", "<link_rigid num=\"2\"/></links>");
        assert!(element(import(&two_links, CABLES)).contains("multi-link"));
        let revolute = BODIES.replace("SPATIAL_EULER_XYZ", "R_X");
        assert!(element(import(&revolute, CABLES)).contains("\"R_X\""));
        let spring = CABLES
            .replacen(
                "<cable_ideal name=\"cable 1\"",
                "<cable_linear_spring name=\"cable 1\"",
                1,
            )
            .replacen("</cable_ideal>", "</cable_linear_spring>", 1);
        assert!(element(import(BODIES, &spring)).starts_with("cable_linear_spring (line"));
        let pulley = CABLES.replacen(
            "</attachments>",
            "<attachment><link>0</link><location>0 0 3</location></attachment></attachments>",
            1,
        );
        assert!(element(import(BODIES, &pulley)).contains("3 attachments"));
        let truncated = &CABLES[..CABLES.len() / 2];
        assert!(element(import(BODIES, truncated)).contains("malformed XML"));
        let nan = BODIES.replace("<mass>25.0</mass>", "<mass>NaN</mass>");
        assert!(element(import(&nan, CABLES)).starts_with("mass (line 8)"));
    }
}
