"""The study's ten figures, drawn from a store alone (no recomputation).

`draw_all(store, out)` writes fig01..fig10 and the ordered fraction of realisations as PNG
and PDF (or only the figures named, FIGURES lists them) and returns their paths and the
fitted numbers the summary reports. Drawing uses
Figure objects on their own Agg canvas: no global matplotlib backend is selected.
"""

from __future__ import annotations

import logging
from pathlib import Path

from forcehet.figures.data import StudyData
from forcehet.figures.dynamics import fig7, fig8
from forcehet.figures.forces import fig4, fig5, peak_table
from forcehet.figures.structure import (
    delta_z_states,
    delta_z_table,
    fig1,
    fig2,
    fig3,
    fig6,
    fig_ordered_fraction,
    ordered_fraction_table,
    weak_regime_slope,
)
from forcehet.figures.style import style
from forcehet.figures.vibrations import fig9, fig10, relative_table

log = logging.getLogger(__name__)


_DRAWERS = {
    "fig1": fig1,
    "fig2": fig2,
    "fig3": fig3,
    "fig4": fig4,
    "fig5": fig5,
    "fig6": fig6,
    "fig7": fig7,
    "fig8": fig8,
    "fig9": fig9,
    "fig10": fig10,
    "fig_ordered_fraction": fig_ordered_fraction,
}
#: The names of the figures draw_all can draw, in drawing order.
FIGURES = tuple(_DRAWERS)


def draw_all(store, out, only=None) -> dict:
    """Draw the figures named in `only` (None: all of FIGURES) from the store; returns
    {"paths", "fits", "skipped", "data"}, "skipped" listing (name, reason) for each figure
    named whose data the store does not hold."""
    names = FIGURES if only is None else tuple(only)
    unknown = [n for n in names if n not in _DRAWERS]
    if unknown:
        raise ValueError(f"only: unknown figures {unknown}; FIGURES lists {list(FIGURES)}")
    data = StudyData(store)
    out = Path(out)
    paths, skipped, fits = [], [], {}
    for name in names:
        fn = _DRAWERS[name]
        try:
            with style():
                result = fn(data, out)
        except (KeyError, ValueError, IndexError) as err:
            log.debug("%s not drawn: %s", name, err)  # the caller reports "skipped"
            skipped.append((name, str(err)))
            continue
        if name == "fig10":
            result, fits["fig10"] = result
        paths.extend(result)
    return {"paths": paths, "fits": fits, "skipped": skipped, "data": data}


__all__ = [
    "FIGURES",
    "StudyData",
    "delta_z_states",
    "delta_z_table",
    "draw_all",
    "fig_ordered_fraction",
    "ordered_fraction_table",
    "peak_table",
    "relative_table",
    "weak_regime_slope",
]
