"""The three-particle contact angle distribution P(theta) (physics.md, "Observables")."""

from __future__ import annotations

import numpy as np

from forcehet import _core
from forcehet._validate import integer
from forcehet.analysis._common import as_contacts

#: Default bins on [0, 180] degrees: odd and not a multiple of 3, so that the fcc angles
#: 60, 90 and 120 never fall on a bin edge (90 sits at a bin centre); width 1.03 degrees.
THETA_BINS = 175
#: The most bins accepted (a histogram of 8 MB).
MAX_BINS = 1_000_000


def contact_angles(obj, contacts=None, nbins: int = THETA_BINS) -> dict:
    """P(theta): the angles jik between pairs of contacts (j, k) of every non-rattler i.

    The loop over particles and pairs of contacts runs in the core (one call). Only backbone
    contacts (both ends non-rattlers) enter.

    Args:
        obj: a Packing or its Contacts.
        contacts: the Contacts of obj when already computed.
        nbins: bins of width 180 / nbins degrees on [0, 180]; theta = 180 is in the last.

    Returns:
        dict: "theta_edges" (nbins + 1,) degrees; "theta_centres" (nbins,) degrees;
        "theta_counts" (nbins,) int64 pair counts; "theta_density" (nbins,) in 1/degree,
        normalised to unit area, sum(density) * width = 1 (zeros if there is no pair);
        "n_angle_pairs": the number of pairs, sum_i z_i (z_i - 1) / 2.
    """
    nbins = integer(nbins, "nbins", low=1, high=MAX_BINS)
    c = as_contacts(obj, contacts)
    keep = np.ascontiguousarray(~np.asarray(c.rattlers, dtype=bool))
    counts = _core.contact_angle_histogram(
        np.ascontiguousarray(c.i, dtype=np.int64),
        np.ascontiguousarray(c.j, dtype=np.int64),
        np.ascontiguousarray(c.normal, dtype=np.float64).reshape(-1, 3),
        keep,
        nbins,
    )
    edges = np.linspace(0.0, 180.0, nbins + 1)
    width = 180.0 / nbins
    total = int(counts.sum())
    return {
        "theta_edges": edges,
        "theta_centres": 0.5 * (edges[1:] + edges[:-1]),
        "theta_counts": counts,
        "theta_density": counts / (total * width) if total else np.zeros(nbins),
        "n_angle_pairs": total,
    }
