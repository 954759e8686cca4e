//! CSV outputs: one header line, one row per record, empty cells where a value does not
//! apply; rows are flushed as they are written so an interrupted run leaves a readable file.
//!
//! Every table the program writes is declared once, as a list of [`Column`]s (name, unit,
//! definition, and how the value is obtained from a record): the writer derives the header
//! and the rows from it, the documentation tables are generated from it ([`markdown_table`],
//! [`markdown_names`]; a test keeps `docs/` and the README in step), and `columns.csv`
//! ([`describe`]) tells the analysis each column's type and unit.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// How a column's cell is obtained from a record.
pub enum Value<R: 'static> {
    /// A number, empty when `None`, in shortest round-trip form ([`fmt`]).
    Number(fn(&R) -> Option<f64>),
    /// A number with this many decimals, empty when `None`.
    Fixed(usize, fn(&R) -> Option<f64>),
    /// Text; an empty string is an empty cell.
    Text(fn(&R) -> String),
}

/// One column of a CSV contract.
pub struct Column<R: 'static> {
    /// The header name (a contract: never renamed).
    pub name: &'static str,
    /// Unit, as an axis label shows it (`""` when dimensionless).
    pub unit: &'static str,
    /// Definition (Markdown): the formula and, where it has one, its source.
    pub doc: &'static str,
    /// How the value is obtained.
    pub value: Value<R>,
    /// A wall-clock measurement: it differs between two runs of the same definition, where
    /// every other column is reproduced exactly.
    pub clock: bool,
}

/// A numeric column.
pub const fn number<R>(
    name: &'static str,
    unit: &'static str,
    doc: &'static str,
    value: fn(&R) -> Option<f64>,
) -> Column<R> {
    Column {
        name,
        unit,
        doc,
        value: Value::Number(value),
        clock: false,
    }
}

/// A numeric column written with `decimals` decimals.
pub const fn fixed<R>(
    name: &'static str,
    unit: &'static str,
    doc: &'static str,
    decimals: usize,
    value: fn(&R) -> Option<f64>,
) -> Column<R> {
    Column {
        name,
        unit,
        doc,
        value: Value::Fixed(decimals, value),
        clock: false,
    }
}

/// A text column.
pub const fn text<R>(
    name: &'static str,
    unit: &'static str,
    doc: &'static str,
    value: fn(&R) -> String,
) -> Column<R> {
    Column {
        name,
        unit,
        doc,
        value: Value::Text(value),
        clock: false,
    }
}

/// `column`, marked as a wall-clock measurement.
pub const fn clock<R>(mut column: Column<R>) -> Column<R> {
    column.clock = true;
    column
}

impl<R> Column<R> {
    /// The cell written for `record`.
    pub fn cell(&self, record: &R) -> String {
        match self.value {
            Value::Number(f) => f(record).map(fmt).unwrap_or_default(),
            Value::Fixed(decimals, f) => f(record)
                .map(|x| format!("{x:.decimals$}"))
                .unwrap_or_default(),
            Value::Text(f) => f(record),
        }
    }

    /// The numeric value for `record` (`None` when empty, and for a text column).
    pub fn number(&self, record: &R) -> Option<f64> {
        match self.value {
            Value::Number(f) | Value::Fixed(_, f) => f(record),
            Value::Text(_) => None,
        }
    }

    /// `number` or `text`, as `columns.csv` names the type.
    pub fn kind(&self) -> &'static str {
        match self.value {
            Value::Number(_) | Value::Fixed(..) => "number",
            Value::Text(_) => "text",
        }
    }
}

/// The header of a table.
pub fn header<R>(columns: &[Column<R>]) -> Vec<String> {
    columns.iter().map(|c| c.name.to_string()).collect()
}

/// The cells of one record.
pub fn row<R>(columns: &[Column<R>], record: &R) -> Vec<String> {
    columns.iter().map(|c| c.cell(record)).collect()
}

/// The column called `name`.
pub fn find<'a, R>(columns: &'a [Column<R>], name: &str) -> Option<&'a Column<R>> {
    columns.iter().find(|c| c.name == name)
}

