"""The study as a list of jobs: which configurations each figure needs, at two scales.

A Job is a pure function of its parameters (every random choice is seeded by them), so the
same plan gives the same results whichever executor runs it and in whatever order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from forcehet.protocols.labels import LABELS

SCALES = ("tiny", "quick", "paper")


@dataclass(frozen=True)
class Job:
    """One configuration to make and measure.

    key: store key, e.g. "i/C6/seed3"; kind: the protocol ("vacancies", "bidisperse",
    "amorphous", "sediment", "sediment_amorphous", "glass", "melted_crystal", "fcc");
    params: keyword arguments of that protocol plus the analysis options ("modes_k").
    """

    key: str
    kind: str
    params: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Scale:
    """Sizes and ensemble of one reproduction of the study."""

    name: str
    cells: int  # protocols (i), (ii): fcc cells per axis (N = 4 cells^3)
    seeds: int  # realisations per label
    seeds_ii: int
    amorphous_n: int
    modes_k: int  # lowest modes per configuration for Figs. 9 and 10
    sediment_cells: tuple
    sediment_labels: tuple
    sediment_seeds: int
    glass_n: int
    melt_cells: int
    md_variants: bool  # protocols (i), (ii) again with quenched MD

    @property
    def n(self) -> int:
        return 4 * self.cells**3


QUICK = Scale(
    "quick",
    cells=8,
    seeds=3,
    seeds_ii=2,
    amorphous_n=2048,
    modes_k=96,
    sediment_cells=(8, 8, 12),
    sediment_labels=("C2", "C6", "C9", "C12"),
    sediment_seeds=1,
    glass_n=2048,
    melt_cells=8,
    md_variants=False,
)
#: Seconds, not minutes: for the tests and the notebooks' smoke runs (not the study's physics).
TINY = Scale(
    "tiny",
    cells=3,
    seeds=2,
    seeds_ii=1,
    amorphous_n=128,
    modes_k=12,
    sediment_cells=(3, 3, 10),
    sediment_labels=("C6", "C12"),
    sediment_seeds=1,
    glass_n=128,
    melt_cells=3,
    md_variants=False,
)
PAPER = Scale(
    "paper",
    cells=16,
    seeds=5,
    seeds_ii=5,
    amorphous_n=16384,
    modes_k=256,
    sediment_cells=(20, 20, 20),
    sediment_labels=tuple(LABELS),
    sediment_seeds=5,
    # Fig. 8 at the size its claim was measured at (docs/physics.md); the study had 256,000
    glass_n=32000,
    melt_cells=20,
    md_variants=True,
)


def scale(name: str) -> Scale:
    """The Scale called `name` ("tiny", "quick" or "paper")."""
    if name not in SCALES:
        raise ValueError(f"scale must be one of {list(SCALES)}, got {name!r}")
    return {"tiny": TINY, "quick": QUICK, "paper": PAPER}[name]


def jobs(s: Scale) -> list:
    """Every job of the study at scale s, in the order the figures need them."""
    out = [Job("fcc/reference", "fcc", {"cells": s.cells, "modes_k": s.modes_k})]
    for label in LABELS:
        for seed in range(s.seeds):
            out.append(
                Job(
                    f"i/{label}/seed{seed}",
                    "vacancies",
                    {
                        "cells": s.cells,
                        "label": label,
                        "seed": seed,
                        "modes_k": s.modes_k if seed == 0 else 0,
                    },
                )
            )
    for label in LABELS:
        for seed in range(s.seeds_ii):
            out.append(
                Job(
                    f"ii/{label}/seed{seed}",
                    "bidisperse",
                    {"cells": s.cells, "label": label, "seed": seed, "modes_k": 0},
                )
            )
    for name, phi in (("A1", 0.742), ("A2", 0.64)):
        for seed in range(s.seeds):
            out.append(
                Job(
                    f"amorphous/{name}/seed{seed}",
                    "amorphous",
                    {"n": s.amorphous_n, "phi": phi, "seed": seed, "modes_k": 0},
                )
            )
    for label in s.sediment_labels:
        for seed in range(s.sediment_seeds):
            out.append(
                Job(
                    f"iii/{label}/seed{seed}",
                    "sediment",
                    {"cells": s.sediment_cells, "label": label, "seed": seed},
                )
            )
    for seed in range(s.sediment_seeds):
        out.append(
            Job(
                f"iii/GA/seed{seed}",
                "sediment_amorphous",
                {"cells": s.sediment_cells, "seed": seed},
            )
        )
    out.append(Job("fig8/glass/seed0", "glass", {"n": s.glass_n, "seed": 0}))
    out.append(Job("fig8/melted/seed0", "melted_crystal", {"cells": s.melt_cells, "seed": 0}))
    if s.md_variants:
        for proto, kind in (("i-md", "vacancies"), ("ii-md", "bidisperse")):
            for cells in (s.cells, 40):
                for label in LABELS:
                    out.append(
                        Job(
                            f"{proto}/N{4 * cells**3}/{label}/seed0",
                            kind,
                            {"cells": cells, "label": label, "seed": 0, "method": "md"},
                        )
                    )
    return out
