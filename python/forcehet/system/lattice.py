"""Initial states: the fcc crystal and uniformly random positions."""

from __future__ import annotations

import numpy as np

from forcehet._validate import choice, integer, real_number
from forcehet.system.packing import LENGTH_RANGE, Packing
from forcehet.system.space_order import space_order

#: Close-packed fcc packing fraction sqrt(2) pi / 6 (touching spheres).
PHI_FCC = np.sqrt(2.0) * np.pi / 6.0

_FCC_BASIS = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]])


#: The most particles a lattice or a random packing is made with here: their positions alone
#: are 2.4 GB in float64, the most a 24 GiB machine can still relax.
MAX_PARTICLES = 10**8


def cell_counts(cells) -> tuple:
    """(n_x, n_y, n_z) fcc cell counts >= 1 from one integer or three."""
    if np.ndim(cells) == 0:
        c = integer(cells, "cells", low=1)
        return (c, c, c)
    if len(cells) != 3:
        raise ValueError(f"cells must be an integer or three integers, got {cells!r}")
    return tuple(integer(c, "cells", low=1) for c in cells)


def fcc(cells=1, phi: float = 0.742, diameter: float = 1.0) -> Packing:
    """The fcc crystal of 4 n_x n_y n_z equal spheres in a periodic box.

    Args:
        cells: conventional cubic cells along each axis (int, or three ints), >= 1.
        phi: packing fraction in (0, 1); at phi > PHI_FCC every sphere overlaps its 12
            neighbours by d (1 - (PHI_FCC / phi)^(1/3)).
        diameter: sphere diameter d in [1e-50, 1e50] (units of d0; LENGTH_RANGE).

    Returns:
        Packing with positions offset by a quarter cell, so none sits on a box face.
    """
    nx, ny, nz = cell_counts(cells)
    if 4 * nx * ny * nz > MAX_PARTICLES:
        raise ValueError(
            f"cells: {(nx, ny, nz)} makes {4 * nx * ny * nz} particles; at most "
            f"{MAX_PARTICLES} (MAX_PARTICLES)"
        )
    phi = real_number(phi, "phi", low=0.0, high=1.0, low_open=True, high_open=True)
    d = real_number(diameter, "diameter", low=LENGTH_RANGE[0], high=LENGTH_RANGE[1])
    a_nn = d * (PHI_FCC / phi) ** (1.0 / 3.0)  # nearest-neighbour distance
    side = a_nn * np.sqrt(2.0)  # conventional cubic cell
    grid = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1)
    sites = (grid.reshape(-1, 1, 3) + _FCC_BASIS[None, :, :]).reshape(-1, 3)
    positions = (sites + 0.25) * side
    radii = np.full(len(positions), 0.5 * d)
    try:
        return Packing(positions, radii, np.array([nx, ny, nz], float) * side)
    except ValueError as exc:
        raise ValueError(
            f"diameter = {d!r} with phi = {phi!r} and cells = {(nx, ny, nz)} gives lengths "
            f"outside those a Packing holds: {exc}"
        ) from exc


def random_packing(n: int, phi: float, seed: int, radii=None, order: str = "space") -> Packing:
    """N uniformly random centres in a periodic cubic box at packing fraction phi.

    Args:
        n: number of particles, >= 1.
        phi: packing fraction in (0, 1).
        seed: seed of numpy's default_rng (the only source of randomness).
        radii: (N,) radii; default 0.5 (monodisperse, d = 1). Particle i keeps radii[i].
        order: "space" (default): the centres drawn are numbered cell by cell among the
            particles of each radius (forcehet.system.space_order), which makes every force
            evaluation on the packing faster and lets threads share it; "drawn": in the
            order drawn, as earlier versions numbered them. The same centres either way.
    """
    n = integer(n, "n", low=1, high=MAX_PARTICLES)
    phi = real_number(phi, "phi", low=0.0, high=1.0, low_open=True, high_open=True)
    seed = integer(seed, "seed", low=0)
    order = choice(order, "order", ("space", "drawn"))
    r = np.full(n, 0.5) if radii is None else np.asarray(radii, dtype=float)
    volume = np.pi / 6.0 * np.sum((2.0 * r) ** 3) / phi
    side = volume ** (1.0 / 3.0)
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.0, side, size=(n, 3))
    box = np.full(3, side)
    p = Packing(x, r, box)  # validates the radii before space_order reads them
    return p if order == "drawn" else p.with_positions(space_order(x, p.radii, box))
