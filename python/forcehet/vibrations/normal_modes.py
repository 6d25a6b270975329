"""Vibrational modes: the sparse Hessian (dynamical matrix, m = 1) and its lowest modes.

Units (physics.md): m = 1, k = 1, d0 = 1, so eigenvalues lambda are in k / m and the
frequencies omega = sqrt(lambda) in sqrt(k / m).

Zero modes. Pair forces depend only on differences of positions, so the three uniform
translations are exact zero modes of the Hessian (periodic or not). Both solvers deflate them
exactly, never by a threshold: the sparse solver runs shift-invert Lanczos on
Q (H - sigma I)^{-1} Q with Q the projector orthogonal to the translations (subtracting the
mean displacement; see cpp/include/forcehet/modes.hpp), the dense solver diagonalises
H - s P, with P the projector on the translations and s = 2 ||H|| + 1, which moves them to
the eigenvalue -s exactly, below the rest of the spectrum. Any further zero mode,
|lambda| <= zero_tol * ||H|| (||H|| the largest absolute row sum, a bound on the spectrum),
exists only when rattlers were kept
(``remove_rattlers=False``: 3 zero modes per particle without contacts, more for floppy
groups) or the packing is not rigid. Such modes are also excluded from the frequencies and
counted in ``Modes.n_zero_modes_excluded`` (3 for a rigid packing with rattlers removed), so
that fewer than n_modes frequencies may come back; ``remove_rattlers=True`` (default) is the
supported case. A Hessian with an eigenvalue below -zero_tol * ||H|| (not at an energy
minimum) raises RuntimeError.

Degenerate modes. Single-vector Lanczos can return a highly degenerate eigenvalue (the
crystal's, 12- or 24-fold) fewer times than its multiplicity, or late: on fcc(3) the sparse
solver found 6 of the 12 lowest copies, on fcc(6) all 24. For the crystal use the dense solver
or the exact ``forcehet.relative.fcc_frequencies``; disordered packings have no such
degeneracy (tests/test_modes.py compares sparse and dense there).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from forcehet import _core
from forcehet._validate import choice, integer, real_number
from forcehet.system.model import Model, as_model
from forcehet.system.packing import Packing

SOLVERS = ("auto", "sparse", "dense")
FACTORIZATIONS = ("auto", "ldlt", "cholmod")
ORDERINGS = ("auto", "amd", "metis")
#: The faster factorisation on the study's N = 16,384 Hessian (docs/performance.md).
DEFAULT_FACTORIZATION = "cholmod" if _core.have_cholmod else "ldlt"
#: METIS nested dissection (through CHOLMOD) fills far less than AMD on 3D contact networks.
DEFAULT_ORDERING = "metis" if _core.have_cholmod else "amd"
#: "auto" uses the dense solver up to this many Hessian rows (N_nr = 500) or for k = None.
DENSE_AUTO_MAX_ROWS = 1500
#: The dense solver refuses Hessians larger than this (12,000 rows: 1.2 GB per matrix copy).
DENSE_MAX_ROWS = 12000
#: Relative threshold of further zero modes, |lambda| <= ZERO_TOL * ||H||.
ZERO_TOL = 1e-10


def _hessian_arrays(p: Packing, model: Model | None, remove_rattlers: bool) -> dict:
    model = as_model(model)
    model.require_pair_only("hessian")
    return _core.hessian(
        p.positions, p.radii, p.box, p.periodic, model.potential, model.k, bool(remove_rattlers)
    )


def _csr(h: dict) -> sp.csr_matrix:
    dim = int(h["dim"])
    return sp.csr_matrix((h["data"], h["indices"], h["indptr"]), shape=(dim, dim))


def _kept_mask(n: int, kept_index: np.ndarray) -> np.ndarray:
    mask = np.zeros(n, dtype=bool)
    mask[kept_index] = True
    return mask


def hessian(
    p: Packing,
    model: Model | None = None,
    remove_rattlers: bool = True,
    return_kept: bool = False,
) -> sp.csr_matrix | tuple:
    """The Hessian (dynamical matrix, unit masses) of p's contact network.

    Off-diagonal 3x3 block of a contact ij: -[V'' n n^T + (V'/r)(I - n n^T)]; diagonal blocks
    are minus the sum of the off-diagonal blocks of their row (physics.md). Row 3 a + c is
    Cartesian component c of the a-th kept particle (kept particles in their original order).

    Args:
        p: the packing (periodic images are included in the contacts).
        model: the pair Model (None: the study's harmonic spheres).
        remove_rattlers: drop, iteratively, particles with fewer than 4 contacts first.
        return_kept: also return the (N,) bool mask of the particles whose rows are in H.

    Returns:
        scipy.sparse.csr_matrix of shape (3 N_nr, 3 N_nr), symmetric; with return_kept,
        the tuple (H, kept).

    Raises:
        ValueError: bad arguments, or a packing without contacts.
    """
    h = _hessian_arrays(p, model, remove_rattlers)
    H = _csr(h)
    return (H, _kept_mask(p.n, h["kept"])) if return_kept else H


def density_of_states(omega, n_modes_total: int, edges) -> np.ndarray:
    """D(omega) on the bins `edges`: counts / (n_modes_total * bin width), normalised per mode
    (n_modes_total = 3 N_nr), so that D integrates to 1 over every mode of the packing.

    Args:
        omega: (M,) frequencies (zero modes excluded), sqrt(k / m).
        n_modes_total: the number of modes in all, 3 N_nr (> 0).
        edges: (B + 1,) increasing bin edges.

    Returns:
        (B,) D(omega) in 1 / omega.
    """
    n_modes_total = integer(n_modes_total, "n_modes_total", low=1)
    edges = np.asarray(edges, dtype=float)
    counts, _ = np.histogram(np.asarray(omega, dtype=float), bins=edges)
    return counts / (n_modes_total * np.diff(edges))


@dataclass(frozen=True, eq=False)
class Modes:
    """The lowest vibrational modes of a packing (zero modes excluded).

    Attributes:
        eigenvalues: (M,) ascending lambda = omega^2 (k / m), zero modes excluded.
        eigenvectors: (3 N_nr, M) orthonormal columns (rows as in `hessian`), or None when
            not asked for.
        participation_ratio: (M,) (sum_i |u_i|^2)^2 / (N_nr sum_i |u_i|^4): 1 for a plane
            wave, ~1/N_nr for a mode on one particle.
        residual: (M,) ||H u - lambda u|| of each unit eigenvector.
        kept: (N,) bool mask of the particles in the Hessian (non-rattlers).
        n_zero_modes_excluded: translations (3) plus any further zero mode (module docstring).
        n_rows: 3 N_nr, the number of modes in all (the normalisation of D(omega)).
        solver: "sparse" or "dense"; factorization: "ldlt-amd", "ldlt-metis",
            "cholmod-amd", "cholmod-metis" or None (dense).
        info: timings (seconds), sigma, ncv, Lanczos iterations, factor nonzeros, seed.
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray | None
    participation_ratio: np.ndarray
    residual: np.ndarray
    kept: np.ndarray
    n_zero_modes_excluded: int
    n_rows: int
    solver: str
    factorization: str | None
    info: dict = field(default_factory=dict)

    @property
    def frequencies(self) -> np.ndarray:
        """(M,) ascending omega = sqrt(lambda), units sqrt(k / m)."""
        return np.sqrt(np.maximum(self.eigenvalues, 0.0))

    @property
    def lowest_frequency(self) -> float:
        """The smallest omega above the zero modes."""
        return float(self.frequencies[0])

    def __len__(self) -> int:
        return int(self.eigenvalues.size)

    def density_of_states(self, bins=50, range=None) -> tuple:
        """D(omega): histogram of the computed frequencies, normalised per mode.

        D = counts / (3 N_nr * bin width), so that integrating D over every mode of the
        packing gives 1; over the M computed (lowest) modes it gives M / (3 N_nr). Zero modes
        are not counted.

        Args:
            bins: number of bins (int >= 1) or an array of bin edges (numpy.histogram).
            range: (low, high) of the bins; default (0, the largest computed omega).

        Returns:
            (centres, D): bin centres and D(omega) there (units 1 / omega).
        """
        w = self.frequencies
        if range is None and np.ndim(bins) == 0:
            range = (0.0, float(w.max()) if w.size else 1.0)
        edges = np.histogram_bin_edges(w, bins=bins, range=range)
        return 0.5 * (edges[1:] + edges[:-1]), density_of_states(w, self.n_rows, edges)

    def __repr__(self) -> str:
        w = self.frequencies
        low = f"{w[0]:.6g}" if w.size else "none"
        return (
            f"Modes(n_modes={len(self)}, lowest_frequency={low}, n_rows={self.n_rows}, "
            f"solver={self.solver!r})"
        )

    def displacements(self, mode: int) -> np.ndarray:
        """(N_nr, 3) displacement field of mode `mode` (needs eigenvectors=True)."""
        if self.eigenvectors is None:
            raise ValueError("eigenvectors were not computed: call modes(..., eigenvectors=True)")
        mode = integer(mode, "mode", low=0, high=len(self) - 1)
        return self.eigenvectors[:, mode].reshape(-1, 3)


def _row_bound(H: sp.csr_matrix) -> float:
    """Largest absolute row sum: an upper bound on |lambda| (Gershgorin)."""
    return float(abs(H).sum(axis=1).max())


def _participation(U: np.ndarray) -> np.ndarray:
    a2 = (U.reshape(-1, 3, U.shape[1]) ** 2).sum(axis=1)  # (N_nr, M)
    return a2.sum(axis=0) ** 2 / (a2.shape[0] * (a2**2).sum(axis=0))


def _dense(H: sp.csr_matrix, n_wanted: int | None) -> tuple:
    """Lowest n_wanted (None: all) eigenpairs of H above the 3 translations."""
    dim = H.shape[0]
    if dim > DENSE_MAX_ROWS:
        raise ValueError(
            f"the dense solver takes at most {DENSE_MAX_ROWS} Hessian rows, this "
            f"one has {dim}: use solver='sparse'"
        )
    A = H.toarray()
    # H - s P: P projects on the uniform translations (1/n_p in each same-component entry);
    # s beyond the Gershgorin bound puts them below every other eigenvalue, even negative ones.
    n_p = dim // 3
    s = 2.0 * _row_bound(H) + 1.0
    for c in range(3):
        A[c::3, c::3] -= s / n_p
    if n_wanted is None:
        lam, U = scipy.linalg.eigh(A, driver="evd")
    else:
        lam, U = scipy.linalg.eigh(A, subset_by_index=(0, min(dim - 1, n_wanted + 2)), driver="evr")
    if not np.allclose(lam[:3], -s, rtol=1e-10):
        raise RuntimeError(f"translations not deflated: lowest eigenvalues {lam[:3]}")
    return lam[3:], U[:, 3:]


def modes(
    p: Packing,
    n_modes: int | None = 20,
    eigenvectors: bool = False,
    solver: str = "auto",
    *,
    model: Model | None = None,
    remove_rattlers: bool = True,
    factorization: str = "auto",
    ordering: str = "auto",
    sigma: float | None = None,
    ncv: int | None = None,
    tol: float = 1e-10,
    maxit: int = 1000,
    seed: int = 12345,
    zero_tol: float = ZERO_TOL,
) -> Modes:
    """The n_modes lowest vibrational modes of p above the zero modes (module docstring).

    Args:
        p: a packing at an energy minimum (else RuntimeError: negative eigenvalues).
        n_modes: number of modes, 1 <= n_modes < 3N and at most 3 N_nr - 3 after rattler
            removal; None: every mode (dense solver).
        eigenvectors: keep the (3 N_nr, n_modes) eigenvectors.
        solver: "sparse" (shift-invert Lanczos, Spectra, on a sparse factorisation of
            H - sigma I), "dense" (LAPACK, up to DENSE_MAX_ROWS rows), or "auto": dense when
            n_modes is None, the Hessian has at most DENSE_AUTO_MAX_ROWS rows or
            n_modes > rows / 4.
        model: the pair Model (None: the study's harmonic spheres).
        remove_rattlers: remove rattlers first (default; see the module docstring otherwise).
        factorization: sparse only: "ldlt" (Eigen SimplicialLDLT), "cholmod" (CHOLMOD
            supernodal LLT) or "auto" (DEFAULT_FACTORIZATION).
        ordering: sparse only: fill-reducing ordering "amd", "metis" (METIS nested
            dissection through CHOLMOD) or "auto" (DEFAULT_ORDERING).
        sigma: sparse shift < 0; None: -1e-4 times the mean diagonal entry of H.
        ncv: Lanczos basis size (> n_modes); None: max(2 n_modes + 1, n_modes + 20).
        tol, maxit: Lanczos tolerance and restart limit.
        seed: seed of the Lanczos starting vector (stored in info).
        zero_tol: relative threshold of further zero modes, in (0, 1e-3].

    Returns:
        Modes.

    Raises:
        ValueError: bad arguments or a packing without contacts.
        RuntimeError: H not positive semi-definite, or Lanczos not converged.
    """
    k = n_modes
    if k is not None:
        k = integer(n_modes, "n_modes", low=1, high=3 * p.n - 1)
    eigenvectors = bool(eigenvectors)
    solver = choice(solver, "solver", SOLVERS)
    factorization = choice(factorization, "factorization", FACTORIZATIONS)
    if factorization == "auto":
        factorization = DEFAULT_FACTORIZATION
    ordering = choice(ordering, "ordering", ORDERINGS)
    if ordering == "auto":
        ordering = DEFAULT_ORDERING
    zero_tol = real_number(zero_tol, "zero_tol", low=0.0, high=1e-3, low_open=True)
    tol = real_number(tol, "tol", low=0.0, high=1e-2, low_open=True)
    maxit = integer(maxit, "maxit", low=1)
    seed = integer(seed, "seed", low=0)
    if sigma is not None:
        sigma = real_number(sigma, "sigma", high=0.0, high_open=True)
    if ncv is not None:
        ncv = integer(ncv, "ncv", low=2 if k is None else k + 1)

    h = _hessian_arrays(p, model, remove_rattlers)
    H = _csr(h)
    dim = H.shape[0]
    if k is not None and k > dim - 3:
        raise ValueError(
            f"n_modes must be at most 3 N_nr - 3 = {dim - 3} (N_nr = {dim // 3} "
            f"particles are left after rattler removal), got {k}"
        )
    if solver == "auto":
        dense = k is None or dim <= DENSE_AUTO_MAX_ROWS or k > dim // 4
        solver = "dense" if dense else "sparse"
    if solver == "sparse" and k is None:
        raise ValueError("solver='sparse' needs a number of modes (n_modes=None is dense only)")
    if solver == "sparse" and k > dim - 4:
        raise ValueError(
            f"the sparse solver finds at most {dim - 4} modes here: use solver='dense'"
        )
    info = {"hessian_seconds": float(h["seconds"]), "contacts": int(h["contacts"]), "seed": seed}
    if solver == "dense":
        lam, U = _dense(H, k)
        participation = _participation(U)
        residual = np.linalg.norm(H @ U - U * lam, axis=0)
        fact = None
    else:
        r = _core.lowest_modes_csr(
            h["indptr"],
            h["indices"],
            h["data"],
            dim,
            k,
            ncv or 0,
            sigma or 0.0,
            maxit,
            tol,
            factorization,
            ordering,
            True,
            seed,
            eigenvectors,
        )
        lam, U = r["eigenvalues"], r.get("eigenvectors")
        participation, residual = r["participation"], r["residual"]
        fact = r["factorization"]
        info["blas"] = _core.blas_vendor() if fact.startswith("cholmod") else "none"
        info.update(
            {
                key: r[key]
                for key in (
                    "sigma",
                    "ncv",
                    "iterations",
                    "operations",
                    "factor_seconds",
                    "solve_seconds",
                    "factor_cpu_seconds",
                    "solve_cpu_seconds",
                    "factor_nonzeros",
                )
            }
        )
    threshold = zero_tol * _row_bound(H)
    if lam.size and lam[0] < -threshold:
        raise RuntimeError(
            f"the Hessian has a negative eigenvalue {lam[0]:.3e}: the packing "
            "is not at an energy minimum (minimise it first)"
        )
    nonzero = np.abs(lam) > threshold
    extra = int(np.count_nonzero(~nonzero))
    keep = np.flatnonzero(nonzero)[: (lam.size if k is None else k)]
    return Modes(
        eigenvalues=lam[keep],
        eigenvectors=U[:, keep] if eigenvectors else None,
        participation_ratio=np.asarray(participation)[keep],
        residual=np.asarray(residual)[keep],
        kept=_kept_mask(p.n, h["kept"]),
        n_zero_modes_excluded=3 + extra,
        n_rows=dim,
        solver=solver,
        factorization=fact,
        info=info,
    )
