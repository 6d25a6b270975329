"""A picture of one packing's force network, without writing code: `draw_force_network`.

Two views: "slab" (default) projects the particles whose centres lie in a slab along one
axis onto the other two, as discs of their true radius, and draws each contact of a particle
in the slab as a segment along its branch vector r_ij; "3d" draws every particle and contact
in perspective (matplotlib mplot3d). Segments are coloured and widened by the force F_ij;
rattlers are marked (red rings). Positions are wrapped into the box along periodic axes, and
a contact across a periodic boundary is drawn from particle i towards j's nearest image.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from forcehet.system.contact_network import contact_arrays, contact_segments, wrapped_positions
from forcehet.system.packing import Packing


def _network(packing: Packing, contacts):
    """(i, j, force, branch (C, 3), rattlers (N,)) from a Contacts or a dict/tuple."""
    c = contact_arrays(contacts, packing.n)
    if c is None:
        raise ValueError("contacts: the force network needs contacts, got None")
    start, end, _ = contact_segments(packing, contacts)
    branch = end - start
    rattlers = getattr(contacts, "rattlers", None)
    if rattlers is None and isinstance(contacts, dict):
        rattlers = contacts.get("rattlers")
    rattlers = np.zeros(packing.n, bool) if rattlers is None else np.asarray(rattlers, bool)
    if rattlers.shape != (packing.n,):
        raise ValueError(f"contacts: rattlers must have shape ({packing.n},), got {rattlers.shape}")
    return c["i"], c["j"], c["force"], branch, rattlers


def draw_force_network(
    packing: Packing,
    contacts,
    path,
    *,
    view: str = "slab",
    axis: int = 2,
    slab=None,
    cmap: str = "viridis",
    title: str | None = None,
    dpi: int = 150,
) -> Path:
    """Render the force network of `packing` to an image file (PNG, or any matplotlib format
    by the suffix of `path`).

    Args:
        packing: the forcehet.Packing.
        contacts: a forcehet.Contacts (its branch vectors and rattlers are used) or a dict /
            tuple (i, j, force) (then branch vectors by minimum image, no rattlers marked).
        path: the output file; its parent directory is created.
        view: "slab" (a 2D projection) or "3d".
        axis: the slab normal, 0, 1 or 2 (x, y, z), for view="slab".
        slab: (lo, hi) in d0 along `axis`, the centres drawn; None takes a slab one large
            diameter thick (d0 = 1) through the middle of the box.
        cmap: a matplotlib colour map for F_ij.
        title: the figure title (None: N, phi and the number of contacts).
        dpi: resolution of a raster output.

    Returns:
        The path written.

    Raises:
        ValueError: an unknown view, an axis outside 0..2, or a slab with hi <= lo.
    """
    if view not in ("slab", "3d"):
        raise ValueError(f"view must be 'slab' or '3d', got {view!r}")
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2 (x, y, z), got {axis!r}")
    i, _, force, branch, rattlers = _network(packing, contacts)
    pos = wrapped_positions(packing)
    scale = float(np.mean(force)) if force.size else 1.0
    scale = scale if scale > 0 else 1.0
    norm = Normalize(0.0, float(force.max()) if force.size else 1.0)
    colours = matplotlib.colormaps[cmap](norm(force))
    widths = 0.4 + 1.6 * force / scale
    if title is None:
        title = f"N = {packing.n}, phi = {packing.phi:.4f}, {force.size} contacts"
    if view == "slab":
        from matplotlib.collections import LineCollection, PatchCollection
        from matplotlib.patches import Circle

        if slab is None:
            mid = 0.5 * packing.box[axis]
            slab = (mid - 0.5, mid + 0.5)
        lo, hi = (float(v) for v in slab)
        if not hi > lo:
            raise ValueError(f"slab must be (lo, hi) with hi > lo, got {slab!r}")
        a, b = [k for k in range(3) if k != axis]
        inside = (pos[:, axis] >= lo) & (pos[:, axis] < hi)
        fig = Figure(figsize=(5.2, 5.2 * packing.box[b] / packing.box[a] + 0.4))
        FigureCanvasAgg(fig)
        ax = fig.subplots()
        discs = [Circle((pos[k, a], pos[k, b]), packing.radii[k]) for k in np.flatnonzero(inside)]
        ax.add_collection(PatchCollection(discs, facecolor="0.9", edgecolor="0.6", lw=0.3))
        shown = inside[i]
        start = pos[i[shown]][:, [a, b]]
        end = start + branch[shown][:, [a, b]]
        ax.add_collection(
            LineCollection(np.stack([start, end], axis=1), colors=colours[shown], lw=widths[shown])
        )
        r = np.flatnonzero(inside & rattlers)
        ax.scatter(pos[r, a], pos[r, b], s=30, facecolors="none", edgecolors="red", lw=1.0)
        ax.set_xlim(0.0, packing.box[a])
        ax.set_ylim(0.0, packing.box[b])
        ax.set_aspect("equal")
        names = "xyz"
        ax.set_xlabel(f"${names[a]} / d_0$")
        ax.set_ylabel(f"${names[b]} / d_0$")
        ax.set_title(f"{title}\n{lo:.2f} <= {names[axis]} < {hi:.2f} ({r.size} rattlers: red)")
    else:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        fig = Figure(figsize=(6.0, 5.6))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(projection="3d")
        ok = ~rattlers
        ax.scatter(*pos[ok].T, s=4, c="0.6", alpha=0.3, depthshade=False)
        ax.scatter(*pos[rattlers].T, s=14, c="red", depthshade=False)
        start = pos[i]
        ax.add_collection3d(
            Line3DCollection(np.stack([start, start + branch], axis=1), colors=colours, lw=widths)
        )
        ax.set_xlim(0.0, packing.box[0])
        ax.set_ylim(0.0, packing.box[1])
        ax.set_zlim(0.0, packing.box[2])
        ax.set_box_aspect(tuple(packing.box))
        ax.set_xlabel("$x / d_0$")
        ax.set_ylabel("$y / d_0$")
        ax.set_zlabel("$z / d_0$")
        ax.set_title(f"{title} ({int(rattlers.sum())} rattlers: red)")
    mappable = ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(mappable, ax=ax, shrink=0.8, label=r"$F_{ij}$ ($k d_0$)")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path
