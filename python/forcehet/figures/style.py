"""Shared look of the study's figures and how they are saved (PNG and PDF).

The figures are matplotlib.figure.Figure objects drawn on their own Agg canvas: importing
this module neither selects a backend nor touches pyplot's global state, so a notebook's
interactive backend is left alone. The house style is applied with ``style()``, a
matplotlib.rc_context, around the drawing (figures.draw_all does so).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

RC = {
    "figure.dpi": 110,
    "savefig.dpi": 150,
    "font.size": 9,
    "axes.labelsize": 10,
    "legend.fontsize": 7,
    "lines.linewidth": 1.2,
}


def style():
    """A context manager applying the figures' rcParams (matplotlib.rc_context)."""
    return matplotlib.rc_context(RC)


def figure(ncols: int = 1, nrows: int = 1, width: float = 3.6, height: float = 2.8, **kw):
    """A figure with a grid of axes sized for a journal column per panel; (fig, axes (nrows,
    ncols)). The figure has its own Agg canvas (no pyplot, no global backend)."""
    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, ax


def save(fig, out: Path, name: str) -> list:
    """Write fig as out/name.png and out/name.pdf; return both paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.png", out / f"{name}.pdf"]
    for p in paths:
        fig.savefig(p)
    return paths


def label_colours(labels) -> dict:
    """A colour per configuration label, ordered from weak to strong disorder."""
    cmap = matplotlib.colormaps["viridis"]
    labels = list(labels)
    return {lab: cmap(i / max(1, len(labels) - 1)) for i, lab in enumerate(labels)}


#: Line styles of the two states of a bimodal ensemble.
STATE_STYLE = {"ordered": "-", "amorphous": ":"}
