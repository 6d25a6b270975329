"""An interactive 3D view of a packing and its force network for Jupyter (k3d).

Particles are spheres of their true diameter (positions wrapped into the box along periodic
axes); each contact is a segment from particle i along its branch vector r_ij (so a contact
across a periodic boundary is drawn from i towards j's image), coloured by its force F_ij.
Rattlers are drawn in grey.
"""

from __future__ import annotations

import numpy as np

from forcehet.system.contact_network import contact_segments, wrapped_positions
from forcehet.system.packing import Packing


def widget(packing: Packing, contacts=None, *, rattlers=None, colormap=None, height=512):
    """A k3d plot (an ipywidget: display it as a notebook cell's value) of the packing and,
    with contacts, its force network.

    Args:
        packing: the forcehet.Packing.
        contacts: a forcehet.Contacts (or dict/tuple i, j, force), or None for particles only.
        rattlers: (N,) bool to draw grey; None takes contacts.rattlers when present.
        colormap: a k3d colour map (default k3d.colormaps.matplotlib_color_maps.Viridis).
        height: the widget height in pixels.

    Returns:
        k3d.plot.Plot with a points object (the particles) and, with contacts, a lines
        object (segments coloured by F_ij).
    """
    import k3d

    if colormap is None:
        colormap = k3d.colormaps.matplotlib_color_maps.Viridis
    if rattlers is None:
        rattlers = getattr(contacts, "rattlers", None)
    rattlers = np.zeros(packing.n, bool) if rattlers is None else np.asarray(rattlers, bool)
    if rattlers.shape != (packing.n,):
        raise ValueError(f"rattlers must have shape ({packing.n},), got {rattlers.shape}")
    plot = k3d.plot(height=int(height), grid_visible=False)
    colors = np.where(rattlers, 0xB0B0B0, 0x4F81BD).astype(np.uint32)
    plot += k3d.points(
        wrapped_positions(packing).astype(np.float32),
        point_sizes=packing.diameters.astype(np.float32),
        colors=colors,
        shader="3d",
        opacity=0.35 if contacts is not None else 1.0,
        name="particles",
    )
    if contacts is not None:
        start, end, force = contact_segments(packing, contacts)
        c = force.size
        vertices = np.empty((2 * c, 3), dtype=np.float32)
        vertices[0::2], vertices[1::2] = start, end
        indices = np.arange(2 * c, dtype=np.uint32).reshape(c, 2)
        attribute = np.repeat(force, 2).astype(np.float32)
        top = float(force.max()) if c else 1.0
        plot += k3d.lines(
            vertices,
            indices,
            indices_type="segment",
            attribute=attribute,
            color_map=colormap,
            color_range=[0.0, top],
            shader="mesh",
            width=0.08,
            name="contacts (F_ij)",
        )
    return plot
