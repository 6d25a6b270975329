"""Protocol (iii): packings sedimented under gravity on a flat base, periodic in x and y with
a free top (Packing periodic=(True, True, False); the box z length is only a reference).

Two starts: the fcc crystal at phi_fcc with a fraction of particles removed at random
(``sediment``), and random positions deposited from a dilute column (``sediment_amorphous``,
the study's GA). Both relax by damped MD under gravity until static (forcehet.relax.quench),
or, with finish="fire" (or "cg", "lbfgs"), by damped MD until the pile has formed and that
minimiser under gravity after it, or, with method="fire" (or "cg", "lbfgs"), by that
minimiser alone from the start.

Gravity is the dimensionless m g d0 / k. Its default 1e-4 keeps overlaps small: in a column
of L fcc layers along [001] the deepest contacts carry F = L m g / (2 sqrt 2), an overlap
F / (2 k) = 7e-4 d0 for the 40 layers of (20, 20, 20) cells, the size of the overlap of fcc
compressed to phi = 0.742 (6.8e-4).
"""

from __future__ import annotations

import numpy as np

from forcehet import _core
from forcehet._validate import as_seed, choice, integer, is_pair, real_number
from forcehet.analysis.profiles import normal_stress_profile, phi_profile, volume_between
from forcehet.protocols.crystal import _fraction
from forcehet.protocols.registry import protocol
from forcehet.protocols.result import ProtocolResult, is_jammed
from forcehet.protocols.selection import select_fraction
from forcehet.relax import FINISHERS, minimize
from forcehet.relax.result import model_params
from forcehet.system.contact_network import contacts
from forcehet.system.lattice import MAX_PARTICLES, PHI_FCC, cell_counts, fcc
from forcehet.system.model import Model, as_model
from forcehet.system.packing import Packing
from forcehet.system.space_order import space_order

__all__ = [
    "DEFAULT_GRAVITY",
    "DEFAULT_WINDOW",
    "in_window",
    "normal_stress_profile",
    "phi_profile",
    "sediment",
    "sediment_amorphous",
    "volume_between",
    "window_statistics",
]

#: m g d0 / k of protocol (iii) (see the module docstring).
DEFAULT_GRAVITY = 1e-4
#: Damping of the sedimentation (sqrt(k / m)). Particles above vacancies leave unstable
#: equilibria at a rate ~ curvature / gamma, so strong damping is slow; the column's slow modes
#: are underdamped below gamma ~ 0.1, so a little below that is fastest, with the same final
#: phi (the damping sweep is in docs/performance.md, "Dynamics").
SEDIMENT_DAMPING = 0.05
#: Static test of a sedimented packing: max |F_i| <= ftol <F> (mean contact force).
SEDIMENT_FTOL = 1e-8
#: Bound on the relaxation's steps, far above what a weakly diluted pile needs: a strongly
#: diluted crystal's pile collapses in avalanches for much longer, even when small
#: (docs/performance.md, "The paper scale, estimated before it runs", has the step counts);
#: the run stops as soon as it is static.
SEDIMENT_MAX_STEPS = 10_000_000
#: Default settle_ftol of a finished sedimentation: the damped MD stops at max |F_i| <= 0.1
#: <F>, while the pile still rearranges, and the minimiser does the rest; a much smaller value
#: leaves the minimiser only the static tail, which is not where the time goes (measured in
#: docs/performance.md, "Sedimentation finished by a minimiser").
SETTLE_FTOL = 0.1
#: (bottom, top) margins in d0 excluded from the depth average: above the base and below
#: the surface, where layering and the free top change phi.
DEFAULT_WINDOW = (5.0, 5.0)
#: The largest gravity accepted (m g d0 / k): one layer's weight then overlaps a contact by
#: a tenth of a diameter.
MAX_GRAVITY = 0.2
#: The largest overlap (d0) of the deepest contacts that the protocol accepts: beyond it the
#: column is no longer a packing of slightly overlapping spheres.
MAX_OVERLAP = 0.05


def in_window(result: ProtocolResult) -> np.ndarray:
    """(N,) bool: particles of a sediment whose centres lie in its depth window."""
    z = result.packing.positions[:, 2]
    return (z >= result.window[0]) & (z <= result.window[1])


