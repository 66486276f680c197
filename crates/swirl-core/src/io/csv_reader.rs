//! CSV demonstrations, read with the `csv` crate.
//!
//! The header row names the columns; every further row is one time step. The
//! delimiter (`,`, `;` or tab) is sniffed from the header line; a UTF-8
//! byte-order mark is dropped; quoted names keep their commas; blank lines
//! and lines starting with `#` (after optional spaces) are skipped; an
//! integer `action` column, when present, holds the actions.
use crate::demo::{Demonstration, Trajectory};
use crate::error::{Error, Result};

/// The delimiters a header line may use, in the order ties are broken.
const DELIMITERS: [u8; 3] = [b',', b';', b'\t'];

/// The delimiter of a CSV text: of `,`, `;` and tab, the one occurring most
/// often outside double quotes on the header line (the first line that is
/// neither blank nor a `#` comment); `,` on a tie or when none occurs.
pub fn sniff_delimiter(text: &str) -> u8 {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let Some(header) = text.lines().map(str::trim).find(|l| !is_skipped_line(l)) else {
        return b',';
    };
    let mut counts = [0usize; 3];
    let mut quoted = false;
    for b in header.bytes() {
        if b == b'"' {
            quoted = !quoted;
        } else if !quoted && let Some(i) = DELIMITERS.iter().position(|&d| d == b) {
            counts[i] += 1;
        }
    }
    let mut best = 0;
    for i in 1..DELIMITERS.len() {
        if counts[i] > counts[best] {
            best = i;
        }
    }
    DELIMITERS[best]
}

/// A trimmed line that is blank or a comment.
fn is_skipped_line(trimmed: &str) -> bool {
    trimmed.is_empty() || trimmed.starts_with('#')
}

/// One record read from the text: its 1-based line and its trimmed cells.
struct Row {
    line: usize,
    cells: csv::StringRecord,
}

/// The records of `text` with blank and comment lines left out.
fn rows(text: &str, delimiter: u8, source: &str) -> Result<Vec<Row>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delimiter)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut out = Vec::new();
    for rec in reader.records() {
        let cells = rec.map_err(|e| csv_error(&e, source))?;
        let (line, byte) = cells
            .position()
            .map(|p| record_start(text, p.byte() as usize, p.line() as usize))
            .unwrap_or((0, 0));
        // A line holding only spaces, or a comment indented by spaces (the
        // `csv` crate recognizes `#` only as a line's first byte).
        let blank = cells.len() == 1 && cells[0].is_empty();
        let indented_comment = text
            .get(byte..)
            .is_some_and(|rest| rest.trim_start_matches([' ', '\t']).starts_with('#'));
        if blank || indented_comment {
            continue;
        }
        out.push(Row { line, cells });
    }
    Ok(out)
}

/// The line and byte where a record really starts. The `csv` crate places
/// a record at the end of the previous one, before the empty lines and `#`
/// comment lines its tokenizer skipped; step over those.
fn record_start(text: &str, mut byte: usize, mut line: usize) -> (usize, usize) {
    let b = text.as_bytes();
    while byte < b.len() {
        match b[byte] {
            b'\n' => {
                line += 1;
                byte += 1;
            }
            b'\r' => byte += 1,
            b'#' => match text[byte..].find('\n') {
                Some(i) => {
                    byte += i + 1;
                    line += 1;
                }
                None => byte = b.len(),
            },
            _ => break,
        }
    }
    (line, byte)
}

fn csv_error(e: &csv::Error, source: &str) -> Error {
    let line = e.position().map(|p| p.line() as usize);
    let message = match e.kind() {
        csv::ErrorKind::Utf8 { err, .. } => format!("cell {} is not UTF-8", err.field() + 1),
        _ => e.to_string(),
    };
    Error::Input {
        file: source.to_string(),
        line,
        message,
    }
}

/// Parse a number cell; with a `;` or tab delimiter a decimal comma
/// (`1,5`) is accepted as well.
fn parse_number(cell: &str, delimiter: u8) -> Option<f64> {
    if let Ok(v) = cell.parse::<f64>() {
        return Some(v);
    }
    if delimiter != b',' && cell.matches(',').count() == 1 && !cell.contains('.') {
        return cell.replace(',', ".").parse().ok();
    }
    None
}

