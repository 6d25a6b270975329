"""The result of a relaxation (minimiser or quench) and the conversion from the core's
result dict, shared by every relaxation method."""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass, field

import numpy as np

from forcehet import _core
from forcehet._validate import integer, real_number
from forcehet.errors import ConvergenceWarning
from forcehet.system.contact_network import contacts
from forcehet.system.evaluation import pressure_from_stress, stress_from_virial
from forcehet.system.model import Model
from forcehet.system.packing import Packing

log = logging.getLogger("forcehet.relax")

#: Relative force tolerance: max net force <= 1e-10 of the mean contact force. At phi = 0.742
#: this is about 1e-13 k d0, where the contact set and P(f) no longer change.
DEFAULT_FTOL = 1e-10


@dataclass(frozen=True, eq=False)
class MinimizeResult:
    """The outcome of a minimisation.

    Attributes:
        packing: the final Packing.
        converged: whether the stopping test was met.
        stopped_by: which test ended it: "force", "energy", "round_off", "max_steps",
            "stalled", "interrupted"; a quench (method "md") says "static" when it met its
            test. "round_off" (converged): max_i |F_i| fell to the round-off of a contact
            force, 2 k eps X (X the box's longest side or the largest coordinate), before
            the force test held; below it a force cannot be told from none. An unjammed
            packing near phi_J ends so, its last overlaps relaxed to ~eps X. A quench's
            floor is 4 * 2 k eps X, with K / N at most that squared over k, and applies
            when the force tolerance asked lies below it.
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

    def __repr__(self) -> str:
        return (
            f"MinimizeResult(method={self.method!r}, stopped_by={self.stopped_by!r}, "
            f"steps={self.steps}, energy={self.energy:.12g}, max_force={self.max_force:.3e}, "
            f"pressure={self.pressure:.6g}, n={self.packing.n})"
        )

    def summary(self) -> dict:
        """Scalars of the result (everything but the packing and arrays), for storage."""
        skip = ("packing", "stress", "extra")
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k not in skip}
        out.update(self.extra)
        return out


def core_params(cls, given, name: str):
    """An instance of the core parameter struct cls from None, an instance or a dict of fields."""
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
    stop.max_steps = integer(max_steps, "max_steps", low=1, high=2**62)
    stop.progress_every = integer(progress_every, "progress_every", low=1)
    return stop


def make_result(
    p: Packing,
    raw: dict,
    *,
    method: str,
    model: Model,
    ftol: float,
    force_tol: float,
    max_steps: int,
    extra: dict | None = None,
) -> MinimizeResult:
    """MinimizeResult from the core's result dict; warns when it did not converge."""
    final = p.with_positions(raw["positions"])
    c = contacts(final, model.pair)
    stress = stress_from_virial(raw["virial"], p.volume)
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
        pressure=pressure_from_stress(stress),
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
    log.info(
        "%s: %s after %d steps (%d evaluations), max force %.3e, energy %.12g, %.3f s",
        method,
        result.stopped_by,
        result.steps,
        result.evaluations,
        result.max_force,
        result.energy,
        result.wall_time,
    )
    if not result.converged:
        warn_unconverged(result, stacklevel=4)
    return result


def warn_unconverged(result: MinimizeResult, stacklevel: int = 2) -> None:
    """ConvergenceWarning saying which test stopped a relaxation that did not converge."""
    warnings.warn(
        f"{result.method} stopped by {result.stopped_by} after {result.steps} steps with max "
        f"force {result.max_force:.3e} (asked for ftol={result.ftol:g}, "
        f"force_tol={result.force_tol:g})",
        ConvergenceWarning,
        stacklevel=stacklevel + 1,
    )


def model_params(model: Model) -> dict:
    """The model as plain values, for a result's params (storable, and enough to rebuild it
    with Model(**params))."""
    return {
        "potential": model.potential,
        "k": model.k,
        "skin": model.skin,
        "gravity": model.gravity,
        "base_z": model.base_z,
    }


def _log_progress(what: str):
    def report(info: dict) -> None:
        shown = ", ".join(
            f"{key} {value:.6g}"
            for key, value in sorted(info.items())
            if isinstance(value, (int, float))
        )
        log.info("%s: %s", what, shown)

    return report


def progress_callback(progress, what: str):
    """The core's progress hook from a user's `progress`: None or False (none), True (a log
    record at INFO on the "forcehet.relax" logger every progress_every steps) or a callable
    taking a dict (which may return False to stop the run)."""
    if progress is None or progress is False:
        return None
    if progress is True:
        return _log_progress(what)
    if not callable(progress):
        raise TypeError(
            f"progress must be None, a bool or a callable taking a dict, got "
            f"{type(progress).__name__}"
        )
    return progress
