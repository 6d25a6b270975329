"""Relaxing the backbone and the rattlers apart.

A rattler (fewer than d + 1 = 4 contacts, found iteratively) carries no force at a minimum:
it sits anywhere in its cage out of contact. Relaxed together with the backbone, a barely
touching rattler is the slowest part of the tail: its few tiny contacts keep opening and
closing, each change is a kink in the energy that the minimiser's line searches and memory
stumble over, and their small forces keep pulling the backbone while it creeps. In large,
strongly disordered packings that makes the tail of CG and FIRE several times longer.

Apart, the minimiser first relaxes all particles together until max |F_i| <= SWITCH_FTOL
<F>, by when the contact network has stopped rearranging and the rattlers are the rattlers
of the minimum (a rattler found earlier may still be caged in by the backbone's last moves
and rejoin it). Then each round takes three steps:

1. the backbone alone (the packing with its rattlers taken out) to the force test, a
   smooth problem without them;
2. the rattlers alone, with the backbone pinned where step 1 left it: each slides out of
   contact in its cage, a small problem in a fixed landscape;
3. the whole packing, starting from there, must pass the same force test as a relaxation
   of all particles together (max |F_i| <= ftol <F> over every particle). If it does not
   (a rattler's cage closed on it while the backbone relaxed, so it holds 4 contacts now),
   the next round starts from there with the rattlers found again; in the last round the
   minimiser relaxes all particles together to the end.

The stored packing is therefore a minimum by the usual rule; only the path to it differs.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from collections.abc import Callable

from forcehet.errors import ConvergenceWarning
from forcehet.relax.result import MinimizeResult, warn_unconverged
from forcehet.system.contact_network import contacts
from forcehet.system.model import Model
from forcehet.system.packing import Packing

#: Rounds of (backbone, rattlers, whole packing) before giving up.
MAX_ROUNDS = 3
#: max |F_i| / <F> down to which all particles relax together before the rounds: below it
#: the contact network no longer rearranges in the strongly disordered crystals measured in
#: docs/performance.md ("Rattlers apart"), while the slow tail the rattlers cause comes later.
SWITCH_FTOL = 1e-6


def relax_apart(
    p: Packing,
    relax: Callable[..., MinimizeResult],
    *,
    model: Model,
    ftol: float,
    force_tol: float,
    max_steps: int,
) -> MinimizeResult:
    """Relax p with its backbone and its rattlers apart (module docstring).

    Args:
        p: the packing (periodic or with a free top but no gravity).
        relax: one minimiser call, relax(packing, ftol=..., force_tol=..., max_steps=...,
            pinned=...) -> MinimizeResult, with the method, model and progress fixed.
        model: the Model (no gravity).
        ftol, force_tol: the force test, as minimize's.
        max_steps: bounds each call; the whole packing's call (step 3) takes one step but
            in the last round.

    Returns:
        The last call's MinimizeResult over the whole packing, with steps, evaluations,
        list builds and wall time summed over every call, and extra: rattlers "apart",
        rounds (0 when the relaxation together already met the test), rattlers_out
        (rattlers taken out in the last round), together_steps, and backbone_steps,
        cage_steps and whole_steps (summed over rounds).
    """
    if model.gravity > 0.0:
        raise ValueError(
            "rattlers='apart' needs a scene without gravity: under gravity every particle "
            f"carries its weight and none is a rattler (gravity={model.gravity})"
        )
    with warnings.catch_warnings():  # the steps' own; the result warns once below
        warnings.simplefilter("ignore", ConvergenceWarning)
        test = functools.partial(relax, ftol=ftol, force_tol=force_tol)
        result = _rounds(p, relax, test, model, ftol, force_tol, max_steps)
    if not result.converged:
        warn_unconverged(result, stacklevel=3)
    return result


def _rounds(p: Packing, relax, test, model: Model, ftol, force_tol, max_steps) -> MinimizeResult:
    calls: list[MinimizeResult] = []
    counts = {"together_steps": 0, "backbone_steps": 0, "cage_steps": 0, "whole_steps": 0}
    final_test = force_tol == 0.0 and ftol >= SWITCH_FTOL
    together = (test if final_test else relax)(
        p, max_steps=max_steps, **({} if final_test else {"ftol": SWITCH_FTOL, "force_tol": 0.0})
    )
    calls.append(together)
    counts["together_steps"] = together.steps
    if final_test or not together.converged:  # the switch is the test, or out of steps
        return _summed(together, calls, counts, 0, None, max_steps)
    current = together.packing
    for round_ in range(1, MAX_ROUNDS + 1):
        out = contacts(current, model.pair).rattlers
        if out.all():
            raise ValueError(
                "rattlers='apart': every particle is a rattler (no backbone to relax); relax "
                "them together"
            )
        positions = current.positions.copy()
        if out.any():
            backbone = test(current.subset(~out), max_steps=max_steps)
            calls.append(backbone)
            counts["backbone_steps"] += backbone.steps
            positions[~out] = backbone.packing.positions
            if not backbone.converged:
                stopped = _stopped(backbone, current.with_positions(positions), test)
                calls.append(stopped)
                counts["whole_steps"] += stopped.steps
                return _summed(stopped, calls, counts, round_, out, max_steps)
            cage = test(current.with_positions(positions), max_steps=max_steps, pinned=~out)
            calls.append(cage)
            counts["cage_steps"] += cage.steps
            positions = cage.packing.positions
            if not cage.converged:
                stopped = _stopped(cage, cage.packing, test)
                calls.append(stopped)
                counts["whole_steps"] += stopped.steps
                return _summed(stopped, calls, counts, round_, out, max_steps)
        last = round_ == MAX_ROUNDS
        # A minimum reached apart passes at once; a rattler whose cage closed on it while
        # the backbone relaxed holds 4 contacts now and starts the next round as backbone.
        whole = test(current.with_positions(positions), max_steps=max_steps if last else 1)
        calls.append(whole)
        counts["whole_steps"] += whole.steps
        if whole.converged or whole.stopped_by == "interrupted" or last:
            return _summed(whole, calls, counts, round_, out, max_steps)
        current = whole.packing
    raise AssertionError("unreachable")


def _stopped(stage: MinimizeResult, whole: Packing, test) -> MinimizeResult:
    """The result over the whole packing of a round whose backbone or cage stage stopped
    (out of steps or interrupted): the stage's own result is over part of the particles (its
    packing, or its force test), so the whole packing is evaluated by one more call of a
    single step, and keeps the stage's reason unless that call meets the test."""
    result = test(whole, max_steps=1)
    if result.converged:
        return result
    return dataclasses.replace(result, stopped_by=stage.stopped_by)


def _summed(last: MinimizeResult, calls, counts, rounds: int, out, max_steps) -> MinimizeResult:
    extra = dict(last.extra)
    extra.pop("pinned", None)
    extra.update(
        rattlers="apart",
        rounds=rounds,
        rattlers_out=0 if out is None else int(out.sum()),
        python_wall_time=sum(c.extra.get("python_wall_time", 0.0) for c in calls),
        **counts,
    )
    return dataclasses.replace(
        last,
        steps=sum(c.steps for c in calls),
        evaluations=sum(c.evaluations for c in calls),
        list_builds=sum(c.list_builds for c in calls),
        wall_time=sum(c.wall_time for c in calls),
        max_steps=max_steps,
        extra=extra,
    )
