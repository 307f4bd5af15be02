//! Where a config error is: byte spans (from `toml::Spanned` and the TOML parser's errors)
//! turned into 1-based line and column (in characters), and the dotted key path of a type
//! error or an unknown key, as serde followed it (`serde_path_to_error`).

use super::ConfigError;
use std::ops::Range;

/// The config being validated: its file name and text, for error locations.
pub struct Ctx<'a> {
    /// The file name as given.
    pub file: String,
    /// The text.
    pub text: &'a str,
}

impl Ctx<'_> {
    /// An error at byte span `span` of the text, at key `path`.
    pub fn err(&self, span: Range<usize>, path: &str, message: impl Into<String>) -> ConfigError {
        let mut at = span.start.min(self.text.len());
        while !self.text.is_char_boundary(at) {
            at -= 1;
        }
        let before = &self.text[..at];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        ConfigError {
            file: self.file.clone(),
            line,
            column,
            path: path.to_string(),
            message: message.into(),
        }
    }

    /// Sections given as something other than a table: serde would read an array in place of
    /// a struct by position (`eigen = [10]` as `nodes = 10`, `grid = [[0, 1, 2], 0.5]` as two
    /// axes), so every key whose value is a section is checked first: `tables` are the dotted
    /// paths of sections (`*.spectral` for a `spectral` table in any section), `table_arrays`
    /// those of arrays of tables (`grid.zip`). A text that does not parse is left to
    /// [`Self::deserialize`], which reports the syntax error.
    pub(crate) fn check_section_shapes(
        &self,
        tables: &[&str],
        table_arrays: &[&str],
    ) -> Result<(), ConfigError> {
        use toml::de::{DeTable, DeValue};
        let Ok(doc) = DeTable::parse(self.text) else {
            return Ok(());
        };
        let is_table_path = |path: &str| {
            tables.iter().any(|t| match t.strip_prefix("*.") {
                Some(tail) => path
                    .rsplit_once('.')
                    .is_some_and(|(head, last)| !head.contains('.') && last == tail),
                None => *t == path,
            })
        };
        fn walk(
            cx: &Ctx<'_>,
            table: &DeTable<'_>,
            prefix: &str,
            is_table_path: &dyn Fn(&str) -> bool,
            table_arrays: &[&str],
        ) -> Result<(), ConfigError> {
            for (key, value) in table.iter() {
                let path = if prefix.is_empty() {
                    key.get_ref().to_string()
                } else {
                    format!("{prefix}.{}", key.get_ref())
                };
                let span = value.span();
                match value.get_ref() {
                    DeValue::Table(t) => walk(cx, t, &path, is_table_path, table_arrays)?,
                    DeValue::Array(items) if table_arrays.contains(&path.as_str()) => {
                        for (i, item) in items.iter().enumerate() {
                            if !item.get_ref().is_table() {
                                return Err(cx.err(
                                    item.span(),
                                    &format!("{path}[{i}]"),
                                    format!(
                                        "expected a table ([[{path}]] or {{ … }}), found {}",
                                        item.get_ref().type_str()
                                    ),
                                ));
                            }
                        }
                    }
                    other if is_table_path(&path) => {
                        return Err(cx.err(
                            span,
                            &path,
                            format!(
                                "expected a table ([{path}] or {{ … }}), found {}",
                                other.type_str()
                            ),
                        ));
                    }
                    _ => {}
                }
            }
            Ok(())
        }
        walk(self, doc.get_ref(), "", &is_table_path, table_arrays)
    }

    /// Parse and deserialize the text. A syntax error is reported at the parser's span (it
    /// has no key: `<toml>`); a type error or an unknown key at the value's span with the
    /// key path that serde followed to it (`simulate.schedule[1].kc9`).
    pub(crate) fn deserialize<T: serde::de::DeserializeOwned>(&self) -> Result<T, ConfigError> {
        let de = toml::de::Deserializer::parse(self.text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let mut message = plain_types(e.message().trim());
            // the parser names no key: the text at its span is the key given twice
            if message.contains("duplicate key")
                && let Some(key) = self.text.get(span.clone()).map(str::trim)
                && !key.is_empty()
            {
                message = format!("{message} `{key}` (each key once per table)");
            }
            self.err(span, "<toml>", message)
        })?;
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = key_path(e.path());
            let inner = e.into_inner();
            let span = inner.span().unwrap_or(0..0);
            self.err(span, &path, plain_types(inner.message().trim()))
        })
    }
}

/// The dotted key path of a deserialization error, without the private fields of
/// `toml::Spanned` (`<toml>` at the root).
fn key_path(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                if key.starts_with("$__") {
                    continue;
                }
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(key);
            }
            Segment::Unknown => {}
        }
    }
    if out.is_empty() { "<toml>".into() } else { out }
}

/// serde's Rust type names in a TOML error, in words (`struct RawParams`, the name of a raw
/// config struct, is a table).
fn plain_types(message: &str) -> String {
    let mut message = message.to_string();
    while let Some(at) = message.find("struct Raw") {
        let end = message[at + 7..]
            .find(|c: char| !c.is_alphanumeric() && c != '_')
            .map_or(message.len(), |k| at + 7 + k);
        message.replace_range(at..end, "a table");
    }
    message
        .replace("expected f64", "expected a number")
        .replace("expected i64", "expected an integer")
        .replace("expected u64", "expected a non-negative integer")
        .replace("as i128, ", "")
}
