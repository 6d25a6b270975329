"""Protocol (iii): packings sedimented under gravity on a flat base, periodic in x and y with
a free top (Packing periodic=(True, True, False); the box z length is only a reference).

Two starts: the fcc crystal at phi_fcc with a fraction of particles removed at random
(``sediment``), and random positions deposited from a dilute column (``sediment_amorphous``,
the study's GA). Both relax by damped MD under gravity until static (forcehet.dynamics).

Gravity is the dimensionless m g d0 / k. Its default 1e-4 keeps overlaps small: in a column
of L fcc layers along [001] the deepest contacts carry F = L m g / (2 sqrt 2), an overlap
F / (2 k) = 7e-4 d0 for the 40 layers of (20, 20, 20) cells, the size of the overlap of fcc
compressed to phi = 0.742 (6.8e-4).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from forcehet import _core
from forcehet._validate import integer, real_number
from forcehet.relax.md import quench
from forcehet.relax.minimizers import DEFAULT_SKIN, MinimizeResult, minimize
from forcehet.system.contact_network import Contacts, contacts
from forcehet.system.lattice import PHI_FCC, _cells3, fcc
from forcehet.system.model import check_potential
from forcehet.system.packing import Packing

#: m g d0 / k of protocol (iii) (see the module docstring).
DEFAULT_GRAVITY = 1e-4
#: Damping of the sedimentation (1 / time). Particles above vacancies leave unstable
#: equilibria at a rate ~ curvature / gamma, and the column's slow modes are underdamped below
#: gamma ~ 0.1: measured on (5, 5, 8) cells with fraction 0.06, gamma = 0.03, 0.05, 0.1, 0.3, 1
#: took 28k, 33k, 56k, 158k, 524k steps to static (dt = 0.1), all to the same phi.
SEDIMENT_DAMPING = 0.05
#: Static test of a sedimented packing: max |F_i| <= ftol <F> (mean contact force).
SEDIMENT_FTOL = 1e-8
#: (bottom, top) margins in d0 excluded from the depth average: above the base and below
#: the surface, where layering and the free top change phi.
DEFAULT_WINDOW = (5.0, 5.0)


@dataclass(frozen=True, eq=False)
class SedimentResult:
    """A sedimented packing and what was measured on it.

    Attributes:
        packing: final Packing (periodic (True, True, False)), base at z = base_z.
        minimization: MinimizeResult of the damped-MD relaxation under gravity (its energy
            includes the gravitational and base energies; its stress uses the reference box).
        protocol: "iii" (fcc start) or "GA" (amorphous start).
        params: every parameter of the run, seed included.
        jammed: relaxation static and with a contact network.
        initial: the Packing before relaxation.
        base_z: height of the base; surface_z: max_i (z_i + r_i), the top of the pile.
        window: (z_lo, z_hi) of the depth average; phi: packing fraction in it (NaN if the
            pile settled below the window).
        profile_z, profile_phi: centres of the slabs and phi in each (exact sphere-slab
            volumes), from the base to the top.
        contacts: particle-particle contacts (forcehet.Contacts; base contacts not included).
        base_contacts: particles touching the base; base_force: total force on the base
            (= total weight N m g when static).
    """

    packing: Packing
    minimization: MinimizeResult
    protocol: str
    params: dict
    jammed: bool
    initial: Packing
    base_z: float
    surface_z: float
    window: tuple
    phi: float
    profile_z: np.ndarray
    profile_phi: np.ndarray
    contacts: Contacts
    base_contacts: int
    base_force: float
    extra: dict = field(default_factory=dict)

    @property
    def in_window(self) -> np.ndarray:
        """(N,) bool: particles whose centres lie in the depth window."""
        z = self.packing.positions[:, 2]
        return (z >= self.window[0]) & (z <= self.window[1])

    def window_statistics(self) -> dict:
        """Contact numbers and forces of the bulk (the depth window), for P(z) and P(f).

        Returns a dict: "z" (contact numbers of the non-rattlers in the window; rattlers by
        particle contacts only, base contacts do not enter, and the window keeps away from
        the base), "f" (F / <F> over backbone contacts with both ends in the window, <F>
        their mean), "mean_force" (<F>, k d0), "rattler_fraction" (in the window).
        """
        c, inside = self.contacts, self.in_window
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


def _volume_below(z: np.ndarray, zc: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Volume of each sphere (centre zc, radius r) below the planes z: shape (len(zc), len(z))."""
    t = np.clip(z[None, :] - zc[:, None], -r[:, None], r[:, None])
    rr = r[:, None]
    return np.pi * (rr * rr * (t + rr) - (t**3 + rr**3) / 3.0)


def volume_between(p: Packing, z_lo: float, z_hi: float) -> float:
    """Total sphere volume between the planes z_lo < z_hi (exact caps)."""
    v = _volume_below(np.array([z_lo, z_hi]), p.positions[:, 2], p.radii)
    return float(np.sum(v[:, 1] - v[:, 0]))


