"""The packing protocols of the study, each one seeded call that returns everything needed
to store the configuration and make it again bit for bit.

- protocol (i), `vacancies`: fcc at phi, remove round(fraction N) particles chosen at random,
  compress affinely back to phi, minimise.
- protocol (ii), `bidisperse`: as (i), but the chosen particles keep their place and have
  their diameters multiplied by (1 - shrink); back to phi; minimise.
- `amorphous`: uniformly random positions minimised at phi (A1: phi = 0.742, A2: 0.64).

Randomness: one ``numpy.random.default_rng(seed)`` per call, used only to choose the
particles (or, for `amorphous`, the positions); the minimisers are deterministic, so the
same arguments give bitwise the same packing.
"""

from __future__ import annotations

import numpy as np

from forcehet._validate import as_seed, integer, real_number
from forcehet.protocols.labels import LABELS, fraction_of
from forcehet.protocols.registry import protocol
from forcehet.protocols.result import ProtocolResult, is_jammed
from forcehet.protocols.selection import select_fraction
from forcehet.relax import DEFAULT_FTOL, minimize
from forcehet.relax.result import model_params
from forcehet.system.lattice import fcc, random_packing
from forcehet.system.model import Model, as_model
from forcehet.system.packing import Packing

#: A1 and A2 of the study: random initial positions minimised at these packing fractions.
PHI_A1 = 0.742
PHI_A2 = 0.64


def _fraction(fraction, label) -> tuple:
    if label is not None:
        if fraction is not None:
            fraction = real_number(fraction, "fraction", low=0.0, high=1.0, high_open=True)
        if fraction is not None and fraction != fraction_of(label):
            raise ValueError(
                f"give fraction or label, not both different: label {label!r} is "
                f"{fraction_of(label)}, fraction is {fraction!r}"
            )
        return fraction_of(label), label
    if fraction is None:
        raise ValueError("fraction: give a fraction in [0, 1) or a label ('C1'..'C12')")
    fraction = real_number(fraction, "fraction", low=0.0, high=1.0, high_open=True)
    # A fraction that is one of the study's names gets its label (C6 for 0.06), else None.
    named = [name for name, value in LABELS.items() if value == fraction]
    return fraction, (named[0] if named else None)


def _finish(protocol, initial, params, method, ftol, model, minimize_kwargs, selected, result):
    # A progress callback is not part of what defines the run (and is not storable).
    stored = {k: v for k, v in minimize_kwargs.items() if k != "progress"}
    params.update(method=method, ftol=float(ftol), minimize_kwargs=stored, **model_params(model))
    return ProtocolResult(
        packing=result.packing,
        minimization=result,
        protocol=protocol,
        params=params,
        jammed=is_jammed(result, model),
        initial=initial,
        selected=np.asarray(np.sort(selected), dtype=np.int64),
    )


def _requench(crystal, batches, change, phi, method, ftol, model, minimize_kwargs):
    """Apply `change` (current packing, batch of original indices) -> packing batch by batch,
    each time compressing back to phi and minimising; (the first packing minimised, the last
    minimisation)."""
    current, result, initial = crystal, None, None
    for batch in batches:
        current = change(current, batch).with_phi(phi)
        initial = current if initial is None else initial
        result = minimize(current, method=method, ftol=ftol, model=model, **minimize_kwargs)
        current = result.packing
    return initial, result


def _choose(cells, fraction, label, phi, seed, steps):
    fraction, label = _fraction(fraction, label)
    phi = real_number(phi, "phi", low=0.0, high=1.0, low_open=True, high_open=True)
    seed = as_seed(seed)
    steps = integer(steps, "steps", low=1)
    crystal = fcc(cells, phi=phi)
    selected = select_fraction(crystal.n, fraction, seed, sort=False)
    if steps > max(1, selected.size):
        raise ValueError(f"steps must be in [1, {max(1, selected.size)}] (the selected count)")
    cells_param = int(cells) if np.ndim(cells) == 0 else [int(c) for c in cells]
    params = dict(
        cells=cells_param,
        fraction=fraction,
        label=label,
        phi=phi,
        seed=seed,
        steps=steps,
        n_initial=crystal.n,
    )
    # Removal in several steps takes the random choice in the order it was drawn, so each
    # step is itself a uniform random fraction of what is left.
    return crystal, selected, np.array_split(selected, steps), params


#: Default minimisers per regime, the fastest to the default tolerance in the measurements of
#: docs/tradeoffs.md ("Which minimiser in which regime"): CG for crystal-like packings and
#: for amorphous ones deep in the jammed phase; L-BFGS near jamming, where FIRE's step count
#: swings with round-off.
CRYSTAL_METHOD = "cg"
AMORPHOUS_METHOD = "lbfgs"
DEEP_AMORPHOUS_METHOD = "cg"
#: Amorphous packings at or above this packing fraction count as deep in the jammed phase
#: (phi_J ~ 0.64 for monodisperse spheres; A1 is at 0.742, A2 at 0.64).
DEEP_PHI = 0.70


def amorphous_method(phi: float) -> str:
    """The default minimiser of `amorphous` at packing fraction phi (see DEEP_PHI)."""
    return DEEP_AMORPHOUS_METHOD if phi >= DEEP_PHI else AMORPHOUS_METHOD


