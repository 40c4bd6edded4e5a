//! Errors located in the file: byte spans to `file:line:column`, serde's messages made readable,
//! and "did you mean" for a misspelt key.

use crate::suggest::closest;
use std::ops::Range;

/// A campaign file that cannot be used.
///
/// `Invalid` reads `campaigns/x.toml:12:5: dispersions.m1_kg.sd: sd must be >= 0, got -1`.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    #[error("{origin}: cannot read the campaign file")]
    Read {
        origin: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{origin}:{line}:{column}: {field}: {message}")]
    Invalid {
        origin: String,
        /// 1-based.
        line: usize,
        /// 1-based, in characters.
        column: usize,
        /// Dotted path of the offending key (`dispersions.m1_kg.sd`), or `(syntax)`.
        field: String,
        message: String,
    },
    /// Two or more `Invalid`s, in file order, one per line.
    #[error("{} problems, in file order:\n{}", .0.len(), lines(.0))]
    Several(Vec<CampaignError>),
}

fn lines(errors: &[CampaignError]) -> String {
    let shown: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
    shown.join("\n")
}

impl CampaignError {
    /// The problems this error holds: itself, or each of `Several`.
    pub fn problems(&self) -> &[CampaignError] {
        match self {
            CampaignError::Several(all) => all,
            one => std::slice::from_ref(one),
        }
    }

    /// (line, column) of an `Invalid`, for ordering.
    pub(super) fn position(&self) -> (usize, usize) {
        match self {
            CampaignError::Invalid { line, column, .. } => (*line, *column),
            _ => (0, 0),
        }
    }
}

/// The text being parsed and its name, for error positions.
pub(super) struct Cx<'a> {
    pub(super) text: &'a str,
    pub(super) origin: &'a str,
}

impl Cx<'_> {
    pub(super) fn err(
        &self,
        span: Range<usize>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> CampaignError {
        let (line, column) = line_column(self.text, span.start);
        CampaignError::Invalid {
            origin: self.origin.to_string(),
            line,
            column,
            field: field.into(),
            message: message.into(),
        }
    }

    /// A toml/serde error: its span locates the key path in the document.
    pub(super) fn serde_error(&self, e: &toml::de::Error) -> CampaignError {
        let span = e.span().unwrap_or(0..0);
        let mut message = e.message().trim().to_string();
        // serde names Rust's types; the file's reader wants the values they hold.
        for rust in ["u64", "usize", "u32"] {
            if let Some(head) = message.strip_suffix(&format!(", expected {rust}")) {
                message = format!("{head}, expected a whole number, 0 or more");
            }
        }
        let field = match toml::de::DeTable::parse(self.text) {
            // toml's message does not name the key its span covers.
            Err(_) if message == "duplicate key" => {
                let key = self.text.get(span.clone()).unwrap_or_default().trim();
                let header = self.text[..span.start].trim_end().ends_with('[');
                message = if header {
                    format!("table `[{key}]` is defined twice")
                } else {
                    format!("duplicate key `{key}`: it is set earlier in the same table")
                };
                // toml's message does not say where: the document with this one key renamed
                // (to a bare key of the same length, so that no offset moves) parses, and
                // the renamed key's path there is the duplicate's.
                let placeholder = "Z".repeat(span.len());
                let mut renamed = self.text.to_string();
                renamed.replace_range(span.clone(), &placeholder);
                let mut path = Vec::new();
                if let Ok(root) = toml::de::DeTable::parse(&renamed) {
                    find_path(root.get_ref(), span.start, &mut path);
                }
                if path.last() == Some(&placeholder) {
                    path.pop();
                }
                path.push(key.trim_matches(|c| c == '"' || c == '\'').to_string());
                path.join(".")
            }
            Err(_) => "(syntax)".to_string(),
            Ok(root) => {
                let mut path = Vec::new();
                // An empty span (serde's missing top-level field) points at no key.
                if !span.is_empty() {
                    find_path(root.get_ref(), span.start, &mut path);
                }
                if let Some(missing) = backticked_after(&message, "missing field ") {
                    path.push(missing);
                }
                if path.is_empty() {
                    "(top level)".to_string()
                } else {
                    path.join(".")
                }
            }
        };
        // A misspelt key: the one it most likely means among those expected.
        if let Some(unknown) = backticked_after(&message, "unknown field ") {
            if let Some((_, expected)) = message.split_once("expected one of ") {
                let names = expected.split(", ").map(|n| n.trim_matches('`'));
                if let Some(meant) = closest(&unknown, names) {
                    message = format!("{message} (did you mean `{meant}`?)");
                }
            }
        }
        // A table where a number goes, most often a distribution where a value is fixed.
        if message.starts_with("invalid type: map") {
            if field.starts_with("set.") {
                message = "[set] fixes a value: a number (or true/false for a flag); a \
                           distribution goes under [dispersions]"
                    .to_string();
            } else if !field.starts_with("dispersions.") && message.ends_with("expected f64") {
                message = "expected a number here, not a table: only [dispersions], the \
                           sensor biases and mass_estimate_error take distributions"
                    .to_string();
            }
        }
        self.err(span, field, message)
    }
}

/// 1-based line and column (in characters) of byte offset `pos`.
pub(super) fn line_column(text: &str, pos: usize) -> (usize, usize) {
    let mut pos = pos.min(text.len());
    while !text.is_char_boundary(pos) {
        pos -= 1;
    }
    let before = &text[..pos];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// The name in backticks right after `prefix` in `message` (serde's "missing field `x`").
fn backticked_after(message: &str, prefix: &str) -> Option<String> {
    let rest = &message[message.find(prefix)? + prefix.len()..];
    let rest = rest.strip_prefix('`')?;
    Some(rest[..rest.find('`')?].to_string())
}

/// Appends to `path` the keys leading to the innermost key or value that contains byte `pos`.
fn find_path(table: &toml::de::DeTable<'_>, pos: usize, path: &mut Vec<String>) -> bool {
    for (key, value) in table.iter() {
        if key.span().contains(&pos) {
            path.push(dotted_key(key.get_ref()));
            return true;
        }
        if let toml::de::DeValue::Table(inner) = value.get_ref() {
            path.push(dotted_key(key.get_ref()));
            if find_path(inner, pos, path) {
                return true;
            }
            path.pop();
        }
        if value.span().contains(&pos) {
            path.push(dotted_key(key.get_ref()));
            return true;
        }
    }
    false
}

/// Where the key at the dotted `path` is written in `text`, as 1-based line and column.
///
/// `None` when the text does not parse or does not hold it. A path reads `dispersions.m1_kg`.
pub(super) fn key_position(text: &str, path: &str) -> Option<(usize, usize)> {
    let root = toml::de::DeTable::parse(text).ok()?;
    let mut table = root.get_ref();
    let keys: Vec<&str> = path.split('.').collect();
    for (k, want) in keys.iter().enumerate() {
        let (key, value) = table
            .iter()
            .find(|(key, _)| key.get_ref().as_ref() == *want)?;
        if k + 1 == keys.len() {
            return Some(line_column(text, key.span().start));
        }
        match value.get_ref() {
            toml::de::DeValue::Table(inner) => table = inner,
            _ => return None,
        }
    }
    None
}

/// A key as a part of a dotted field path: bare when TOML allows it, else quoted.
///
/// `m1_kg` stays bare; `""` and `"a.b"` are quoted. So a field is never empty and its dots
/// always separate keys.
pub(super) fn dotted_key(key: &str) -> String {
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-');
    if bare {
        key.to_string()
    } else {
        format!("{key:?}")
    }
}
