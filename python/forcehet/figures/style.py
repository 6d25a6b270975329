"""Shared look of the study's figures and how they are saved (PNG and PDF)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # figures are files; no display is needed or assumed
import matplotlib.pyplot as plt

plt.rcParams.update(
    {
        "figure.dpi": 110,
        "savefig.dpi": 150,
        "font.size": 9,
        "axes.labelsize": 10,
        "legend.fontsize": 7,
        "lines.linewidth": 1.2,
    }
)


def figure(ncols: int = 1, nrows: int = 1, width: float = 3.6, height: float = 2.8, **kw):
    """A figure with a grid of axes sized for a journal column per panel."""
    return plt.subplots(
        nrows,
        ncols,
        figsize=(width * ncols, height * nrows),
        constrained_layout=True,
        squeeze=False,
        **kw,
    )


def save(fig, out: Path, name: str) -> list:
    """Write fig as out/name.png and out/name.pdf; return both paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.png", out / f"{name}.pdf"]
    for p in paths:
        fig.savefig(p)
    plt.close(fig)
    return paths


def label_colours(labels) -> dict:
    """A colour per configuration label, ordered from weak to strong disorder."""
    cmap = plt.get_cmap("viridis")
    labels = list(labels)
    return {lab: cmap(i / max(1, len(labels) - 1)) for i, lab in enumerate(labels)}
