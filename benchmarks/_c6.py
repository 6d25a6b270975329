"""The protocol (i) C6 configuration of the modes benchmark, cached in benchmarks/out/.

fcc(16) (N = 16,384), remove round(0.06 N) particles chosen with default_rng(seed), compress
affinely back to phi = 0.742, minimise with CG to max |F| <= 1e-13 (the protocols module does
this properly; this is the brief's stand-in).
"""

from __future__ import annotations

import pathlib
import time

import numpy as np

import forcehet as fh

OUT = pathlib.Path(__file__).resolve().parent / "out"


def c6_packing(cells: int = 16, fraction: float = 0.06, seed: int = 1, phi: float = 0.742):
    """The minimised packing and a dict describing how it was made (cached as .npz)."""
    OUT.mkdir(exist_ok=True)
    path = OUT / f"c{cells}_removed{fraction}_seed{seed}_phi{phi}.npz"
    if path.exists():
        z = np.load(path)
        meta = {key: z[key].item() for key in z.files if z[key].ndim == 0}
        return fh.Packing(z["positions"], z["radii"], z["box"]), meta
    p = fh.fcc(cells)
    rng = np.random.default_rng(seed)
    removed = rng.choice(p.n, size=round(fraction * p.n), replace=False)
    keep = np.ones(p.n, dtype=bool)
    keep[removed] = False
    p = p.subset(keep).with_phi(phi)
    t0 = time.perf_counter()
    r = fh.minimize(p, "cg", force_tol=1e-13, max_steps=2_000_000)
    meta = {
        "cells": cells,
        "fraction": fraction,
        "seed": seed,
        "phi": phi,
        "minimize_seconds": time.perf_counter() - t0,
        "steps": r.steps,
        "converged": bool(r.converged),
        "max_force": r.max_force,
    }
    q = r.packing
    np.savez(path, positions=q.positions, radii=q.radii, box=q.box, **meta)
    return q, meta


if __name__ == "__main__":
    import sys

    cells = int(sys.argv[1]) if len(sys.argv) > 1 else 16
    q, meta = c6_packing(cells)
    print(q, meta)
