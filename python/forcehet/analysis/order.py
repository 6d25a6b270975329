"""Order parameters: is a configuration crystalline or amorphous (physics.md, "Observables")?

Four measures, each with a stated definition:

- Collinear fraction: over every non-rattler i and every pair (j, k) of its backbone
  contacts (the pairs of P(theta)), the fraction with angle jik >= COLLINEAR_DEGREES = 175
  degrees (cos theta <= cos 175 deg). fcc: 6 of the 66 pairs of 12 contacts, 1/11 = 0.0909.
  It is counted from the contact normals, not from the last bin of P(theta), whose width
  (1.03 degrees) undercounts once the angles broaden.
- Steinhardt bond order q6 (per particle) and Q6 (global): the bonds of a particle are its
  neighbours, the pairs with r < NEIGHBOUR_CUTOFF d_ij (1.2: between the first fcc shell at
  ~1 and the second at ~1.41), both ends non-rattlers. q_6m(i) = (1/n_b) sum_b Y_6m(r_b),
  q6(i) = sqrt(4 pi / 13 sum_m |q_6m(i)|^2); Q6 the same with q_6m averaged over every bond
  of the configuration. Perfect fcc: q6 = Q6 = 0.5745 (hcp 0.4848); random directions give
  q6 ~ 1 / sqrt(n_b) and Q6 ~ 1 / sqrt(number of bonds).
- Crystal-like fraction (ten Wolde, Ruiz-Montero and Frenkel's solid bonds): a bond ij is
  ordered when the normalised correlation Re sum_m q_6m(i) q_6m(j)* / (|q_6(i)| |q_6(j)|)
  exceeds SOLID_BOND = 0.7; a particle is crystal-like when at least SOLID_NEIGHBOURS = 7 of
  its bonds are ordered. The crystal-like fraction is their share of the non-rattlers
  (1 for fcc, and for hcp: this measure does not tell the two close packings apart).
- Bragg amplitude (fcc_order): the mean |(1/N) sum_i exp(i G . x_i)| over the fcc reciprocal
  vectors of the conventional cell of the box; 1 for the perfect crystal aligned with the
  box, O(1 / sqrt(N)) for a liquid.

The classifier ``ordered(obs)`` calls a configuration ordered when its crystal-like fraction
is at least ORDERED_FRACTION = 0.5.

Loops over particles and bonds are vectorised: the bond-order sums in chunks of CHUNK * 8
bonds, the collinear pairs over the particles with the same number of bonds at a time, in
blocks of at most BOND_PAIRS_BUDGET pairs, so that N = 256,000 runs in seconds and memory
stays bounded whatever the contact numbers.
"""

from __future__ import annotations

import numpy as np

from forcehet import _core
from forcehet._validate import integer, real_number
from forcehet.analysis._common import as_contacts
from forcehet.system.lattice import cell_counts
from forcehet.system.packing import Packing

#: Threshold angle of a collinear pair of contacts (degrees).
COLLINEAR_DEGREES = 175.0
#: Neighbours of the bond order: pairs with r < NEIGHBOUR_CUTOFF * d_ij.
NEIGHBOUR_CUTOFF = 1.2
#: A bond is ordered (solid-like) when its normalised q6 correlation exceeds this.
SOLID_BOND = 0.7
#: A particle is crystal-like with at least this many ordered bonds.
SOLID_NEIGHBOURS = 7
#: A configuration is ordered when at least this fraction of its non-rattlers is crystal-like.
ORDERED_FRACTION = 0.5
#: The exact q6 of every particle of the perfect fcc crystal (12 neighbours).
Q6_FCC = 0.5745242597140698
#: The bond-order sums take CHUNK * 8 bonds at a time.
CHUNK = 16384
#: Bond pairs (cosines) held at once by collinear_fraction: 32 MB of float64.
BOND_PAIRS_BUDGET = 2**22

_L = 6


