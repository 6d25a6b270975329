"""forcehet: jammed soft-sphere packings from the fcc crystal to amorphous states.

A C++17 core (forcehet._core) under a NumPy API. Units (docs/physics.md): particle mass
m = 1, spring constant k = 1, large diameter d0 = 1; V(r) = k (d_ij - r)^2 for r < d_ij.

The names here are the public API; the subpackages `analysis` (observables), `interop`
(MDAnalysis, H5MD, LAMMPS, extended XYZ), `figures` and the modules `protocols`,
`relative`, `dynamics`, `sediment` (protocol iii: `sediment.sediment`) and `glass`
(`glass.glass`) hold the rest. (`forcehet.modes`, `forcehet.minimize` and
`forcehet.contacts` are the functions; their modules are imported as
`from forcehet.modes import Modes` and so on.)
"""

from . import analysis, dynamics, glass, interop, protocols, relative, sediment
from ._core import __version__
from .contacts import MIN_CONTACTS, Contacts, contacts
from .dynamics import quench, run_md
from .errors import ConvergenceWarning
from .forces import energy, evaluate, forces, pressure, stress
from .glass import melted_crystal
from .jamming import jammed
from .labels import LABELS, WEAK_LABELS
from .lattice import PHI_FCC, fcc, random_packing
from .minimize import DEFAULT_FTOL, DEFAULT_SKIN, MinimizeResult, minimize
from .modes import Modes, hessian, modes
from .packing import Packing
from .protocols import ProtocolResult, amorphous, bidisperse, vacancies
from .sediment import sediment_amorphous
from .store import Store, StoreError, StoreRecord

__all__ = [
    "DEFAULT_FTOL",
    "DEFAULT_SKIN",
    "LABELS",
    "MIN_CONTACTS",
    "PHI_FCC",
    "WEAK_LABELS",
    "Contacts",
    "ConvergenceWarning",
    "MinimizeResult",
    "Modes",
    "Packing",
    "ProtocolResult",
    "Store",
    "StoreError",
    "StoreRecord",
    "__version__",
    "amorphous",
    "analysis",
    "bidisperse",
    "contacts",
    "dynamics",
    "energy",
    "evaluate",
    "fcc",
    "forces",
    "glass",
    "hessian",
    "interop",
    "jammed",
    "melted_crystal",
    "minimize",
    "modes",
    "pressure",
    "protocols",
    "quench",
    "random_packing",
    "relative",
    "run_md",
    "sediment",
    "sediment_amorphous",
    "stress",
    "vacancies",
]
