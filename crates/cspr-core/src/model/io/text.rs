//! Text files and their errors, shared by every file cspr reads (robots,
//! cable robots, scenarios): bounded reads, and TOML parse errors with the
//! line and the key they concern.

use std::ops::Range;

use toml::de::{DeTable, DeValue};

use crate::error::{Error, Result};

/// Reads a whole text file of at most
/// [`MAX_FILE_BYTES`](crate::limits::MAX_FILE_BYTES); the error names the
/// path.
pub fn read_text(path: &std::path::Path) -> Result<String> {
    read_bounded(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?
}

/// Reads a whole UTF-8 text file, refusing one larger than
/// [`MAX_FILE_BYTES`](crate::limits::MAX_FILE_BYTES) with
/// [`Error::TooLarge`] before reading it all (a device such as
/// `/dev/zero` included). The outer error is the operating system's.
pub fn read_bounded(path: &std::path::Path) -> std::io::Result<Result<String>> {
    use std::io::Read;
    let limit = crate::limits::MAX_FILE_BYTES;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        let size = std::fs::metadata(path)
            .map_or(0, |m| m.len())
            .max(limit + 1);
        return Ok(Err(Error::TooLarge {
            field: "path".into(),
            value: path.display().to_string(),
            size: size as f64,
            limit: limit as f64,
            unit: "bytes",
        }));
    }
    String::from_utf8(bytes)
        .map(Ok)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

/// Converts a JSON parse error into [`Error::Parse`] with its line.
pub fn json_error(e: serde_json::Error) -> Error {
    Error::Parse {
        format: "JSON",
        line: Some(e.line()),
        message: e.to_string(),
    }
}

/// 1-based line of byte offset `offset` in `text`.
pub(crate) fn line_at(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Converts a TOML parse error into [`Error::Parse`] with its 1-based line
/// and a message that names the key (the innermost key at the error).
pub fn toml_error(text: &str, e: &toml::de::Error) -> Error {
    let mut line = e.span().map(|s| line_at(text, s.start));
    let mut message = e.message().trim_end().to_string();
    if let (Some(span), Ok(doc)) = (e.span(), DeTable::parse(text)) {
        let root = DeValue::Table(doc.into_inner());
        if let Some(mut key) = key_at(&root, span.start) {
            // A list of the wrong length (see `exact`): name the list, and
            // give the line of its first extra entry.
            if let Some(n) = message
                .split("expected exactly ")
                .nth(1)
                .and_then(|rest| rest.split(' ').next()?.parse::<usize>().ok())
            {
                if key.ends_with(']') {
                    if let Some(open) = key.rfind('[') {
                        key.truncate(open);
                    }
                }
                if let Some(s) = span_of(&root, &format!("{key}[{n}]")) {
                    line = Some(line_at(text, s.start));
                }
            }
            if !message.contains(&format!("`{key}`")) {
                message = format!("{message} (key `{key}`)");
            }
        }
    }
    Error::Parse {
        format: "TOML",
        line,
        message,
    }
}

/// The dotted key whose key or value contains byte offset `pos` (the
/// innermost one).
pub(crate) fn key_at(root: &DeValue<'_>, pos: usize) -> Option<String> {
    fn walk(value: &DeValue<'_>, pos: usize, path: &str, best: &mut Option<(usize, String)>) {
        let mut visit = |sub: String, spans: [Range<usize>; 2], child: &DeValue<'_>| {
            for s in spans {
                if s.contains(&pos) || s.start == pos {
                    let width = s.end - s.start;
                    if best.as_ref().map_or(true, |(w, _)| width <= *w) {
                        *best = Some((width, sub.clone()));
                    }
                }
            }
            walk(child, pos, &sub, best);
        };
        match value {
            DeValue::Table(t) => {
                for (k, v) in t.iter() {
                    let sub = if path.is_empty() {
                        k.get_ref().to_string()
                    } else {
                        format!("{path}.{}", k.get_ref())
                    };
                    visit(sub, [k.span(), v.span()], v.get_ref());
                }
            }
            DeValue::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    visit(format!("{path}[{i}]"), [v.span(), v.span()], v.get_ref());
                }
            }
            _ => {}
        }
    }
    let mut best = None;
    walk(root, pos, "", &mut best);
    best.map(|(_, k)| k)
}

/// Span of the value at a dotted path such as `objects[2].pick.x`; the
/// deepest existing prefix when the full path is absent.
pub(crate) fn span_of(root: &DeValue<'_>, path: &str) -> Option<Range<usize>> {
    let mut value = root;
    let mut span = None;
    for part in path.split('.') {
        let (key, indices) = part
            .split_once('[')
            .map_or((part, ""), |(k, rest)| (k, rest));
        let Some(v) = value.get(key) else { break };
        span = Some(v.span());
        value = v.get_ref();
        for idx in indices
            .split('[')
            .filter_map(|i| i.trim_end_matches(']').parse::<usize>().ok())
        {
            let Some(v) = value.get(idx) else { return span };
            span = Some(v.span());
            value = v.get_ref();
        }
    }
    span
}
