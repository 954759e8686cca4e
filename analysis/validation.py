#!/usr/bin/env python3
"""Charts and a Markdown summary of a `sphlab validate` output folder.

Usage: python3 analysis/validation.py DIR [--out OUTDIR]

Reads DIR/validation.csv (one row per validation run) and DIR/<case>/comparison.csv
(simulated curves beside reference data) and writes into DIR/analysis (or OUTDIR):
`error_cost_<case>`, `convergence_<case>` and `comparison_<series>` as SVG and PNG,
convergence.csv and validation.md. The input contract is in analysis/README.md.
Input errors are reported on stderr without a traceback, with exit code 2.
"""

import argparse
import csv
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

# Keep the source tree clean: no __pycache__ next to the scripts.
sys.dont_write_bytecode = True

from analyse import EXIT_INPUT_ERROR, INSTALL_HINT  # noqa: E402  (after the bytecode switch)

try:
    import numpy as np

    import plotting
    import sphdata
    from charts import GROUP_MARKERS, Chart, sentence
    from plotting import tag
    from report import cell
    from sphdata import AnalysisError, malformed
except ImportError as err:
    print(f"error: {err}; install the dependencies with: {INSTALL_HINT}", file=sys.stderr)
    sys.exit(EXIT_INPUT_ERROR)

VALIDATION_CSV = "validation.csv"
COMPARISON_CSV = "comparison.csv"
REQUIRED_COLUMNS = (
    "case",
    "method",
    "resolution",
    "n_particles",
    "primary_error",
    "wall_time_s",
    "particle_steps_per_s",
    "status",
)
# Numeric columns of validation.csv besides the (open) set of `*_error` columns.
NUMERIC_COLUMNS = ("resolution", "n_particles", "wall_time_s", "particle_steps_per_s", "spacing")
COMPARISON_COLUMNS = ("run_id", "method", "resolution", "series", "x", "reference", "simulated")

CASE_NAMES = {
    "hydrostatic": "Hydrostatic column",
    "dam_break": "Dam break",
    "rayleigh_taylor": "Rayleigh-Taylor instability",
    "conservation": "Conservation",
    "van_keken": "Stokes Rayleigh-Taylor (van Keken et al. 1997)",
}


@dataclass(frozen=True)
class SeriesInfo:
    """How a comparison series is titled and labelled."""

    title: str
    x_label: str
    y_label: str
    reference: str


DAM_FRONT_X = "T = t √(2g/a) (dimensionless)"
DAM_FRONT_Y = "Z = front / a (dimensionless)"
RT_X = "t* = t √(g/W) (dimensionless)"
SERIES_INFO = {
    "front_martin_moyce": SeriesInfo(
        "Dam break: surge front, Martin & Moyce (1952)",
        DAM_FRONT_X,
        DAM_FRONT_Y,
        "Martin & Moyce (1952)",
    ),
    "front_koshizuka_oka": SeriesInfo(
        "Dam break: surge front, Koshizuka & Oka (1996)",
        DAM_FRONT_X,
        DAM_FRONT_Y,
        "Koshizuka & Oka (1996)",
    ),
    "residual_height_martin_moyce": SeriesInfo(
        "Dam break: residual column height, Martin & Moyce (1952)",
        "τ = t √(g/a) (dimensionless)",
        "H, residual column height (dimensionless)",
        "Martin & Moyce (1952)",
    ),
    "bubble_he1999": SeriesInfo(
        "Rayleigh-Taylor: bubble front, He et al. (1999)",
        RT_X,
        "bubble front y / height (dimensionless)",
        "He et al. (1999)",
    ),
    "vrms_van_keken": SeriesInfo(
        "Stokes Rayleigh-Taylor: v_rms, first peak of van Keken et al. (1997) case 1a",
        "t (dimensionless, velocity scale Δρ g H² / η = 1)",
        "v_rms (dimensionless)",
        "van Keken et al. (1997) HS 81x81 first peak, and every tenth point of the"
        " reference solution (analysis/van_keken_reference.py)",
    ),
    "spike_he1999": SeriesInfo(
        "Rayleigh-Taylor: spike front, He et al. (1999)",
        RT_X,
        "spike front y / height (dimensionless)",
        "He et al. (1999)",
    ),
}


def series_info(case, series):
    """The SeriesInfo of a series name; a generic one for names not in SERIES_INFO."""
    title = f"{case_name(case)}: {series.replace('_', ' ')}"
    return SERIES_INFO.get(series, SeriesInfo(title, "x", "value", "reference"))


def case_name(case):
    """The human name of a validation case."""
    return CASE_NAMES.get(case, sentence(case.replace("_", " ")))


