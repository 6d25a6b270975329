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

from dataclasses import dataclass, field

import numpy as np

from forcehet._validate import integer, real_number
from forcehet.protocols.labels import LABELS, fraction_of
from forcehet.relax.minimizers import DEFAULT_FTOL, MinimizeResult, minimize
from forcehet.system.contact_network import contacts
from forcehet.system.lattice import fcc, random_packing
from forcehet.system.packing import Packing

#: A1 and A2 of the study: random initial positions minimised at these packing fractions.
PHI_A1 = 0.742
PHI_A2 = 0.64


@dataclass(frozen=True, eq=False)
class ProtocolResult:
    """One configuration made by a protocol.

    Attributes:
        packing: the final, minimised Packing.
        minimization: the MinimizeResult of the final minimisation.
        protocol: "vacancies", "bidisperse" or "amorphous".
        params: every argument that defines the run (protocol, seed, label, fraction,
            n_removed or n_resized, cells or n, phi, shrink, method, ftol, minimize_kwargs,
            n_initial), plain values only, so that ``remake(params)`` gives the same packing.
        jammed: the final packing is a jammed solid: the minimisation converged, the pressure
            is > 0 and the backbone (rattlers removed) has at least d (N_nr - 1) + 1 = 3 N_nr - 2
            contacts, the isostatic count of a periodic packing (z >= 6 - 4 / N_nr).
        initial: the packing handed to the minimiser (after removal and compression).
        selected: indices (into the initial fcc) of the removed or resized particles
            (empty for amorphous).
    """

    packing: Packing
    minimization: MinimizeResult
    protocol: str
    params: dict
    jammed: bool
    initial: Packing
    selected: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))


def _fraction(fraction, label) -> tuple:
    if label is not None:
        if fraction is not None and float(fraction) != fraction_of(label):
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


def _count(fraction: float, n: int) -> int:
    # Round half up (Python's round() rounds half to even, which nobody expects here).
    return int(np.floor(fraction * n + 0.5))


def is_jammed(result: MinimizeResult, min_contacts: int = 4) -> bool:
    """Jammed: converged, p > 0, and backbone contacts >= 3 (N_nr - 1) + 1 (see
    ProtocolResult.jammed)."""
    if not result.converged or not result.pressure > 0.0:
        return False
    c = contacts(result.packing, min_contacts=min_contacts)
    n_nr = c.n - c.n_rattlers
    return n_nr > 1 and int(np.count_nonzero(c.backbone)) >= 3 * (n_nr - 1) + 1


def _finish(protocol, initial, params, method, ftol, minimize_kwargs, selected):
    result = minimize(initial, method=method, ftol=ftol, **minimize_kwargs)
    # A progress callback is not part of what defines the run (and is not storable).
    stored = {k: v for k, v in minimize_kwargs.items() if k != "progress"}
    params.update(method=method, ftol=float(ftol), minimize_kwargs=stored)
    return ProtocolResult(
        packing=result.packing,
        minimization=result,
        protocol=protocol,
        params=params,
        jammed=is_jammed(result),
        initial=initial,
        selected=np.asarray(selected, dtype=np.int64),
    )


def _choose(cells, fraction, label, phi, seed):
    fraction, label = _fraction(fraction, label)
    phi = real_number(phi, "phi", low=0.0, high=1.0, low_open=True, high_open=True)
    seed = integer(seed, "seed", low=0)
    crystal = fcc(cells, phi=phi)
    n_sel = _count(fraction, crystal.n)
    if n_sel >= crystal.n:
        raise ValueError(f"fraction {fraction} would select all {crystal.n} particles")
    rng = np.random.default_rng(seed)
    selected = np.sort(rng.choice(crystal.n, size=n_sel, replace=False))
    cells_param = int(cells) if np.ndim(cells) == 0 else [int(c) for c in cells]
    params = dict(
        cells=cells_param, fraction=fraction, label=label, phi=phi, seed=seed, n_initial=crystal.n
    )
    return crystal, selected, params


#: Default minimisers per regime, the fastest to the default tolerance measured in
#: docs/tradeoffs.md at N = 2,000 and 16,384. CG for crystal-like packings (fewest seconds
#: per decade of tolerance) and for amorphous ones deep in the jammed phase (A1 at N =
#: 16,384: CG 7.3 s, L-BFGS 9.1 s, FIRE 15 s); L-BFGS near jamming (A2: the fastest at
#: N = 2,000 on both seeds; at 16,384 214 s against CG's 387 s and FIRE's 179 s, whose step
#: count there swings by 2-3x with round-off, and which missed 1e5 steps at N = 2,000).
CRYSTAL_METHOD = "cg"
AMORPHOUS_METHOD = "lbfgs"
DEEP_AMORPHOUS_METHOD = "cg"
#: Amorphous packings at or above this packing fraction count as deep in the jammed phase
#: (phi_J ~ 0.64 for monodisperse spheres; A1 is at 0.742, A2 at 0.64).
DEEP_PHI = 0.70


