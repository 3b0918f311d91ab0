//! What both scene formats share: the device limits a scene is checked
//! against, the one-line [`SceneError`], reading a file, the target size
//! check, and turning toml errors into a key path.
//!
//! Both `file` (2D) and `file3d` (3D) build on this; neither depends on the
//! other, and [`super::load_any`] picks between them.

use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;

/// Largest target, in bytes of RGBA8, a scene may ask for.
const MAX_TARGET_BYTES: u64 = 1 << 30;

/// Device limits a scene is checked against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// `VkPhysicalDeviceLimits::maxImageDimension2D`.
    pub max_dimension: u32,
}

/// Why a scene file could not be loaded. Displays as a single line naming the
/// file and, where there is one, the field.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read file: {error}")]
    Io { file: String, error: std::io::Error },
    /// The toml crate rejected the document: a syntax error, an unknown or
    /// missing key, or a value of the wrong type.
    #[error("{file}: {}", toml_detail(*.line, *.column, .path.as_deref(), .message))]
    Toml {
        file: String,
        /// 1-based line and column of the offending text, when known.
        line: Option<usize>,
        column: Option<usize>,
        /// Key path such as `lines[2].color[1]`, when it could be found.
        path: Option<String>,
        message: String,
    },
    /// The document is well-formed but a value is not acceptable.
    #[error("{file}: {path}: {message}")]
    Invalid {
        file: String,
        /// Key path such as `polygons[0].points[3][1]`.
        path: String,
        message: String,
    },
}

impl SceneError {
    /// A value error: `file`, the key path and what is wrong.
    pub fn invalid(file: &str, path: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            file: file.to_owned(),
            path: path.into(),
            message: message.into(),
        }
    }
}

fn toml_detail(
    line: Option<usize>,
    column: Option<usize>,
    path: Option<&str>,
    message: &str,
) -> String {
    let mut s = String::new();
    match (line, column) {
        (Some(l), Some(c)) => {
            let _ = write!(s, "line {l}, column {c}: ");
        }
        (Some(l), None) => {
            let _ = write!(s, "line {l}: ");
        }
        _ => {}
    }
    if let Some(p) = path {
        let _ = write!(s, "{p}: ");
    }
    s.push_str(message);
    s
}

/// A scene file's name (as errors show it) and text.
pub(crate) fn read_text(path: &Path) -> Result<(String, String), SceneError> {
    let file = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => Ok((file, text)),
        Err(error) => Err(SceneError::Io { file, error }),
    }
}

/// The target size of a scene (2D or 3D): each side within the device's
/// limit and the RGBA8 image within MAX_TARGET_BYTES.
pub(crate) fn target_size(
    file: &str,
    width: i64,
    height: i64,
    limits: &Limits,
) -> Result<[u32; 2], SceneError> {
    let invalid = |path: &str, message: String| SceneError::invalid(file, path, message);
    let dimension = |name: &str, v: i64| match u32::try_from(v) {
        Ok(d) if d >= 1 && d <= limits.max_dimension => Ok(d),
        _ => Err(invalid(
            name,
            format!(
                "{v} is not a valid target {name} (1..={})",
                limits.max_dimension
            ),
        )),
    };
    let (width, height) = (dimension("width", width)?, dimension("height", height)?);
    let bytes = u64::from(width) * u64::from(height) * 4;
    if bytes > MAX_TARGET_BYTES {
        return Err(invalid(
            "height",
            format!(
                "a {width}x{height} target is too large ({} MiB of RGBA8; at most {} MiB)",
                bytes.div_ceil(1 << 20),
                MAX_TARGET_BYTES >> 20
            ),
        ));
    }
    Ok([width, height])
}

/// A float as the user might have written it: plain unless huge or tiny.
pub(crate) fn show(f: f64) -> String {
    if f != 0.0 && !(1e-6..1e9).contains(&f.abs()) {
        format!("{f:e}")
    } else {
        f.to_string()
    }
}

/// `count` random mutations of `base` (characters replaced, removed or
/// inserted from TOML's alphabet), seeded: the loaders' no-panic tests.
#[cfg(test)]
pub(crate) fn garbled(base: &str, seed: u64, count: usize) -> Vec<String> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let alphabet = b"[]{}=,.\"'#\n 0123456789-+eEnaiftrux_";
    (0..count)
        .map(|_| {
            let mut bytes = base.as_bytes().to_vec();
            for _ in 0..rng.random_range(1..8) {
                let i = rng.random_range(0..bytes.len());
                match rng.random_range(0..3) {
                    0 => bytes[i] = alphabet[rng.random_range(0..alphabet.len())],
                    1 => {
                        bytes.remove(i);
                    }
                    _ => bytes.insert(i, alphabet[rng.random_range(0..alphabet.len())]),
                }
            }
            String::from_utf8_lossy(&bytes).into_owned()
        })
        .collect()
}

