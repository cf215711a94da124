"""Figure plumbing of the viewer: Agg figures, PNG output, colormaps, layout and text notes.

Figures are drawn on matplotlib's Agg canvas (no pyplot, so no global state and no figures left
open); matplotlib is imported only when a figure is made.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fpmpc.viz.trajectory import EPS

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.colors import Colormap, Normalize
    from matplotlib.figure import Figure

F = NDArray[np.float64]

DPI = 130  #: resolution of every figure [dots per inch]
TIME_CMAP = "viridis"  #: colormap over time (snapshots)
STEP_CMAP = "plasma"  #: colormap over the predictive step k (prohibited ranges)


def new_figure(width: float, height: float) -> Figure:
    """A new figure on an Agg canvas with constrained layout."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, path: str | Path) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI, format="png")
    return out


def colormap(name: str, lo: float = 0.0, hi: float = 1.0) -> Colormap:
    """``name`` restricted to ``[lo, hi]`` (to avoid colours too pale on white)."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap

    return ListedColormap(colormaps[name](np.linspace(lo, hi, 256)), name=f"{name}_cut")


def time_colors(end: float) -> tuple[Colormap, Normalize]:
    from matplotlib.colors import Normalize

    return colormap(TIME_CMAP, 0.0, 0.92), Normalize(0.0, end if end > 0.0 else 1.0)


def fit_height(fig: Figure, ax: Axes, width: float, extra: float) -> None:
    """Resize the figure so an equal-aspect plot of the current limits fills the width."""
    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    aspect = box_aspect((np.array([x0, y0]), np.array([x1, y1])))
    fig.set_size_inches(width, float(np.clip(0.8 * width * aspect + extra, 3.5, 11.0)))


def box_aspect(box: tuple[F, F]) -> float:
    """Height over width of a box (lo, hi corners)."""
    size = np.asarray(box[1]) - np.asarray(box[0])
    return float(size[1] / max(size[0], EPS))


def set_box(ax: Axes, box: tuple[F, F]) -> None:
    """Show at least ``box`` (lo, hi corners) at equal aspect, widening it to fill the axes."""
    ax.dataLim.set_points(np.array([box[0], box[1]], dtype=float))
    ax.margins(0.0)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()


def style_xy(ax: Axes, title: str | None = None) -> None:
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.04)
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    if title:
        ax.set_title(title)


def annotate(ax: Axes, text: str, *, blank: bool = False) -> None:
    """A grey message in the middle of an axes (for missing data); ``blank`` also drops the ticks."""
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=10,
            color="0.35", wrap=True)
    if blank:
        ax.set_xticks([])
        ax.set_yticks([])


def note(ax: Axes, text: str, loc: str) -> None:
    """A small grey note in a corner of an axes."""
    x = 0.02 if "left" in loc else 0.98
    y = 0.98 if "upper" in loc else 0.02
    ax.text(x, y, text, transform=ax.transAxes, fontsize=8, color="0.35",
            ha="left" if "left" in loc else "right", va="top" if "upper" in loc else "bottom")