def phi_profile(p: Packing, base_z: float = 0.0, bin_width: float = 0.5, top=None) -> tuple:
    """Packing fraction in slabs of width bin_width from base_z up to top.

    Returns:
        (centres, phi): slab centres (M,) and phi in each (M,), phi = sphere volume in the
        slab / (L_x L_y bin_width).
    """
    bin_width = real_number(bin_width, "bin_width", low=0.0, low_open=True)
    top = float(np.max(p.positions[:, 2] + p.radii)) if top is None else float(top)
    edges = base_z + bin_width * np.arange(int(np.ceil((top - base_z) / bin_width)) + 1)
    area = p.box[0] * p.box[1]
    v = np.zeros(edges.size)
    for s in range(0, p.n, 4096):  # chunks keep the (n, M) work array small
        v += _volume_below(edges, p.positions[s : s + 4096, 2], p.radii[s : s + 4096]).sum(axis=0)
    return 0.5 * (edges[1:] + edges[:-1]), np.diff(v) / (area * bin_width)


def normal_stress_profile(p: Packing, z, potential: str = "harmonic", k: float = 1.0) -> np.ndarray:
    """sigma_zz(z) by the method of planes: the z-force that the contacts crossing each plane
    z transmit to the particles above it, per unit area (k / d0). Under gravity and static,
    it equals the weight above the plane per area."""
    z = np.atleast_1d(np.asarray(z, dtype=float))
    c = contacts(p, potential, k)
    zi = p.positions[c.i, 2]
    zj = zi + c.branch[:, 2]
    lo, hi = np.minimum(zi, zj), np.maximum(zi, zj)
    fz = c.force * np.abs(c.normal[:, 2])
    order = np.argsort(z)
    zs = z[order]
    # A contact adds fz to every plane with lo < z < hi: difference array over sorted planes.
    start = np.searchsorted(zs, lo, side="right")
    stop = np.searchsorted(zs, hi, side="left")
    acc = np.zeros(zs.size + 1)
    np.add.at(acc, start, fz)
    np.add.at(acc, stop, -fz)
    out = np.empty(zs.size)
    out[order] = np.cumsum(acc)[:-1]
    return out / (p.box[0] * p.box[1])


def _relax(
    initial: Packing,
    protocol: str,
    params: dict,
    *,
    gravity,
    damping,
    dt,
    ftol,
    max_steps,
    window,
    bin_width,
    skin,
    potential,
    k,
    progress,
) -> SedimentResult:
    top = float(np.max(initial.positions[:, 2] + initial.radii))
    if top - window[1] <= window[0]:
        raise ValueError(f"window={window}: the pile (height {top:.2f} d0) is too thin for it")
    relaxed = quench(
        initial,
        ftol=ftol,
        max_steps=max_steps,
        skin=skin,
        potential=potential,
        k=k,
        progress=progress,
        damping=damping,
        dt=dt,
        gravity=gravity,
        base_z=0.0,
    )
    final = relaxed.packing
    load = _core.scene_evaluate(
        final.positions, final.radii, final.box, final.periodic, potential, k, gravity, 0.0
    )
    surface = float(np.max(final.positions[:, 2] + final.radii))
    z_lo, z_hi = window[0], surface - window[1]
    area = final.box[0] * final.box[1]
    # The pile settled into less than the window (checked on the start): no depth average.
    phi = volume_between(final, z_lo, z_hi) / (area * (z_hi - z_lo)) if z_hi > z_lo else np.nan
    zc, prof = phi_profile(final, 0.0, bin_width, surface)
    c = contacts(final, potential, k)
    return SedimentResult(
        packing=final,
        minimization=relaxed,
        protocol=protocol,
        params=params,
        jammed=bool(relaxed.converged and c.size > 0),
        initial=initial,
        base_z=0.0,
        surface_z=surface,
        window=(z_lo, z_hi),
        phi=float(phi),
        profile_z=zc,
        profile_phi=prof,
        contacts=c,
        base_contacts=int(load["base_contacts"]),
        base_force=float(load["base_force"]),
    )


def _common(gravity, damping, ftol, max_steps, window, bin_width, seed, potential, k):
    gravity = real_number(gravity, "gravity", low=0.0, low_open=True)
    damping = real_number(damping, "damping", low=0.0, low_open=True)
    ftol = real_number(ftol, "ftol", low=0.0, high=1.0, low_open=True, high_open=True)
    max_steps = integer(max_steps, "max_steps", low=1)
    if len(window) != 2:
        raise ValueError(f"window must be (bottom, top) margins in d0, got {window!r}")
    window = tuple(real_number(w, "window", low=0.0) for w in window)
    bin_width = real_number(bin_width, "bin_width", low=0.0, low_open=True)
    seed = integer(seed, "seed", low=0)
    potential, k = check_potential(potential, k)
    return gravity, damping, ftol, max_steps, window, bin_width, seed, potential, k


