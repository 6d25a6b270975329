"""Energy minimisation: FIRE 2.0, Polak-Ribiere conjugate gradient, L-BFGS and FIRE-then-Newton
(the exact sparse Hessian, for packings near jamming), each one call into the core that runs to
convergence with the GIL released.

Stopping rule: max_i |F_i| <= ftol <F>, with <F> the mean contact force of the current
configuration (scale free), or max_i |F_i| <= force_tol when an absolute force_tol > 0 is
given. ``DEFAULT_FTOL`` is justified in docs/tradeoffs.md.
"""

from __future__ import annotations

import time

from forcehet import _core
from forcehet._validate import choice
from forcehet.relax.md import quench
from forcehet.relax.result import (
    DEFAULT_FTOL,
    MinimizeResult,
    core_params,
    make_result,
    progress_callback,
    stop_criteria,
)
from forcehet.system.model import Model, as_model
from forcehet.system.packing import Packing

METHODS = ("fire", "cg", "lbfgs", "newton", "md")


def minimize(
    p: Packing,
    method: str = "fire",
    ftol: float = DEFAULT_FTOL,
    max_steps: int = 1_000_000,
    *,
    model: Model | None = None,
    force_tol: float = 0.0,
    fire=None,
    cg=None,
    lbfgs=None,
    newton=None,
    progress=None,
    progress_every: int = 1000,
    **md_options,
) -> MinimizeResult:
    """Minimise the energy of p at fixed box.

    Args:
        p: the packing to relax (not modified).
        method: "fire" (FIRE 2.0), "cg" (Polak-Ribiere conjugate gradient), "lbfgs"
            (limited-memory BFGS, cpp/include/forcehet/lbfgs.hpp), "newton" (FIRE until
            max |F| <= switch_ftol <F>, then Newton steps on the exact sparse Hessian,
            cpp/include/forcehet/newton.hpp) or "md" (quenched, damped molecular dynamics;
            see forcehet.relax.quench).
        ftol: relative force tolerance in (0, 1): stop at max_i |F_i| <= ftol <F>.
        max_steps: iteration limit in [1, 2^62]; reaching it warns ConvergenceWarning.
        model: the Model (potential, k, skin, and gravity and a base for a packing with z
            open); None: the study's harmonic spheres. Every method but "newton" (whose
            Hessian holds the pair terms only) takes gravity and a base; the energy is then
            the scene's, pair terms + m g z + the base's, and the forces are net forces.
        force_tol: absolute force tolerance (the forces' units); when > 0 it replaces the
            relative test.
        fire, cg, lbfgs, newton: parameter overrides (dict or _core.FireParams /
            _core.CgParams / _core.LbfgsParams / _core.NewtonParams); FIRE's times are in units
            of sqrt(m / k); "newton" runs L-BFGS (with `lbfgs`; or FIRE with `fire` when
            newton={"descent": "fire"}) before its Newton steps. A "newton"
            result's extra holds the Newton phase's counts (factorizations, cg_iterations,
            descent_steps, newton_steps, fallbacks ...) and processor seconds.
        progress: True (log records), or a callable(dict) called every progress_every
            steps that returns None or a bool; False stops the run (the result then says
            "interrupted"). Ctrl-C or SIGTERM stop a run with or without one.

    Returns:
        MinimizeResult.

    >>> import forcehet as fh
    >>> r = fh.minimize(fh.fcc(2).subset(slice(1, None)), method="cg")
    >>> r.converged, r.stopped_by
    (True, 'force')
    """
    method = choice(method, "method", METHODS)
    model = as_model(model)
    if method == "md":
        return quench(
            p,
            model=model,
            ftol=ftol,
            max_steps=max_steps,
            force_tol=force_tol,
            progress=progress,
            progress_every=progress_every,
            **md_options,
        )
    if md_options:
        raise ValueError(f"unknown options for method {method!r}: {sorted(md_options)}")
    if method == "newton":  # its Hessian holds the pair terms only
        model.require_pair_only("minimize(method='newton')")
    model.check_packing(p.periodic)
    stop = stop_criteria(ftol, force_tol, max_steps, progress_every)
    fp = core_params(_core.FireParams, fire, "fire")
    cp = core_params(_core.CgParams, cg, "cg")
    lp = core_params(_core.LbfgsParams, lbfgs, "lbfgs")
    np_ = core_params(_core.NewtonParams, newton, "newton")
    t0 = time.perf_counter()
    raw = _core.minimize(
        p.positions,
        p.radii,
        p.box,
        p.periodic,
        method,
        model.potential,
        model.k,
        stop,
        model.skin,
        fp,
        cp,
        progress_callback(progress, method),
        lp,
        np_,
        model.gravity * model.k,
        model.base_z,
    )
    extra = {"python_wall_time": time.perf_counter() - t0}
    if model.has_external:
        extra.update(gravity=model.gravity, base_z=model.base_z)
    extra.update(raw.get("newton", {}))
    return make_result(
        p,
        raw,
        method=method,
        model=model,
        ftol=stop.ftol,
        force_tol=stop.force_tol,
        max_steps=stop.max_steps,
        extra=extra,
    )
