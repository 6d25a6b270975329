"""Pair potentials by name, as the engine knows them (cpp/include/forcehet/potentials.hpp)."""

from __future__ import annotations

from ._validate import choice, real_number

#: V(r) = k (d - r)^2 (physics.md) and the Hertzian k (d - r)^(5/2), for r < d.
POTENTIALS = ("harmonic", "hertzian")


def check_potential(potential: str, k: float) -> tuple:
    """Validated (potential name, stiffness k > 0)."""
    return choice(potential, "potential", POTENTIALS), real_number(k, "k", low=0.0, low_open=True)