def window_statistics(result: ProtocolResult) -> dict:
    """Contact numbers and forces of a sediment's bulk (its depth window), for P(z) and P(f).

    Returns a dict: "z" (contact numbers of the non-rattlers in the window; rattlers by
    particle contacts only, base contacts do not enter, and the window keeps away from the
    base), "f" (F / <F> over backbone contacts with both ends in the window, <F> their
    mean), "mean_force" (<F>, k d0), "rattler_fraction" (in the window).
    """
    c, inside = result.contacts, in_window(result)
    keep = inside & ~c.rattlers
    both = c.backbone & inside[c.i] & inside[c.j]
    forces = c.force[both]
    mean = float(forces.mean()) if forces.size else float("nan")
    return {
        "z": c.z_backbone[keep],
        "f": forces / mean if forces.size else forces,
        "mean_force": mean,
        "rattler_fraction": float(np.count_nonzero(inside & c.rattlers))
        / max(1, int(np.count_nonzero(inside))),
    }


def _relax(
    initial: Packing,
    protocol: str,
    params: dict,
    *,
    model: Model,
    damping,
    dt,
    ftol,
    max_steps,
    window,
    bin_width,
    progress,
    finish,
    settle_ftol,
    method="md",
) -> ProtocolResult:
    top = float(np.max(initial.positions[:, 2] + initial.radii))
    if top - window[1] <= window[0]:
        raise ValueError(f"window={window}: the pile (height {top:.2f} d0) is too thin for it")
    if method == "md":
        relaxed = minimize(
            initial,
            method="md",
            model=model,
            ftol=ftol,
            max_steps=max_steps,
            progress=progress,
            damping=damping,
            dt=dt,
            **({} if finish is None else {"finish": finish, "settle_ftol": settle_ftol}),
        )
        md_steps = int(relaxed.extra.get("md_steps", relaxed.steps))
        finish_steps = int(relaxed.extra.get("finish_steps", 0))
    else:  # the minimiser under gravity from the start
        relaxed = minimize(
            initial, method=method, model=model, ftol=ftol, max_steps=max_steps, progress=progress
        )
        md_steps, finish_steps = 0, relaxed.steps
    final = relaxed.packing
    if np.min(final.positions[:, 2]) < model.base_z:
        raise ValueError(
            f"gravity={model.gravity}: the weight pushed particles through the base (lowest "
            f"centre at z = {np.min(final.positions[:, 2]):.3g}); use a weaker gravity"
        )
    load = _core.scene_evaluate(
        final.positions,
        final.radii,
        final.box,
        final.periodic,
        model.potential,
        model.k,
        model.gravity * model.k,
        model.base_z,
    )
    surface = float(np.max(final.positions[:, 2] + final.radii))
    z_lo, z_hi = window[0], surface - window[1]
    if z_hi <= z_lo:
        raise ValueError(
            f"window={window}: the pile settled to height {surface:.2f} d0, too thin for the "
            f"depth window (gravity={model.gravity} compacts it; use more layers or a smaller "
            "window)"
        )
    area = final.box[0] * final.box[1]
    phi = volume_between(final, z_lo, z_hi) / (area * (z_hi - z_lo))
    zc, prof = phi_profile(final, 0.0, bin_width, surface)
    c = contacts(final, model.pair)
    params.update(model_params(model))
    return ProtocolResult(
        packing=final,
        minimization=relaxed,
        protocol=protocol,
        params=params,
        jammed=is_jammed(relaxed, model),
        initial=initial,
        details={
            "base_z": model.base_z,
            "surface_z": surface,
            "window": (z_lo, z_hi),
            "phi_bulk": float(phi),
            "profile_z": zc,
            "profile_phi": prof,
            "contacts": c,
            "base_contacts": int(load["base_contacts"]),
            "base_force": float(load["base_force"]),
            "md_steps": md_steps,
            "finish_steps": finish_steps,
        },
    )


def _finish(finish, settle_ftol, ftol, method) -> tuple:
    """(method, finish, settle_ftol) checked: a finish needs the damped MD it finishes."""
    method = choice(method, "method", ("md", *FINISHERS))
    settle_ftol = real_number(settle_ftol, "settle_ftol", low=ftol, high=1.0, high_open=True)
    if finish is None:
        return method, None, None
    if method != "md":
        raise ValueError(
            f"finish={finish!r} ends a damped MD: it needs method='md', not {method!r}"
        )
    return method, choice(finish, "finish", FINISHERS), settle_ftol


def _common(gravity, damping, ftol, max_steps, window, bin_width, seed, model):
    gravity = real_number(gravity, "gravity", low=0.0, high=MAX_GRAVITY, low_open=True)
    damping = real_number(damping, "damping", low=0.0, low_open=True)
    ftol = real_number(ftol, "ftol", low=0.0, high=1.0, low_open=True, high_open=True)
    max_steps = integer(max_steps, "max_steps", low=1, high=2**62)
    if not is_pair(window):
        raise ValueError(f"window must be (bottom, top) margins in d0, got {window!r}")
    window = tuple(real_number(w, "window", low=0.0) for w in window)
    bin_width = real_number(bin_width, "bin_width", low=0.0, low_open=True)
    seed = as_seed(seed)
    model = as_model(model)
    if model.has_external:
        raise ValueError("model: give the pair model; the protocol adds gravity and the base")
    scene = model.replace(gravity=gravity, base_z=0.0)
    return gravity, damping, ftol, max_steps, window, bin_width, seed, scene


