"""Packings just above jamming, made on purpose: bisection in phi (O'Hern et al., PRE 68,
011306 (2003)).

From uniformly random centres (forcehet.random_packing) the energy is minimised; the
minimised packing is *jammed* when its energy per particle stays above a floor (it cannot
relax its overlaps away) and *unjammed* when the overlaps relax to (almost) nothing. The
packing fraction is changed affinely from the last minimised state, as O'Hern et al. did:
by steps of dphi_start, compressing when unjammed and decompressing when jammed, until the
state changes; from then on by bisection of the bracket [phi_lo, phi_hi] (largest unjammed,
smallest jammed phi seen), which narrows to the jamming point phi_J of this protocol and
seed. Finally the smallest jammed packing is compressed to the target (phi_J + delta_phi, or
the phi where the pressure equals the target, found by bisection on p(phi), which is
linear just above jamming for the harmonic potential) and minimised to a tight tolerance.

Precision near jamming: positions are stored to eps * L (L the box length), so overlaps and
forces carry an absolute round-off of about 2 k eps L. At pressure p the mean contact force
is of order p d0^2, so the relative force tolerance cannot usefully go below about
2 eps L / p: for N = 1,000 and p = 1e-6 that is ~2e-8. ``ftol`` is therefore raised to that
floor (times a safety factor) when it asks for less, and the result says so in ``params``.
"""

from __future__ import annotations

import numpy as np

from forcehet import _core
from forcehet._validate import as_seed, choice, integer, real_number
from forcehet.protocols.registry import protocol
from forcehet.protocols.result import ProtocolResult, is_jammed
from forcehet.relax.result import core_params, make_result, model_params, stop_criteria
from forcehet.system.evaluation import pressure_from_stress, stress_from_virial
from forcehet.system.lattice import random_packing
from forcehet.system.model import Model, as_model
from forcehet.system.packing import Packing

#: Energy per particle (k d0^2) below which a minimised packing counts as unjammed: overlaps
#: of ~1e-10 d0, i.e. a pressure ~1e-10, far below any target this module aims at.
ENERGY_FLOOR = 1e-20
#: Relative force tolerance of the minimisations inside the bisection (classification only).
BISECT_FTOL = 1e-5
#: Safety factor over the round-off floor 2 eps L / <F> of the relative force tolerance.
ROUNDOFF_FACTOR = 20.0
#: Neighbour-list skin of the default model here (d0): the many short minimisations near
#: jamming move particles little, so a small list is cheapest.
JAMMING_SKIN = 0.1

_METHODS = ("fire", "cg", "lbfgs")


class _Relaxer:
    """Minimises at fixed box and classifies jammed / unjammed; keeps the history."""

    def __init__(self, method, model, bisect_max_steps, max_steps, options):
        self.method, self.model = method, model
        self.bisect_max_steps, self.max_steps = bisect_max_steps, max_steps
        self.fire = core_params(_core.FireParams, options.get("fire"), "fire")
        self.cg = core_params(_core.CgParams, options.get("cg"), "cg")
        self.lbfgs = core_params(_core.LbfgsParams, options.get("lbfgs"), "lbfgs")
        self.history = []

    def raw(self, p: Packing, ftol: float, floor: bool):
        """One core minimisation. With floor=True it also stops (as 'interrupted') once
        E / N < ENERGY_FLOOR, which is how an unjammed packing ends."""
        steps = self.bisect_max_steps if floor else self.max_steps
        stop = stop_criteria(ftol, 0.0, steps, progress_every=200)
        limit = ENERGY_FLOOR * p.n

        def below_floor(state):
            return state["energy"] >= limit

        raw = _core.minimize(
            p.positions, p.radii, p.box, p.periodic, self.method, self.model.potential,
            self.model.k, stop, self.model.skin, self.fire, self.cg,
            below_floor if floor else None, self.lbfgs,
        )  # fmt: skip
        return raw, stop

    def classify(self, p: Packing, ftol: float):
        """(minimised packing, jammed?, pressure)."""
        raw, _ = self.raw(p, ftol, floor=True)
        q = p.with_positions(raw["positions"])
        e_per = raw["energy"] / p.n
        pressure = pressure_from_stress(stress_from_virial(raw["virial"], p.volume))
        # Interrupted = the energy fell below the floor: unjammed. Otherwise (converged, or
        # bisect_max_steps / stalled just above phi_J) the energy that is left decides.
        jammed = raw["stopped_by"] != "interrupted" and e_per > ENERGY_FLOOR
        self.history.append(
            {
                "phi": p.phi,
                "energy_per_particle": e_per,
                "pressure": pressure,
                "jammed": jammed,
                "steps": int(raw["steps"]),
                "stopped_by": str(raw["stopped_by"]),
            }
        )
        return q, jammed, pressure


def _roundoff_ftol(p: Packing, mean_force: float, k: float) -> float:
    """The smallest meaningful relative force tolerance at this scale (module docstring)."""
    if mean_force <= 0.0:
        return BISECT_FTOL
    return ROUNDOFF_FACTOR * 2.0 * k * np.finfo(float).eps * float(np.max(p.box)) / mean_force


