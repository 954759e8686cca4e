"""The charts of `sphlab analyse`.

Every builder takes an Experiment and a ChartSpec (the defaults when the definition
declares nothing) and returns a list of Chart objects, empty when the data needed
are absent. Every plotted series gets the gid `series:<label>` (see plotting.tag);
other artists (failure markers, colourbars, legends) get none or another prefix.
"""

import math
from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib.figure import Figure

import plotting
import sphdata
from plotting import axis_label, categories, color, format_value, pretty, tag
from sphdata import AnalysisError, ChartSpec

STATUS_MARKERS = {"completed": "o", "unstable": "X", "interrupted": "s", "error": "D"}
STATUS_COLOURS = {"completed": "tab:green", "interrupted": "lightgrey", "error": "dimgrey"}
GROUP_MARKERS = ("o", "s", "^", "D", "v", "P", "*", "<", ">", "h")
# Aggregation order of the stability map: a cell takes the first status present.
STATUS_PRIORITY = ("unstable", "error", "interrupted", "completed")
FIT_POINTS = 50


@dataclass
class Chart:
    """A finished figure and what the report says about it."""

    stem: str
    title: str
    caption: str
    fig: Figure


# ---------------------------------------------------------------- labels


def short_names(keys):
    """Shortest distinct dotted suffixes: `method.eos.tait.gamma` -> `gamma`."""
    depth = {key: 1 for key in keys}
    while True:
        names = {key: ".".join(key.split(".")[-depth[key] :]) for key in keys}
        counts = {}
        for name in names.values():
            counts[name] = counts.get(name, 0) + 1
        clashing = [k for k in keys if counts[names[k]] > 1 and depth[k] < len(k.split("."))]
        if not clashing:
            return names
        for key in clashing:
            depth[key] += 1


def run_labels(exp):
    """A unique label per run id from its swept values (`gamma=7, integrator=leapfrog`)."""
    names = short_names(exp.swept_keys)
    labels = {}
    for run in exp.runs:
        parts = [f"{names[k]}={format_value(run.row[k])}" for k in exp.swept_keys]
        labels[run.run_id] = ", ".join(parts) or run.run_id
    counts = {}
    for label in labels.values():
        counts[label] = counts.get(label, 0) + 1
    return {rid: (lab if counts[lab] == 1 else f"{lab} [{rid}]") for rid, lab in labels.items()}


def sentence(text):
    """`text` with its first letter upper-case."""
    return text[:1].upper() + text[1:]


def group_label(value):
    """The legend text of a group value."""
    text = format_value(value)
    return text if text else "(none)"


# ---------------------------------------------------------------- validation


def spec_location(exp, spec):
    """`<dir>/experiment.toml: [[analysis.chart]] number N (kind 'k')` for messages."""
    where = f"{exp.path / 'experiment.toml'}: [[analysis.chart]]"
    return f"{where} number {spec.number} (kind '{spec.kind}')"


def check_column(exp, spec, key, allowed, what):
    """Raise AnalysisError when the spec's `key` names no column in `allowed`."""
    value = getattr(spec, key)
    if value is not None and value not in allowed:
        raise AnalysisError(
            f"{spec_location(exp, spec)}: {key} = '{value}' is not a column of {what}"
        )


def check_summary_columns(exp, spec, keys):
    """Validate the spec's summary-column keys."""
    for key in keys:
        check_column(exp, spec, key, exp.summary_columns, "summary.csv")


def check_diagnostic_column(exp, spec):
    """Validate the spec's `y` as a diagnostics column (of some run's diagnostics.csv)."""
    check_column(exp, spec, "y", exp.diagnostics_columns(), "diagnostics.csv")


# ---------------------------------------------------------------- time series


def diagnostics_with_data(exp):
    """Diagnostics columns (not step or time) with data in some run, in header order; dt
    and wall_time last."""
    present = []
    last = ["dt", "wall_time"]
    columns = [c for c in exp.diagnostics_columns() if c not in ["step", "time", *last]]
    for column in columns + last:
        if any(len(run.series(column)[0]) for run in exp.runs):
            present.append(column)
    return present


