"""forcehet: jammed soft-sphere packings from the fcc crystal to amorphous states.

A C++17 core (forcehet._core) under a NumPy API. Units (docs/physics.md): particle mass
m = 1, spring constant k = 1, large diameter d0 = 1; V(r) = k (d_ij - r)^2 for r < d_ij.

The names here are the public API. The layers below them (ARCHITECTURE.md), bottom up:
``system`` (Packing, lattices, Model, energy and forces, contacts), ``relax`` (minimisers
and MD), ``vibrations`` (Hessian, modes), ``analysis`` (observables), ``protocols`` (every
way the study makes a packing: ``forcehet.protocols.NAME``), ``store``, ``interop``,
``figures``, ``study`` (plan, jobs, the reproduction) and the command line ``cli``.
"""

from forcehet import analysis, interop, protocols, relax, store, system, vibrations
from forcehet._core import __version__
from forcehet.errors import ConvergenceWarning
from forcehet.protocols import (
    LABELS,
    WEAK_LABELS,
    ProtocolResult,
    amorphous,
    bidisperse,
    glass,
    jammed,
    melted_crystal,
    sediment,
    sediment_amorphous,
    vacancies,
)
from forcehet.relax import (
    DEFAULT_FTOL,
    MdRun,
    MinimizeResult,
    minimize,
    quench,
    run_md,
)
from forcehet.store import Store, StoreError, StoreRecord
from forcehet.system import (
    MIN_CONTACTS,
    PHI_FCC,
    Contacts,
    Packing,
    contacts,
    energy,
    evaluate,
    fcc,
    forces,
    pressure,
    random_packing,
    stress,
)
from forcehet.system.model import DEFAULT_SKIN, HARMONIC, POTENTIALS, Model
from forcehet.system.threads import get_num_threads, set_num_threads
from forcehet.vibrations import Modes, hessian, modes

__all__ = [
    "DEFAULT_FTOL",
    "DEFAULT_SKIN",
    "HARMONIC",
    "LABELS",
    "MIN_CONTACTS",
    "PHI_FCC",
    "POTENTIALS",
    "WEAK_LABELS",
    "Contacts",
    "ConvergenceWarning",
    "MdRun",
    "MinimizeResult",
    "Model",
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
    "energy",
    "evaluate",
    "fcc",
    "forces",
    "get_num_threads",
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
    "relax",
    "run_md",
    "sediment",
    "sediment_amorphous",
    "set_num_threads",
    "store",
    "stress",
    "system",
    "vacancies",
    "vibrations",
]
