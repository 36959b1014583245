//! Files of a [`CableRobot`](crate::model::CableRobot): cspr's own TOML
//! and JSON form ([`toml`](mod@self::toml)), and importers of CASPR XML
//! ([`caspr`]) and WireX `.wcrfx` ([`wirex`]), over the bounded text reads
//! of [`text`]. Every importer refuses what
//! it does not support with [`Error::Import`], which names the file, the
//! element and the reason; nothing is dropped silently.

pub mod caspr;
pub mod text;
pub mod toml;
pub mod wirex;

use roxmltree::{Document, Node, ParsingOptions};

use crate::error::{Error, Result};
use crate::limits::MAX_CABLES;

/// Most XML nodes of an imported file: far above any robot of
/// [`MAX_CABLES`] cables, far below what would exhaust memory.
const MAX_XML_NODES: u32 = 64 * MAX_CABLES as u32 * 16;

/// An [`Error::Import`] for `element` of file `path`.
pub(crate) fn import_error(path: &str, element: &str, reason: impl Into<String>) -> Error {
    Error::Import {
        path: path.to_string(),
        element: element.to_string(),
        reason: reason.into(),
    }
}

/// Parses `text` as XML (a DOCTYPE allowed, its external DTD not read).
/// A malformed or truncated document is an [`Error::Import`] with the
/// parser's line and column.
pub(crate) fn parse_xml<'a>(path: &str, text: &'a str) -> Result<Document<'a>> {
    let options = ParsingOptions {
        allow_dtd: true,
        nodes_limit: MAX_XML_NODES,
        ..ParsingOptions::default()
    };
    Document::parse_with_options(text, options)
        .map_err(|e| import_error(path, "document", format!("malformed XML: {e}")))
}

/// The element children of `node`.
pub(crate) fn elements<'a, 'i>(node: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(|n| n.is_element())
}

/// Where `node` is, for messages: its tag and line.
pub(crate) fn at(node: Node<'_, '_>) -> String {
    let pos = node.document().text_pos_at(node.range().start);
    format!("{} (line {})", node.tag_name().name(), pos.row)
}

/// The one child element `name` of `node`.
pub(crate) fn child<'a, 'i>(path: &str, node: Node<'a, 'i>, name: &str) -> Result<Node<'a, 'i>> {
    let mut found = elements(node).filter(|n| n.has_tag_name(name));
    match (found.next(), found.next()) {
        (Some(n), None) => Ok(n),
        (None, _) => Err(import_error(path, &at(node), format!("missing <{name}>"))),
        (Some(_), Some(second)) => Err(import_error(
            path,
            &at(second),
            format!("a second <{name}>: only one is supported"),
        )),
    }
}

/// The numbers of a whitespace-separated list, exactly `n` of them, each
/// finite.
pub(crate) fn numbers(path: &str, node: Node<'_, '_>, text: &str, n: usize) -> Result<Vec<f64>> {
    let values: Vec<f64> = text
        .split_whitespace()
        .map(|t| number(path, node, t))
        .collect::<Result<_>>()?;
    if values.len() != n {
        return Err(import_error(
            path,
            &at(node),
            format!("expected {n} numbers, got {} in {text:?}", values.len()),
        ));
    }
    Ok(values)
}

/// One finite number.
pub(crate) fn number(path: &str, node: Node<'_, '_>, text: &str) -> Result<f64> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(import_error(
            path,
            &at(node),
            format!("{text:?} is not a finite number"),
        )),
    }
}

/// The text of the one child element `name` of `node`, as `n` numbers.
pub(crate) fn child_numbers(
    path: &str,
    node: Node<'_, '_>,
    name: &str,
    n: usize,
) -> Result<Vec<f64>> {
    let c = child(path, node, name)?;
    numbers(path, c, c.text().unwrap_or(""), n)
}

/// The attribute `name` of `node`, required.
pub(crate) fn attribute<'a>(path: &str, node: Node<'a, '_>, name: &str) -> Result<&'a str> {
    node.attribute(name)
        .ok_or_else(|| import_error(path, &at(node), format!("missing attribute `{name}`")))
}

/// Refuses any element child of `node` whose tag is not in `known`.
pub(crate) fn only(path: &str, node: Node<'_, '_>, known: &[&str], what: &str) -> Result<()> {
    match elements(node).find(|n| !known.contains(&n.tag_name().name())) {
        Some(n) => Err(import_error(
            path,
            &at(n),
            format!("not supported here ({what}: {})", known.join(", ")),
        )),
        None => Ok(()),
    }
}