def amorphous_method(phi: float) -> str:
    """The default minimiser of `amorphous` at packing fraction phi (see DEEP_PHI)."""
    return DEEP_AMORPHOUS_METHOD if phi >= DEEP_PHI else AMORPHOUS_METHOD


def vacancies(
    cells,
    fraction: float | None = None,
    *,
    label: str | None = None,
    phi: float = 0.742,
    seed: int,
    method: str = CRYSTAL_METHOD,
    ftol: float = DEFAULT_FTOL,
    **minimize_kwargs,
) -> ProtocolResult:
    """Protocol (i): an fcc crystal with vacancies, compressed back to phi and minimised.

    Args:
        cells: fcc cells per axis (int >= 1 or three ints); N = 4 cells^3 before removal.
        fraction: delta N / N in [0, 1); n_removed = round(fraction N) (half up).
        label: instead of fraction, one of "C1".."C12" (forcehet.labels.LABELS).
        phi: packing fraction of the crystal and of the final packing, in (0, 1).
        seed: seed (>= 0) of the choice of removed particles.
        method, ftol, minimize_kwargs: passed to forcehet.minimize.

    Returns:
        ProtocolResult; params["n_removed"] is delta N.
    """
    crystal, selected, params = _choose(cells, fraction, label, phi, seed)
    keep = np.ones(crystal.n, dtype=bool)
    keep[selected] = False
    initial = crystal.subset(keep).with_phi(params["phi"])
    params.update(protocol="vacancies", n_removed=int(selected.size))
    return _finish("vacancies", initial, params, method, ftol, minimize_kwargs, selected)


def bidisperse(
    cells,
    fraction: float | None = None,
    *,
    label: str | None = None,
    shrink: float = 0.10,
    phi: float = 0.742,
    seed: int,
    method: str = CRYSTAL_METHOD,
    ftol: float = DEFAULT_FTOL,
    **minimize_kwargs,
) -> ProtocolResult:
    """Protocol (ii): fcc with a random fraction of the particles shrunk, back to phi, minimised.

    Args:
        cells, fraction, label, phi, seed, method, ftol, minimize_kwargs: as in `vacancies`.
        shrink: relative diameter reduction in (0, 1): chosen diameters become d (1 - shrink).

    Returns:
        ProtocolResult; params["n_resized"] (and "n_removed", the same count, for uniform
        tables) is delta N.
    """
    shrink = real_number(shrink, "shrink", low=0.0, high=1.0, low_open=True, high_open=True)
    crystal, selected, params = _choose(cells, fraction, label, phi, seed)
    radii = crystal.radii.copy()
    radii[selected] *= 1.0 - shrink
    initial = Packing(crystal.positions, radii, crystal.box, crystal.periodic)
    initial = initial.with_phi(params["phi"])
    params.update(
        protocol="bidisperse",
        shrink=shrink,
        n_resized=int(selected.size),
        n_removed=int(selected.size),
    )
    return _finish("bidisperse", initial, params, method, ftol, minimize_kwargs, selected)


def amorphous(
    n: int,
    phi: float,
    *,
    seed: int,
    method: str | None = None,
    ftol: float = DEFAULT_FTOL,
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
    seed = integer(seed, "seed", low=0)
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
    return _finish("amorphous", initial, params, method, ftol, minimize_kwargs, [])


def remake(params: dict) -> ProtocolResult:
    """Run again the protocol described by a ProtocolResult.params dict."""
    p = dict(params)
    kw = dict(p.get("minimize_kwargs") or {})
    common = dict(seed=p["seed"], method=p["method"], ftol=p["ftol"], **kw)
    if p["protocol"] == "vacancies":
        return vacancies(p["cells"], p["fraction"], phi=p["phi"], **common)
    if p["protocol"] == "bidisperse":
        return bidisperse(p["cells"], p["fraction"], shrink=p["shrink"], phi=p["phi"], **common)
    if p["protocol"] == "amorphous":
        return amorphous(p["n"], p["phi"], **common)
    raise ValueError(f"protocol must be vacancies, bidisperse or amorphous, got {p['protocol']!r}")


# Packings just above jamming (O'Hern et al. 2003 bisection in phi) live in jamming.py; they
# are a protocol too, so they are reachable as protocols.jammed.
