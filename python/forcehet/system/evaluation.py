"""Energy, forces, stress and pressure of a packing (one call into the core each).

Units (physics.md): k = 1, d0 = 1, so energies are in k d0^2, forces in k d0, stresses and
pressures in k / d0.
"""

from __future__ import annotations

import numpy as np

from forcehet import _core
from forcehet.system.model import check_potential
from forcehet.system.packing import Packing


def evaluate(p: Packing, potential: str = "harmonic", k: float = 1.0) -> dict:
    """Energy E, forces (N, 3), virial W (3, 3) = sum_contacts F_ij n_ij (x) r_ij, and the
    contact count, in one pass."""
    potential, k = check_potential(potential, k)
    return _core.evaluate(p.positions, p.radii, p.box, p.periodic, potential, k)


def energy(p: Packing, potential: str = "harmonic", k: float = 1.0) -> float:
    """Total potential energy E = sum_contacts V(r_ij)."""
    return float(evaluate(p, potential, k)["energy"])


def forces(p: Packing, potential: str = "harmonic", k: float = 1.0) -> np.ndarray:
    """(N, 3) net force on each particle, -dE/dx_i."""
    return evaluate(p, potential, k)["forces"]


def stress(p: Packing, potential: str = "harmonic", k: float = 1.0) -> np.ndarray:
    """(3, 3) static stress tensor sigma = (1/V) sum_contacts F_ij n_ij (x) r_ij
    (positive in compression; sigma = -(1/V) dE/d(strain))."""
    return evaluate(p, potential, k)["virial"] / p.volume


def pressure(p: Packing, potential: str = "harmonic", k: float = 1.0) -> float:
    """Static pressure p = (1 / 3V) sum_contacts F_ij r_ij = trace(sigma) / 3."""
    return float(np.trace(stress(p, potential, k)) / 3.0)
