"""Energy, forces, stress and pressure of a packing (one call into the core each).

Units (physics.md): k = 1, d0 = 1, so energies are in k d0^2, forces in k d0, stresses and
pressures in k / d0. These are the pair interactions of a Model; a model with external terms
(gravity, a base) is refused here rather than answered with the pair part alone.
"""

from __future__ import annotations

import numpy as np

from forcehet import _core
from forcehet._validate import real_number
from forcehet.system.lattice import PHI_FCC
from forcehet.system.model import Model, as_model
from forcehet.system.packing import Packing


def evaluate(p: Packing, model: Model | None = None) -> dict:
    """Energy E, forces (N, 3), virial W (3, 3) = sum_contacts F_ij n_ij (x) r_ij, and the
    contact count, in one pass.

    >>> import forcehet as fh
    >>> out = fh.evaluate(fh.fcc(2, phi=0.742))
    >>> sorted(out), out["contacts"]
    (['contacts', 'energy', 'forces', 'mean_contact_force', 'virial'], 192)
    """
    model = as_model(model)
    model.require_pair_only("evaluate")
    return _core.evaluate(p.positions, p.radii, p.box, p.periodic, model.potential, model.k)


def energy(p: Packing, model: Model | None = None) -> float:
    """Total potential energy E = sum_contacts V(r_ij) (k d0^2)."""
    return float(evaluate(p, model)["energy"])


def forces(p: Packing, model: Model | None = None) -> np.ndarray:
    """(N, 3) net force on each particle, -dE/dx_i (k d0)."""
    return evaluate(p, model)["forces"]


def stress_from_virial(virial, volume: float) -> np.ndarray:
    """(3, 3) stress sigma = W / V from the virial W = sum_contacts F_ij n_ij (x) r_ij."""
    return np.asarray(virial, dtype=np.float64) / float(volume)


def pressure_from_stress(sigma) -> float:
    """p = trace(sigma) / 3."""
    return float(np.trace(np.asarray(sigma)) / 3.0)


def stress(p: Packing, model: Model | None = None) -> np.ndarray:
    """(3, 3) static stress tensor sigma = (1/V) sum_contacts F_ij n_ij (x) r_ij
    (positive in compression; sigma = -(1/V) dE/d(strain)), k / d0."""
    return stress_from_virial(evaluate(p, model)["virial"], p.volume)


def pressure(p: Packing, model: Model | None = None) -> float:
    """Static pressure p = (1 / 3V) sum_contacts F_ij r_ij = trace(sigma) / 3 (k / d0)."""
    return pressure_from_stress(stress(p, model))


def fcc_pressure(phi: float, model: Model | None = None, diameter: float = 1.0) -> float:
    """Exact static pressure of the harmonic fcc crystal at packing fraction phi (physics.md):
    each sphere has 12 contacts at a = d (PHI_FCC / phi)^(1/3) carrying F = 2 k (d - a), so
    p = (1 / 3V) sum F a = 2 sqrt(2) F / a^2 (k / d0); zero below PHI_FCC.

    >>> round(fcc_pressure(0.742), 13)
    0.0038694006206
    """
    model = as_model(model)
    if model.potential != "harmonic":
        raise ValueError(f"fcc_pressure is the harmonic crystal's; model is {model.potential!r}")
    phi = real_number(phi, "phi", low=0.0, high=1.0, low_open=True, high_open=True)
    d = real_number(diameter, "diameter", low=0.0, low_open=True)
    a = d * (PHI_FCC / phi) ** (1.0 / 3.0)
    force = max(2.0 * model.k * (d - a), 0.0)
    return float(2.0 * np.sqrt(2.0) * force / a**2)
