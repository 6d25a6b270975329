"""The interaction model of a scene as one value: pair potential, stiffness, neighbour-list
skin and the external terms (gravity, a flat base). Every engine call takes one Model, the way
jax-md's ``energy.soft_sphere_pair`` turns a potential and its parameters into one energy
function that every minimiser and integrator accepts.

Units (physics.md): k sets the energy scale (k d0^2), d0 = 1 the length, m = 1 the mass, so
times are in sqrt(m / k) and gravity (m g d0 / k) is dimensionless.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from forcehet import _core
from forcehet._validate import choice, real_number

#: The pair potentials the engine knows, from its one list of evaluators
#: (cpp/include/forcehet/potentials.hpp): V(r) = k (d - r)^2 (physics.md) and the Hertzian
#: k (d - r)^(5/2), for r < d.
POTENTIALS: tuple = tuple(getattr(_core, "potentials", ("harmonic", "hertzian")))
#: Stiffnesses k outside this range make energies or forces of a unit overlap under- or
#: overflow float64 arithmetic on the way (k^2 and 1/k appear in the minimisers and the MD).
K_RANGE = (1e-100, 1e100)
#: Neighbour-list skin in units of d0 (list rebuilt when a particle moved skin / 2); the
#: fastest measured on protocol (i) C6 (docs/tradeoffs.md, docs/performance.md).
DEFAULT_SKIN = 0.3


@dataclass(frozen=True)
class Model:
    """What the particles feel: a pair potential and, where the scene has them, external terms.

    Args:
        potential: one of POTENTIALS ("harmonic": V = k (d - r)^2; "hertzian": k (d - r)^(5/2)).
        k: stiffness k > 0 in K_RANGE (units of energy / d0^2; 1 in the study).
        skin: neighbour-list skin >= 0 (d0); a numerical knob, not physics (docs/tradeoffs.md).
        gravity: m g d0 / k >= 0 along -z; needs a base and z open (protocol iii).
        base_z: height of a flat harmonic base (the wall pushes with the pair potential's
            harmonic law, stiffness k), or None for no base.

    A periodic scene is ``Model()``: the engine then runs no gravity or wall code at all.
    """

    potential: str = "harmonic"
    k: float = 1.0
    skin: float = DEFAULT_SKIN
    gravity: float = 0.0
    base_z: float | None = None

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "potential", choice(self.potential, "potential", POTENTIALS))
        set_(self, "k", real_number(self.k, "k", low=K_RANGE[0], high=K_RANGE[1]))
        set_(self, "skin", real_number(self.skin, "skin", low=0.0))
        set_(self, "gravity", real_number(self.gravity, "gravity", low=0.0))
        if self.base_z is not None:
            set_(self, "base_z", real_number(self.base_z, "base_z"))
        if self.gravity > 0 and self.base_z is None:
            raise ValueError(
                "gravity > 0 needs a base: give base_z (the packing would fall forever)"
            )

    @property
    def has_external(self) -> bool:
        """Whether the scene has gravity or a base (needs a packing with z open)."""
        return self.gravity > 0 or self.base_z is not None

    @property
    def pair(self) -> Model:
        """The same pair interactions without external terms."""
        return dataclasses.replace(self, gravity=0.0, base_z=None)

    def replace(self, **changes) -> Model:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def check_packing(self, periodic) -> None:
        """ValueError unless a packing with these periodic flags can live in this scene."""
        if self.has_external and periodic[2]:
            raise ValueError("gravity and base_z need z open: Packing periodic=(True, True, False)")

    def require_pair_only(self, what: str) -> None:
        """ValueError for a model with external terms where only pair terms are computed."""
        if self.has_external:
            raise ValueError(
                f"{what} computes pair interactions only, but the model has external terms "
                f"(gravity={self.gravity}, base_z={self.base_z}); pass model.pair"
            )


#: The study's model: harmonic spheres, k = 1, no external terms.
HARMONIC = Model()


def as_model(model) -> Model:
    """`model` if it is a Model, the study's HARMONIC for None; TypeError otherwise."""
    if model is None:
        return HARMONIC
    if not isinstance(model, Model):
        raise TypeError(f"model must be a forcehet.Model or None, got {type(model).__name__}")
    return model


def check_potential(potential: str, k: float) -> tuple:
    """Validated (potential name, stiffness k > 0)."""
    m = Model(potential, k)
    return m.potential, m.k
