//! Whitespace-separated numeric tables, the layout of the Victoria Park
//! `.dat` files: one row a line, a fixed number of columns, blank lines
//! ignored.
//!
//! Every error names the file, the line (1-based), the column (1-based) and
//! the text at fault, so a damaged file can be fixed by hand.

use std::path::Path;

use crate::{Error, Result};

/// One parsed row: its 1-based line number in the file and its values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row<const N: usize> {
    /// 1-based line number in the file.
    pub line: usize,
    /// The `N` values, in column order.
    pub values: [f64; N],
}

/// Reads the file at `path` as a table of exactly `N` finite numbers per
/// non-blank line; `columns` names them (for the error messages).
///
/// The first column is a time stamp: it must not decrease from one row to
/// the next (equal stamps are allowed, e.g. the detections of one scan). A
/// file without any row (empty, or blank lines only) is an error.
pub fn read<const N: usize>(path: &Path, columns: [&str; N]) -> Result<Vec<Row<N>>> {
    let ferr = |reason: String| Error::file(path.display().to_string(), reason);
    if path.is_dir() {
        return Err(ferr("is a directory, expected a data file".into()));
    }
    let bytes = std::fs::read(path)
        .map_err(|e| Error::file_caused(path.display().to_string(), "cannot read", e))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
        ferr(format!(
            "line {line}: not text (invalid UTF-8 at byte {at})"
        ))
    })?;
    // a byte-order mark (some editors write one) is not data
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let rows = parse(text, columns).map_err(ferr)?;
    if rows.is_empty() {
        return Err(ferr(format!(
            "no data rows (the file is empty), expected {N} columns ({})",
            columns.join(", ")
        )));
    }
    Ok(rows)
}

/// Parses `text` like [`read`]; the error is the reason only (without the
/// path), so [`read`] can prefix the path.
pub fn parse<const N: usize>(
    text: &str,
    columns: [&str; N],
) -> std::result::Result<Vec<Row<N>>, String> {
    let mut rows = Vec::with_capacity(text.len() / (12 * N).max(1));
    let mut previous_t = f64::NEG_INFINITY;
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        if raw.trim().is_empty() {
            continue;
        }
        let mut values = [0.0; N];
        let mut found = 0;
        for (col, field) in raw.split_whitespace().enumerate() {
            if col < N {
                let v: f64 = field.parse().map_err(|_| {
                    format!(
                        "line {line}, column {} ({}): cannot parse `{field}` as a number",
                        col + 1,
                        columns[col]
                    )
                })?;
                if !v.is_finite() {
                    return Err(format!(
                        "line {line}, column {} ({}): `{field}` is not a finite number",
                        col + 1,
                        columns[col]
                    ));
                }
                values[col] = v;
            }
            found += 1;
        }
        if found != N {
            return Err(format!(
                "line {line}: expected {N} columns ({}), found {found} in `{}`",
                columns.join(", "),
                raw.trim()
            ));
        }
        if values[0] < previous_t {
            return Err(format!(
                "line {line}, column 1 ({}): time {} is earlier than the previous row's {previous_t}",
                columns[0], values[0]
            ));
        }
        previous_t = values[0];
        rows.push(Row { line, values });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    const COLS: [&str; 3] = ["t", "a", "b"];

    #[test]
    fn a_byte_order_mark_is_not_data() {
        let dir = std::env::temp_dir().join(format!("metapf-table-bom-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bom.dat");
        std::fs::write(&p, "\u{feff}1 2 3\n2 4 5\n").unwrap();
        let rows = read(&p, COLS).unwrap();
        assert_eq!(rows[0].values, [1.0, 2.0, 3.0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn parses_rows_and_skips_blank_lines() {
        let rows = parse("  1.0  2.5 -3\n\n 2.0\t4 5e-1 \n", COLS).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(
            rows[0],
            Row {
                line: 1,
                values: [1.0, 2.5, -3.0]
            }
        );
        assert_eq!(
            rows[1],
            Row {
                line: 3,
                values: [2.0, 4.0, 0.5]
            }
        );
    }

    #[test]
    fn names_line_column_and_text() {
        let e = parse("1 2 3\n2 x7 3\n", COLS).unwrap_err();
        assert!(
            e.contains("line 2") && e.contains("column 2 (a)") && e.contains("`x7`"),
            "{e}"
        );
        let e = parse("1 2 3\n2 3\n", COLS).unwrap_err();
        assert!(
            e.contains("line 2") && e.contains("expected 3 columns") && e.contains("found 2"),
            "{e}"
        );
        let e = parse("1 2 3 4\n", COLS).unwrap_err();
        assert!(e.contains("found 4"), "{e}");
        let e = parse("1 2 NaN\n", COLS).unwrap_err();
        assert!(
            e.contains("column 3 (b)") && e.contains("not a finite"),
            "{e}"
        );
        let e = parse("2 2 3\n1 2 3\n", COLS).unwrap_err();
        assert!(e.contains("line 2") && e.contains("earlier"), "{e}");
    }
}
