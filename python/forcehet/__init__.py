"""forcehet: jammed soft-sphere packings from the fcc crystal to amorphous states.

A C++17 core (forcehet._core) under a NumPy API. Units (physics.md): particle mass m = 1,
spring constant k = 1, large diameter d0 = 1; V(r) = k (d_ij - r)^2 for r < d_ij.
"""

from ._core import __version__
from .contacts import MIN_CONTACTS, Contacts, contacts
from .errors import ConvergenceWarning
from .forces import energy, evaluate, forces, pressure, stress
from .lattice import PHI_FCC, fcc, random_packing
from .minimize import DEFAULT_FTOL, DEFAULT_SKIN, MinimizeResult, minimize
from .packing import Packing

__all__ = [
    "DEFAULT_FTOL",
    "DEFAULT_SKIN",
    "MIN_CONTACTS",
    "PHI_FCC",
    "Contacts",
    "ConvergenceWarning",
    "MinimizeResult",
    "Packing",
    "__version__",
    "contacts",
    "energy",
    "evaluate",
    "fcc",
    "forces",
    "minimize",
    "pressure",
    "random_packing",
    "stress",
]