# ---------------------------------------------------------------- input


@dataclass
class Run:
    """One row of validation.csv; numbers are floats, None when the cell is empty."""

    case: str
    method: str
    run_id: str
    resolution: float
    n_particles: float | None
    primary_error: float | None
    wall_time_s: float | None
    particle_steps_per_s: float | None
    status: str
    quick: bool
    errors: dict = field(default_factory=dict)  # the other `*_error` columns, header order

    def describe(self):
        """`wcsph at resolution 80 (unstable)` for captions."""
        return f"{self.method} at resolution {format_resolution(self.resolution)} ({self.status})"


@dataclass
class Curve:
    """One run's rows of one comparison series."""

    run_id: str
    method: str
    resolution: float
    simulated: list = field(default_factory=list)  # (x, simulated) at the output times
    matched: list = field(default_factory=list)  # (x, reference, simulated) at reference points

    def line(self):
        """(x, y) of the simulated curve sorted by x: the output times, else the matched points."""
        points = self.simulated or [(x, s) for x, _, s in self.matched]
        points = sorted(points, key=lambda p: p[0])
        return [p[0] for p in points], [p[1] for p in points]


@dataclass
class Comparison:
    """One series of a case's comparison.csv: the reference points and the runs' curves."""

    case: str
    series: str
    curves: dict = field(default_factory=dict)  # (run_id, method, resolution) -> Curve

    def reference(self):
        """The distinct (x, reference) points over all runs, sorted by x."""
        points = {(x, r) for curve in self.curves.values() for x, r, _ in curve.matched}
        return sorted(points)


def parse_cell(path, index, cells, column, required=False):
    """The number in `cells[column]` (None when empty); AnalysisError when malformed."""
    text = cells[column]
    try:
        value = sphdata.parse_number(text)
    except ValueError:
        raise malformed(path, index, column, text, "a number") from None
    if value is None and required:
        raise malformed(path, index, column, text, "a number")
    return value


def parse_text(path, index, cells, column):
    """The stripped, non-empty text of `cells[column]`."""
    text = cells[column].strip()
    if text == "":
        raise malformed(path, index, column, text, "a value")
    return text


def parse_run(path, index, cells, error_columns):
    """A Run from one row of validation.csv."""
    numbers = {
        column: parse_cell(path, index, cells, column, required=column == "resolution")
        for column in NUMERIC_COLUMNS + tuple(error_columns) + ("primary_error",)
        if column in cells
    }
    status = cells["status"].strip()
    if status not in sphdata.STATUSES:
        raise malformed(path, index, "status", status, "one of " + ", ".join(sphdata.STATUSES))
    return Run(
        case=parse_text(path, index, cells, "case"),
        method=parse_text(path, index, cells, "method"),
        run_id=cells.get("run_id", "").strip(),
        resolution=numbers["resolution"],
        n_particles=numbers["n_particles"],
        primary_error=numbers["primary_error"],
        wall_time_s=numbers["wall_time_s"],
        particle_steps_per_s=numbers["particle_steps_per_s"],
        status=status,
        quick=cells.get("quick", "").strip() == "true",
        errors={column: numbers[column] for column in error_columns},
    )


def load_validation(directory):
    """(runs, the `*_error` columns other than primary_error) of DIR/validation.csv."""
    if not directory.is_dir():
        raise AnalysisError(f"{directory}: validation folder not found")
    path = directory / VALIDATION_CSV
    header, rows = sphdata.read_csv(path)
    sphdata.require_columns(path, header, REQUIRED_COLUMNS)
    error_columns = [c for c in header if c.endswith("_error") and c != "primary_error"]
    runs = [parse_run(path, index, cells, error_columns) for index, cells in rows]
    return runs, error_columns


def load_comparisons(directory, case):
    """The Comparison of every series in DIR/<case>/comparison.csv ([] without the file)."""
    path = directory / case / COMPARISON_CSV
    if not path.is_file():
        return []
    header, rows = sphdata.read_csv(path)
    sphdata.require_columns(path, header, COMPARISON_COLUMNS)
    comparisons = {}
    for index, cells in rows:
        series = parse_text(path, index, cells, "series")
        method = parse_text(path, index, cells, "method")
        resolution = parse_cell(path, index, cells, "resolution", required=True)
        x = parse_cell(path, index, cells, "x", required=True)
        reference = parse_cell(path, index, cells, "reference")
        simulated = parse_cell(path, index, cells, "simulated")
        key = (cells["run_id"].strip(), method, resolution)
        comparison = comparisons.setdefault(series, Comparison(case, series))
        curve = comparison.curves.setdefault(key, Curve(*key))
        if reference is None:
            curve.simulated.append((x, math.nan if simulated is None else simulated))
        else:
            curve.matched.append((x, reference, math.nan if simulated is None else simulated))
    return list(comparisons.values())


