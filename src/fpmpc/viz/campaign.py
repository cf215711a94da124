"""Figures of measurement campaigns: outcome rates and step times of ``fpmpc bench``, and the step
time grid of ``fpmpc perf``.

Each function draws one figure on matplotlib's Agg canvas (imported only when a figure is drawn),
writes it as a PNG to ``path`` and returns that path. They take the data already summarised (rows
of the bench summary, per-method step times, rows of the perf grid); reading the records is the
campaign's own business (:mod:`fpmpc.experiments.bench`, :mod:`fpmpc.experiments.perf`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fpmpc.viz.canvas import DPI

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Colour of each outcome, in the order the rates are stacked.
OUTCOME_COLORS = {"reached_goal": "#2ca02c", "collision": "#d62728",
                  "collision_while_stopped": "#9467bd", "infeasible": "#ff7f0e",
                  "timeout": "#7f7f7f"}


def plot_rates(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """Stacked outcome rates per family (groups) and method (bars), from the bench summary's rows
    (``family``, ``method``, optional ``setting``, and ``<outcome>_rate`` for every outcome)."""
    families = sorted({r["family"] for r in rows})

    def name(r: Mapping[str, Any]) -> str:
        return r["method"] if r.get("setting", "-") == "-" else f"{r['method']} ({r['setting']})"

    methods = list(dict.fromkeys(name(r) for r in rows))
    by = {(r["family"], name(r)): r for r in rows}
    fig = _figure(min(14.0, max(6.0, 2.0 + 0.38 * len(families) * len(methods))), 5.0)
    ax = fig.add_subplot()
    width = 0.8 / max(1, len(methods))
    for mi, method in enumerate(methods):
        for fi, family in enumerate(families):
            r = by.get((family, method))
            if r is None:
                continue
            x, bottom = fi + (mi - (len(methods) - 1) / 2) * width, 0.0
            for o, colour in OUTCOME_COLORS.items():
                h = r[f"{o}_rate"]
                ax.bar(x, h, width * 0.92, bottom=bottom, color=colour,
                       label=o if (mi, fi) == (0, 0) else None, edgecolor="white", linewidth=0.5)
                bottom += h
            ax.text(x, 1.01, method, rotation=90, ha="center", va="bottom", fontsize=7)
    ax.set_xticks(range(len(families)), families)
    longest = max((len(m) for m in methods), default=0)
    ax.set_ylim(0, max(1.35, 1.1 + 0.026 * longest))  # room for the rotated bar labels
    ax.set_ylabel("fraction of runs")
    ax.set_title("Outcomes per family and method")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncols=5, fontsize=8, frameon=False)
    return _save(fig, path)


def plot_step_times(per_method: Mapping[str, Sequence[float]], path: Path) -> Path:
    """Distribution of the per-run median step time [ms] per method (box plot, log scale)."""
    fig = _figure(6.0, 4.0)
    ax = fig.add_subplot()
    if per_method:
        names = list(per_method)
        ax.boxplot([per_method[n] for n in names], tick_labels=names)
        ax.set_yscale("log")
    ax.set_ylabel("median step time per run [ms]")
    ax.set_title("Controller.step wall time")
    ax.grid(True, axis="y", alpha=0.3)
    return _save(fig, path)


def plot_perf(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """Median step time (and p99) against the number of obstacles, one line per horizon length,
    from the rows of ``fpmpc perf`` (``obstacles``, ``steps``, ``step_ms`` and ``solver_ms``)."""
    fig = _figure(6.5, 4.2)
    ax = fig.add_subplot()
    for n_steps in sorted({r["steps"] for r in rows}):
        sel = sorted((r for r in rows if r["steps"] == n_steps), key=lambda r: r["obstacles"])
        x = [r["obstacles"] for r in sel]
        line = ax.plot(x, [r["step_ms"]["median"] for r in sel], marker="o",
                       label=f"N = {n_steps}: step median")[0]
        ax.plot(x, [r["step_ms"]["p99"] for r in sel], ls=":", color=line.get_color(),
                label=f"N = {n_steps}: step p99")
        ax.plot(x, [r["solver_ms"]["median"] for r in sel], ls="--", color=line.get_color(),
                alpha=0.6, label=f"N = {n_steps}: QP solvers")
    ax.set_xlabel("obstacles")
    ax.set_ylabel("time per control period [ms]")
    ax.set_title("FPMPC (proposed) step time")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, path)


def _figure(width: float, height: float) -> Figure:
    """A new figure [in] on an Agg canvas, laid out tightly when saved."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return path
