"""Structural and force observables of packings (physics.md, "Observables").

Every observable is taken over the mechanically stable backbone: rattlers (fewer than 4
contacts, removed iteratively) and their contacts are left out. Units: d0 = 1, k = 1.
"""

from forcehet.analysis.angles import THETA_BINS, contact_angles
from forcehet.analysis.coordination import PZ_MAX, Z_FCC, coordination
from forcehet.analysis.ensemble import ensemble_mean
from forcehet.analysis.fits import PowerLawFit, power_law_free_fit
from forcehet.analysis.force_distribution import (
    depth_normalised_forces,
    force_distribution,
    gaussian_peak_fit,
    pooled_force_distribution,
)
from forcehet.analysis.observe import observe
from forcehet.analysis.order import (
    ORDERED_FRACTION,
    bond_order,
    collinear_fraction,
    fcc_order,
    order_parameters,
    ordered,
)
from forcehet.analysis.rdf import radial_distribution
from forcehet.analysis.stress import fcc_pressure, particle_pressure, particle_stress, stress_map

__all__ = [
    "ORDERED_FRACTION",
    "PZ_MAX",
    "THETA_BINS",
    "Z_FCC",
    "PowerLawFit",
    "bond_order",
    "collinear_fraction",
    "contact_angles",
    "coordination",
    "depth_normalised_forces",
    "ensemble_mean",
    "fcc_order",
    "fcc_pressure",
    "force_distribution",
    "gaussian_peak_fit",
    "observe",
    "order_parameters",
    "ordered",
    "particle_pressure",
    "particle_stress",
    "pooled_force_distribution",
    "power_law_free_fit",
    "radial_distribution",
    "stress_map",
]