# ---------------------------------------------------------------- analysis


def positive(value):
    """Whether a value can go on a log axis (finite and > 0)."""
    return value is not None and math.isfinite(value) and value > 0


def by_case(runs):
    """{case: its runs}, cases sorted."""
    cases = {}
    for run in sorted(runs, key=lambda r: r.case):
        cases.setdefault(run.case, []).append(run)
    return cases


def by_method(runs):
    """{method: its runs sorted by resolution}, methods sorted."""
    methods = {}
    for run in sorted(runs, key=lambda r: (r.method, r.resolution)):
        methods.setdefault(run.method, []).append(run)
    return methods


def converging(runs):
    """The runs of the convergence fit and charts: positive primary error and resolution."""
    return [r for r in runs if positive(r.primary_error) and positive(r.resolution)]


def observed_order(runs):
    """-(least-squares slope of log primary error against log resolution) over `runs`.

    None when they have fewer than two distinct resolutions.
    """
    if len({r.resolution for r in runs}) < 2:
        return None
    log_n = np.log([r.resolution for r in runs])
    log_e = np.log([r.primary_error for r in runs])
    return -float(np.polyfit(log_n, log_e, 1)[0])


def convergence_rows(runs):
    """(case, method, order or None, points) for every case and method, sorted."""
    rows = []
    for case, case_runs in by_case(runs).items():
        for method, method_runs in by_method(case_runs).items():
            usable = converging(method_runs)
            rows.append((case, method, observed_order(usable), len(usable)))
    return rows


def format_order(order):
    """`2.00`, or `n/a` when the order is undefined."""
    return "n/a" if order is None else f"{order:.2f}"


# ---------------------------------------------------------------- charts


def omitted_note(runs, plotted):
    """The caption's list of the runs not drawn, empty when all are."""
    left = [run.describe() for run in runs if run not in plotted]
    return f" Not drawn (no positive primary error): {'; '.join(left)}." if left else ""


def method_line(ax, points, method, style):
    """One tagged line with markers through `points` (x, y, resolution), labelled by N."""
    xs, ys, resolutions = zip(*points, strict=True)
    (line,) = ax.plot(xs, ys, lw=1.5, ms=6, mec="black", zorder=3, **style)
    for x, y, n in zip(xs, ys, resolutions, strict=True):
        ax.annotate(
            format_resolution(n),
            (x, y),
            xytext=(5, 4),
            textcoords="offset points",
            fontsize="x-small",
            color=style["color"],
        )
    return tag(line, method)


def method_styles(runs):
    """{method: colour and marker}, the same for a method in every chart."""
    methods = sorted({run.method for run in runs})
    return {
        method: {"color": plotting.color(i), "marker": GROUP_MARKERS[i % len(GROUP_MARKERS)]}
        for i, method in enumerate(methods)
    }


def error_cost_chart(case, runs, styles):
    """Primary error against wall-clock time per method, or None without plottable runs."""
    fig, axes = plotting.new_figure()
    ax = axes[0]
    plotted = []
    for method, method_runs in by_method(runs).items():
        usable = [r for r in method_runs if positive(r.primary_error) and positive(r.wall_time_s)]
        if usable:
            points = [(r.wall_time_s, r.primary_error, r.resolution) for r in usable]
            method_line(ax, points, method, styles[method])
            plotted += usable
    if not plotted:
        return None
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall-clock time (s)")
    ax.set_ylabel("primary error (relative)")
    title = f"{case_name(case)}: error against cost"
    plotting.finish(fig, axes, title, min_series=1)
    caption = (
        "Primary error against wall-clock time, one line per method through its resolutions"
        " (labels: resolution)." + omitted_note(runs, plotted)
    )
    return Chart(f"error_cost_{case}", title, caption, fig)