def plot_run_lines(ax, exp, column):
    """One line per run with data in `column`; returns the number of lines drawn."""
    labels = run_labels(exp)
    drawn = 0
    for index, run in enumerate(exp.runs):
        times, values = run.series(column)
        if len(times) == 0:
            continue
        style = plotting.LINESTYLES[run.status]
        (line,) = ax.plot(times, values, linestyle=style, color=color(index), linewidth=1.5)
        tag(line, labels[run.run_id])
        if run.status == "unstable":
            (mark,) = ax.plot(times[-1:], values[-1:], "x", ms=9, mew=2, color=color(index))
            mark.set_gid(f"failure:{labels[run.run_id]}")
        drawn += 1
    return drawn


def style_note(exp):
    """The caption's explanation of the line styles that occur."""
    statuses = {run.status for run in exp.runs}
    notes = []
    if "unstable" in statuses:
        notes.append("dashed lines ending in x: unstable runs")
    if "interrupted" in statuses:
        notes.append("dotted: interrupted")
    if "error" in statuses:
        notes.append("dash-dot: error")
    return f" ({'; '.join(notes)})" if notes else ""


def timeseries_chart(exp, column, spec, stem):
    """A timeseries chart of one diagnostics column saved as `stem`, or None without data."""
    fig, axes = plotting.new_figure()
    if plot_run_lines(axes[0], exp, column) == 0:
        return None
    axes[0].set_xlabel(axis_label("time", exp.units))
    axes[0].set_ylabel(axis_label(column, exp.units))
    title = spec.title or f"{exp.name}: {pretty(column)} against time"
    plotting.finish(fig, axes, title)
    caption = f"{sentence(pretty(column))} of every run against simulated time{style_note(exp)}."
    return Chart(stem, title, caption, fig)


def timeseries(exp, spec):
    """Time series of `spec.y`, or of every diagnostics column with data."""
    check_diagnostic_column(exp, spec)
    if spec.y:
        chart = timeseries_chart(exp, spec.y, spec, spec.name or f"timeseries_{spec.y}")
        return [chart] if chart else []
    prefix = spec.name or "timeseries"
    charts = [timeseries_chart(exp, c, spec, f"{prefix}_{c}") for c in diagnostics_with_data(exp)]
    return [chart for chart in charts if chart is not None]


# ---------------------------------------------------------------- stability map


def aggregate_cells(exp, x_key, y_key):
    """{(x value, y value): cell} with the worst status and earliest failure over runs."""
    cells = {}
    for run in exp.runs:
        key = (run.row.get(x_key), run.row.get(y_key))
        cell = cells.setdefault(key, {"statuses": [], "failure_times": []})
        cell["statuses"].append(run.status)
        if run.status == "unstable":
            cell["failure_times"].append(run.number("failure_time"))
    for cell in cells.values():
        cell["status"] = next(s for s in STATUS_PRIORITY if s in cell["statuses"])
        finite = [t for t in cell["failure_times"] if math.isfinite(t)]
        cell["failure_time"] = min(finite) if finite else math.nan
    return cells


def colour_range(exp):
    """(0, latest simulated or failure time) for the failure-time colour scale."""
    times = [run.number("sim_time") for run in exp.runs]
    times += [run.number("failure_time") for run in exp.runs]
    finite = [t for t in times if math.isfinite(t) and t > 0]
    return 0.0, max(finite) if finite else 1.0


def scatter_cells(fig, ax, exp, cells, positions):
    """Draw one marker per cell, one series per status; colourbar for failure times."""
    vmin, vmax = colour_range(exp)
    cmap = matplotlib.colormaps["plasma"].with_extremes(bad="black")
    for status in sphdata.STATUSES:
        keys = [k for k, cell in cells.items() if cell["status"] == status]
        if not keys:
            continue
        xs = [positions[0][k[0]] for k in keys]
        ys = [positions[1][k[1]] for k in keys]
        style = {"marker": STATUS_MARKERS[status], "s": 320, "edgecolors": "black"}
        if status == "unstable":
            times = [cells[k]["failure_time"] for k in keys]
            points = ax.scatter(
                xs, ys, c=times, cmap=cmap, vmin=vmin, vmax=vmax, plotnonfinite=True, **style
            )
            fig.colorbar(points, ax=ax, label="time to failure (s)")
        else:
            points = ax.scatter(xs, ys, color=STATUS_COLOURS[status], **style)
        tag(points, status)


