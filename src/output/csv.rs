//! CSV outputs: one header line, one row per record, empty cells where a value does not
//! apply; rows are flushed as they are written so an interrupted run leaves a readable file.

use crate::diagnostics::Diagnostics;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// Diagnostics columns, in order: the contract of `diagnostics.csv`.
pub const DIAGNOSTICS_COLUMNS: [&str; 40] = [
    "step",
    "time",
    "dt",
    "wall_time",
    "mean_density",
    "max_density_error",
    "mean_density_error",
    "kinetic_energy",
    "potential_energy",
    "momentum_x",
    "momentum_y",
    "max_speed",
    "mean_neighbours",
    "interface_height",
    "interface_max",
    "spike_height",
    "overturn",
    "front",
    "column_height",
    "pressure_rms_error",
    "bottom_pressure_error",
    "internal_energy",
    "leaked_fraction",
    "density_rms_error",
    "vrms",
    "solver_iterations",
    "solver_seconds",
    "divergence_error",
    "solver_unknowns",
    "solver_nonzeros",
    "symbolic_reused",
    "surface_height",
    "surface_diapirs",
    "diapir_spacing",
    "buried_fraction",
    "density_iterations",
    "divergence_iterations",
    "density_solve_error",
    "divergence_solve_error",
    "viscosity_iterations",
];

/// Writes `diagnostics.csv`.
pub struct DiagnosticsWriter {
    out: csv::Writer<BufWriter<File>>,
}

impl DiagnosticsWriter {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut out = csv::Writer::from_writer(BufWriter::new(File::create(path)?));
        out.write_record(DIAGNOSTICS_COLUMNS)?;
        out.flush()?;
        Ok(DiagnosticsWriter { out })
    }

    /// Appends one row and flushes it.
    pub fn write(&mut self, d: &Diagnostics, wall_time: f64) -> std::io::Result<()> {
        let cells: Vec<String> = DIAGNOSTICS_COLUMNS
            .iter()
            .map(|&c| match c {
                "step" => d.step.to_string(),
                "wall_time" => fmt(wall_time),
                _ => d.get(c).map(fmt).unwrap_or_default(),
            })
            .collect();
        self.out.write_record(&cells)?;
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

/// Writes a whole table atomically (to a temporary file, then renamed over `path`), so a
/// reader never sees half a file.
pub fn write_table(path: &Path, header: &[String], rows: &[Vec<String>]) -> std::io::Result<()> {
    let tmp = path.with_extension("csv.tmp");
    {
        let mut w = csv::Writer::from_writer(BufWriter::new(File::create(&tmp)?));
        w.write_record(header)?;
        for r in rows {
            w.write_record(r)?;
        }
        w.flush()?;
        w.into_inner()
            .map_err(|e| std::io::Error::other(e.to_string()))?
            .get_ref()
            .sync_all()?;
    }
    std::fs::rename(&tmp, path)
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
