"""Relaxation: the minimisers (FIRE, CG, L-BFGS) and molecular dynamics (NVE, Langevin,
damped quenches), each one call into the core, all returning a MinimizeResult or MdRun."""

from forcehet.relax.md import MdRun, quench, run_md
from forcehet.relax.minimizers import DEFAULT_FTOL, FINISHERS, minimize
from forcehet.relax.result import MinimizeResult

__all__ = [
    "DEFAULT_FTOL",
    "DEFAULT_SKIN",
    "FINISHERS",
    "MdRun",
    "MinimizeResult",
    "minimize",
    "quench",
    "run_md",
]
