"""Figure 10's quantities: the lowest mode frequency, the pressure and the contact energy of a
packing relative to the fcc crystal at the same packing fraction, and power-law fits.

Delta X = (X - X_fcc) / X_fcc (physics.md). The fcc values are exact (nearest-neighbour
contacts only, which holds for phi_fcc < phi < about 0.96):

    a = d (PHI_FCC / phi)^(1/3),  F = 2 k (d - a),  epsilon = 6 k (d - a)^2,
    p = 2 sqrt(2) F / a^2,

and omega_min, which depends on the box, is the lowest nonzero frequency of the crystal of
``cells``^3 conventional cubic cells (4 cells^3 particles, default 16: the study's
N = 16,384) in its periodic box: the minimum over the box's smallest wave vectors
q = 2 pi m / L (integer m) of the nearest-neighbour dynamical matrix

    D(q) = sum over the 12 neighbours r of [V'' n n^T + (V'/a)(I - n n^T)] (1 - cos q.r),

with V'' = 2k and V' = -F (compressed, so the tension term lowers the frequencies).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from forcehet._validate import integer, real_array, real_number
from forcehet.system.contact_network import contacts
from forcehet.system.evaluation import energy, fcc_pressure, pressure
from forcehet.system.lattice import PHI_FCC
from forcehet.system.model import Model, as_model
from forcehet.vibrations.normal_modes import modes

#: The 12 nearest-neighbour directions of fcc, in units of a / sqrt(2).
_NEIGHBOURS = np.array(
    [v for v in itertools.product((-1, 0, 1), repeat=3) if sum(abs(c) for c in v) == 2],
    dtype=float,
)


@dataclass(frozen=True)
class FccReference:
    """The fcc crystal at packing fraction phi (units of physics.md).

    Attributes: phi, cells, diameter, k; a (nearest-neighbour distance), overlap d - a,
    force F, pressure p, epsilon (energy per particle), omega_min (lowest nonzero frequency in
    the periodic box of cells^3 cubic cells) and q_min (a wave vector where it occurs).
    """

    phi: float
    cells: int
    diameter: float
    k: float
    a: float
    overlap: float
    force: float
    pressure: float
    epsilon: float
    omega_min: float
    q_min: tuple


def fcc_dynamical_matrix(q, a: float, k: float = 1.0, diameter: float = 1.0) -> np.ndarray:
    """Nearest-neighbour fcc dynamical matrix D(q) (m = 1) for wave vectors q (..., 3).

    Returns (..., 3, 3); its eigenvalues are omega^2 of the three branches at q.
    """
    q = np.asarray(q, dtype=float)
    r = _NEIGHBOURS * (a / np.sqrt(2.0))  # (12, 3)
    n = r / a
    dv = -2.0 * k * (diameter - a)  # V'(a) < 0
    K = 2.0 * k * n[:, :, None] * n[:, None, :] + (dv / a) * (
        np.eye(3) - n[:, :, None] * n[:, None, :]
    )  # (12, 3, 3)
    w = 1.0 - np.cos(q @ r.T)  # (..., 12)
    return np.einsum("...s,sij->...ij", w, K)


def fcc_reference(
    phi: float, cells: int = 16, k: float = 1.0, diameter: float = 1.0
) -> FccReference:
    """The fcc crystal's a, F, p, epsilon and omega_min at phi (module docstring).

    Args:
        phi: packing fraction in (PHI_FCC, 0.96): the crystal must be compressed.
        cells: conventional cubic cells per side of the periodic box (>= 1); omega_min
            refers to this box (the packings of protocol i: 16).
        k, diameter: stiffness and sphere diameter.
    """
    phi = real_number(phi, "phi", low=PHI_FCC, high=0.96, low_open=True, high_open=True)
    cells = integer(cells, "cells", low=1)
    k = real_number(k, "k", low=0.0, low_open=True)
    d = real_number(diameter, "diameter", low=0.0, low_open=True)
    a = d * (PHI_FCC / phi) ** (1.0 / 3.0)
    h = d - a
    force = 2.0 * k * h
    L = cells * a * np.sqrt(2.0)
    # The lowest branch rises with |q| near q = 0: the smallest wave vectors suffice; the
    # reciprocal lattice vectors (D = 0, translations) are skipped.
    m = np.array([v for v in itertools.product(range(-2, 3), repeat=3) if any(v)], dtype=float)
    q = 2.0 * np.pi * m / L
    eig = np.linalg.eigvalsh(fcc_dynamical_matrix(q, a, k, d))  # (M, 3) ascending
    lam = eig[:, 0]
    ok = eig[:, -1] > 1e-9 * k
    best = int(np.argmin(np.where(ok, lam, np.inf)))
    return FccReference(
        phi=phi,
        cells=cells,
        diameter=d,
        k=k,
        a=float(a),
        overlap=float(h),
        force=float(force),
        pressure=fcc_pressure(phi, Model(k=k), diameter=d),
        epsilon=float(6.0 * k * h**2),
        omega_min=float(np.sqrt(lam[best])),
        q_min=tuple(float(c) for c in q[best]),
    )


def fcc_frequencies(
    phi: float, cells: int = 16, k: float = 1.0, diameter: float = 1.0
) -> np.ndarray:
    """Every nonzero vibrational frequency of the nearest-neighbour fcc crystal of
    cells^3 cubic cells in its periodic box, exactly, ascending: 3 N - 3 values (N = 4 cells^3).

    The box allows q = 2 pi m / L; m over {0, ..., 2 cells - 1}^3 meets each of the N distinct
    wave vectors (modulo the reciprocal bcc lattice) exactly twice, so the sorted eigenvalues
    of D(q) over that cube, taken every second, are the spectrum. Use it for D(omega) of the
    crystal (Figure 9): Lanczos may miss copies of the crystal's highly degenerate modes.
    """
    ref = fcc_reference(phi, cells, k, diameter)
    n2 = 2 * ref.cells
    m = np.stack(np.meshgrid(*(np.arange(n2),) * 3, indexing="ij"), -1).reshape(-1, 3)
    q = 2.0 * np.pi * m / (ref.cells * ref.a * np.sqrt(2.0))
    lam = np.sort(np.linalg.eigvalsh(fcc_dynamical_matrix(q, ref.a, ref.k, ref.diameter)).ravel())
    lam = lam[::2][3:]  # drop the 3 translations (q = 0)
    return np.sqrt(np.maximum(lam, 0.0))


def relative_to_fcc(
    omega_min=None,
    pressure=None,
    epsilon=None,
    *,
    phi: float,
    cells: int = 16,
    k: float = 1.0,
    diameter: float = 1.0,
) -> dict:
    """Delta X = (X - X_fcc) / X_fcc for each quantity given (scalars or arrays).

    Args:
        omega_min: lowest nonzero mode frequency (forcehet.modes(p).lowest_frequency).
        pressure: static pressure p (forcehet.pressure).
        epsilon: contact energy per particle E / N.
        phi, cells, k, diameter: the reference crystal (fcc_reference).

    Returns:
        dict with keys "omega", "p", "epsilon" for the quantities given (signed; the study
        plots |Delta X| on log-log axes against delta z).
    """
    ref = fcc_reference(phi, cells, k, diameter)
    out = {}
    for key, value, ref_value in (
        ("omega", omega_min, ref.omega_min),
        ("p", pressure, ref.pressure),
        ("epsilon", epsilon, ref.epsilon),
    ):
        if value is not None:
            out[key] = (np.asarray(value, dtype=float) - ref_value) / ref_value
    return out


@dataclass(frozen=True)
class PowerLaw:
    """y = amplitude * x^exponent (the exponent fixed by the caller)."""

    amplitude: float
    exponent: float

    def __call__(self, x) -> np.ndarray:
        return self.amplitude * np.asarray(x, dtype=float) ** self.exponent


def power_law_fit(x, y, exponent: float) -> PowerLaw:
    """Fit |y| = A x^exponent with the exponent fixed (1 and 2 in Figure 10).

    A is the least-squares fit on log-log axes, the way the study draws the lines:
    log A = mean(log|y| - exponent log x) over the points with x > 0 and y != 0.

    Args:
        x: (M,) positive abscissae (delta z); y: (M,) values (Delta omega, ...).
        exponent: the fixed power.
    """
    x = real_array(x, "x", (-1,))
    y = real_array(y, "y", (-1,))
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same shape, got {x.shape} and {y.shape}")
    exponent = real_number(exponent, "exponent")
    ok = (x > 0) & (y != 0)
    if not np.any(ok):
        raise ValueError("power_law_fit needs at least one point with x > 0 and y != 0")
    log_a = np.mean(np.log(np.abs(y[ok])) - exponent * np.log(x[ok]))
    return PowerLaw(float(np.exp(log_a)), exponent)


def relative_quantities(p, *, cells: int = 16, model=None, **modes_options) -> dict:
    """One point of Figure 10 for packing p (at an energy minimum).

    Args:
        p: the packing; its phi selects the reference crystal.
        cells: the reference crystal's box (fcc_reference).
        model: the pair Model (None: harmonic, k = 1); the fcc reference is harmonic, so
            a model with another potential is refused.
        modes_options: passed to forcehet.modes (for example solver=...).

    Returns:
        dict with delta_z (12 - z over non-rattlers), rattler_fraction, omega_min, pressure,
        epsilon (E / N over all N particles), and d_omega, d_p, d_epsilon relative to fcc.
    """
    model = as_model(model)
    if model.potential != "harmonic":
        raise ValueError(f"the fcc reference is harmonic; model is {model.potential!r}")
    k = model.k
    c = contacts(p, model)
    m = modes(p, modes_options.pop("n_modes", 4), model=model, **modes_options)
    values = {
        "delta_z": 12.0 - c.z_mean,
        "rattler_fraction": c.rattler_fraction,
        "omega_min": m.lowest_frequency,
        "pressure": pressure(p, model),
        "epsilon": energy(p, model) / p.n,
    }
    rel = relative_to_fcc(
        values["omega_min"], values["pressure"], values["epsilon"], phi=p.phi, cells=cells, k=k
    )
    values.update({f"d_{key}": float(v) for key, v in rel.items()})
    return values
