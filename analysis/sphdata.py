"""Loading and validation of one experiment folder written by `sphlab`.

The folder layout is a contract (see analysis/README.md):

    <dir>/experiment.toml                copy of the experiment definition
    <dir>/summary.csv                    one row per run
    <dir>/runs/<run id>/diagnostics.csv  time series of that run

Only these files are read. Every problem with them raises `AnalysisError` with a
message naming the file, the column and, for malformed values, the row.
"""

import csv
import math
import re
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# Columns of diagnostics.csv, in the order the simulator writes them.
DIAGNOSTIC_COLUMNS = (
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
    "vrms",
    "solver_iterations",
    "solver_seconds",
    "divergence_error",
    "surface_height",
    "surface_diapirs",
    "diapir_spacing",
    "buried_fraction",
)
# Diagnostics columns without which a diagnostics.csv is rejected.
REQUIRED_DIAGNOSTICS = ("step", "time")

# Columns of summary.csv after the swept ones, in order.
SUMMARY_FIXED_COLUMNS = (
    "scene",
    "method",
    "n_particles",
    "n_fluid",
    "steps",
    "sim_time",
    "wall_time_s",
    "particle_steps_per_s",
    "status",
    "failure_step",
    "failure_time",
    "failure_reason",
    "quick",
    "final_mean_density_error",
    "max_mean_density_error",
    "final_kinetic_energy",
    "energy_drift",
    "growth_rate",
    "time_to_lid",
    "atwood",
)
# Columns of summary.csv after the fixed ones, read as numbers when present (older files and
# other tools' files may lack them).
SUMMARY_OPTIONAL_COLUMNS = (
    "surface_diapirs",
    "diapir_spacing",
    "buried_fraction",
    "vrms_growth_rate",
    "linear_growth_rate",
)
SUMMARY_TEXT_COLUMNS = ("run_id", "scene", "method", "status", "failure_reason", "quick")
SUMMARY_NUMERIC_COLUMNS = tuple(c for c in SUMMARY_FIXED_COLUMNS if c not in SUMMARY_TEXT_COLUMNS)
STATUSES = ("completed", "unstable", "interrupted", "error")

# Units for axis labels ("" = dimensionless or a count).
UNITS = {
    "step": "",
    "time": "s",
    "dt": "s",
    "wall_time": "s",
    "mean_density": "kg/m²",
    "max_density_error": "relative",
    "mean_density_error": "relative",
    "kinetic_energy": "J/m",
    "potential_energy": "J/m",
    "momentum_x": "kg·m/s per m",
    "momentum_y": "kg·m/s per m",
    "max_speed": "m/s",
    "mean_neighbours": "count",
    "interface_height": "m",
    "interface_max": "m",
    "spike_height": "m",
    "overturn": "fraction",
    "front": "m",
    "column_height": "m",
    "pressure_rms_error": "relative",
    "bottom_pressure_error": "relative",
    "n_particles": "count",
    "n_fluid": "count",
    "steps": "count",
    "sim_time": "s",
    "wall_time_s": "s",
    "particle_steps_per_s": "particle-steps/s",
    "failure_step": "step",
    "failure_time": "s",
    "final_mean_density_error": "relative",
    "max_mean_density_error": "relative",
    "final_kinetic_energy": "J/m",
    "energy_drift": "relative",
    "growth_rate": "1/s",
    "time_to_lid": "s",
    "atwood": "dimensionless",
    "vrms": "m/s",
    "solver_iterations": "count",
    "solver_seconds": "s",
    "divergence_error": "relative",
    "surface_height": "m",
    "surface_diapirs": "count",
    "diapir_spacing": "m",
    "buried_fraction": "fraction",
    "vrms_growth_rate": "1/s",
    "linear_growth_rate": "1/s",
}

# Names for axis labels and titles where the column name reads poorly.
NAMES = {
    "dt": "time step",
    "wall_time": "wall-clock time",
    "mean_neighbours": "mean neighbour count",
    "n_particles": "particles N",
    "sim_time": "simulated time",
    "wall_time_s": "wall-clock time",
    "particle_steps_per_s": "speed",
    "atwood": "Atwood number",
}

CHART_KINDS = (
    "timeseries",
    "stability_map",
    "speed_accuracy",
    "growth",
    "particle_count",
    "scatter",
    "regime_map",
)
CHART_KEYS = ("kind", "x", "y", "group", "title", "name", "value")