def _bonds_by_owner(i, j, normal, n: int):
    """Every bond listed under both ends, grouped by the particle that owns it: the unit
    vectors (2B, 3), the first row of each particle's bonds (N,) and their counts (N,)."""
    owner = np.concatenate([i, j])
    vec = np.concatenate([normal, -normal])
    order = np.argsort(owner, kind="stable")
    counts = np.bincount(owner, minlength=n)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    return vec[order], start, counts


def _collinear_pairs(vec: np.ndarray, first: np.ndarray, k: int, cos_t: float) -> int:
    """Pairs (a < b) among each of the particles' k bonds, the rows first[p] .. first[p] + k
    of vec, whose cosine is at most cos_t; in blocks of at most BOND_PAIRS_BUDGET pairs."""
    hits = 0
    rows = max(1, BOND_PAIRS_BUDGET // k)
    per_block = max(1, BOND_PAIRS_BUDGET // (k * k))
    for s in range(0, first.size, per_block):
        tb = vec[first[s : s + per_block, None] + np.arange(k)]  # (m, k, 3)
        for a0 in range(0, k, rows):  # rows of the (k, k) cosines: one block unless k is vast
            a1 = min(k, a0 + rows)
            cos = np.einsum("pai,pbi->pab", tb[:, a0:a1], tb)
            above = np.arange(a0, a1)[:, None] < np.arange(k)[None, :]
            hits += int(np.count_nonzero((cos <= cos_t) & above))
    return hits


def collinear_fraction(obj, contacts=None, threshold_degrees: float = COLLINEAR_DEGREES) -> dict:
    """The fraction of pairs of backbone contacts at a non-rattler with angle >= threshold.

    Args:
        obj: a Packing or its Contacts; contacts: its Contacts when already computed.
        threshold_degrees: the collinearity threshold in (90, 180] degrees.

    Returns:
        dict: "collinear_fraction" (pairs with theta >= threshold over all pairs, the
        normalisation of P(theta); 0 if there is no pair), "n_collinear", "n_angle_pairs",
        "collinear_threshold" (degrees).
    """
    t = real_number(threshold_degrees, "threshold_degrees", low=90.0, high=180.0, low_open=True)
    c = as_contacts(obj, contacts)
    b = np.asarray(c.backbone, dtype=bool)
    normal = np.asarray(c.normal, dtype=np.float64).reshape(-1, 3)[b]
    vec, start, counts = _bonds_by_owner(np.asarray(c.i)[b], np.asarray(c.j)[b], normal, c.n)
    # cos(180 deg) = -1 exactly; a tolerance keeps theta = threshold on the collinear side.
    cos_t = np.cos(np.radians(t)) + 1e-12
    # The particles with k bonds at a time, so that no particle's table is padded to another's
    # length (one big sphere among small ones would make every table its size).
    hits = sum(
        _collinear_pairs(vec, start[counts == k], int(k), cos_t)
        for k in np.unique(counts)
        if k >= 2
    )
    pairs = int(np.sum(counts * (counts - 1) // 2))
    return {
        "collinear_fraction": hits / pairs if pairs else 0.0,
        "n_collinear": hits,
        "n_angle_pairs": pairs,
        "collinear_threshold": t,
    }


def neighbours(packing: Packing, cutoff: float = NEIGHBOUR_CUTOFF) -> dict:
    """Every pair (and periodic image) with centre distance r < cutoff * d_ij.

    Returns dict: "i", "j" (int64, (B,)), "normal" (B, 3) unit vectors from i to j, "r" (B,).
    """
    cutoff = real_number(cutoff, "cutoff", low=1.0, high=2.0)
    if not isinstance(packing, Packing):
        raise ValueError(f"packing must be a forcehet.Packing, got {type(packing).__name__}")
    # The pairs within cutoff * d_ij are the contacts of the same centres with radii scaled
    # by cutoff (one core call, minimum image and small boxes handled there).
    c = _core.contacts(
        packing.positions,
        packing.radii * cutoff,
        packing.box,
        packing.periodic,
        "harmonic",
        1.0,
    )
    return {
        "i": np.asarray(c["i"], dtype=np.int64),
        "j": np.asarray(c["j"], dtype=np.int64),
        "normal": np.asarray(c["normal"], dtype=np.float64).reshape(-1, 3),
        "r": np.asarray(c["distance"], dtype=np.float64),
    }


def _ylm(normal: np.ndarray) -> np.ndarray:
    """Y_6m of unit vectors (B, 3): (B, 13) complex, m = -6..6."""
    from scipy.special import sph_harm_y

    polar = np.arccos(np.clip(normal[:, 2], -1.0, 1.0))
    azimuth = np.arctan2(normal[:, 1], normal[:, 0])
    m = np.arange(-_L, _L + 1)
    return sph_harm_y(_L, m[None, :], polar[:, None], azimuth[:, None])


def bond_order(
    packing: Packing,
    contacts=None,
    *,
    cutoff: float = NEIGHBOUR_CUTOFF,
    solid_bond: float = SOLID_BOND,
    solid_neighbours: int = SOLID_NEIGHBOURS,
) -> dict:
    """Steinhardt q6 per particle, the global Q6 and the crystal-like fraction (module doc).

    Args:
        packing: the Packing; contacts: its Contacts (for the rattlers) when computed.
        cutoff: neighbours are pairs with r < cutoff * d_ij.
        solid_bond: threshold of the normalised q6 bond correlation, in (0, 1).
        solid_neighbours: ordered bonds a crystal-like particle needs (>= 1).

    Returns:
        dict: "q6" (N,) per particle (0 for rattlers and particles without neighbours),
        "q6_mean" mean q6 over non-rattlers with neighbours, "q6_global" Q6, "solid_bonds"
        (N,) int64 ordered bonds per particle, "crystalline" (N,) bool,
        "crystalline_fraction" over non-rattlers, "n_neighbours_mean".
    """
    solid_bond = real_number(solid_bond, "solid_bond", low=0.0, high=1.0, low_open=True)
    solid_neighbours = integer(solid_neighbours, "solid_neighbours", low=1)
    c = as_contacts(packing, contacts)
    rattlers = np.asarray(c.rattlers, dtype=bool)
    nb = neighbours(packing, cutoff)
    keep = ~(rattlers[nb["i"]] | rattlers[nb["j"]])
    i, j, normal = nb["i"][keep], nb["j"][keep], nb["normal"][keep]
    n = packing.n
    qlm = np.zeros((n, 2 * _L + 1), dtype=np.complex128)
    total = np.zeros(2 * _L + 1, dtype=np.complex128)
    step = CHUNK * 8
    for s in range(0, i.size, step):
        y = _ylm(normal[s : s + step])
        # Y_lm(-r) = (-1)^l Y_lm(r) = Y_lm(r) for l = 6: both ends get the same harmonics.
        np.add.at(qlm, i[s : s + step], y)
        np.add.at(qlm, j[s : s + step], y)
        total += 2.0 * y.sum(axis=0)
    nbond = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    has = nbond > 0
    qlm[has] /= nbond[has, None]
    norm = np.sqrt(np.sum(np.abs(qlm) ** 2, axis=1))
    q6 = np.sqrt(4.0 * np.pi / (2 * _L + 1)) * norm
    counted = has & ~rattlers
    q6_global = (
        float(np.sqrt(4.0 * np.pi / (2 * _L + 1) * np.sum(np.abs(total / (2 * i.size)) ** 2)))
        if i.size
        else 0.0
    )
    solid = np.zeros(n, dtype=np.int64)
    for s in range(0, i.size, step):
        a, b = i[s : s + step], j[s : s + step]
        corr = np.real(np.sum(qlm[a] * np.conj(qlm[b]), axis=1))
        den = norm[a] * norm[b]
        ok = (den > 0) & (corr > solid_bond * den)
        solid += np.bincount(a[ok], minlength=n) + np.bincount(b[ok], minlength=n)
    crystalline = (solid >= solid_neighbours) & ~rattlers
    n_nr = int(np.count_nonzero(~rattlers))
    return {
        "q6": np.where(counted, q6, 0.0),
        "q6_mean": float(q6[counted].mean()) if np.any(counted) else 0.0,
        "q6_global": q6_global,
        "solid_bonds": solid,
        "crystalline": crystalline,
        "crystalline_fraction": float(np.count_nonzero(crystalline) / n_nr) if n_nr else 0.0,
        "n_neighbours_mean": float(nbond[~rattlers].mean()) if n_nr else 0.0,
    }


def fcc_order(packing: Packing, cells) -> float:
    """The fcc Bragg amplitude: mean over the reciprocal vectors G = (2 pi / a)(+-1, +-1, +-1)
    (four) and (2 pi / a)(2, 0, 0) (three) of |(1/N) sum_i exp(i G . x_i)|, with a = box / cells
    the conventional cubic cell (d0). 1 for the perfect crystal aligned with the box, reduced
    by a Debye-Waller factor when hot, O(1 / sqrt(N)) for a liquid.

    Args:
        packing: the Packing; cells: conventional fcc cells along each axis (int or 3 ints).
    """
    if not isinstance(packing, Packing):
        raise ValueError(f"packing must be a forcehet.Packing, got {type(packing).__name__}")
    cell = packing.box / np.asarray(cell_counts(cells), dtype=float)
    g = np.array([[1, 1, 1], [1, 1, -1], [1, -1, 1], [-1, 1, 1], [2, 0, 0], [0, 2, 0], [0, 0, 2]])
    q = 2.0 * np.pi * g / cell[None, :]
    amp = np.zeros(len(q), dtype=np.complex128)
    for s in range(0, packing.n, 8192):  # chunks keep the (n, 7) work array small
        amp = amp + np.exp(1j * packing.positions[s : s + 8192] @ q.T).sum(axis=0)
    return float(np.mean(np.abs(amp)) / packing.n)


def lattice_cells(packing: Packing, contacts=None) -> int | None:
    """The fcc cells per side a cubic periodic box holds, from the median contact distance
    (the cubic cell is sqrt(2) times the nearest-neighbour distance); None when the box is not
    cubic and periodic or there are no contacts. For packings made from an fcc crystal by
    removing or resizing particles and compressing affinely (protocols i and ii), the cell
    shrinks with the box and this recovers the crystal's cells."""
    box = np.asarray(packing.box, dtype=float)
    if not all(packing.periodic) or not np.allclose(box, box[0], rtol=1e-9):
        return None
    c = as_contacts(packing, contacts)
    if c.size == 0:
        return None
    cells = round(box[0] / (np.sqrt(2.0) * float(np.median(c.distance))))
    return cells if cells >= 1 else None


def order_parameters(packing: Packing, contacts=None) -> dict:
    """Every order parameter of one configuration, as plain values (for analysis.observe).

    Returns dict: "collinear_fraction", "collinear_threshold" (degrees), "q6" (N,),
    "q6_mean", "q6_global", "crystalline_fraction", "n_neighbours_mean", "fcc_bragg" (the
    Bragg amplitude for the cells lattice_cells finds, NaN when it finds none) and
    "ordered" (1 or 0, the classifier ``ordered``).
    """
    c = as_contacts(packing, contacts)
    col = collinear_fraction(c)
    bo = bond_order(packing, c)
    cells = lattice_cells(packing, c)
    out = {
        "collinear_fraction": col["collinear_fraction"],
        "collinear_threshold": col["collinear_threshold"],
        "q6": bo["q6"],
        "q6_mean": bo["q6_mean"],
        "q6_global": bo["q6_global"],
        "crystalline_fraction": bo["crystalline_fraction"],
        "n_neighbours_mean": bo["n_neighbours_mean"],
        "fcc_bragg": fcc_order(packing, cells) if cells else float("nan"),
    }
    out["ordered"] = int(ordered(out))
    return out


def ordered(obs) -> bool:
    """Whether a configuration is ordered: crystal-like fraction >= ORDERED_FRACTION.

    Args:
        obs: a dict with "crystalline_fraction" (analysis.observe's output, a store
            record's observables); KeyError names the key when it is missing.
    """
    if "crystalline_fraction" not in obs:
        raise KeyError("ordered(obs) needs obs['crystalline_fraction'] (analysis.order)")
    return bool(float(obs["crystalline_fraction"]) >= ORDERED_FRACTION)