def annotate_cells(ax, cells, positions):
    """Write the failure time and, for aggregated cells, the unstable count under markers."""
    for key, cell in cells.items():
        lines = []
        if math.isfinite(cell["failure_time"]):
            lines.append(f"t={cell['failure_time']:.3g} s")
        if len(cell["statuses"]) > 1 and "unstable" in cell["statuses"]:
            lines.append(f"{cell['statuses'].count('unstable')}/{len(cell['statuses'])} unstable")
        if lines:
            x, y = positions[0][key[0]], positions[1][key[1]]
            ax.annotate(
                "\n".join(lines),
                (x, y),
                xytext=(0, -16),
                textcoords="offset points",
                ha="center",
                va="top",
                fontsize="x-small",
            )


def categorical_axis(ax, which, values, key):
    """Ticks at 0..n-1 labelled with the values; returns {value: position}."""
    order = categories(values)
    ticks = list(range(len(order)))
    labels = [format_value(v) or "(none)" for v in order]
    if which == "x":
        long = len(order) * max((len(label) for label in labels), default=0) > 48
        ax.set_xticks(ticks, labels, rotation=30 if long else 0, ha="right" if long else "center")
        ax.set_xlim(-0.6, len(order) - 0.4)
        ax.set_xlabel(key)
    else:
        ax.set_yticks(ticks, labels)
        ax.set_ylim(-0.6, len(order) - 0.4)
        ax.set_ylabel(key)
    return {value: position for position, value in enumerate(order)}


def map_axes(exp, spec):
    """(fig, axes, keys, positions) of a map over two swept keys (spec.x and spec.y, else the
    first swept keys), with categorical axes; None when there are not two keys or no runs."""
    keys = [spec.x, spec.y]
    defaults = [k for k in exp.swept_keys if k not in keys]
    keys = [k if k else defaults.pop(0) if defaults else None for k in keys]
    if None in keys or not exp.runs:
        return None
    fig, axes = plotting.new_figure(width=6.5, height=4.5)
    ax = axes[0]
    ax.grid(False)
    positions = (
        categorical_axis(ax, "x", exp.column_values(keys[0]), keys[0]),
        categorical_axis(ax, "y", exp.column_values(keys[1]), keys[1]),
    )
    return fig, axes, keys, positions


def stability_map(exp, spec):
    """Stable vs unstable over the first two swept keys (or spec.x, spec.y)."""
    check_summary_columns(exp, spec, ("x", "y"))
    layout = map_axes(exp, spec)
    if layout is None:
        return []
    fig, axes, keys, positions = layout
    ax = axes[0]
    cells = aggregate_cells(exp, keys[0], keys[1])
    scatter_cells(fig, ax, exp, cells, positions)
    annotate_cells(ax, cells, positions)
    title = spec.title or f"{exp.name}: stability map"
    plotting.finish(fig, axes, title, below=True)
    others = [k for k in exp.swept_keys if k not in keys]
    caption = "Status of each combination; unstable cells coloured by time to failure"
    if others:
        caption += f", aggregated over {', '.join(others)}"
        caption += " (any unstable => unstable, earliest failure time)"
    return [Chart(spec.name or "stability_map", title, caption + ".", fig)]