class AnalysisError(Exception):
    """A problem with the input that the user must fix; reported without a traceback."""


def warn(message):
    """Print a non-fatal note on stderr."""
    print(f"warning: {message}", file=sys.stderr)


@dataclass
class ChartSpec:
    """One `[[analysis.chart]]` table of the experiment definition."""

    kind: str
    number: int = 0  # position among the declared charts, from 1 (0 for defaults)
    x: str | None = None
    y: str | None = None
    group: str | None = None
    title: str | None = None
    name: str | None = None
    value: str | None = None


@dataclass
class Run:
    """One row of summary.csv plus the run's diagnostics time series."""

    run_id: str
    row: dict
    diagnostics: dict = field(default_factory=dict)

    @property
    def status(self):
        """One of STATUSES."""
        return self.row["status"]

    def number(self, column):
        """The summary value of `column` as a float (NaN when empty or not numeric)."""
        value = self.row.get(column)
        return value if isinstance(value, float) else math.nan

    def series(self, column):
        """(time, values) of a diagnostics column with the undefined rows removed."""
        if column not in self.diagnostics:
            return np.array([]), np.array([])
        values = self.diagnostics[column]
        keep = np.isfinite(values) & np.isfinite(self.diagnostics["time"])
        return self.diagnostics["time"][keep], values[keep]


@dataclass
class Experiment:
    """Everything the charts and the report need about one experiment folder."""

    path: Path
    name: str
    description: str
    swept_keys: list
    summary_columns: list
    runs: list
    chart_specs: list

    def column_values(self, column):
        """The summary values of `column`, one per run."""
        return [run.row.get(column) for run in self.runs]


def parse_number(text):
    """A float from a CSV cell, None for an empty cell; raises ValueError otherwise."""
    text = text.strip()
    if text == "":
        return None
    return float(text)


def parse_value(text):
    """A swept value: a float when the cell is numeric, else the stripped string."""
    try:
        number = parse_number(text)
    except ValueError:
        return text.strip()
    return "" if number is None else number


def read_csv(path):
    """(header, rows with their line numbers) of a CSV file; rejects ragged rows."""
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            lines = list(csv.reader(handle))
    except FileNotFoundError:
        raise AnalysisError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise AnalysisError(f"{path}: cannot read: {err}") from None
    if not lines:
        raise AnalysisError(f"{path}: empty file, expected a header row")
    header = [name.strip() for name in lines[0]]
    rows = []
    for index, cells in enumerate(lines[1:], start=1):
        if not cells or all(c.strip() == "" for c in cells):
            continue
        if len(cells) != len(header):
            raise AnalysisError(
                f"{path}: row {index} (line {index + 1}) has {len(cells)} cells, "
                f"the header has {len(header)}"
            )
        rows.append((index, dict(zip(header, cells, strict=True))))
    return header, rows


def require_columns(path, header, required):
    """Raise AnalysisError naming the first required column missing from `header`."""
    for column in required:
        if column not in header:
            raise AnalysisError(f"{path}: missing required column '{column}'")


def malformed(path, index, column, text, expected):
    """The AnalysisError for a cell that does not parse."""
    return AnalysisError(
        f"{path}: row {index} (line {index + 1}), column '{column}': "
        f"expected {expected}, got '{text}'"
    )


def load_definition(directory):
    """The parsed experiment.toml (an empty table, with a warning, when absent)."""
    path = directory / "experiment.toml"
    if not path.is_file():
        warn(f"{path}: not found; using the folder name as the experiment name")
        return {}
    try:
        with open(path, "rb") as handle:
            return tomllib.load(handle)
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise AnalysisError(f"{path}: cannot parse TOML: {err}") from None


