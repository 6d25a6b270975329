"""To and from an MDAnalysis Universe.

Precision: MDAnalysis holds coordinates and box dimensions in float32 (its Timestep and
MemoryReader cast to float32, whatever is given), so positions and box read back from a
Universe are the float32 roundings of the packing's (exactly: float64(float32(x))). Radii are
a float64 topology attribute and come back bitwise. Contacts become the ``bonds`` topology
attribute; each bond's ``order`` holds its force F_ij (a float64, bitwise). MDAnalysis sorts
bonds by (i, j) with i <= j and keeps one bond per pair, so a pair touching through two
periodic images (a box smaller than two diameters) cannot be represented: that raises.
"""

from __future__ import annotations

import numpy as np

from forcehet.system.contact_network import contact_arrays
from forcehet.system.packing import Packing


def _mda():
    import MDAnalysis

    return MDAnalysis


def to_universe(packing: Packing, contacts=None):
    """An MDAnalysis Universe of the packing: one atom per particle (name "P", type by
    radius), positions, dimensions [Lx, Ly, Lz, 90, 90, 90], radii; contacts as bonds
    whose order is the contact force.

    Args:
        packing: the forcehet.Packing.
        contacts: a forcehet.Contacts, a dict with i, j, force, a tuple, or None.

    Raises:
        ValueError: two contacts between the same pair (periodic images).
    """
    from MDAnalysis.coordinates.memory import MemoryReader

    mda = _mda()
    n = packing.n
    u = mda.Universe.empty(n, n_residues=1, atom_resindex=np.zeros(n, dtype=int), trajectory=False)
    u.load_new(
        packing.positions[np.newaxis].copy(),
        format=MemoryReader,
        dimensions=np.r_[packing.box, 90.0, 90.0, 90.0],
    )
    u.add_TopologyAttr("radii", packing.radii.copy())
    u.add_TopologyAttr("names", np.full(n, "P", dtype=object))
    u.add_TopologyAttr("types", _types_by_radius(packing.radii).astype(str).astype(object))
    c = contact_arrays(contacts, n)
    if c is not None:
        lo, hi = np.minimum(c["i"], c["j"]), np.maximum(c["i"], c["j"])
        pairs = np.stack([lo, hi], axis=1)
        if len(np.unique(pairs, axis=0)) != len(pairs):
            raise ValueError(
                "contacts: a pair touches through two periodic images; MDAnalysis bonds hold one "
                "bond per pair (use a box larger than two diameters)"
            )
        from MDAnalysis.core.topologyattrs import Bonds

        u.add_TopologyAttr(Bonds([tuple(p) for p in pairs.tolist()], order=c["force"].tolist()))
    return u


def _types_by_radius(radii: np.ndarray) -> np.ndarray:
    """(N,) int species 1, 2, ... by decreasing radius (1 = the large one); all 1 when there
    are more than 16 distinct radii (polydisperse)."""
    values = np.unique(radii)[::-1]
    if values.size > 16:
        return np.ones(radii.size, dtype=np.int64)
    return np.searchsorted(-values, -radii) + 1


def from_universe(u, periodic=(True, True, True), *, radii=None):
    """The packing (and contacts) held by a Universe.

    Args:
        u: an MDAnalysis Universe with orthorhombic dimensions.
        periodic: the periodic axes (a Universe does not record them).
        radii: (N,) radii (d0); None takes the Universe's ``radii`` topology attribute, which
            a Universe read from a file usually lacks (MDAnalysis's LAMMPS data and H5MD
            readers do not load diameters or radii): then pass them, e.g. from
            forcehet.interop.read_lammps_data(path)[0].radii.

    Returns:
        (Packing, contacts): contacts is a dict i, j (int64, i <= j, sorted), force (float64,
        the bond orders; NaN where a bond has none) when the Universe has bonds, else None.

    Raises:
        ValueError: no dimensions, a non-orthorhombic box, no radii or radii of the wrong
            shape.
    """
    dims = u.dimensions
    if dims is None:
        raise ValueError("universe: no box dimensions (a packing needs its box)")
    dims = np.asarray(dims, dtype=np.float64)
    if not np.allclose(dims[3:], 90.0):
        raise ValueError(f"universe: box angles {dims[3:].tolist()}; forcehet needs 90, 90, 90")
    if radii is None:
        if not hasattr(u.atoms, "radii"):
            raise ValueError(
                "universe: no 'radii' topology attribute; pass radii= (N,) (MDAnalysis does "
                "not read diameters from LAMMPS data or H5MD files)"
            )
        radii = u.atoms.radii
    radii = np.asarray(radii, dtype=np.float64)
    if radii.shape != (u.atoms.n_atoms,):
        raise ValueError(
            f"radii must have shape ({u.atoms.n_atoms},) (one per atom), got {radii.shape}"
        )
    packing = Packing(u.atoms.positions.astype(np.float64), radii, dims[:3], periodic)
    contacts = None
    if hasattr(u, "bonds") and len(u.bonds):
        bonds = u.bonds  # sorted by (i, j), i <= j
        order = getattr(bonds, "_order", None)
        if order is None or len(order) != len(bonds):  # no array view: one bond at a time
            order = [b.order for b in bonds]
        force = np.array([np.nan if o is None else o for o in order], dtype=np.float64)
        pairs = np.asarray(bonds.indices, dtype=np.int64).reshape(-1, 2)
        contacts = {"i": pairs[:, 0], "j": pairs[:, 1], "force": force}
    return packing, contacts
