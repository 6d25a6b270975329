"""The radial distribution function g(r) under periodic boundaries (physics.md)."""

from __future__ import annotations

import numpy as np

from forcehet import _core
from forcehet._validate import integer, real_number
from forcehet.system.packing import Packing

#: Default bin width of g(r), units of d0.
RDF_WIDTH = 0.01
#: Default largest r, units of d0 (capped at half the shortest box length).
RDF_RMAX = 5.0
#: The most bins accepted (a histogram of 8 MB).
MAX_BINS = 1_000_000


def radial_distribution(
    packing: Packing, r_max: float | None = None, nbins: int | None = None, keep=None
) -> dict:
    """g(r) of the particles selected by `keep`, minimum image in a periodic box.

    The pair histogram (every unordered pair once, cell list) runs in the core.
    Normalisation: with M selected particles in volume V,
    g(r_b) = n_b / [M (M - 1) / (2 V) * (4 pi / 3) (r_{b+1}^3 - r_b^3)], n_b the pairs in
    bin b, so that M uniformly random points give g = 1 in expectation at every r.

    Args:
        packing: a packing periodic along x, y and z; r in units of d0.
        r_max: largest r, at most half the shortest box length L_min / 2 (the bins are
            half-open, so a pair at exactly L_min / 2, which has two nearest images, is never
            counted); default min(5, the largest multiple of the bin width below L_min / 2,
            which tools that need r_max < L / 2, such as freud, accept too).
        nbins: bins on [0, r_max), at most MAX_BINS; default r_max / 0.01 (capped there).
        keep: (N,) bool mask of the particles to include (e.g. ~rattlers); default all.

    Returns:
        dict: "r_edges" (nbins + 1,), "r_centres" (nbins,), "g_r" (nbins,),
        "pair_counts" (nbins,) int64, "n_used" M, "rdf_density" M / V.
    """
    if not all(packing.periodic):
        raise ValueError("packing: g(r) needs a box periodic along x, y and z")
    half = 0.5 * float(np.min(packing.box))
    if r_max is None:
        r_max = min(RDF_RMAX, RDF_WIDTH * (np.ceil(half / RDF_WIDTH) - 1.0))
        if r_max <= 0.0:
            r_max = 0.5 * half
    else:
        r_max = real_number(r_max, "r_max", low=0.0, high=half, low_open=True)
    nbins = (
        min(MAX_BINS, max(1, round(r_max / RDF_WIDTH)))
        if nbins is None
        else integer(nbins, "nbins", low=1, high=MAX_BINS)
    )
    if keep is None:
        keep = np.ones(packing.n, dtype=bool)
    keep = np.asarray(keep)
    if keep.shape != (packing.n,) or keep.dtype != bool:
        raise ValueError(
            f"keep must be a bool mask of shape ({packing.n},), got {keep.dtype} {keep.shape}"
        )
    keep = np.ascontiguousarray(keep)
    counts = _core.pair_distance_histogram(
        packing.positions, keep, packing.box, packing.periodic, r_max, nbins
    )
    m = int(keep.sum())
    edges = np.linspace(0.0, r_max, nbins + 1)
    shell = 4.0 * np.pi / 3.0 * (edges[1:] ** 3 - edges[:-1] ** 3)
    ideal = m * (m - 1) / (2.0 * packing.volume) * shell
    return {
        "r_edges": edges,
        "r_centres": 0.5 * (edges[1:] + edges[:-1]),
        "g_r": counts / ideal if m > 1 else np.zeros(nbins),
        "pair_counts": counts,
        "n_used": m,
        "rdf_density": m / packing.volume,
    }