def regime_map(exp, spec):
    """A summary column (spec.value) over the first two swept keys (or spec.x, spec.y).

    Each cell is coloured by the mean of the value over the completed runs of the cell and
    labelled with it; cells without a completed run are drawn with their status marker.
    """
    if not spec.value:
        raise AnalysisError(f"{spec_location(exp, spec)}: a regime_map needs key 'value'")
    check_summary_columns(exp, spec, ("x", "y", "value"))
    layout = map_axes(exp, spec)
    if layout is None:
        return []
    fig, axes, keys, positions = layout
    ax = axes[0]
    values, others = {}, {}
    for run in exp.runs:
        key = (run.row.get(keys[0]), run.row.get(keys[1]))
        v = run.number(spec.value)
        if run.status == "completed" and math.isfinite(v):
            values.setdefault(key, []).append(v)
        else:
            others.setdefault(key, run.status)
    cells = {k: sum(v) / len(v) for k, v in values.items()}
    if cells:
        xs = [positions[0][k[0]] for k in cells]
        ys = [positions[1][k[1]] for k in cells]
        points = ax.scatter(
            xs, ys, c=list(cells.values()), cmap="viridis", s=900, marker="s", edgecolors="black"
        )
        fig.colorbar(points, ax=ax, label=axis_label(spec.value, exp.units))
        tag(points, spec.value)
        middle = float(np.mean(list(cells.values())))
        for v, x, y in zip(cells.values(), xs, ys, strict=True):
            ax.annotate(
                format_value(round(v, 2)),
                (x, y),
                ha="center",
                va="center",
                fontsize="small",
                color="white" if v < middle else "black",
            )
    for status in sphdata.STATUSES:
        keys_here = [k for k, s in others.items() if s == status and k not in cells]
        if keys_here:
            points = ax.scatter(
                [positions[0][k[0]] for k in keys_here],
                [positions[1][k[1]] for k in keys_here],
                marker=STATUS_MARKERS[status],
                s=320,
                color="lightgrey",
                edgecolors="black",
            )
            tag(points, status)
    title = spec.title or f"{exp.name}: {pretty(spec.value)}"
    plotting.finish(fig, axes, title, below=True)
    caption = (
        f"{sentence(pretty(spec.value))} of each combination of {pretty(keys[0])} and "
        f"{pretty(keys[1])}, the mean over its completed runs; runs that did not complete are "
        "marked with their status."
    )
    stem = spec.name or f"regime_map_{spec.value}"
    return [Chart(stem, title, caption, fig)]


# ---------------------------------------------------------------- speed / accuracy


def pareto_front(points):
    """Points (x, y) not dominated for max x and min y, sorted by increasing x."""
    front, best = [], math.inf
    for x, y in sorted(points, key=lambda p: (-p[0], p[1])):
        if y < best:
            front.append((x, y))
            best = y
    return sorted(front)


def grouped_points(runs, x_col, y_col, group_col):
    """{group value: [(x, y), ...]} of the runs with finite x and y, groups in order."""
    groups = {}
    for value in categories([run.row.get(group_col) for run in runs]):
        groups[value] = []
    for run in runs:
        x, y = run.number(x_col), run.number(y_col)
        if math.isfinite(x) and math.isfinite(y):
            groups[run.row.get(group_col)].append((x, y))
    return {value: pts for value, pts in groups.items() if pts}


def scatter_groups(ax, groups, suffix=""):
    """One scatter series per group, distinct colour and marker."""
    for index, (value, pts) in enumerate(groups.items()):
        xs, ys = zip(*pts, strict=True)
        points = ax.scatter(
            xs,
            ys,
            s=45,
            color=color(index),
            edgecolors="black",
            marker=GROUP_MARKERS[index % len(GROUP_MARKERS)],
            zorder=3,
        )
        tag(points, group_label(value) + suffix)


def log_if_positive(ax, groups):
    """Log scales on the axes whose values are all positive."""
    pts = [p for values in groups.values() for p in values]
    if all(x > 0 for x, _ in pts):
        ax.set_xscale("log")
    if all(y > 0 for _, y in pts):
        ax.set_yscale("log")


def speed_accuracy(exp, spec):
    """Accuracy metric against speed for the completed runs, with the Pareto front."""
    check_summary_columns(exp, spec, ("x", "y", "group"))
    x_col = spec.x or "particle_steps_per_s"
    y_col = spec.y or "final_mean_density_error"
    group_col = spec.group or "method"
    completed = [run for run in exp.runs if run.status == "completed"]
    groups = grouped_points(completed, x_col, y_col, group_col)
    if not groups:
        return []
    fig, axes = plotting.new_figure()
    ax = axes[0]
    scatter_groups(ax, groups)
    front = pareto_front([p for pts in groups.values() for p in pts])
    (line,) = ax.step(
        *zip(*front, strict=True), where="pre", color="black", lw=1, alpha=0.7, zorder=2
    )
    tag(line, "Pareto front")
    log_if_positive(ax, groups)
    ax.set_xlabel(axis_label(x_col, exp.units))
    ax.set_ylabel(axis_label(y_col, exp.units))
    title = spec.title or f"{exp.name}: speed against accuracy"
    plotting.finish(fig, axes, title)
    caption = (
        f"{sentence(pretty(y_col))} against {pretty(x_col)} of the completed runs, "
        f"grouped by {pretty(group_col)}; the step line is the Pareto front."
    )
    return [Chart(spec.name or "speed_accuracy", title, caption, fig)]