/// The documentation table of `columns`: `| column | unit | definition |`, one row each
/// (`-` for a dimensionless column, `|` escaped; wall-clock columns say so).
pub fn markdown_table<R>(columns: &[Column<R>]) -> String {
    let mut s = String::from("| column | unit | definition |\n| --- | --- | --- |\n");
    for c in columns {
        let unit = if c.unit.is_empty() { "-" } else { c.unit };
        let clock = if c.clock {
            " (wall clock: differs from run to run)"
        } else {
            ""
        };
        s += &format!(
            "| `{}` | {} | {}{clock} |\n",
            c.name,
            unit.replace('|', "\\|"),
            c.doc.replace('|', "\\|")
        );
    }
    s
}

/// The column names as a Markdown list in prose: `` `a`, `b`, `c` ``.
pub fn markdown_names<R>(columns: &[Column<R>]) -> String {
    let names: Vec<String> = columns.iter().map(|c| format!("`{}`", c.name)).collect();
    names.join(", ")
}

/// The header of `columns.csv`, which describes the columns of the other tables.
pub const DESCRIBE_HEADER: [&str; 5] = ["file", "column", "type", "unit", "definition"];

/// The rows of `columns.csv` for the table `file`: file, column, type, unit, definition.
pub fn describe<R>(file: &str, columns: &[Column<R>]) -> Vec<Vec<String>> {
    columns
        .iter()
        .map(|c| {
            vec![
                file.to_string(),
                c.name.to_string(),
                c.kind().to_string(),
                c.unit.to_string(),
                c.doc.to_string(),
            ]
        })
        .collect()
}

/// Writes a table row by row, flushing each row (`diagnostics.csv`).
pub struct RowWriter<R: 'static> {
    out: csv::Writer<BufWriter<File>>,
    columns: &'static [Column<R>],
}

impl<R> RowWriter<R> {
    /// Creates the file and writes the header.
    pub fn create(path: &Path, columns: &'static [Column<R>]) -> std::io::Result<Self> {
        let mut out = csv::Writer::from_writer(BufWriter::new(File::create(path)?));
        out.write_record(columns.iter().map(|c| c.name))?;
        out.flush()?;
        Ok(RowWriter { out, columns })
    }

    /// Appends one row and flushes it.
    pub fn write(&mut self, record: &R) -> std::io::Result<()> {
        self.out.write_record(row(self.columns, record))?;
        self.out.flush()
    }
}

/// A number as written in CSV: shortest round-trip form, `nan`/`inf` spelled as pandas reads.
pub fn fmt(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x}")
    }
}

/// A temporary file beside `path`, unique to this process and call: concurrent writers of
/// the same file (threads, or the shards of a sweep on several machines) never share one.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
    // The clock tells apart processes of the same id on different machines.
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    path.with_file_name(format!(
        ".{}.{}.{nanos}.{n}.tmp",
        name.unwrap_or_default(),
        std::process::id()
    ))
}

/// Writes `bytes` to `path` atomically: to a temporary file, then renamed over `path`, so a
/// reader never sees half a file and concurrent writers of the same content never corrupt it.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let f = File::create(&tmp)?;
        std::io::Write::write_all(&mut &f, bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes a whole table atomically ([`write_atomic`]).
pub fn write_table(path: &Path, header: &[String], rows: &[Vec<String>]) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for r in rows {
        w.write_record(r)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    write_atomic(path, &bytes)
}

/// Reads a table written by [`write_table`]: the header and the rows.
pub fn read_table(path: &Path) -> std::io::Result<(Vec<String>, Vec<Vec<String>>)> {
    let mut r = csv::Reader::from_path(path).map_err(std::io::Error::other)?;
    let header = r
        .headers()
        .map_err(std::io::Error::other)?
        .iter()
        .map(str::to_owned)
        .collect();
    let mut rows = Vec::new();
    for rec in r.records() {
        rows.push(
            rec.map_err(std::io::Error::other)?
                .iter()
                .map(str::to_owned)
                .collect(),
        );
    }
    Ok((header, rows))
}
