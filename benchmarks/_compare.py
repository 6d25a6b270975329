"""Comparisons shared by the benchmarks: whether two relaxations of one start end in the
same minimum."""

from __future__ import annotations

import numpy as np

from forcehet.system.contact_network import contacts


def same_minimum(a, b) -> dict:
    """How far packing b lies from packing a off the rattlers.

    A rattler has no restoring force and stops wherever a relaxation leaves it, so the
    minimum is compared over the backbone: the largest displacement (d0, minimum image along
    the periodic axes) of a particle that is a rattler in neither packing, whether the
    rattlers are the same, whether the backbone contacts are, and the rattlers' largest
    displacement.
    """
    ca, cb = contacts(a), contacts(b)
    d = b.positions - a.positions
    periodic = np.asarray(a.periodic, dtype=bool)
    d[:, periodic] -= np.round(d[:, periodic] / a.box[periodic]) * a.box[periodic]
    backbone = ~(ca.rattlers | cb.rattlers)

    def pairs(c):
        keep = c.backbone
        return set(zip(c.i[keep].tolist(), c.j[keep].tolist(), strict=True))

    return {
        "rattlers": int(ca.n_rattlers),
        "same_rattlers": bool(np.array_equal(ca.rattlers, cb.rattlers)),
        "same_backbone_contacts": pairs(ca) == pairs(cb),
        "backbone_max_displacement": float(np.abs(d[backbone]).max()),
        "rattler_max_displacement": float(np.abs(d[~backbone]).max()) if (~backbone).any() else 0.0,
    }