@protocol("vacancies")
def vacancies(
    cells,
    fraction: float | None = None,
    *,
    label: str | None = None,
    phi: float = 0.742,
    seed,
    steps: int = 1,
    method: str = CRYSTAL_METHOD,
    ftol: float = DEFAULT_FTOL,
    model: Model | None = None,
    **minimize_kwargs,
) -> ProtocolResult:
    """Protocol (i): an fcc crystal with vacancies, compressed back to phi and minimised.

    Args:
        cells: fcc cells per axis (int >= 1 or three ints); N = 4 cells^3 before removal.
        fraction: delta N / N in [0, 1); n_removed = round(fraction N) (half up).
        label: instead of fraction, one of "C1".."C12" (forcehet.labels.LABELS).
        phi: packing fraction of the crystal and of the final packing, in (0, 1).
        seed: seed of the choice of removed particles (int >= 0, or a SeedSequence or
            Generator, stored as the int it gives).
        steps: remove the particles in this many equal random batches, compressing back to
            phi and minimising after each (1: all at once, the study's protocol).
        method, ftol, model, minimize_kwargs: passed to forcehet.minimize.

    Returns:
        ProtocolResult; params["n_removed"] is delta N.
    """
    model = as_model(model)
    crystal, selected, batches, params = _choose(cells, fraction, label, phi, seed, steps)
    alive = [np.arange(crystal.n)]  # original index of each particle still there

    def remove(current: Packing, batch: np.ndarray) -> Packing:
        stays = ~np.isin(alive[0], batch)
        alive[0] = alive[0][stays]
        return current.subset(stays)

    initial, result = _requench(
        crystal, batches, remove, params["phi"], method, ftol, model, minimize_kwargs
    )
    params.update(protocol="vacancies", n_removed=int(selected.size))
    return _finish(
        "vacancies", initial, params, method, ftol, model, minimize_kwargs, selected, result
    )


@protocol("bidisperse")
def bidisperse(
    cells,
    fraction: float | None = None,
    *,
    label: str | None = None,
    shrink: float = 0.10,
    phi: float = 0.742,
    seed,
    steps: int = 1,
    method: str = CRYSTAL_METHOD,
    ftol: float = DEFAULT_FTOL,
    model: Model | None = None,
    **minimize_kwargs,
) -> ProtocolResult:
    """Protocol (ii): fcc with a random fraction of the particles shrunk, back to phi, minimised.

    Args:
        cells, fraction, label, phi, seed, steps, method, ftol, model, minimize_kwargs: as
            in `vacancies` (steps: resize in batches, re-quenching after each).
        shrink: relative diameter reduction in (0, 1): chosen diameters become d (1 - shrink).

    Returns:
        ProtocolResult; params["n_resized"] (and "n_removed", the same count, for uniform
        tables) is delta N.
    """
    shrink = real_number(shrink, "shrink", low=0.0, high=1.0, low_open=True, high_open=True)
    model = as_model(model)
    crystal, selected, batches, params = _choose(cells, fraction, label, phi, seed, steps)

    def resize(current: Packing, batch: np.ndarray) -> Packing:
        radii = current.radii.copy()
        radii[batch] *= 1.0 - shrink
        return Packing(current.positions, radii, current.box, current.periodic)

    initial, result = _requench(
        crystal, batches, resize, params["phi"], method, ftol, model, minimize_kwargs
    )
    params.update(
        protocol="bidisperse",
        shrink=shrink,
        n_resized=int(selected.size),
        n_removed=int(selected.size),
    )
    return _finish(
        "bidisperse", initial, params, method, ftol, model, minimize_kwargs, selected, result
    )


@protocol("amorphous")
def amorphous(
    n: int,
    phi: float,
    *,
    seed,
    method: str | None = None,
    ftol: float = DEFAULT_FTOL,
    model: Model | None = None,
    **minimize_kwargs,
) -> ProtocolResult:
    """A1 / A2: n uniformly random spheres (d = 1) minimised at packing fraction phi.

    Args:
        n: number of particles, >= 2.
        phi: packing fraction in (0, 1): PHI_A1 = 0.742, PHI_A2 = 0.64.
        seed: seed (>= 0) of the random initial positions.
        method: minimiser; None picks `amorphous_method(phi)` (CG deep in the jammed phase,
            L-BFGS near jamming).
        ftol, minimize_kwargs: passed to forcehet.minimize.

    Returns:
        ProtocolResult. Check `.jammed`: below jamming a draw relaxes to an unjammed state
        (zero pressure or too few contacts) and is reported as such, never as jammed.
    """
    n = integer(n, "n", low=2)
    phi = real_number(phi, "phi", low=0.0, high=1.0, low_open=True, high_open=True)
    seed = as_seed(seed)
    model = as_model(model)
    if method is None:
        method = amorphous_method(phi)
    initial = random_packing(n, phi, seed)
    params = dict(
        protocol="amorphous",
        n=n,
        phi=phi,
        seed=seed,
        label=None,
        fraction=0.0,
        n_removed=0,
        n_initial=n,
    )
    result = minimize(initial, method=method, ftol=ftol, model=model, **minimize_kwargs)
    return _finish("amorphous", initial, params, method, ftol, model, minimize_kwargs, [], result)
