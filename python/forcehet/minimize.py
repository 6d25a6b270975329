"""Energy minimisation: FIRE 2.0, Polak-Ribiere conjugate gradient and L-BFGS, each one call into
the core that runs to convergence with the GIL released.

Stopping rule: max_i |F_i| <= ftol <F>, with <F> the mean contact force of the current
configuration (scale free), or max_i |F_i| <= force_tol when an absolute force_tol > 0 is
given. ``DEFAULT_FTOL`` is justified in docs/tradeoffs.md.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._validate import choice, integer, real_number
from .contacts import contacts
from .errors import ConvergenceWarning
from .packing import Packing
from .potential import check_potential

#: Relative force tolerance: max net force <= 1e-10 of the mean contact force. At phi = 0.742
#: this is about 1e-13 k d0, where the contact set and P(f) no longer change.
DEFAULT_FTOL = 1e-10
#: Neighbour-list skin in units of d0 (list rebuilt when a particle moved skin / 2); 0.3 is
#: the fastest measured on protocol (i) C6 (docs/tradeoffs.md, docs/performance.md).
DEFAULT_SKIN = 0.3
METHODS = ("fire", "cg", "lbfgs", "md")


@dataclass(frozen=True, eq=False)
class MinimizeResult:
    """The outcome of a minimisation.

    Attributes:
        packing: the final Packing.
        converged: whether the stopping test was met.
        stopped_by: which test ended it: "force", "energy", "max_steps", "stalled",
            "interrupted".
        steps, evaluations, list_builds: iterations, force evaluations, neighbour-list builds.
        energy: final E (k d0^2); max_force: final max_i |F_i|; mean_contact_force: <F>.
        pressure: static pressure (k / d0); stress: (3, 3).
        contacts: number of contacts; small_overlaps: contacts with overlap < 1e-8 d_ij.
        wall_time: seconds inside the core.
        method, ftol, force_tol, max_steps: what was asked.
    """

    packing: Packing
    converged: bool
    stopped_by: str
    steps: int
    evaluations: int
    list_builds: int
    energy: float
    max_force: float
    mean_contact_force: float
    pressure: float
    stress: np.ndarray
    contacts: int
    small_overlaps: int
    wall_time: float
    method: str
    ftol: float
    force_tol: float
    max_steps: int
    extra: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """Scalars of the result (everything but the packing and arrays), for storage."""
        skip = ("packing", "stress", "extra")
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k not in skip}
        out.update(self.extra)
        return out


def _params(cls, given, name):
    obj = cls()
    if given is None:
        return obj
    if isinstance(given, cls):
        return given
    for key, value in dict(given).items():
        if not hasattr(obj, key):
            raise ValueError(f"{name}: unknown parameter {key!r}")
        setattr(obj, key, value)
    return obj


def stop_criteria(
    ftol: float, force_tol: float, max_steps: int, progress_every: int = 1000
) -> _core.StopCriteria:
    """The core's StopCriteria from validated Python arguments."""
    stop = _core.StopCriteria()
    stop.ftol = real_number(ftol, "ftol", low=0.0, high=1.0, low_open=True, high_open=True)
    stop.force_tol = real_number(force_tol, "force_tol", low=0.0)
    stop.max_steps = integer(max_steps, "max_steps", low=1)
    stop.progress_every = integer(progress_every, "progress_every", low=1)
    return stop