# ---------------------------------------------------------------- diapirs


def growth_column(exp, spec):
    """The diagnostics column of the growth curves, or None without data."""
    if spec.y:
        return spec.y
    # The tallest light column (the diapir tip) shows growth; the mean height barely moves.
    for column in ("interface_max", "interface_height"):
        if any(len(run.series(column)[0]) for run in exp.runs):
            return column
    return None


def growth_curves(exp, spec):
    """Diapir tip height (interface_max, or spec.y) against time, one line per run."""
    check_diagnostic_column(exp, spec)
    column = growth_column(exp, spec)
    if column is None:
        return []
    fig, axes = plotting.new_figure()
    if plot_run_lines(axes[0], exp, column) == 0:
        return []
    axes[0].set_xlabel(axis_label("time", exp.units))
    axes[0].set_ylabel(axis_label(column, exp.units))
    title = spec.title or f"{exp.name}: growth of the {pretty(column)}"
    plotting.finish(fig, axes, title)
    caption = f"{sentence(pretty(column))} against time, one line per run{style_note(exp)}."
    return [Chart(spec.name or "growth_curves", title, caption, fig)]


def sqrt_fit(points):
    """Least-squares c of sigma = c * sqrt(A) over points (A, sigma) with A >= 0."""
    usable = [(a, s) for a, s in points if a >= 0]
    denominator = sum(a for a, _ in usable)
    if denominator <= 0:
        return None
    return sum(math.sqrt(a) * s for a, s in usable) / denominator


def linear_theory_points(runs):
    """(A, linear_growth_rate) of the runs that carry the theory, sorted, one per A."""
    points = {}
    for run in runs:
        a, s = run.number("atwood"), run.number("linear_growth_rate")
        if math.isfinite(a) and math.isfinite(s):
            points[a] = s
    return sorted(points.items())


def growth_rate(exp, spec):
    """Fitted growth rate against Atwood number, beside the runs' own linear theory
    (`linear_growth_rate`) where they carry it, else the sigma = c sqrt(A) trend."""
    groups = grouped_points(exp.runs, "atwood", "growth_rate", spec.group or "method")
    if not groups:
        return []
    fig, axes = plotting.new_figure()
    ax = axes[0]
    scatter_groups(ax, groups)
    theory = linear_theory_points(exp.runs)
    cosh = grouped_points(exp.runs, "atwood", "cosh_growth_rate", spec.group or "method")
    if theory:
        xs, ys = zip(*theory, strict=True)
        (line,) = ax.plot(xs, ys, color="black", lw=1, marker="x")
        tag(line, "linear theory (finite depth, linear_growth_rate)")
        for index, (value, pts) in enumerate(cosh.items()):
            cx, cy = zip(*pts, strict=True)
            hollow = ax.scatter(
                cx,
                cy,
                s=45,
                facecolors="none",
                edgecolors=color(index),
                marker=GROUP_MARKERS[index % len(GROUP_MARKERS)],
                zorder=3,
            )
            tag(hollow, group_label(value) + ", cosh fit (cosh_growth_rate)")
        mode = grouped_points(exp.runs, "atwood", "mode_growth_rate", spec.group or "method")
        for index, (value, pts) in enumerate(mode.items()):
            mx, my = zip(*pts, strict=True)
            crosses = ax.scatter(mx, my, s=60, color=color(index), marker="+", zorder=4)
            tag(crosses, group_label(value) + ", seeded mode (mode_growth_rate)")
        trend = (
            "the linear theory of each run's own set-up (line), the cosh fit of the tallest "
            "light column (hollow) and of the seeded mode's amplitude (+)"
        )
    else:
        coefficient = sqrt_fit([p for pts in groups.values() for p in pts])
        trend = "the linear-theory trend σ ∝ √A (constant fitted by least squares)"
        if coefficient is not None:
            top = max(a for pts in groups.values() for a, _ in pts)
            atwood = np.linspace(0.0, 1.05 * top, FIT_POINTS)
            (line,) = ax.plot(atwood, coefficient * np.sqrt(atwood), color="black", lw=1)
            tag(line, f"linear theory sigma = c*sqrt(A), least-squares c = {coefficient:.3g} 1/s")
    ax.set_xlabel("Atwood number A = (ρh - ρl)/(ρh + ρl)")
    ax.set_ylabel(axis_label("growth_rate", exp.units))
    title = f"{spec.title} (rate)" if spec.title else f"{exp.name}: growth rate against A"
    plotting.finish(fig, axes, title)
    caption = f"Fitted growth rate of each run against its Atwood number A, with {trend}."
    stem = f"{spec.name}_rate" if spec.name else "growth_rate"
    return [Chart(stem, title, caption, fig)]