def _check_load(gravity: float, layers: float) -> None:
    # The deepest contacts carry about the weight of the column above them, F ~ layers m g;
    # an overlap F / (2 k) beyond MAX_OVERLAP is no longer a small-overlap soft-sphere packing.
    overlap = layers * gravity / 2.0
    if overlap > MAX_OVERLAP:
        raise ValueError(
            f"gravity={gravity}: a column of {layers:.0f} layers would overlap its deepest "
            f"contacts by ~{overlap:.2g} d0 (> {MAX_OVERLAP}); use gravity <= "
            f"{2.0 * MAX_OVERLAP / layers:.2g}"
        )


@protocol("sediment")
def sediment(
    cells=(20, 20, 20),
    fraction: float | None = None,
    *,
    label: str | None = None,
    gravity: float = DEFAULT_GRAVITY,
    seed=0,
    damping: float = SEDIMENT_DAMPING,
    dt: float | None = None,
    ftol: float = SEDIMENT_FTOL,
    max_steps: int = SEDIMENT_MAX_STEPS,
    window=DEFAULT_WINDOW,
    bin_width: float = 0.5,
    model: Model | None = None,
    progress=None,
    finish: str | None = None,
    settle_ftol: float = SETTLE_FTOL,
    method: str = "md",
) -> ProtocolResult:
    """Protocol (iii): fcc at phi_fcc on a flat base, a fraction removed, relaxed under gravity.

    Args:
        cells: fcc cells (n_x, n_y, n_z) (int or 3 ints); N = 4 n_x n_y n_z (32,000 for the
            default), [001] layers stacked along z, the lowest layer touching the base z = 0.
        fraction: delta N / N in [0, 1) removed at random (protocols.selection), or
        label: one of "C1".."C12" instead (default: no removal).
        gravity: m g d0 / k in (0, MAX_GRAVITY], and small enough that the deepest overlaps
            stay below MAX_OVERLAP.
        seed: seed of the removal.
        damping, dt, ftol, max_steps: the damped-MD relaxation (forcehet.relax.quench).
        finish: None (damped MD until static, the study's protocol) or one of FINISHERS:
            damped MD only until max |F_i| <= settle_ftol <F>, then that minimiser under
            gravity to ftol (docs/performance.md, "Sedimentation finished by a minimiser",
            measures the saving and the packings at settle_ftol = 0.1). max_steps bounds
            each of the two stages; an MD stage that reaches it ends the relaxation there,
            unconverged (ConvergenceWarning), without the minimiser.
        settle_ftol: in [ftol, 1), the switch of a finished sedimentation.
        method: "md" (damped MD, the study's) or one of FINISHERS: that minimiser under
            gravity from the start instead, without MD (damping and dt unused; a different
            relaxation path, whose packings docs/performance.md, "Sedimentation by a
            minimiser alone", compares with MD's).
        window: (bottom, top) margins (d0) excluded from the depth-averaged phi.
        bin_width: slab width of the phi(z) profile (d0).
        model: the pair Model (None: harmonic, k = 1); the protocol adds gravity and the base.

    Returns:
        ProtocolResult with details base_z, surface_z (top of the pile), window (z_lo, z_hi)
        and phi_bulk (packing fraction in it), profile_z and profile_phi (slab centres and phi,
        exact sphere-slab volumes), contacts (particle-particle, forcehet.Contacts),
        base_contacts and base_force (= the total weight N m g when static), md_steps (the
        damped MD's, 0 with a minimiser for method) and finish_steps (the minimiser's, 0
        by damped MD alone).
    """
    nx, ny, nz = cell_counts(cells)
    fraction, label = _fraction(0.0 if fraction is None and label is None else fraction, label)
    gravity, damping, ftol, max_steps, window, bin_width, seed, scene = _common(
        gravity, damping, ftol, max_steps, window, bin_width, seed, model
    )
    method, finish, settle_ftol = _finish(finish, settle_ftol, ftol, method)
    _check_load(gravity, 2 * nz)
    crystal = fcc((nx, ny, nz), phi=PHI_FCC)
    keep = np.ones(crystal.n, dtype=bool)
    keep[select_fraction(crystal.n, fraction, seed)] = False
    removed = int(crystal.n - np.count_nonzero(keep))
    x = crystal.positions[keep].copy()
    x[:, 2] -= np.min(x[:, 2]) - 0.5  # the lowest layer rests on the base z = 0
    initial = Packing(x, crystal.radii[keep], crystal.box, (True, True, False))
    params = dict(
        cells=(nx, ny, nz),
        fraction=fraction,
        label=label,
        removed=removed,
        gravity=gravity,
        seed=seed,
        damping=damping,
        dt=dt,
        ftol=ftol,
        max_steps=max_steps,
        window=window,
        bin_width=bin_width,
        **({} if finish is None else {"finish": finish, "settle_ftol": settle_ftol}),
        **({} if method == "md" else {"method": method}),
    )
    return _relax(
        initial,
        "sediment",
        params,
        model=scene,
        damping=damping,
        dt=dt,
        ftol=ftol,
        max_steps=max_steps,
        window=window,
        bin_width=bin_width,
        progress=progress,
        finish=finish,
        settle_ftol=settle_ftol,
        method=method,
    )