def sediment(
    cells=(20, 20, 20),
    fraction: float = 0.0,
    *,
    gravity: float = DEFAULT_GRAVITY,
    seed: int = 0,
    damping: float = SEDIMENT_DAMPING,
    dt: float | None = None,
    ftol: float = SEDIMENT_FTOL,
    max_steps: int = 1_000_000,
    window=DEFAULT_WINDOW,
    bin_width: float = 0.5,
    skin: float = DEFAULT_SKIN,
    potential: str = "harmonic",
    k: float = 1.0,
    progress=None,
) -> SedimentResult:
    """Protocol (iii): fcc at phi_fcc on a flat base, a fraction removed, relaxed under gravity.

    Args:
        cells: fcc cells (n_x, n_y, n_z) (int or 3 ints); N = 4 n_x n_y n_z (32,000 for the
            default), [001] layers stacked along z, the lowest layer touching the base z = 0.
        fraction: delta N / N in [0, 1) removed at random (default_rng(seed), round(f N)).
        gravity: m g d0 / k > 0.
        seed: seed of the removal.
        damping, dt, ftol, max_steps: the damped-MD relaxation (forcehet.dynamics.quench).
        window: (bottom, top) margins (d0) excluded from the depth-averaged phi.
        bin_width: slab width of the phi(z) profile (d0).
    """
    nx, ny, nz = _cells3(cells)
    fraction = real_number(fraction, "fraction", low=0.0, high=1.0, high_open=True)
    gravity, damping, ftol, max_steps, window, bin_width, seed, potential, k = _common(
        gravity, damping, ftol, max_steps, window, bin_width, seed, potential, k
    )
    crystal = fcc((nx, ny, nz), phi=PHI_FCC)
    rng = np.random.default_rng(seed)
    removed = round(fraction * crystal.n)
    if removed >= crystal.n:
        raise ValueError(f"fraction={fraction} removes every particle")
    keep = np.ones(crystal.n, dtype=bool)
    keep[rng.choice(crystal.n, size=removed, replace=False)] = False
    x = crystal.positions[keep].copy()
    x[:, 2] -= np.min(x[:, 2]) - 0.5  # the lowest layer rests on the base z = 0
    initial = Packing(x, crystal.radii[keep], crystal.box, (True, True, False))
    params = dict(
        cells=(nx, ny, nz),
        fraction=fraction,
        removed=removed,
        gravity=gravity,
        seed=seed,
        damping=damping,
        dt=dt,
        ftol=ftol,
        max_steps=max_steps,
        window=window,
        bin_width=bin_width,
        skin=skin,
        potential=potential,
        k=k,
    )
    return _relax(
        initial,
        "iii",
        params,
        gravity=gravity,
        damping=damping,
        dt=dt,
        ftol=ftol,
        max_steps=max_steps,
        window=window,
        bin_width=bin_width,
        skin=skin,
        potential=potential,
        k=k,
        progress=progress,
    )


def sediment_amorphous(
    n: int = 32_000,
    *,
    width: float = 20 * np.sqrt(2.0),
    phi_initial: float = 0.3,
    gravity: float = DEFAULT_GRAVITY,
    seed: int = 0,
    damping: float = SEDIMENT_DAMPING,
    dt: float | None = None,
    ftol: float = SEDIMENT_FTOL,
    max_steps: int = 2_000_000,
    window=DEFAULT_WINDOW,
    bin_width: float = 0.5,
    skin: float = DEFAULT_SKIN,
    potential: str = "harmonic",
    k: float = 1.0,
    progress=None,
) -> SedimentResult:
    """GA: random positions in a dilute column deposited under gravity on the base.

    Args:
        n: particles (d = 1).
        width: lateral box side L_x = L_y (d0); the default is that of (20, 20, 20) fcc cells.
        phi_initial: packing fraction of the initial column in (0, 0.5]; its overlaps are
            removed by FIRE (no gravity) before the deposition.
        the rest: as in ``sediment`` (seed draws the initial positions).
    """
    n = integer(n, "n", low=1)
    width = real_number(width, "width", low=0.0, low_open=True)
    phi_initial = real_number(phi_initial, "phi_initial", low=0.0, high=0.5, low_open=True)
    gravity, damping, ftol, max_steps, window, bin_width, seed, potential, k = _common(
        gravity, damping, ftol, max_steps, window, bin_width, seed, potential, k
    )
    height = n * np.pi / 6.0 / (phi_initial * width * width)
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.0, 1.0, size=(n, 3)) * np.array([width, width, height])
    box = np.array([width, width, height])
    loose = Packing(x, np.full(n, 0.5), box, (True, True, False))
    # Remove the overlaps of the random start at zero gravity (E -> 0 well below jamming).
    spread = minimize(loose, ftol=0.5, force_tol=1e-12, skin=skin, potential=potential, k=k)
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
        skin=skin,
        potential=potential,
        k=k,
    )
    return _relax(
        initial,
        "GA",
        params,
        gravity=gravity,
        damping=damping,
        dt=dt,
        ftol=ftol,
        max_steps=max_steps,
        window=window,
        bin_width=bin_width,
        skin=skin,
        potential=potential,
        k=k,
        progress=progress,
    )