def growth(exp, spec):
    """The growth curves and the growth-rate chart."""
    check_summary_columns(exp, spec, ("group",))
    return growth_curves(exp, spec) + growth_rate(exp, spec)


# ---------------------------------------------------------------- particle count


def particle_key(exp, spec):
    """The column of N: spec.x, else `n_particles` when some swept key ends with it."""
    if spec.x:
        return spec.x
    if any(key.endswith("n_particles") for key in exp.swept_keys):
        return "n_particles"
    return None


def particle_number(run, key, exp):
    """N of a run: the `key` column, else the swept n_particles value."""
    value = run.number(key)
    if math.isfinite(value):
        return value
    swept = [run.row[k] for k in exp.swept_keys if k.endswith("n_particles")]
    return swept[0] if swept and isinstance(swept[0], float) else math.nan


def status_panel(ax, exp, key, group_col):
    """Time reached (failure time or simulated time) against N, marker by status."""
    groups = categories([run.row.get(group_col) for run in exp.runs])
    for index, value in enumerate(groups):
        for status in sphdata.STATUSES:
            runs = [r for r in exp.runs if r.row.get(group_col) == value and r.status == status]
            pts = [(particle_number(r, key, exp), time_reached(r)) for r in runs]
            pts = [(n, t) for n, t in pts if math.isfinite(n) and math.isfinite(t)]
            if pts:
                points = ax.scatter(
                    *zip(*pts, strict=True),
                    s=60,
                    color=color(index),
                    edgecolors="black",
                    marker=STATUS_MARKERS[status],
                    zorder=3,
                )
                tag(points, f"{group_label(value)}: {status}")
    plotting.value_ticks(ax, [particle_number(r, key, exp) for r in exp.runs])
    ax.set_xlabel("N (particles)")
    ax.set_ylabel("simulated time reached (s)")
    ax.set_title("status (x: unstable, failure time)", fontsize="medium")


def time_reached(run):
    """The failure time of an unstable run, else its simulated time."""
    failure = run.number("failure_time")
    if run.status == "unstable" and math.isfinite(failure):
        return failure
    return run.number("sim_time")


def cost_panel(ax, exp, key, group_col):
    """Cost per particle-step (1/particle_steps_per_s) against N; False without data."""
    groups = {}
    for run in exp.runs:
        n, rate = particle_number(run, key, exp), run.number("particle_steps_per_s")
        if math.isfinite(n) and math.isfinite(rate) and rate > 0 and n > 0:
            groups.setdefault(run.row.get(group_col), []).append((n, 1.0 / rate))
    scatter_groups(ax, groups, suffix=": cost")
    plotting.value_ticks(ax, [particle_number(r, key, exp) for r in exp.runs])
    ax.set_yscale("log")
    ax.set_xlabel("N (particles)")
    ax.set_ylabel("cost per particle-step (s)")
    ax.set_title("cost", fontsize="medium")
    return bool(groups)