def parse_chart_specs(directory, definition):
    """The `[[analysis.chart]]` tables as ChartSpec objects, validated."""
    path = directory / "experiment.toml"
    analysis = definition.get("analysis", {})
    tables = analysis.get("chart", []) if isinstance(analysis, dict) else None
    if not isinstance(tables, list):
        raise AnalysisError(f"{path}: 'analysis.chart' must be an array of tables")
    specs = []
    for number, table in enumerate(tables, start=1):
        where = f"{path}: [[analysis.chart]] number {number}"
        if not isinstance(table, dict):
            raise AnalysisError(f"{where}: must be a table")
        for key, value in table.items():
            if key not in CHART_KEYS:
                warn(f"{where}: ignoring unknown key '{key}'")
            elif not isinstance(value, str):
                raise AnalysisError(f"{where}: key '{key}' must be a string")
        if table.get("kind") not in CHART_KINDS:
            raise AnalysisError(
                f"{where}: key 'kind' must be one of {', '.join(CHART_KINDS)}, "
                f"got {table.get('kind')!r}"
            )
        name = table.get("name")
        if name is not None and not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
            raise AnalysisError(f"{where}: key 'name' must be a plain file stem, got '{name}'")
        specs.append(ChartSpec(number=number, **{k: table.get(k) for k in CHART_KEYS}))
    return specs


def parse_summary_row(path, index, cells, swept_keys):
    """Typed values of one summary.csv row (numbers as floats, empty numbers as None)."""
    row = {column: cells[column].strip() for column in SUMMARY_TEXT_COLUMNS}
    for column in swept_keys:
        row[column] = parse_value(cells[column])
    optional = [c for c in SUMMARY_OPTIONAL_COLUMNS if c in cells]
    for column in SUMMARY_NUMERIC_COLUMNS + tuple(optional):
        try:
            row[column] = parse_number(cells[column])
        except ValueError:
            raise malformed(path, index, column, cells[column], "a number") from None
    if row["status"] not in STATUSES:
        raise malformed(path, index, "status", cells["status"], "one of " + ", ".join(STATUSES))
    if row["quick"] not in ("true", "false"):
        raise malformed(path, index, "quick", cells["quick"], "true or false")
    if row["run_id"] == "":
        raise malformed(path, index, "run_id", "", "a run id")
    return row


def load_summary(directory):
    """(swept keys, header, typed rows) of summary.csv."""
    path = directory / "summary.csv"
    header, rows = read_csv(path)
    require_columns(path, header, ("run_id",) + SUMMARY_FIXED_COLUMNS)
    if header[0] != "run_id":
        raise AnalysisError(f"{path}: the first column must be 'run_id', got '{header[0]}'")
    swept_keys = header[1 : header.index("scene")]
    typed, seen = [], set()
    for index, cells in rows:
        row = parse_summary_row(path, index, cells, swept_keys)
        if row["run_id"] in seen:
            raise malformed(path, index, "run_id", row["run_id"], "a unique run id")
        seen.add(row["run_id"])
        typed.append(row)
    return swept_keys, header, typed


def load_diagnostics(path):
    """Diagnostics columns as float arrays (NaN for empty cells); {} when the file is absent."""
    if not path.is_file():
        return {}
    header, rows = read_csv(path)
    require_columns(path, header, REQUIRED_DIAGNOSTICS)
    columns = [c for c in header if c in DIAGNOSTIC_COLUMNS]
    data = {column: np.full(len(rows), math.nan) for column in columns}
    for position, (index, cells) in enumerate(rows):
        for column in columns:
            try:
                value = parse_number(cells[column])
            except ValueError:
                raise malformed(path, index, column, cells[column], "a number") from None
            if value is None and column in REQUIRED_DIAGNOSTICS:
                raise malformed(path, index, column, "", "a number")
            data[column][position] = math.nan if value is None else value
    return data


def load_experiment(directory):
    """Read and validate an experiment folder into an Experiment."""
    directory = Path(directory)
    if not directory.is_dir():
        raise AnalysisError(f"{directory}: experiment folder not found")
    definition = load_definition(directory)
    swept_keys, header, rows = load_summary(directory)
    runs = []
    for row in rows:
        diagnostics_path = directory / "runs" / row["run_id"] / "diagnostics.csv"
        diagnostics = load_diagnostics(diagnostics_path)
        if not diagnostics:
            warn(f"{diagnostics_path}: not found; run '{row['run_id']}' has no time series")
        runs.append(Run(row["run_id"], row, diagnostics))
    return Experiment(
        path=directory,
        name=str(definition.get("name") or directory.name),
        description=str(definition.get("description") or "").strip(),
        swept_keys=swept_keys,
        summary_columns=header,
        runs=runs,
        chart_specs=parse_chart_specs(directory, definition),
    )
