"""The one rule by which protocols pick a random fraction of particles to remove or resize."""

from __future__ import annotations

import numpy as np

from forcehet._validate import real_number


def selection_count(fraction: float, n: int) -> int:
    """round(fraction n), halves rounded up (Python's round() rounds half to even, which
    nobody expects of a particle count)."""
    return int(np.floor(fraction * n + 0.5))


def select_fraction(n: int, fraction: float, seed: int, sort: bool = True) -> np.ndarray:
    """Indices of selection_count(fraction, n) distinct particles of n, chosen uniformly by
    numpy.random.default_rng(seed), sorted (or in the order drawn with sort=False).
    ValueError when that is all of them."""
    fraction = real_number(fraction, "fraction", low=0.0, high=1.0, high_open=True)
    count = selection_count(fraction, n)
    if count >= n:
        raise ValueError(f"fraction {fraction} would select all {n} particles")
    rng = np.random.default_rng(seed)
    chosen = rng.choice(n, size=count, replace=False)
    return np.sort(chosen) if sort else chosen