def particle_count(exp, spec):
    """Status and cost per particle-step against the particle count N."""
    check_summary_columns(exp, spec, ("x", "group"))
    key = particle_key(exp, spec)
    if key is None or not exp.runs:
        return []
    group_col = spec.group or "method"
    fig, axes = plotting.new_figure(ncols=2)
    status_panel(axes[0], exp, key, group_col)
    cost_panel(axes[1], exp, key, group_col)
    title = spec.title or f"{exp.name}: particle count"
    plotting.finish(fig, axes, title, below=True)
    caption = (
        f"Left: simulated time reached against N (marker = status). Right: wall-clock cost "
        f"per particle-step against N; grouped by {pretty(group_col)}."
    )
    return [Chart(spec.name or "particle_count", title, caption, fig)]


# ---------------------------------------------------------------- scatter


def scatter(exp, spec):
    """Summary column y against x grouped by `group` (default `method`)."""
    if not (spec.x and spec.y):
        raise AnalysisError(f"{spec_location(exp, spec)}: kind 'scatter' needs keys x and y")
    check_summary_columns(exp, spec, ("x", "y", "group"))
    group_col = spec.group or "method"
    x_values = exp.column_values(spec.x)
    numeric_x = all(isinstance(v, float) for v in x_values)
    fig, axes = plotting.new_figure()
    ax = axes[0]
    positions = None if numeric_x else categorical_axis(ax, "x", x_values, spec.x)
    groups = {}
    for run in exp.runs:
        x = run.row.get(spec.x) if numeric_x else float(positions[run.row.get(spec.x)])
        y = run.number(spec.y)
        if isinstance(x, float) and math.isfinite(x) and math.isfinite(y):
            groups.setdefault(run.row.get(group_col), []).append((x, y))
    if not groups:
        return []
    scatter_groups(ax, groups)
    if numeric_x and plotting.use_log(x_values):
        ax.set_xscale("log")
    if plotting.use_log(exp.column_values(spec.y)):
        ax.set_yscale("log")
    ax.set_xlabel(axis_label(spec.x, exp.units))
    ax.set_ylabel(axis_label(spec.y, exp.units))
    title = spec.title or f"{exp.name}: {pretty(spec.y)} against {pretty(spec.x)}"
    plotting.finish(fig, axes, title)
    caption = f"{sentence(pretty(spec.y))} against {pretty(spec.x)} per run"
    caption += f", grouped by {pretty(group_col)}."
    stem = spec.name or f"scatter_{spec.y}_vs_{spec.x}".replace(".", "_")
    return [Chart(stem, title, caption, fig)]


# ---------------------------------------------------------------- dispatch

BUILDERS = {
    "timeseries": timeseries,
    "stability_map": stability_map,
    "speed_accuracy": speed_accuracy,
    "growth": growth,
    "particle_count": particle_count,
    "scatter": scatter,
    "regime_map": regime_map,
}
DEFAULT_KINDS = ("stability_map", "speed_accuracy", "growth", "particle_count")


def analysis_charts(exp):
    """The declared charts, or the default analysis charts when none are declared.

    Yields (chart, declared) with declared False for defaults, so the caller can
    warn about declared charts that produced nothing.
    """
    if exp.chart_specs:
        for spec in exp.chart_specs:
            charts = BUILDERS[spec.kind](exp, spec)
            if not charts:
                sphdata.warn(f"{spec_location(exp, spec)} skipped: no data for it")
            yield from charts
    else:
        for kind in DEFAULT_KINDS:
            yield from BUILDERS[kind](exp, ChartSpec(kind))


def default_timeseries(exp, taken):
    """The default time series whose file stems are not in `taken`."""
    for column in diagnostics_with_data(exp):
        if f"timeseries_{column}" not in taken:
            spec = ChartSpec("timeseries", y=column)
            chart = timeseries_chart(exp, column, spec, f"timeseries_{column}")
            if chart is not None:
                yield chart


def all_charts(exp):
    """Every chart of the experiment: analysis charts first, then the time series."""
    taken = set()
    for chart in analysis_charts(exp):
        if chart.stem in taken:
            sphdata.warn(f"chart '{chart.stem}' declared twice; keeping the first")
            continue
        taken.add(chart.stem)
        yield chart
    yield from default_timeseries(exp, taken)