def convergence_chart(case, runs, styles):
    """Primary error against resolution per method with the observed order in the legend."""
    fig, axes = plotting.new_figure()
    ax = axes[0]
    plotted = []
    for method, method_runs in by_method(runs).items():
        usable = converging(method_runs)
        if usable:
            order = observed_order(usable)
            points = [(r.resolution, r.primary_error, r.resolution) for r in usable]
            label = f"{method} (order {format_order(order)})"
            method_line(ax, points, label, styles[method])
            plotted += usable
    if not plotted:
        return None
    plotting.value_ticks(ax, [r.resolution for r in plotted])
    ax.set_yscale("log")
    ax.set_xlabel("resolution (particles across the characteristic length)")
    ax.set_ylabel("primary error (relative)")
    title = f"{case_name(case)}: convergence"
    plotting.finish(fig, axes, title, min_series=1)
    caption = (
        "Primary error against resolution, log-log; the observed order p is minus the"
        " least-squares slope of log error against log resolution." + omitted_note(runs, plotted)
    )
    return Chart(f"convergence_{case}", title, caption, fig)


def format_resolution(resolution):
    """Particles across the case's length, to four significant digits (a spacing of 0.016667
    gives 60, not 59.9988)."""
    return f"{resolution:.4g}"


def curve_labels(curves):
    """{key: `method, resolution N`}, with ` [run id]` where that is not unique."""
    labels = {
        k: f"{c.method}, resolution {format_resolution(c.resolution)}" for k, c in curves.items()
    }
    counts = {}
    for label in labels.values():
        counts[label] = counts.get(label, 0) + 1
    return {k: (lab if counts[lab] == 1 else f"{lab} [{k[0]}]") for k, lab in labels.items()}


def weights(curves):
    """{key: 0 < weight <= 1}: the rank of the curve's resolution within its method."""
    resolutions = {}
    for curve in curves.values():
        resolutions.setdefault(curve.method, set()).add(curve.resolution)
    ranks = {m: sorted(values) for m, values in resolutions.items()}
    return {
        key: (ranks[c.method].index(c.resolution) + 1) / len(ranks[c.method])
        for key, c in curves.items()
    }


def comparison_chart(comparison, stem, styles, statuses):
    """Reference markers and one simulated line per run, finest resolution boldest.

    `statuses` maps run ids to validation.csv statuses: the line style follows the status
    (plotting.LINESTYLES), solid for runs not in validation.csv.
    """
    info = series_info(comparison.case, comparison.series)
    fig, axes = plotting.new_figure()
    ax = axes[0]
    labels, weight = curve_labels(comparison.curves), weights(comparison.curves)
    for key in sorted(comparison.curves, key=lambda k: (k[1], k[2], k[0])):
        xs, ys = comparison.curves[key].line()
        style = {
            "color": styles.get(key[1], {"color": "grey"})["color"],
            "linestyle": plotting.LINESTYLES.get(statuses.get(key[0]), "-"),
            "lw": 0.6 + 1.9 * weight[key],
            "alpha": 0.3 + 0.7 * weight[key],
        }
        (line,) = ax.plot(xs, ys, zorder=2, **style)
        tag(line, labels[key])
    reference = comparison.reference()
    if reference:
        points = ax.scatter(*zip(*reference, strict=True), s=24, color="black", zorder=4)
        tag(points, info.reference)
    ax.set_xlabel(info.x_label)
    ax.set_ylabel(info.y_label)
    plotting.finish(fig, axes, info.title, min_series=1)
    caption = f"{sentence(info.reference)} (black markers) and the" if reference else "The"
    caption += (
        f" simulated curve of every run of the {case_name(comparison.case).lower()} case;"
        " colour = method, the finest resolution of each method drawn boldest, line style ="
        " status (dashed: unstable, dotted: interrupted, dash-dot: error)."
    )
    return Chart(stem, info.title, caption, fig)


def comparison_charts(directory, runs, styles):
    """The comparison charts of every case's comparison.csv (stem made unique per case)."""
    statuses = {run.run_id: run.status for run in runs}
    taken = set()
    for case in by_case(runs):
        for comparison in load_comparisons(directory, case):
            stem = f"comparison_{comparison.series}"
            if stem in taken:
                stem = f"comparison_{case}_{comparison.series}"
            taken.add(stem)
            yield comparison_chart(comparison, stem, styles, statuses)


def all_charts(directory, runs):
    """Every chart: error/cost and convergence per case, then the comparisons."""
    styles = method_styles(runs)
    for case, case_runs in by_case(runs).items():
        for builder in (error_cost_chart, convergence_chart):
            chart = builder(case, case_runs, styles)
            if chart is not None:
                yield chart
    yield from comparison_charts(directory, runs, styles)


# ---------------------------------------------------------------- report


def percent(value):
    """A relative error as a percentage: `1.23 %`, empty when undefined."""
    if value is None:
        return ""
    scaled = 100.0 * value
    if scaled == 0 or abs(scaled) >= 0.1 or not math.isfinite(scaled):
        return f"{scaled:.2f} %"
    return f"{scaled:.2g} %"


