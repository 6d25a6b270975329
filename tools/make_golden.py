"""Make the small golden jammed packings in tests/data/ (run from the repository root).

    PYTHONPATH=python python3 tools/make_golden.py

Each packing starts from uniformly random centres (numpy default_rng(seed), the seed is
stored), is minimised with forcehet.minimize, and is stored as tests/data/<name>.npz with
its positions, radii, box, periodic flags, the protocol (seed, method, ftol, phi) and the
quantities tests/test_golden.py checks: energy, stress, pressure, contact count, mean contact
force, rattler count. Those quantities are computed here with NumPy (minimum image, an
all-pairs sum), not with the core's evaluator, so the golden test compares the core against
an independent calculation of the same positions.
"""

from __future__ import annotations

import argparse
import pathlib
import warnings

import numpy as np

import forcehet

DATA = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data"

# name: (N, phi, seed, radii rule, method)
SPECS = {
    "mono_n64_phi0742": (64, 0.742, 101, "mono", "fire"),
    "bidisperse_n128_phi070": (128, 0.70, 202, "bidisperse", "cg"),
    "poly_n500_phi066": (500, 0.66, 303, "poly", "fire"),
}
FTOL = 1e-12  # stricter than the default: the stored force balance has room to spare


def radii_for(rule: str, n: int, seed: int) -> np.ndarray:
    """Monodisperse d = 1; bidisperse 50:50 with diameter ratio 1.4; uniform in [0.4, 0.6]."""
    if rule == "mono":
        return np.full(n, 0.5)
    if rule == "bidisperse":
        return np.where(np.arange(n) < n // 2, 0.5, 0.7)
    return np.random.default_rng(seed + 1).uniform(0.4, 0.6, n)


def numpy_quantities(x: np.ndarray, radii: np.ndarray, box: np.ndarray) -> dict:
    """Energy, forces, virial, contacts of the harmonic model by minimum image (L > 2 reach)."""
    assert np.all(box > 2 * 2 * radii.max()), "minimum image needs L > 2 (r_i + r_j)"
    i, j = np.triu_indices(len(x), 1)
    d = x[j] - x[i]
    d -= box * np.round(d / box)
    r = np.linalg.norm(d, axis=1)
    h = radii[i] + radii[j] - r
    c = h > 0
    i, j, d, r, h = i[c], j[c], d[c], r[c], h[c]
    f = 2.0 * h  # k = 1
    fvec = (f / r)[:, None] * d
    forces = np.zeros_like(x)
    np.add.at(forces, j, fvec)
    np.add.at(forces, i, -fvec)
    virial = np.einsum("c,ca,cb->ab", f / r, d, d)
    return dict(energy=float(np.sum(h**2)), forces=forces, virial=virial, i=i, j=j, force=f)


def rattler_count(i: np.ndarray, j: np.ndarray, n: int) -> int:
    """Particles left after removing, repeatedly, those with fewer than 4 kept contacts."""
    kept = np.ones(n, bool)
    while True:
        alive = kept[i] & kept[j]
        z = np.bincount(i[alive], minlength=n) + np.bincount(j[alive], minlength=n)
        drop = kept & (z < 4)
        if not drop.any():
            return int(n - kept.sum())
        kept &= ~drop


def make(name: str) -> dict:
    n, phi, seed, rule, method = SPECS[name]
    start = forcehet.random_packing(n, phi, seed=seed, radii=radii_for(rule, n, seed))
    with warnings.catch_warnings():
        warnings.simplefilter("error", forcehet.ConvergenceWarning)
        res = forcehet.minimize(start, method, ftol=FTOL)
    p = res.packing
    q = numpy_quantities(p.positions, p.radii, p.box)
    fmax = float(np.linalg.norm(q["forces"], axis=1).max())
    mean_f = float(q["force"].mean())
    assert fmax <= FTOL * mean_f, (name, fmax, mean_f)
    stress = q["virial"] / p.volume
    return dict(
        positions=p.positions,
        radii=p.radii,
        box=p.box,
        periodic=np.array(p.periodic),
        seed=seed,
        phi=phi,
        radii_rule=rule,
        method=method,
        ftol=FTOL,
        steps=res.steps,
        energy=q["energy"],
        stress=stress,
        pressure=float(np.trace(stress) / 3.0),
        contacts=int(q["i"].size),
        mean_contact_force=mean_f,
        max_force=fmax,
        rattlers=rattler_count(q["i"], q["j"], p.n),
        made_by=f"tools/make_golden.py, forcehet {forcehet.__version__}, numpy {np.__version__}",
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=list(SPECS), help="which packings")
    args = parser.parse_args()
    DATA.mkdir(parents=True, exist_ok=True)
    for name in args.names:
        data = make(name)
        np.savez_compressed(DATA / f"{name}.npz", **data)
        print(
            f"{name}: N = {len(data['radii'])}, E = {data['energy']:.12e}, "
            f"p = {data['pressure']:.12e}, contacts = {data['contacts']}, "
            f"rattlers = {data['rattlers']}, steps = {data['steps']}"
        )


if __name__ == "__main__":
    main()
