"""Per-particle stress and pressure, and the coarse-grained stress map of the study's Fig. 4.

Per-particle stress (physics.md): sigma_i = (1 / 2 v_i) sum_j F_ij n_ij (x) r_ij over the
backbone contacts of i (rattlers and their contacts removed), with v_i = V / N, the
particle's share of the box (N counts every particle, rattlers included), so that
sum_i v_i sigma_i is the backbone's part of the virial. Units k / d0, positive in
compression. The pressure of particle i is p_i = trace(sigma_i) / 3.
"""

from __future__ import annotations

import numpy as np

from forcehet import _core
from forcehet._validate import integer, is_pair, real_number
from forcehet.analysis._common import as_contacts
from forcehet.system.evaluation import fcc_pressure


def particle_stress(packing, contacts=None, volume=None) -> np.ndarray:
    """(N, 3, 3) per-particle stress tensors over backbone contacts (module docstring).

    Args:
        packing: the Packing.
        contacts: its Contacts when already computed.
        volume: (N,) particle volumes v_i (d0^3); default V / N for every particle.

    Returns:
        (N, 3, 3) float64, k / d0; zero for rattlers.
    """
    c = as_contacts(packing, contacts)
    v = (
        np.full(packing.n, packing.volume / packing.n)
        if volume is None
        else np.ascontiguousarray(volume, dtype=np.float64)
    )
    if v.shape != (packing.n,):
        raise ValueError(f"volume must have shape ({packing.n},), got {v.shape}")
    return _core.particle_stress(
        np.ascontiguousarray(c.i, dtype=np.int64),
        np.ascontiguousarray(c.j, dtype=np.int64),
        np.ascontiguousarray(c.force, dtype=np.float64),
        np.ascontiguousarray(c.branch, dtype=np.float64).reshape(-1, 3),
        np.ascontiguousarray(c.backbone, dtype=bool),
        v,
    )


def particle_pressure(packing, contacts=None, volume=None) -> np.ndarray:
    """(N,) per-particle pressure p_i = trace(sigma_i) / 3 (k / d0); 0 for rattlers."""
    s = particle_stress(packing, contacts, volume)
    return np.trace(s, axis1=1, axis2=2) / 3.0


def stress_map(
    packings, axis: int = 2, grid: tuple = (16, 16), p_reference: float | None = None, contacts=None
) -> dict:
    """The Fig. 4 map: (p(x) - p_ref) / p_ref on a 2D grid, averaged over realisations.

    For each packing, the plane perpendicular to `axis` is cut into grid[0] x grid[1]
    columns running through the whole box along `axis`; the local pressure of a column is
    p_col = sum_{i in column} v_i p_i / V_col (the stress density, so that a vacancy lowers
    it), with p_i and v_i = V / N from particle_pressure. The relative maps are averaged
    over the packings, which must share the grid (box sizes may differ: each is binned in
    its own box, positions wrapped).

    Args:
        packings: a Packing or a sequence of packings (the realisations).
        axis: the direction averaged through (0, 1, 2); the map's axes are the other two in
            increasing order.
        grid: (n_a, n_b) columns along those two axes.
        p_reference: the reference pressure; default fcc_pressure(phi, diameter=d) of the
            first packing, d its largest diameter (the crystal of its spheres at the same phi;
            for phi at or below the fcc's contact value this is zero, and p_reference must
            be given).
        contacts: optional sequence of their Contacts.

    Returns:
        dict: "map" (n_a, n_b) mean of (p_col - p_ref) / p_ref over realisations;
        "map_err" (n_a, n_b) its standard error (0 for one realisation); "p_reference";
        "n_realisations"; "axis"; "grid" (2,).
    """
    from forcehet.system.packing import Packing

    if isinstance(packings, Packing):
        packings = [packings]
    packings = list(packings)
    if not packings:
        raise ValueError("packings: need at least one packing")
    for p in packings:
        if not isinstance(p, Packing):
            raise TypeError(f"packings must hold forcehet.Packing objects, got {type(p).__name__}")
    axis = integer(axis, "axis", low=0, high=2)
    if not is_pair(grid):
        raise ValueError(f"grid must be two integers, got {grid!r}")
    na, nb = (integer(g, "grid", low=1) for g in grid)
    cs = [None] * len(packings) if contacts is None else list(contacts)
    if len(cs) != len(packings):
        raise ValueError("contacts: need one Contacts per packing")
    if p_reference is None:
        first = packings[0]
        if not 0.0 < first.phi < 1.0:
            raise ValueError(
                f"packings: the first packing's phi = {first.phi:.6g} lies outside (0, 1), "
                "where the fcc crystal has no pressure to refer to; give p_reference"
            )
        p_reference = fcc_pressure(first.phi, diameter=2.0 * float(first.radii.max()))
        if p_reference <= 0.0:
            raise ValueError(
                f"packings: the fcc crystal at the first packing's phi = {first.phi:.6g} has "
                "no contacts and no pressure to refer to; give p_reference"
            )
    p_reference = real_number(p_reference, "p_reference", low=0.0, low_open=True)
    others = [a for a in range(3) if a != axis]
    maps = []
    for p, c in zip(packings, cs):
        pp = particle_pressure(p, c)
        frac = np.mod(p.positions[:, others] / p.box[others], 1.0)
        ia = np.minimum((frac[:, 0] * na).astype(np.int64), na - 1)
        ib = np.minimum((frac[:, 1] * nb).astype(np.int64), nb - 1)
        column = np.bincount(ia * nb + ib, weights=pp, minlength=na * nb).reshape(na, nb)
        v_particle, v_column = p.volume / p.n, p.volume / (na * nb)
        maps.append((column * v_particle / v_column - p_reference) / p_reference)
    maps = np.array(maps)
    err = maps.std(axis=0, ddof=1) / np.sqrt(len(maps)) if len(maps) > 1 else np.zeros((na, nb))
    return {
        "map": maps.mean(axis=0),
        "map_err": err,
        "p_reference": p_reference,
        "n_realisations": len(maps),
        "axis": axis,
        "grid": np.array([na, nb]),
    }
