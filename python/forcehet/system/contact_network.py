"""The contact network: contacts with their forces, coordination and rattlers."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from forcehet import _core
from forcehet._validate import integer
from forcehet.system.model import Model, as_model
from forcehet.system.packing import Packing

#: 3D frictionless: a particle needs d + 1 = 4 contacts to be mechanically stable.
MIN_CONTACTS = 4


@dataclass(frozen=True, eq=False)
class Contacts:
    """Every contact (pair and periodic image with r < d_ij) of a packing.

    Arrays over the C contacts: i, j (int64), force F_ij > 0 (k d0), overlap d_ij - r (d0),
    distance r, contact_distance d_ij, normal n_ij (C, 3) from i to j, branch r_ij (C, 3).
    Per particle: z (N,) contact numbers, rattlers (N,) bool after iterative removal of
    particles with fewer than `min_contacts` contacts.
    """

    n: int
    i: np.ndarray
    j: np.ndarray
    force: np.ndarray
    overlap: np.ndarray
    distance: np.ndarray
    contact_distance: np.ndarray
    normal: np.ndarray
    branch: np.ndarray
    z: np.ndarray
    rattlers: np.ndarray
    min_contacts: int = MIN_CONTACTS

    @property
    def size(self) -> int:
        """Number of contacts C (all, rattlers included)."""
        return int(self.i.size)

    @property
    def backbone(self) -> np.ndarray:
        """(C,) bool: contacts between two non-rattlers (the mechanically stable network)."""
        return ~(self.rattlers[self.i] | self.rattlers[self.j])

    @property
    def n_rattlers(self) -> int:
        return int(np.count_nonzero(self.rattlers))

    @property
    def rattler_fraction(self) -> float:
        """Fraction of the N particles that are rattlers."""
        return self.n_rattlers / self.n

    @property
    def z_backbone(self) -> np.ndarray:
        """(N,) contact numbers counting backbone contacts only (0 for rattlers)."""
        b = self.backbone
        return np.bincount(self.i[b], minlength=self.n) + np.bincount(self.j[b], minlength=self.n)

    @property
    def z_mean(self) -> float:
        """Mean coordination over non-rattlers, 2 C_backbone / N_nr (0 when all rattle)."""
        n_nr = self.n - self.n_rattlers
        return 2.0 * np.count_nonzero(self.backbone) / n_nr if n_nr else 0.0

    def __repr__(self) -> str:
        return (
            f"Contacts(n={self.n}, contacts={self.size}, z_mean={self.z_mean:.6g}, "
            f"rattlers={self.n_rattlers})"
        )

    def small_overlaps(self, relative: float = 1e-8) -> int:
        """Contacts whose overlap is below relative * d_ij: many of them mean the contact set
        is not converged (physics.md)."""
        return int(np.count_nonzero(self.overlap < relative * self.contact_distance))


def contacts(p: Packing, model: Model | None = None, min_contacts: int = MIN_CONTACTS) -> Contacts:
    """The contact network of p with rattlers removed iteratively (fewer than min_contacts).

    Contacts are particle pairs (with their periodic image) at r < d_ij; contacts with a
    base are not included (they are not pairs).

    >>> import forcehet as fh
    >>> fh.contacts(fh.fcc(2, phi=0.742))
    Contacts(n=32, contacts=192, z_mean=12, rattlers=0)
    """
    model = as_model(model)
    min_contacts = integer(min_contacts, "min_contacts", low=0)
    c = _core.contacts(p.positions, p.radii, p.box, p.periodic, model.potential, model.k)
    z = _core.coordination(c["i"], c["j"], p.n)
    rattlers = _core.rattlers(c["i"], c["j"], p.n, min_contacts)
    return Contacts(n=p.n, z=z, rattlers=rattlers, min_contacts=min_contacts, **c)


def contact_arrays(contacts, n: int) -> dict | None:
    """{"i", "j", "force"} (int64, int64, float64, + extra arrays) from a forcehet.Contacts, a
    dict or a tuple (i, j, force), checked against N; None stays None (ValueError if bad)."""
    if contacts is None:
        return None
    if isinstance(contacts, Mapping):
        data = dict(contacts)
    elif isinstance(contacts, tuple) and len(contacts) == 3:
        data = dict(zip(("i", "j", "force"), contacts))
    elif all(hasattr(contacts, a) for a in ("i", "j", "force")):
        data = {"i": contacts.i, "j": contacts.j, "force": contacts.force}
    else:
        raise ValueError("contacts: expected a forcehet.Contacts, a dict or a tuple (i, j, force)")
    missing = {"i", "j", "force"} - set(data)
    if missing:
        raise ValueError(f"contacts: missing {sorted(missing)} (need i, j and force)")
    out = {name: np.asarray(value) for name, value in data.items()}
    c = out["i"].shape
    for name in ("i", "j"):
        a = out[name]
        if a.ndim != 1 or a.shape != c or (a.size and a.dtype.kind not in "iu"):
            raise ValueError(f"contacts: {name} must be a (C,) integer array like i, got {a.shape}")
        if a.size and (a.min() < 0 or a.max() >= n):
            raise ValueError(f"contacts: {name} must lie in [0, N) with N = {n}")
        out[name] = a.astype(np.int64)
    for name, a in out.items():
        if a.shape[:1] != c:
            raise ValueError(f"contacts: {name} has {a.shape[:1]} rows, expected C = {c[0]}")
    out["force"] = out["force"].astype(np.float64, copy=False)
    return out


def wrapped_positions(packing: Packing) -> np.ndarray:
    """(N, 3) positions wrapped into [0, L) along the periodic axes (unchanged elsewhere)."""
    pos = np.array(packing.positions, dtype=np.float64)
    for axis, (length, periodic) in enumerate(zip(packing.box, packing.periodic)):
        if periodic:
            pos[:, axis] = np.mod(pos[:, axis], length)
    return pos


def branch_vectors(packing: Packing, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """(C, 3) minimum-image vectors from particle i to particle j (d0)."""
    d = packing.positions[j] - packing.positions[i]
    for axis, (length, periodic) in enumerate(zip(packing.box, packing.periodic)):
        if periodic:
            d[:, axis] -= length * np.round(d[:, axis] / length)
    return d


def contact_segments(packing: Packing, contacts):
    """The force network as segments: (starts (C, 3), ends (C, 3), force (C,)), from each
    wrapped particle i along the contact's branch vector (the Contacts' own branch r_ij when
    given, else the minimum image)."""
    c = contact_arrays(contacts, packing.n)
    if c is None:
        raise ValueError("contacts: the force network needs contacts, got None")
    branch = getattr(contacts, "branch", None)
    if branch is None and isinstance(contacts, dict):
        branch = contacts.get("branch")
    if branch is None:
        branch = branch_vectors(packing, c["i"], c["j"])
    branch = np.asarray(branch, dtype=np.float64).reshape(-1, 3)
    start = wrapped_positions(packing)[c["i"]]
    return start, start + branch, c["force"]
