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

# The columns are read from each file's header: every column `sphlab` writes is loaded.
# `columns.csv`, written by `sphlab run` beside summary.csv, gives each column's type (number
# or text) and unit, taken from the one definition of the columns in the Rust code.
COLUMNS_CSV = "columns.csv"
COLUMNS_CSV_HEADER = ("file", "column", "type", "unit", "definition")
COLUMN_TYPES = ("number", "text")
# Diagnostics columns without which a diagnostics.csv is rejected (every column is a number).
REQUIRED_DIAGNOSTICS = ("step", "time")
# Summary columns the analysis relies on; the swept keys are the columns between `run_id`
# and `scene`.
REQUIRED_SUMMARY = ("run_id", "scene", "method", "status")
# Summary columns read as text without a columns.csv (folders from other tools or older
# versions); the other cells are numbers where they parse as one.
TEXT_SUMMARY = ("run_id", "scene", "method", "status", "failure_reason", "quick")
STATUSES = ("completed", "unstable", "interrupted", "error")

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
    units: dict = field(default_factory=dict)  # column -> unit, from columns.csv

    def diagnostics_columns(self):
        """The diagnostics columns of the runs, in header order (first run first)."""
        return list(dict.fromkeys(c for run in self.runs for c in run.diagnostics))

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


def load_column_types(directory):
    """{(file, column): (type, unit)} from the folder's columns.csv ({} when absent)."""
    path = directory / COLUMNS_CSV
    if not path.is_file():
        return {}
    header, rows = read_csv(path)
    require_columns(path, header, COLUMNS_CSV_HEADER)
    types = {}
    for index, cells in rows:
        if cells["type"] not in COLUMN_TYPES:
            raise malformed(path, index, "type", cells["type"], "number or text")
        types[(cells["file"], cells["column"])] = (cells["type"], cells["unit"])
    return types


def parse_summary_row(path, index, cells, swept_keys, types):
    """Typed values of one summary.csv row: every column of the header, numbers as floats
    (empty numbers as None), text stripped; a column's type from columns.csv, else text for
    TEXT_SUMMARY and a number where the cell parses as one."""
    row = {}
    for column, text in cells.items():
        kind = types.get(("summary.csv", column), (None, ""))[0]
        if column in swept_keys:
            row[column] = parse_value(text)
        elif kind == "number":
            try:
                row[column] = parse_number(text)
            except ValueError:
                raise malformed(path, index, column, text, "a number") from None
        elif kind == "text" or column in TEXT_SUMMARY:
            row[column] = text.strip()
        else:
            row[column] = parse_value(text)
    if row["status"] not in STATUSES:
        raise malformed(path, index, "status", cells["status"], "one of " + ", ".join(STATUSES))
    if row.get("quick", "false") not in ("true", "false", ""):
        raise malformed(path, index, "quick", cells["quick"], "true or false")
    if row["run_id"] == "":
        raise malformed(path, index, "run_id", "", "a run id")
    return row


def load_summary(directory, types):
    """(swept keys, header, typed rows) of summary.csv."""
    path = directory / "summary.csv"
    header, rows = read_csv(path)
    require_columns(path, header, REQUIRED_SUMMARY)
    if header[0] != "run_id":
        raise AnalysisError(f"{path}: the first column must be 'run_id', got '{header[0]}'")
    swept_keys = header[1 : header.index("scene")]
    typed, seen = [], set()
    for index, cells in rows:
        row = parse_summary_row(path, index, cells, swept_keys, types)
        if row["run_id"] in seen:
            raise malformed(path, index, "run_id", row["run_id"], "a unique run id")
        seen.add(row["run_id"])
        typed.append(row)
    return swept_keys, header, typed


def load_diagnostics(path):
    """Every column of a diagnostics.csv as a float array (NaN for empty cells), in header
    order; {} when the file is absent."""
    if not path.is_file():
        return {}
    header, rows = read_csv(path)
    require_columns(path, header, REQUIRED_DIAGNOSTICS)
    data = {column: np.full(len(rows), math.nan) for column in header}
    for position, (index, cells) in enumerate(rows):
        for column in header:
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
    types = load_column_types(directory)
    swept_keys, header, rows = load_summary(directory, types)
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
        units={column: unit for (_, column), (_, unit) in types.items() if unit},
    )