pub(crate) fn toml_error(file: &str, text: &str, e: &toml::de::Error) -> SceneError {
    match e.span() {
        Some(span) => {
            let (line, column) = line_col(text, span.start);
            SceneError::Toml {
                file: file.to_owned(),
                line: Some(line),
                column: Some(column),
                path: locate(text, &span, e.message().starts_with("missing field")),
                message: one_line(e.message()),
            }
        }
        // Without a span the crate's own text carries the key path.
        None => SceneError::Toml {
            file: file.to_owned(),
            line: None,
            column: None,
            path: None,
            message: one_line(&e.to_string()),
        },
    }
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut off = offset.min(text.len());
    while !text.is_char_boundary(off) {
        off -= 1;
    }
    let before = &text[..off];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().unwrap_or("").chars().count() + 1;
    (line, column)
}

/// Joins the lines of a message with "; " and blanks control characters, so
/// an error always prints as one line.
fn one_line(message: &str) -> String {
    message
        .split(['\n', '\r'])
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

/// Any TOML value, remembering where each key and value sits in the text.
enum Node {
    Table(Vec<(Spanned<String>, Spanned<Node>)>),
    Array(Vec<Spanned<Node>>),
    Leaf,
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Node;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("any TOML value")
            }
            fn visit_bool<E: de::Error>(self, _: bool) -> Result<Node, E> {
                Ok(Node::Leaf)
            }
            fn visit_i64<E: de::Error>(self, _: i64) -> Result<Node, E> {
                Ok(Node::Leaf)
            }
            fn visit_u64<E: de::Error>(self, _: u64) -> Result<Node, E> {
                Ok(Node::Leaf)
            }
            fn visit_f64<E: de::Error>(self, _: f64) -> Result<Node, E> {
                Ok(Node::Leaf)
            }
            fn visit_str<E: de::Error>(self, _: &str) -> Result<Node, E> {
                Ok(Node::Leaf)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
                let mut items = Vec::new();
                while let Some(item) = seq.next_element()? {
                    items.push(item);
                }
                Ok(Node::Array(items))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
                let mut entries = Vec::new();
                while let Some(entry) = map.next_entry()? {
                    entries.push(entry);
                }
                Ok(Node::Table(entries))
            }
        }
        d.deserialize_any(V)
    }
}

/// The key path (`lines[2].color[1]`) of the deepest key or value whose text
/// contains the start of `span`, if the document parses. A missing-field error
/// spans the whole table that lacks the field, so with `table` set only a
/// value whose span equals `span` matches (and the document root, which has no
/// span of its own, gives no path).
fn locate(text: &str, span: &Range<usize>, table: bool) -> Option<String> {
    // A table only implied by a dotted header (`[materials.shiny]` with no
    // `[materials]`) has no span, so it cannot be read as `Spanned`; the
    // same document with those parents declared at its end parses, and
    // every earlier span stays where it was.
    let root: Node = toml::from_str(text)
        .or_else(|_| toml::from_str(&with_parent_tables(text)))
        .ok()?;
    let hit = |s: &Range<usize>| {
        if table {
            s == span
        } else {
            s.start <= span.start && span.start < s.end.max(s.start + 1)
        }
    };
    let mut path = String::new();
    locate_in(&root, &hit, table, &mut path).then_some(path)
}

/// `text` plus a `[parent]` header at the end for every parent of a dotted
/// `[a.b]` header (bare keys only) that no header of its own declares.
fn with_parent_tables(text: &str) -> String {
    let headers: Vec<(bool, &str)> = text
        .lines()
        .filter_map(|l| {
            let l = l.split('#').next().unwrap_or("").trim();
            let array = l.starts_with("[[");
            let inner = l.trim_start_matches('[').trim_end_matches(']').trim();
            let bare = !inner.is_empty()
                && inner
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
            (l.starts_with('[') && l.ends_with(']') && bare).then_some((array, inner))
        })
        .collect();
    let mut out = text.to_owned();
    let mut added = std::collections::BTreeSet::new();
    for (array, key) in &headers {
        if *array {
            continue;
        }
        let mut prefix = String::new();
        for part in key.split('.').take(key.split('.').count() - 1) {
            if !prefix.is_empty() {
                prefix.push('.');
            }
            prefix.push_str(part);
            let declared = headers.iter().any(|(_, k)| *k == prefix);
            if !declared && added.insert(prefix.clone()) {
                let _ = write!(out, "\n[{prefix}]\n");
            }
        }
    }
    out
}

fn locate_in(
    node: &Node,
    hit: &dyn Fn(&Range<usize>) -> bool,
    table: bool,
    path: &mut String,
) -> bool {
    let len = path.len();
    match node {
        Node::Table(entries) => {
            for (key, value) in entries {
                if !path.is_empty() {
                    path.push('.');
                }
                push_key(path, key.get_ref());
                if (!table && hit(&key.span()))
                    || locate_in(value.get_ref(), hit, table, path)
                    || hit(&value.span())
                {
                    return true;
                }
                path.truncate(len);
            }
        }
        Node::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let _ = write!(path, "[{i}]");
                if locate_in(item.get_ref(), hit, table, path) || hit(&item.span()) {
                    return true;
                }
                path.truncate(len);
            }
        }
        Node::Leaf => {}
    }
    false
}

fn push_key(path: &mut String, key: &str) {
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        path.push_str(key);
    } else {
        let _ = write!(path, "{key:?}");
    }
}