def make_result(
    p: Packing,
    raw: dict,
    *,
    method: str,
    potential: str,
    k: float,
    ftol: float,
    force_tol: float,
    max_steps: int,
    extra: dict | None = None,
) -> MinimizeResult:
    """MinimizeResult from the core's result dict; warns when it did not converge."""
    final = p.with_positions(raw["positions"])
    c = contacts(final, potential, k)
    stress = np.asarray(raw["virial"]) / p.volume
    result = MinimizeResult(
        packing=final,
        converged=bool(raw["converged"]),
        stopped_by=str(raw["stopped_by"]),
        steps=int(raw["steps"]),
        evaluations=int(raw["evaluations"]),
        list_builds=int(raw["list_builds"]),
        energy=float(raw["energy"]),
        max_force=float(raw["max_force"]),
        mean_contact_force=float(raw["mean_contact_force"]),
        pressure=float(np.trace(stress) / 3.0),
        stress=stress,
        contacts=int(raw["contacts"]),
        small_overlaps=c.small_overlaps(),
        wall_time=float(raw["wall_time"]),
        method=method,
        ftol=ftol,
        force_tol=force_tol,
        max_steps=max_steps,
        extra=dict(extra or {}),
    )
    if not result.converged:
        warnings.warn(
            f"{method} stopped by {result.stopped_by} after {result.steps} steps with max force "
            f"{result.max_force:.3e} (asked for ftol={ftol:g}, force_tol={force_tol:g})",
            ConvergenceWarning,
            stacklevel=3,
        )
    return result


def minimize(
    p: Packing,
    method: str = "fire",
    ftol: float = DEFAULT_FTOL,
    max_steps: int = 1_000_000,
    *,
    force_tol: float = 0.0,
    skin: float = DEFAULT_SKIN,
    potential: str = "harmonic",
    k: float = 1.0,
    fire=None,
    cg=None,
    lbfgs=None,
    progress=None,
    progress_every: int = 1000,
    **md_options,
) -> MinimizeResult:
    """Minimise the energy of p at fixed box.

    Args:
        p: the packing to relax (not modified).
        method: "fire" (FIRE 2.0), "cg" (Polak-Ribiere conjugate gradient), "lbfgs"
            (limited-memory BFGS, cpp/include/forcehet/lbfgs.hpp) or "md"
            (quenched, damped molecular dynamics; see forcehet.dynamics.quench).
        ftol: relative force tolerance in (0, 1): stop at max_i |F_i| <= ftol <F>.
        max_steps: iteration limit >= 1; reaching it warns ConvergenceWarning.
        force_tol: absolute tolerance (k d0); when > 0 it replaces the relative test.
        skin: neighbour-list skin >= 0 (d0).
        potential, k: pair potential name and stiffness.
        fire, cg, lbfgs: parameter overrides (dict or _core.FireParams / _core.CgParams /
            _core.LbfgsParams).
        progress: optional callable(dict) called every progress_every steps; return False
            to stop (the result then says "interrupted").

    Returns:
        MinimizeResult.
    """
    method = choice(method, "method", METHODS)
    potential, k = check_potential(potential, k)
    if method == "md":
        from .dynamics import quench  # dynamics builds on the core, not the other way round

        return quench(
            p,
            ftol=ftol,
            max_steps=max_steps,
            force_tol=force_tol,
            skin=skin,
            potential=potential,
            k=k,
            progress=progress,
            progress_every=progress_every,
            **md_options,
        )
    if md_options:
        raise ValueError(f"unknown options for method {method!r}: {sorted(md_options)}")
    stop = stop_criteria(ftol, force_tol, max_steps, progress_every)
    skin = real_number(skin, "skin", low=0.0)
    fp = _params(_core.FireParams, fire, "fire")
    cp = _params(_core.CgParams, cg, "cg")
    lp = _params(_core.LbfgsParams, lbfgs, "lbfgs")
    t0 = time.perf_counter()
    raw = _core.minimize(
        p.positions,
        p.radii,
        p.box,
        p.periodic,
        method,
        potential,
        k,
        stop,
        skin,
        fp,
        cp,
        progress,
        lp,
    )
    extra = {"python_wall_time": time.perf_counter() - t0}
    return make_result(
        p,
        raw,
        method=method,
        potential=potential,
        k=k,
        ftol=stop.ftol,
        force_tol=stop.force_tol,
        max_steps=stop.max_steps,
        extra=extra,
    )