/// Parse CSV demonstration text (`source` names it in errors and becomes the
/// demonstration's [`Demonstration::source`]).
pub fn parse_csv_demo(text: &str, source: &str) -> Result<Trajectory> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let delimiter = sniff_delimiter(text);
    let mut rows = rows(text, delimiter, source)?.into_iter();
    let header = rows
        .next()
        .ok_or_else(|| Error::input(source, "empty file: expected a header row"))?;
    let hline = header.line;
    let names: Vec<String> = header.cells.iter().map(str::to_string).collect();
    for (i, n) in names.iter().enumerate() {
        if n.is_empty() {
            return Err(Error::input_at(
                source,
                hline,
                format!("header cell {} is empty", i + 1),
            ));
        }
        if n.parse::<f64>().is_ok() {
            return Err(Error::input_at(
                source,
                hline,
                format!("expected a header row of column names, found the number `{n}`"),
            ));
        }
        if names[..i].contains(n) {
            return Err(Error::input_at(
                source,
                hline,
                format!("column `{n}` appears twice"),
            ));
        }
    }
    let action_col = names.iter().position(|n| n == "action");
    let columns: Vec<String> = names.iter().filter(|n| *n != "action").cloned().collect();
    if columns.is_empty() {
        return Err(Error::input_at(
            source,
            hline,
            "no state columns (only `action`)",
        ));
    }
    let mut data = Vec::new();
    let mut actions = Vec::new();
    let mut n_rows = 0;
    for Row { line: ln, cells } in rows {
        if cells.len() != names.len() {
            return Err(Error::input_at(
                source,
                ln,
                format!(
                    "expected {} cells (one per header column), found {}",
                    names.len(),
                    cells.len()
                ),
            ));
        }
        for (i, c) in cells.iter().enumerate() {
            if Some(i) == action_col {
                let a: usize = c.parse().map_err(|_| {
                    Error::input_at(
                        source,
                        ln,
                        format!("action `{c}` is not a non-negative integer"),
                    )
                })?;
                actions.push(a);
            } else {
                let v = parse_number(c, delimiter).ok_or_else(|| {
                    Error::input_at(
                        source,
                        ln,
                        format!("column `{}`: `{c}` is not a number", names[i]),
                    )
                })?;
                if !v.is_finite() {
                    return Err(Error::input_at(
                        source,
                        ln,
                        format!("column `{}`: value `{c}` is not finite", names[i]),
                    ));
                }
                data.push(v);
            }
        }
        n_rows += 1;
    }
    if n_rows == 0 {
        return Err(Error::input(source, "no data rows after the header"));
    }
    let t = Trajectory::new(columns, data, action_col.map(|_| actions))
        .map_err(|e| Error::input(source, e.to_string()))?;
    Ok(t.with_source(source))
}

