"""Energy minimisation: FIRE 2.0, Polak-Ribiere conjugate gradient, L-BFGS and FIRE-then-Newton
(the exact sparse Hessian, for packings near jamming), each one call into the core that runs to
convergence with the GIL released.

Stopping rule: max_i |F_i| <= ftol <F>, with <F> the mean contact force of the current
configuration (scale free), or max_i |F_i| <= force_tol when an absolute force_tol > 0 is
given. ``DEFAULT_FTOL`` is justified in docs/tradeoffs.md.
"""

from __future__ import annotations

import dataclasses
import functools
import time

from forcehet import _core
from forcehet._validate import as_mask, choice, real_number
from forcehet.relax.md import quench
from forcehet.relax.rattlers_apart import relax_apart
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
#: How a minimiser treats the rattlers: with everything else, or apart from the backbone
#: (forcehet.relax.rattlers_apart).
RATTLER_MODES = ("together", "apart")
#: Minimisers that can finish a quench (minimize(method="md", finish=...)): the damped MD
#: then runs only until max |F_i| <= settle_ftol <F>, and the minimiser takes it to ftol.
FINISHERS = ("fire", "cg", "lbfgs")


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
    pinned=None,
    rattlers: str = "together",
    **md_options,
) -> MinimizeResult:
    """Minimise the energy of p at fixed box.

    Args:
        p: the packing to relax (not modified).
        method: "fire" (FIRE 2.0), "cg" (Polak-Ribiere conjugate gradient), "lbfgs"
            (limited-memory BFGS, cpp/include/forcehet/lbfgs.hpp), "newton" (L-BFGS, or
            FIRE with newton={"descent": "fire"}, until max |F| <= switch_ftol <F>, then
            Newton steps on the exact sparse Hessian,
            cpp/include/forcehet/newton.hpp) or "md" (quenched, damped molecular dynamics;
            see forcehet.relax.quench, whose options md_options are). method="md" also takes
            finish (one of FINISHERS) and settle_ftol in [ftol, 1): the MD then stops at
            max |F_i| <= settle_ftol <F> and that minimiser relaxes the rest of the way to
            ftol (a damped MD's approach to its minimum is exponential with the slowest
            mode's rate; docs/performance.md, "Quenches finished by a minimiser", measures
            where the finished quench lands against the quench alone). The result's steps,
            evaluations, list builds and wall time are both phases' sums; its extra holds
            finish, settle_ftol, md_steps and finish_steps.
        ftol: relative force tolerance in (0, 1): stop at max_i |F_i| <= ftol <F>, or
            once max_i |F_i| is no more than round-off (stopped_by "round_off", as an
            unjammed packing ends; MinimizeResult).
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
        pinned: None, or an (N,) bool mask of particles held in place ("fire", "cg" and
            "lbfgs"): their net force is set to zero, so they do not move, and the force
            test runs over the free particles. The energy still holds their pairs.
        rattlers: "together" (every particle relaxes at once) or "apart": the backbone
            relaxes with the rattlers taken out, then the rattlers relax in their cages
            with the backbone pinned, and the whole packing must pass the same force test
            (forcehet.relax.rattlers_apart; for "fire", "cg", "lbfgs" and a finished quench,
            whose minimiser then relaxes this way; not under gravity, where every particle
            carries its weight).

    Returns:
        MinimizeResult.

    >>> import forcehet as fh
    >>> r = fh.minimize(fh.fcc(2).subset(slice(1, None)), method="cg")
    >>> r.converged, r.stopped_by
    (True, 'force')
    """
    method = choice(method, "method", METHODS)
    model = as_model(model)
    rattlers = choice(rattlers, "rattlers", RATTLER_MODES)
    if pinned is not None and method not in FINISHERS:
        raise ValueError(f"pinned takes method 'fire', 'cg' or 'lbfgs', not {method!r}")
    if rattlers == "apart":
        if method == "md":
            if md_options.get("finish") is None:
                raise ValueError(
                    "rattlers='apart' with method 'md' needs finish (one of "
                    f"{FINISHERS}): the damped MD itself relaxes every particle at once"
                )
            md_options["rattlers"] = rattlers
        elif method not in FINISHERS:
            raise ValueError(
                f"rattlers='apart' takes method 'fire', 'cg' or 'lbfgs', not {method!r}"
            )
        elif pinned is not None:
            raise ValueError("rattlers='apart' pins particles itself: pass pinned=None")
        else:
            return relax_apart(
                p,
                functools.partial(
                    minimize,
                    method=method,
                    model=model,
                    fire=fire,
                    cg=cg,
                    lbfgs=lbfgs,
                    progress=progress,
                    progress_every=progress_every,
                ),
                model=model,
                ftol=ftol,
                force_tol=force_tol,
                max_steps=max_steps,
            )
    if method == "md":
        finished = any(md_options.get(k) is not None for k in ("finish", "settle_ftol"))
        if not finished:  # finish=None and settle_ftol=None spelled out: a plain quench
            md_options.pop("finish", None)
            md_options.pop("settle_ftol", None)
        relax = _finished_quench if finished else quench
        return relax(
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
    if pinned is not None:
        pinned = as_mask(pinned, p.n, "pinned")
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
        pinned,
    )
    extra = {"python_wall_time": time.perf_counter() - t0}
    if pinned is not None:
        extra["pinned"] = int(pinned.sum())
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


def _finished_quench(
    p: Packing,
    *,
    model: Model,
    ftol: float,
    max_steps: int,
    force_tol: float,
    progress,
    progress_every: int,
    finish=None,
    settle_ftol=None,
    rattlers: str = "together",
    **md_options,
) -> MinimizeResult:
    """Damped MD until max |F_i| <= settle_ftol <F>, then the minimiser `finish` to ftol
    (or force_tol); max_steps bounds each phase."""
    if finish is None:
        raise ValueError(f"finish must be one of {FINISHERS} when settle_ftol is given")
    finish = choice(finish, "finish", FINISHERS)
    if settle_ftol is None:
        raise ValueError("settle_ftol must be given with finish (a value in [ftol, 1))")
    settle_ftol = real_number(settle_ftol, "settle_ftol", low=ftol, high=1.0, high_open=True)
    settled = quench(
        p,
        model=model,
        ftol=settle_ftol,
        max_steps=max_steps,
        progress=progress,
        progress_every=progress_every,
        **md_options,
    )
    if not settled.converged:  # interrupted or out of steps: the quench says so itself
        return settled
    done = minimize(
        settled.packing,
        method=finish,
        ftol=ftol,
        max_steps=max_steps,
        model=model,
        force_tol=force_tol,
        progress=progress,
        progress_every=progress_every,
        rattlers=rattlers,
    )
    extra = dict(settled.extra)
    extra.update(done.extra)
    extra.update(
        finish=finish,
        settle_ftol=settle_ftol,
        md_steps=settled.steps,
        finish_steps=done.steps,
        python_wall_time=settled.extra["python_wall_time"] + done.extra["python_wall_time"],
    )
    extra.pop("kinetic", None)  # the MD's, at the switch: not the final state's
    return dataclasses.replace(
        done,
        method="md",
        steps=settled.steps + done.steps,
        evaluations=settled.evaluations + done.evaluations,
        list_builds=settled.list_builds + done.list_builds,
        wall_time=settled.wall_time + done.wall_time,
        extra=extra,
    )
