//! Optimiser configs in files: a TOML or JSON document names an optimiser
//! by its `type` tag and gives its parameters; whatever is left out takes
//! the type's default. Loading deserialises **and** validates; every error
//! is an [`Error::InvalidConfig`] naming the field (`type`,
//! `strategies[2].cr`, `np`, …), never a panic.
//!
//! ```
//! use metapf::optim::config::{from_toml_str, to_toml_string};
//! let toml = r#"
//! type = "mde"
//! np = 12
//! selection_phase = 30
//!
//! [[strategies]]
//! strategy = { type = "best/1" }
//! f = [0.1, 0.2, 0.3, 0.4, 0.5]
//! cr = [0.8, 0.85, 0.9, 0.95, 1.0]
//!
//! [[strategies]]
//! strategy = { type = "mean/hdif-ldif" }
//! f = [0.3, 0.4, 0.5, 0.6, 0.7]
//! cr = [0.4, 0.5, 0.6, 0.7, 0.8]
//! "#;
//! let mde = from_toml_str(toml)?;
//! assert_eq!(mde.name(), "MDE{DE/best/1, DE/mean/HDIF-LDIF}");
//! let again = from_toml_str(&to_toml_string(mde.as_ref())?)?;
//! assert_eq!(again.name(), mde.name());
//!
//! let err = from_toml_str("type = \"mde\"\n[[strategies]]\ncr = 1.5").unwrap_err();
//! assert_eq!(err, metapf::Error::config("strategies[0].cr", "must be in [0, 1], got 1.5"));
//! # Ok::<(), metapf::Error>(())
//! ```

use super::WeightOptimizer;
use crate::error::{Error, Result};
use std::path::Path;

/// Reads an optimiser from a TOML document and validates it.
pub fn from_toml_str(s: &str) -> Result<Box<dyn WeightOptimizer>> {
    let table: toml::Table = toml::from_str(s).map_err(|e| {
        let line = e
            .span()
            .map_or(1, |r| s[..r.start].matches('\n').count() + 1);
        Error::config("toml", format!("line {line}: {}", e.message().trim_end()))
    })?;
    from_value(toml::Value::Table(table))
}

/// Reads an optimiser from a JSON document and validates it.
pub fn from_json_str(s: &str) -> Result<Box<dyn WeightOptimizer>> {
    let value: serde_json::Value =
        serde_json::from_str(s).map_err(|e| Error::config("json", e.to_string()))?;
    from_value(json_to_toml(value, "")?)
}

/// Deserialises and validates; a failure names the field path that
/// `serde_path_to_error` records (`strategies[1].f`). A failure of the
/// document as a whole (not a table, no `type`) is put on `type`.
fn from_value(value: toml::Value) -> Result<Box<dyn WeightOptimizer>> {
    let opt: Box<dyn WeightOptimizer> = serde_path_to_error::deserialize(tag_first(value))
        .map_err(|e| {
            let path = e.path().to_string();
            let field = if path == "." { "type".into() } else { path };
            // toml appends the keys (`in `np``) on lines of their own: the
            // path above says that, so the first line is kept
            let message = e.into_inner().message().to_string();
            let first = message.lines().next().unwrap_or_default();
            Error::config(field, unknown_type_hint(first))
        })?;
    opt.validate()?;
    Ok(opt)
}

/// An unknown `type` tag: the registry names the tags it knows; add that
/// a tag defined in another crate is registered only when that crate is
/// linked into the binary. A `weight_update` in an optimiser table: say
/// where the setting lives now.
fn unknown_type_hint(message: &str) -> String {
    if message.starts_with("unknown variant") {
        format!(
            "{message}; if the type is defined in another crate, that crate must be linked into \
             this binary: depend on it and name it once, e.g. `use my_optimizers as _;`"
        )
    } else if message.starts_with("unknown field `weight_update`") {
        format!(
            "{message}; the weight rule is a setting of the filter stage, not of the optimiser: \
             set `weight_update` beside `optimizer` (the `[slam]` table, `FilterSettings`, \
             `FilterBuilder::weight_update`)"
        )
    } else {
        message.to_string()
    }
}

