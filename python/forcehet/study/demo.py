"""A one-minute demonstration: an fcc crystal with vacancies, re-quenched at phi = 0.742,
with its coordination, pressure and P(f) summary."""

from __future__ import annotations

import numpy as np

from forcehet.protocols import vacancies
from forcehet.system.contact_network import contacts


def demo(cells: int = 6, fraction: float = 0.03, seed: int = 0, method: str = "fire") -> dict:
    """Protocol (i) in miniature (forcehet.protocols.vacancies): remove a seeded random
    fraction of an fcc crystal, compress back to phi = 0.742, minimise; the key numbers as a
    dict."""
    made = vacancies(cells, fraction, seed=seed, method=method)
    result = made.minimization
    c = contacts(result.packing)
    f = c.force[c.backbone]
    f = f / f.mean()
    return {
        "n": result.packing.n,
        "removed": made.params["n_removed"],
        "seed": seed,
        "method": method,
        "converged": result.converged,
        "stopped_by": result.stopped_by,
        "steps": result.steps,
        "max_force": result.max_force,
        "z_mean": c.z_mean,
        "delta_z": 12.0 - c.z_mean,
        "rattler_fraction": c.rattler_fraction,
        "pressure": result.pressure,
        "energy_per_particle": result.energy / result.packing.n,
        "f_quantiles": dict(
            zip(
                ("5%", "25%", "50%", "75%", "95%"),
                np.quantile(f, [0.05, 0.25, 0.5, 0.75, 0.95]).tolist(),
            )
        ),
        "f_std": float(f.std()),
        "wall_time": result.wall_time,
    }
