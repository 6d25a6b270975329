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


def jamming_config(n: int = 16384, seed: int = 0, phi: float = 0.64):
    """A2 start: n uniformly random unit spheres at phi (near jamming), seeded. Unminimised."""
    return fh.random_packing(n, phi, seed)


TIMERS_BUILD = (
    "cmake -S . -B build/bench -G Ninja -DFORCEHET_INPLACE=ON -DFORCEHET_BENCHMARK_TIMERS=ON "
    "-Dpybind11_DIR=$(python3 -m pybind11 --cmakedir) && cmake --build build/bench"
)


def require_timers() -> None:
    """Exit with a clear message unless _core was built with the benchmark timers (they are
    left out of the production module)."""
    if not hasattr(fh._core, "time_force_loop"):
        raise SystemExit(
            "this benchmark needs forcehet._core built with -DFORCEHET_BENCHMARK_TIMERS=ON "
            "(time_force_loop, time_force_calls); from the repository root:\n  " + TIMERS_BUILD
        )
