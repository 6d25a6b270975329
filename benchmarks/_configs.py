"""Configurations shared by the benchmarks: built from the core alone, seeded."""

from __future__ import annotations

import numpy as np

import forcehet as fh


def vacancy_config(cells: int = 16, fraction: float = 0.06, seed: int = 0, phi: float = 0.742):
    """Protocol (i) start: fcc, round(fraction N) particles removed at random (seeded),
    compressed affinely back to phi. Unminimised."""
    p = fh.fcc(cells, phi=phi)
    rng = np.random.default_rng(seed)
    keep = np.ones(p.n, bool)
    keep[rng.choice(p.n, round(fraction * p.n), replace=False)] = False
    return p.subset(keep).with_phi(phi)