@protocol("jammed")
def jammed(
    n: int,
    *,
    pressure: float | None = None,
    delta_phi: float | None = None,
    seed,
    phi_start: float = 0.62,
    dphi_start: float = 1e-2,
    phi_tol: float | None = None,
    pressure_rtol: float = 0.05,
    radii=None,
    method: str = "lbfgs",
    ftol: float = 1e-10,
    max_steps: int = 2_000_000,
    bisect_max_steps: int = 200_000,
    max_iterations: int = 200,
    model: Model | None = None,
    **options,
) -> ProtocolResult:
    """A packing of n spheres just above its jamming point, by bisection in phi.

    Exactly one of ``pressure`` and ``delta_phi`` is given.

    Args:
        n: number of particles >= 2.
        pressure: target pressure (k / d0) > 0; the result is within pressure_rtol of it.
        delta_phi: target distance above the jamming point, > 0.
        seed: seed of the random initial positions (numpy default_rng), stored in params.
        phi_start: packing fraction of the random initial state, in (0, 1).
        dphi_start: first compression / decompression step.
        phi_tol: width of the final bracket on phi_J; default delta_phi / 100, or for a
            pressure target 1e-2 pressure / k (a few % of the phi step that pressure needs;
            phi_J then only seeds the secant on p(phi)); at least 1e-12.
        pressure_rtol: relative tolerance on the target pressure.
        radii: (n,) radii; default 0.5 (monodisperse, d0 = 1).
        method: minimiser, "fire", "cg" or "lbfgs" (default: near jamming L-BFGS was 5x
            faster than CG and 30x faster than FIRE here; docs/tradeoffs.md).
        ftol: relative force tolerance of the final minimisation (raised to the round-off
            floor when it asks for less; see the module docstring).
        max_steps: iteration limit of the final minimisation.
        bisect_max_steps: iteration limit of each classifying minimisation; one that hits it
            (a packing within ~1e-9 of phi_J relaxes very slowly) is classified by its energy.
        max_iterations: limit on the number of minimisations in all.
        model: the pair Model (None: harmonic, k = 1, with the small skin 0.1 that suits
            the many short minimisations near jamming).
        **options: fire=, cg=, lbfgs= parameter dicts for the minimiser.

    Returns:
        ProtocolResult with details phi_j (midpoint of the final bracket), phi_j_bracket
        (largest unjammed, smallest jammed phi seen), delta_phi (packing.phi - phi_j),
        pressure (k / d0) and history (one dict per minimisation: phi, energy per particle,
        pressure, jammed, steps).

    Raises:
        ValueError: bad arguments, or both / neither of pressure and delta_phi.
        RuntimeError: the bisection did not bracket phi_J within max_iterations.
    """
    n = integer(n, "n", low=2)
    seed = as_seed(seed)
    model = Model(skin=JAMMING_SKIN) if model is None else as_model(model)
    model.require_pair_only("jammed")
    k = model.k
    if (pressure is None) == (delta_phi is None):
        raise ValueError("jammed: give exactly one of pressure= and delta_phi=")
    if pressure is not None:
        pressure = real_number(pressure, "pressure", low=0.0, high=1.0, low_open=True)
    if delta_phi is not None:
        delta_phi = real_number(delta_phi, "delta_phi", low=0.0, high=0.2, low_open=True)
    phi_start = real_number(
        phi_start, "phi_start", low=0.0, high=1.0, low_open=True, high_open=True
    )
    dphi_start = real_number(dphi_start, "dphi_start", low=0.0, high=0.1, low_open=True)
    pressure_rtol = real_number(
        pressure_rtol, "pressure_rtol", low=0.0, high=1.0, low_open=True, high_open=True
    )
    method = choice(method, "method", _METHODS)
    ftol = real_number(ftol, "ftol", low=0.0, high=1.0, low_open=True, high_open=True)
    max_steps = integer(max_steps, "max_steps", low=1)
    bisect_max_steps = integer(bisect_max_steps, "bisect_max_steps", low=1)
    max_iterations = integer(max_iterations, "max_iterations", low=2)
    unknown = set(options) - {"fire", "cg", "lbfgs"}
    if unknown:
        raise ValueError(f"jammed: unknown options {sorted(unknown)}")
    if phi_tol is None:
        # Just above jamming p ~ k dphi (harmonic): a few % of the step the target needs.
        phi_tol = delta_phi / 100.0 if delta_phi is not None else 1e-2 * pressure / k
    phi_tol = real_number(max(phi_tol, 1e-12), "phi_tol", low=0.0, low_open=True)

    relax = _Relaxer(method, model, bisect_max_steps, max_steps, options)
    p, start_jammed, _ = relax.classify(random_packing(n, phi_start, seed, radii), BISECT_FTOL)
    phi_lo, phi_hi = (-np.inf, p.phi) if start_jammed else (p.phi, np.inf)
    best = p if start_jammed else None  # the smallest-phi jammed packing so far
    step, direction = dphi_start, (-1 if start_jammed else 1)
    iterations = 1
    while not (np.isfinite(phi_lo) and np.isfinite(phi_hi) and phi_hi - phi_lo <= phi_tol):
        if iterations >= max_iterations:
            raise RuntimeError(
                f"jammed: no bracket of width {phi_tol:g} on phi_J after "
                f"{iterations} minimisations (bracket [{phi_lo}, {phi_hi}])"
            )
        if np.isfinite(phi_lo) and np.isfinite(phi_hi):
            phi_new = 0.5 * (phi_lo + phi_hi)  # bracketed: bisect, from the last state
        else:
            phi_new = p.phi + direction * step  # not yet: keep stepping the same way
        if not 0.0 < phi_new < 1.0:
            raise RuntimeError(f"jammed: bisection left (0, 1) at phi = {phi_new}")
        p, now_jammed, _ = relax.classify(p.with_phi(phi_new), BISECT_FTOL)
        iterations += 1
        if now_jammed:
            phi_hi = min(phi_hi, p.phi)
            if best is None or p.phi <= best.phi:
                best = p
        else:
            phi_lo = max(phi_lo, p.phi)
    phi_j = 0.5 * (phi_lo + phi_hi)

    if delta_phi is not None:
        target = best.with_phi(phi_j + delta_phi)
        raw, stop, final_ftol = _final(relax, target, ftol, k)
        final = target
    else:
        final, raw, stop, final_ftol = _pressure_target(
            relax, best, phi_j, pressure, pressure_rtol, ftol, k, max_iterations - iterations
        )
    result = make_result(
        final,
        raw,
        method=method,
        model=model,
        ftol=stop.ftol,
        force_tol=0.0,
        max_steps=max_steps,
    )
    params = {
        "n": n,
        "seed": seed,
        "pressure": pressure,
        "delta_phi": delta_phi,
        "phi_start": phi_start,
        "dphi_start": dphi_start,
        "phi_tol": phi_tol,
        "pressure_rtol": pressure_rtol,
        "method": method,
        "ftol_asked": ftol,
        "ftol": final_ftol,
        "bisect_ftol": BISECT_FTOL,
        "energy_floor": ENERGY_FLOOR,
        "max_steps": max_steps,
        "bisect_max_steps": bisect_max_steps,
        "minimisations": len(relax.history) + 2,
        **model_params(model),
    }
    return ProtocolResult(
        packing=result.packing,
        minimization=result,
        protocol="jammed",
        params=params,
        jammed=is_jammed(result, model),
        initial=random_packing(n, phi_start, seed, radii),
        details={
            "phi_j": phi_j,
            "phi_j_bracket": (phi_lo, phi_hi),
            "pressure": result.pressure,
            "delta_phi": result.packing.phi - phi_j,
            "history": relax.history,
        },
    )