def error_heading(column):
    """`front rms error` for `front_rms_error`."""
    return column.replace("_", " ")


def results_table(case_runs, error_columns):
    """The Markdown table of one case's runs, sorted by method then resolution."""
    extra = [c for c in error_columns if any(r.errors[c] is not None for r in case_runs)]
    headings = ["case", "method", "resolution", "particles", "primary error"]
    headings += [error_heading(c) for c in extra]
    headings += ["wall time (s)", "particle-steps/s", "status"]
    lines = ["| " + " | ".join(headings) + " |", "|" + "---|" * len(headings)]
    for run in sorted(case_runs, key=lambda r: (r.method, r.resolution)):
        cells = [run.case, run.method, cell(run.resolution), cell(run.n_particles)]
        cells += [percent(run.primary_error)] + [percent(run.errors[c]) for c in extra]
        cells += [cell(run.wall_time_s), cell(run.particle_steps_per_s), run.status]
        lines.append("| " + " | ".join(text.replace("|", "\\|") for text in cells) + " |")
    return lines


def run_counts(runs):
    """`12 runs over 2 cases: 11 completed, 1 unstable.` plus a note on quick runs."""
    counts = {}
    for run in runs:
        counts[run.status] = counts.get(run.status, 0) + 1
    parts = ", ".join(f"{n} {status}" for status, n in counts.items())
    text = f"{len(runs)} runs over {len(by_case(runs))} cases" + (f": {parts}." if parts else ".")
    quick = sum(run.quick for run in runs)
    if quick:
        text += f" {quick} used the quick (coarse, short) settings."
    return text


def render(runs, error_columns, orders, charts):
    """The text of validation.md; `charts` are (stem, title, caption) in display order."""
    lines = ["# Validation", "", run_counts(runs), "", "## Results", ""]
    lines += ["Errors are relative, in per cent; an empty cell does not apply or the run failed."]
    for case, case_runs in by_case(runs).items():
        lines += ["", f"### {case_name(case)}", ""] + results_table(case_runs, error_columns)
    lines += ["", "## Convergence orders", ""]
    lines += [
        "Observed order p = -(least-squares slope of log primary error against log resolution)"
        " over the runs with a positive primary error; n/a with fewer than two resolutions.",
        "",
        "| case | method | order | points |",
        "|---|---|---|---|",
    ]
    lines += [f"| {c} | {m} | {format_order(o)} | {n} |" for c, m, o, n in orders]
    lines += ["", "## Figures", ""]
    if not charts:
        lines += ["No chart: no run has a positive primary error.", ""]
    for stem, title, caption in charts:
        lines += [f"![{title}]({stem}.png)", "", f"*{caption}* ([SVG]({stem}.svg))", ""]
    return "\n".join(lines)


def write_convergence(orders, out_dir):
    """Write convergence.csv (case,method,order,points; empty order = n/a); returns its path."""
    path = out_dir / "convergence.csv"
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(("case", "method", "order", "points"))
        for case, method, order, points in orders:
            writer.writerow((case, method, "" if order is None else f"{order:.6g}", points))
    return path


# ---------------------------------------------------------------- command line


def parse_args(argv):
    """The command-line arguments."""
    parser = argparse.ArgumentParser(
        prog="sphlab validate", description="Charts and tables of a validation output folder."
    )
    parser.add_argument("dir", type=Path, help="the validation output folder")
    parser.add_argument("--out", type=Path, help="output folder (default: <dir>/analysis)")
    return parser.parse_args(argv)


def run(args):
    """Load, chart and report; returns the list of files written."""
    runs, error_columns = load_validation(args.dir)
    out_dir = args.out or args.dir / "analysis"
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise AnalysisError(f"{out_dir}: cannot create the output folder: {err}") from None
    plotting.configure()
    written, entries = [], []
    for chart in all_charts(args.dir, runs):
        plotting.save(chart.fig, out_dir, chart.stem)
        entries.append((chart.stem, chart.title, chart.caption))
        written += [out_dir / f"{chart.stem}.svg", out_dir / f"{chart.stem}.png"]
    orders = convergence_rows(runs)
    written.append(write_convergence(orders, out_dir))
    report = out_dir / "validation.md"
    report.write_text(render(runs, error_columns, orders, entries), encoding="utf-8")
    written.append(report)
    return written


def main(argv=None):
    """Entry point: exit 0 on success, 2 on an input error (message on stderr)."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        written = run(args)
    except AnalysisError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    except OSError as err:
        print(f"error: {err.filename or ''}: {err.strerror or err}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    print(f"wrote {len(written)} files to {written[-1].parent}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
