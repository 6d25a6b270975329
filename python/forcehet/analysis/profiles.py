"""Depth profiles of packings on a base (protocol iii): packing fraction phi(z) from exact
sphere-slab volumes, and the normal stress sigma_zz(z) by the method of planes."""

from __future__ import annotations

import numpy as np

from forcehet._validate import real_number
from forcehet.system.contact_network import contacts
from forcehet.system.model import Model
from forcehet.system.packing import Packing


def _volume_below(z: np.ndarray, zc: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Volume of each sphere (centre zc, radius r) below the planes z: shape (len(zc), len(z))."""
    t = np.clip(z[None, :] - zc[:, None], -r[:, None], r[:, None])
    rr = r[:, None]
    return np.pi * (rr * rr * (t + rr) - (t**3 + rr**3) / 3.0)


def volume_between(p: Packing, z_lo: float, z_hi: float) -> float:
    """Total sphere volume between the planes z_lo < z_hi (exact caps)."""
    v = _volume_below(np.array([z_lo, z_hi]), p.positions[:, 2], p.radii)
    return float(np.sum(v[:, 1] - v[:, 0]))


def phi_profile(p: Packing, base_z: float = 0.0, bin_width: float = 0.5, top=None) -> tuple:
    """Packing fraction in slabs of width bin_width from base_z up to top.

    Returns:
        (centres, phi): slab centres (M,) and phi in each (M,), phi = sphere volume in the
        slab / (L_x L_y bin_width).
    """
    bin_width = real_number(bin_width, "bin_width", low=0.0, low_open=True)
    top = float(np.max(p.positions[:, 2] + p.radii)) if top is None else float(top)
    edges = base_z + bin_width * np.arange(int(np.ceil((top - base_z) / bin_width)) + 1)
    area = p.box[0] * p.box[1]
    v = np.zeros(edges.size)
    for s in range(0, p.n, 4096):  # chunks keep the (n, M) work array small
        v += _volume_below(edges, p.positions[s : s + 4096, 2], p.radii[s : s + 4096]).sum(axis=0)
    return 0.5 * (edges[1:] + edges[:-1]), np.diff(v) / (area * bin_width)


def normal_stress_profile(p: Packing, z, model: Model | None = None) -> np.ndarray:
    """sigma_zz(z) by the method of planes: the z-force that the contacts crossing each plane
    z transmit to the particles above it, per unit area (k / d0). Under gravity and static,
    it equals the weight above the plane per area."""
    z = np.atleast_1d(np.asarray(z, dtype=float))
    c = contacts(p, model)
    zi = p.positions[c.i, 2]
    zj = zi + c.branch[:, 2]
    lo, hi = np.minimum(zi, zj), np.maximum(zi, zj)
    fz = c.force * np.abs(c.normal[:, 2])
    order = np.argsort(z)
    zs = z[order]
    # A contact adds fz to every plane with lo < z < hi: difference array over sorted planes.
    start = np.searchsorted(zs, lo, side="right")
    stop = np.searchsorted(zs, hi, side="left")
    acc = np.zeros(zs.size + 1)
    np.add.at(acc, start, fz)
    np.add.at(acc, stop, -fz)
    out = np.empty(zs.size)
    out[order] = np.cumsum(acc)[:-1]
    return out / (p.box[0] * p.box[1])
