"""Matplotlib set-up and small helpers shared by the charts.

Figures are built with `matplotlib.figure.Figure` directly (no pyplot state) on the
Agg backend. The rcParams below make the SVG output byte-for-byte deterministic:
a fixed `svg.hashsalt`, glyphs written as paths, no date in the metadata, and no
path simplification, so that every data point is one vertex of its series' path.
"""

import math

import matplotlib

matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402  (after selecting the backend)
from matplotlib.ticker import NullLocator  # noqa: E402

import sphdata  # noqa: E402

RC_PARAMS = {
    "svg.hashsalt": "sphlab",
    "svg.fonttype": "path",
    "path.simplify": False,
    "font.family": "DejaVu Sans",
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.fontsize": "small",
    "savefig.dpi": 120,
}
LINESTYLES = {"completed": "-", "unstable": "--", "interrupted": ":", "error": "-."}
LEGEND_ROWS = 18
PALETTE = matplotlib.colormaps["tab10"].colors + matplotlib.colormaps["Dark2"].colors


def configure():
    """Apply the deterministic rcParams."""
    matplotlib.rcParams.update(RC_PARAMS)


def new_figure(width=7.0, height=4.5, ncols=1):
    """A figure with `ncols` side-by-side axes; returns (figure, list of axes)."""
    fig = Figure(figsize=(width * (1 if ncols == 1 else 0.75 * ncols), height))
    axes = fig.subplots(1, ncols, squeeze=False, gridspec_kw={"wspace": 0.35})[0]
    return fig, list(axes)


def save(fig, out_dir, stem):
    """Write `<stem>.svg` and `<stem>.png` into `out_dir`."""
    fig.savefig(out_dir / f"{stem}.svg", format="svg", metadata={"Date": None}, bbox_inches="tight")
    fig.savefig(out_dir / f"{stem}.png", format="png", bbox_inches="tight")


def tag(artist, label):
    """Label a plotted series and give it the gid `series:<label>` (the SVG contract)."""
    artist.set_label(label)
    artist.set_gid(f"series:{label}")
    return artist


def color(index):
    """The index-th colour of the palette (cycling)."""
    return PALETTE[index % len(PALETTE)]


def pretty(column):
    """A column's name for titles and labels: sphdata.NAMES, else the last dotted part."""
    return sphdata.NAMES.get(column, column.split(".")[-1].replace("_", " "))


def axis_label(column, units):
    """`name (unit)` for an axis label, the unit taken from `units` (column -> unit)."""
    unit = units.get(column, "")
    return f"{pretty(column)} ({unit})" if unit else pretty(column)


def finish(fig, axes, title, below=False, min_series=2):
    """Set the title; legend (right of, or below, the axes) where there are >= min_series series."""
    fig.suptitle(title)
    for ax in axes:
        handles, _ = ax.get_legend_handles_labels()
        if len(handles) < min_series:
            continue
        if below:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncols=2, markerscale=0.6)
        else:
            ncols = math.ceil(len(handles) / LEGEND_ROWS)
            ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, ncols=ncols)


def value_ticks(ax, values):
    """Log x axis with one plain tick per distinct value (for swept particle counts)."""
    ax.set_xscale("log")
    ticks = sorted({v for v in values if math.isfinite(v) and v > 0})
    ax.set_xticks(ticks, [format_value(v) for v in ticks])
    ax.xaxis.set_minor_locator(NullLocator())


def format_value(value):
    """A compact text for a swept value: `7` not `7.0`, `0.0001`, strings as they are."""
    if isinstance(value, float):
        if math.isfinite(value) and value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        return f"{value:.6g}"
    return "" if value is None else str(value)


def categories(values):
    """Distinct values in axis order: sorted when all numeric, else by first appearance."""
    distinct = list(dict.fromkeys(values))
    if distinct and all(isinstance(v, float) for v in distinct):
        return sorted(distinct)
    return distinct


def use_log(values):
    """Whether an axis of these values reads better on a log scale (positive, >= 2 decades)."""
    finite = [v for v in values if isinstance(v, float) and math.isfinite(v)]
    return bool(finite) and min(finite) > 0 and max(finite) / min(finite) >= 100