/// A header name as written: quoted (with `"` doubled) only when it would
/// otherwise not read back as itself — it holds a delimiter, a quote or a
/// line break, or starts with `#` — so names that need no quoting are
/// written exactly as before.
fn header_cell(name: &str) -> String {
    let needs_quotes = name.starts_with('#')
        || name
            .chars()
            .any(|c| matches!(c, ',' | ';' | '\t' | '"' | '\n' | '\r'));
    if needs_quotes {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

/// Render a demonstration as CSV (header, then one row per step; `action`
/// last when present). Numbers are written in Rust's shortest round-trip
/// form, so reading the text back gives the same values bit for bit.
pub fn demo_to_csv(d: &dyn Demonstration) -> String {
    let mut s = String::new();
    let cols: Vec<String> = d
        .columns()
        .map(|c| c.iter().map(|n| header_cell(n)).collect())
        .unwrap_or_else(|| (0..d.dim()).map(|i| format!("x{i}")).collect());
    let has_actions = !d.is_empty() && d.action(0).is_some();
    s.push_str(&cols.join(","));
    if has_actions {
        s.push_str(",action");
    }
    s.push('\n');
    for t in 0..d.len() {
        let row: Vec<String> = d.state(t).iter().map(|v| format!("{v}")).collect();
        s.push_str(&row.join(","));
        if has_actions {
            s.push_str(&format!(",{}", d.action(t).unwrap_or(0)));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse_csv_demo(text, "d.csv").unwrap_err().to_string()
    }

    #[test]
    fn csv_parses_with_actions_and_reports_lines() {
        let t = parse_csv_demo("x,y,action\n1,2,0\n3,4,1\n", "d.csv").unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t.dim(), 2);
        assert_eq!(t.action(1), Some(1));
        assert_eq!(
            err("x,y\n1,2\n3\n"),
            "d.csv:3: expected 2 cells (one per header column), found 1"
        );
        let e = err("x,y\n1,2\n3,abc\n");
        assert!(e.starts_with("d.csv:3: column `y`"), "{e}");
        let e = err("x,y\n1,NaN\n");
        assert!(e.starts_with("d.csv:2:") && e.contains("not finite"), "{e}");
        assert!(err("x,y\n").contains("no data rows"));
        assert!(err("1,2\n3,4\n").contains("header"));
        assert_eq!(
            err("x,action\n1,0\n2,-1\n"),
            "d.csv:3: action `-1` is not a non-negative integer"
        );
        assert_eq!(
            err("x,action\n1,0\n2,1.5\n"),
            "d.csv:3: action `1.5` is not a non-negative integer"
        );
    }

    #[test]
    fn byte_order_mark_is_dropped() {
        let t = parse_csv_demo("\u{feff}x,y\n1,2\n", "d.csv").unwrap();
        assert_eq!(t.column_names(), ["x", "y"]);
        let t = parse_csv_demo("\u{feff}# note\nx;y\n1;2\n", "d.csv").unwrap();
        assert_eq!(t.column_names(), ["x", "y"]);
    }

    #[test]
    fn quoted_names_keep_their_commas() {
        let t = parse_csv_demo("\"pos, x\",\"say \"\"hi\"\"\",y\n1,2,3\n", "d.csv").unwrap();
        assert_eq!(t.column_names(), ["pos, x", "say \"hi\"", "y"]);
        assert_eq!(t.data(), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn semicolon_and_tab_exports_are_read() {
        let t = parse_csv_demo("x;y;action\n1.5;2;0\n3;4;1\n", "d.csv").unwrap();
        assert_eq!(t.column_names(), ["x", "y"]);
        assert_eq!(t.data(), [1.5, 2.0, 3.0, 4.0]);
        assert_eq!(t.actions(), Some(&[0, 1][..]));
        // A semicolon export with decimal commas (a European spreadsheet).
        let t = parse_csv_demo("x;y\n1,5;-2,25\n", "d.csv").unwrap();
        assert_eq!(t.data(), [1.5, -2.25]);
        let t = parse_csv_demo("x\ty\n1\t2\n3\t4\n", "d.tsv").unwrap();
        assert_eq!(t.data(), [1.0, 2.0, 3.0, 4.0]);
        // The header decides: a quoted `;` does not count.
        assert_eq!(sniff_delimiter("\"a;b\",c\n1,2\n"), b',');
        assert_eq!(sniff_delimiter("\"a,b\";c;d\n"), b';');
        assert_eq!(sniff_delimiter("# a;b;c\nx,y\n"), b',');
        assert_eq!(sniff_delimiter("x\n1\n"), b',');
        // With a comma delimiter a decimal comma is a ragged row.
        assert_eq!(
            err("x,y\n1,5,2\n"),
            "d.csv:2: expected 2 cells (one per header column), found 3"
        );
        let e = err("x;y\n1;2\n3;x\n");
        assert_eq!(e, "d.csv:3: column `y`: `x` is not a number");
    }

    #[test]
    fn comments_and_blank_lines_are_skipped_and_lines_counted() {
        let text = "# a comment\n\nx,y\n  # indented comment\n1,2\n   \n\n3,4\n# end\n";
        let t = parse_csv_demo(text, "d.csv").unwrap();
        assert_eq!(t.data(), [1.0, 2.0, 3.0, 4.0]);
        let e = err("# c\n\nx,y\n1,2\n\n# c\n3\n");
        assert_eq!(
            e,
            "d.csv:7: expected 2 cells (one per header column), found 1"
        );
        let e = err("x,y\r\n1,2\r\n3,q\r\n");
        assert_eq!(e, "d.csv:3: column `y`: `q` is not a number");
        // A quoted first name starting with `#` is a name, not a comment.
        let t = parse_csv_demo("\"#id\",y\n1,2\n", "d.csv").unwrap();
        assert_eq!(t.column_names(), ["#id", "y"]);
    }

    #[test]
    fn header_errors() {
        assert_eq!(err("x,,y\n1,2,3\n"), "d.csv:1: header cell 2 is empty");
        assert_eq!(err("x,x\n1,2\n"), "d.csv:1: column `x` appears twice");
        assert_eq!(
            err("action\n1\n"),
            "d.csv:1: no state columns (only `action`)"
        );
        assert_eq!(
            err("# only\n\n"),
            "d.csv: empty file: expected a header row"
        );
    }

    #[test]
    fn writer_quotes_only_names_that_need_it() {
        let t = Trajectory::new(
            vec![
                "a".into(),
                "b c".into(),
                "p, q".into(),
                "#n".into(),
                "s\"t".into(),
            ],
            vec![0.5, -1.25, 3.0, 1e-7, 2.0],
            Some(vec![2]),
        )
        .unwrap();
        let text = demo_to_csv(&t);
        assert_eq!(
            text,
            "a,b c,\"p, q\",\"#n\",\"s\"\"t\",action\n0.5,-1.25,3,0.0000001,2,2\n"
        );
        let back = parse_csv_demo(&text, "x").unwrap();
        assert_eq!(back.column_names(), t.column_names());
        assert_eq!(back.data(), t.data());
        assert_eq!(back.actions(), t.actions());
    }

    #[test]
    fn csv_round_trip() {
        let t = Trajectory::new(
            vec!["a".into(), "b".into()],
            vec![0.5, -1.25, 3.0, 1e-7],
            Some(vec![2, 0]),
        )
        .unwrap();
        let back = parse_csv_demo(&demo_to_csv(&t), "x").unwrap();
        assert_eq!(back.data(), t.data());
        assert_eq!(back.actions(), t.actions());
    }
}
