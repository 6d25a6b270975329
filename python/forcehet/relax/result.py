"""The result of a relaxation (minimiser or quench) and the conversion from the core's
result dict, shared by every relaxation method."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from forcehet import _core
from forcehet._validate import integer, real_number
from forcehet.errors import ConvergenceWarning
from forcehet.system.contact_network import contacts
from forcehet.system.packing import Packing

#: Relative force tolerance: max net force <= 1e-10 of the mean contact force. At phi = 0.742
#: this is about 1e-13 k d0, where the contact set and P(f) no longer change.
DEFAULT_FTOL = 1e-10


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
