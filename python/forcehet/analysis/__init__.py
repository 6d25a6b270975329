"""Structural and force observables of packings (physics.md, "Observables").

Every observable is taken over the mechanically stable backbone: rattlers (fewer than 4
contacts, removed iteratively) and their contacts are left out. Units: d0 = 1, k = 1.
"""

from .angles import THETA_BINS, contact_angles
from .coordination import PZ_MAX, Z_FCC, coordination
from .ensemble import ensemble_mean
from .force_distribution import force_distribution, gaussian_peak_fit, pooled_force_distribution
from .observe import observe
from .rdf import radial_distribution
from .stress import fcc_pressure, particle_pressure, particle_stress, stress_map

__all__ = [
    "PZ_MAX",
    "THETA_BINS",
    "Z_FCC",
    "contact_angles",
    "coordination",
    "ensemble_mean",
    "fcc_pressure",
    "force_distribution",
    "gaussian_peak_fit",
    "observe",
    "particle_pressure",
    "particle_stress",
    "pooled_force_distribution",
    "radial_distribution",
    "stress_map",
]
