"""Numbering particles in space order, so that particles near each other in space are near
each other in memory.

Why it matters: the force loop runs over the pairs row by row in particle order, so the
partners of consecutive rows are found in the cache only when their indices are close; and
on several threads the rows are cut into contiguous spans of indices, one per thread, which
can add their own forces at once only when few partners lie in another span (the list's
span plan, cpp/src/neighbors.cpp). Centres drawn uniformly at random have neither property:
their indices say nothing of where they are. Numbered cell by cell, in slabs along z, the
spans become slabs and only the forces across a slab's faces wait.
"""

from __future__ import annotations

import numpy as np

#: Cells per side of the ordering grid at most: MAX_CELLS^3 = 2^60 keys fit an int64.
MAX_CELLS = 2**20


def space_order(positions: np.ndarray, radii: np.ndarray, box: np.ndarray) -> np.ndarray:
    """The centres renumbered in cell order within each set of particles of equal radius.

    The box is cut into cells at least one largest diameter wide; cells are numbered x
    fastest, then y, then z, and the particles of one radius take their centres in that cell
    order (within a cell in their given order). Radii stay where they are, so particle i keeps
    its radius and only the centres trade places among particles of the same radius: the
    packing is the same set of spheres, numbered otherwise, and every quantity that does not
    depend on the numbering (the contacts and their forces, P(f), g(r); energy and stress up to
    the order of their sums) is unchanged.

    Args:
        positions: (N, 3) centres, float64, inside [0, box) along each axis.
        radii: (N,) radii > 0.
        box: (3,) box sides > 0.

    Returns:
        (N, 3) float64: the same centres, renumbered.
    """
    positions = np.asarray(positions, dtype=float)
    radii = np.asarray(radii, dtype=float)
    box = np.asarray(box, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != 3 or radii.shape != positions.shape[:1]:
        raise ValueError(
            f"positions must be (N, 3) and radii (N,), got {positions.shape} and {radii.shape}"
        )
    if box.shape != (3,) or not np.all(np.isfinite(box) & (box > 0)):
        raise ValueError(f"box must be three finite sides > 0, got {box!r}")
    if positions.shape[0] == 0:
        return positions.copy()
    # Cells of about one diameter, at most MAX_CELLS per side so that the cell key fits an
    # int64 in a box far larger than its spheres (the order is then by coarser cells).
    cells = np.clip(np.floor(box / (2.0 * radii.max())), 1, MAX_CELLS).astype(np.int64)
    c = np.clip(np.floor(positions / box * cells).astype(np.int64), 0, cells - 1)
    key = (c[:, 2] * cells[1] + c[:, 1]) * cells[0] + c[:, 0]
    radius_class = np.unique(radii, return_inverse=True)[1]
    # Both orders group the particles by radius, the classes in the same order and of the same
    # sizes: the first by index, the second by cell, so each class's slots (ascending indices)
    # receive its centres in cell order.
    slots = np.argsort(radius_class, kind="stable")
    by_cell = np.lexsort((key, radius_class))
    out = np.empty_like(positions)
    out[slots] = positions[by_cell]
    return out