/// Moves every table's `type` key to the front. The typetag registry reads
/// the tag first; a tag found later makes it buffer the table, and the
/// field path of an error inside it is lost.
fn tag_first(v: toml::Value) -> toml::Value {
    match v {
        toml::Value::Table(mut t) => {
            let mut out = toml::Table::new();
            if let Some(tag) = t.remove("type") {
                out.insert("type".into(), tag);
            }
            out.extend(t.into_iter().map(|(k, x)| (k, tag_first(x))));
            toml::Value::Table(out)
        }
        toml::Value::Array(a) => toml::Value::Array(a.into_iter().map(tag_first).collect()),
        other => other,
    }
}

/// A JSON value as TOML, so both formats take one path. A `null` member is
/// left out (the same as an absent `Option` field); `null` elsewhere and
/// integers beyond `i64` are errors naming their path.
fn json_to_toml(v: serde_json::Value, at: &str) -> Result<toml::Value> {
    use serde_json::Value as J;
    let shown = || {
        if at.is_empty() {
            "json".to_string()
        } else {
            at.to_string()
        }
    };
    Ok(match v {
        J::Null => return Err(Error::config(shown(), "null is not a value here")),
        J::Bool(b) => toml::Value::Boolean(b),
        J::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => toml::Value::Integer(i),
            (None, Some(x)) if !n.is_u64() => toml::Value::Float(x),
            _ => return Err(Error::config(shown(), format!("integer {n} is too large"))),
        },
        J::String(s) => toml::Value::String(s),
        J::Array(a) => toml::Value::Array(
            a.into_iter()
                .enumerate()
                .map(|(i, x)| json_to_toml(x, &format!("{at}[{i}]")))
                .collect::<Result<_>>()?,
        ),
        J::Object(m) => {
            let mut t = toml::Table::new();
            for (k, x) in m.into_iter().filter(|(_, x)| !x.is_null()) {
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                t.insert(k, json_to_toml(x, &path)?);
            }
            toml::Value::Table(t)
        }
    })
}

/// Reads an optimiser from a `.toml` or `.json` file and validates it.
/// Every error is an [`Error::File`] naming the file: one that cannot be
/// read or parsed says where; a parsed config that is wrong has the
/// [`Error::InvalidConfig`] naming the field as its
/// [`std::error::Error::source`] (shown as ``invalid config `g_max`: …``).
///
/// ```
/// use metapf::Error;
/// let p = std::env::temp_dir().join(format!("metapf-doc-bad-de-{}.toml", std::process::id()));
/// std::fs::write(&p, "type = \"de\"\ncr = 1.5\n")?;
/// let e = metapf::optim::config::from_file(&p).unwrap_err();
/// assert!(matches!(&e, Error::File { path, .. } if path.ends_with(".toml")));
/// assert!(e.to_string().contains("invalid config `cr`: must be in [0, 1], got 1.5"), "{e}");
/// let field = std::error::Error::source(&e).and_then(|s| s.downcast_ref::<Error>());
/// assert!(matches!(field, Some(Error::InvalidConfig { field, .. }) if field == "cr"));
/// # std::fs::remove_file(&p)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn from_file(path: impl AsRef<Path>) -> Result<Box<dyn WeightOptimizer>> {
    let path = path.as_ref();
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::file_caused(&shown, "", e))?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let parsed = match ext.as_deref() {
        Some("toml") => from_toml_str(&text),
        Some("json") => from_json_str(&text),
        _ => {
            return Err(Error::file(
                &shown,
                "expected a .toml or .json optimiser config",
            ));
        }
    };
    parsed.map_err(|e| match e {
        Error::InvalidConfig { field, reason } if field == "toml" || field == "json" => {
            Error::file(&shown, reason)
        }
        // a config that parses but is wrong: the file's name, the field
        // path and the value; the field-level error stays the source
        other => Error::file_caused(&shown, "", other),
    })
}

/// Writes an optimiser's configuration as TOML (state is not written).
pub fn to_toml_string(opt: &dyn WeightOptimizer) -> Result<String> {
    toml::to_string(opt).map_err(|e| Error::config("toml", e.to_string()))
}

/// Writes an optimiser's configuration as JSON (state is not written).
pub fn to_json_string(opt: &dyn WeightOptimizer) -> Result<String> {
    serde_json::to_string_pretty(opt).map_err(|e| Error::config("json", e.to_string()))
}