@protocol("sediment_amorphous")
def sediment_amorphous(
    n: int | None = None,
    *,
    cells=None,
    width: float | None = None,
    phi_initial: float = 0.3,
    gravity: float = DEFAULT_GRAVITY,
    seed=0,
    damping: float = SEDIMENT_DAMPING,
    dt: float | None = None,
    ftol: float = SEDIMENT_FTOL,
    max_steps: int = SEDIMENT_MAX_STEPS,
    window=DEFAULT_WINDOW,
    bin_width: float = 0.5,
    model: Model | None = None,
    progress=None,
    finish: str | None = None,
    settle_ftol: float = SETTLE_FTOL,
    method: str = "md",
) -> ProtocolResult:
    """GA: random positions in a dilute column deposited under gravity on the base.

    Args:
        n: particles (d = 1); default that of the fcc column of `cells`.
        cells: the fcc cells (n_x, n_y, n_z) of a protocol (iii) column to match: n and the
            width default to its 4 n_x n_y n_z spheres and its lateral side n_x sqrt(2) d0
            (default (20, 20, 20): 32,000 spheres).
        width: lateral box side L_x = L_y (d0).
        phi_initial: packing fraction of the initial column in (0, 0.5]; its overlaps are
            removed by FIRE (no gravity) before the deposition.
        the rest: as in ``sediment`` (seed draws the initial positions; finish and
            settle_ftol end the deposition with a minimiser the same way, and method
            deposits it by a minimiser under gravity instead of damped MD).
    """
    nx, ny, nz = cell_counts((20, 20, 20) if cells is None else cells)
    n = integer(4 * nx * ny * nz if n is None else n, "n", low=1, high=MAX_PARTICLES)
    width = real_number(nx * np.sqrt(2.0) if width is None else width, "width", low=0.0,
                        low_open=True)  # fmt: skip
    phi_initial = real_number(phi_initial, "phi_initial", low=0.0, high=0.5, low_open=True)
    gravity, damping, ftol, max_steps, window, bin_width, seed, scene = _common(
        gravity, damping, ftol, max_steps, window, bin_width, seed, model
    )
    method, finish, settle_ftol = _finish(finish, settle_ftol, ftol, method)
    # Settled near random close packing, the column is about n / (0.64 width^2) d0 high.
    _check_load(gravity, n * np.pi / 6.0 / (0.64 * width * width))
    height = n * np.pi / 6.0 / (phi_initial * width * width)
    rng = np.random.default_rng(seed)
    box = np.array([width, width, height])
    x = space_order(rng.uniform(0.0, 1.0, size=(n, 3)) * box, np.full(n, 0.5), box)
    loose = Packing(x, np.full(n, 0.5), box, (True, True, False))
    # Remove the overlaps of the random start at zero gravity (E -> 0 well below jamming).
    spread = minimize(loose, ftol=0.5, force_tol=1e-12, model=scene.pair)
    x = spread.packing.positions.copy()
    x[:, 2] -= np.min(x[:, 2]) - 0.5
    initial = loose.with_positions(x)
    params = dict(
        n=n,
        width=width,
        phi_initial=phi_initial,
        gravity=gravity,
        seed=seed,
        damping=damping,
        dt=dt,
        ftol=ftol,
        max_steps=max_steps,
        window=window,
        bin_width=bin_width,
        **({} if finish is None else {"finish": finish, "settle_ftol": settle_ftol}),
        **({} if method == "md" else {"method": method}),
    )
    return _relax(
        initial,
        "sediment_amorphous",
        params,
        model=scene,
        damping=damping,
        dt=dt,
        ftol=ftol,
        max_steps=max_steps,
        window=window,
        bin_width=bin_width,
        progress=progress,
        finish=finish,
        settle_ftol=settle_ftol,
        method=method,
    )