def _final(relax: _Relaxer, p: Packing, ftol: float, k: float):
    """Tight minimisation of p: a loose pass to learn <F>, then ftol raised to the round-off
    floor if needed. Returns (raw dict, StopCriteria, the ftol used)."""
    raw, _ = relax.raw(p, BISECT_FTOL, floor=False)
    p = p.with_positions(raw["positions"])
    use = max(ftol, _roundoff_ftol(p, raw["mean_contact_force"], k))
    use = min(use, BISECT_FTOL)
    raw, stop = relax.raw(p, use, floor=False)
    return raw, stop, use


def _pressure_target(relax, best, phi_j, target, rtol, ftol, k, budget):
    """Find phi with p(phi) = target by the secant through (phi_j, 0) and the last state
    (p is linear in phi - phi_j just above jamming for the harmonic potential), safeguarded
    by bisection inside the bracket; then the final tight pass. Returns (packing, raw dict,
    StopCriteria, ftol used)."""
    lo, hi = phi_j, np.inf
    state = best
    phi = phi_j + 2.0 * target / k  # p ~ k (phi - phi_j) just above jamming: a little above
    for _ in range(max(budget, 2)):
        q, jammed_now, pres = relax.classify(state.with_phi(phi), BISECT_FTOL)
        if jammed_now and abs(pres / target - 1.0) <= 0.5 * rtol:
            raw, stop, used = _final(relax, q, ftol, k)
            pres_final = pressure_from_stress(stress_from_virial(raw["virial"], q.volume))
            if abs(pres_final / target - 1.0) <= rtol:
                return q, raw, stop, used
        if pres > target:
            hi = min(hi, phi)
        else:
            lo = max(lo, phi)
        if jammed_now:
            state = q  # carry the relaxed configuration, as in the bisection
        guess = phi_j + (phi - phi_j) * target / pres if jammed_now and pres > 0 else np.inf
        if lo < guess < hi:
            phi = guess
        elif np.isfinite(hi):
            phi = 0.5 * (lo + hi)
        else:
            phi = phi_j + 2.0 * (phi - phi_j)
    raise RuntimeError(f"jammed: pressure {target:g} not reached within rtol {rtol:g}")
