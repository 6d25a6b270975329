"""The study as a list of jobs: which configurations each figure needs, at several scales.

A Job is a pure function of its parameters (every random choice is seeded by them), so the
same plan gives the same results whichever executor runs it and in whatever order.

Scales: "tiny", "quick" and "paper" run every figure; "study" runs the figures of protocols
(i) and (ii), the amorphous packings and the low modes (Figs. 1-6, 9, 10) at the study's
N = 16,384 and 5 realisations, without protocol (iii), Fig. 8 and the MD variants; "paths"
is the bistability study: protocols (i) and (ii), C6..C12, ten realisations, one job per
relaxation path (see PATHS), listed in priority order so that a run cut short holds the most
important jobs and a rerun completes the rest.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from forcehet.protocols.labels import LABELS

#: The scales that draw every figure (what `forcehet reproduce --scale` has offered).
SCALES = ("tiny", "quick", "paper")
#: Scales of part of the study: the study's sizes within reach, and the bistability study.
EXTRA_SCALES = ("study", "paths")
ALL_SCALES = SCALES + EXTRA_SCALES
#: What each scale is for, one line each.
DESCRIPTIONS = {
    "tiny": "seconds; N = 108, for tests and smoke runs, not the study's physics",
    "quick": "minutes; N = 2048, every figure with the study's trends",
    "paper": "hours to days; the study's sizes and ensembles",
    "study": "Figs. 1-6, 9, 10 at N = 16,384 with 5 realisations (20 minutes on 2 idle "
    "cores, docs/performance.md)",
    "paths": "ordered fraction of protocols (i), (ii) C6..C12 per relaxation path, N = 16,384, "
    "10 realisations (hours on one core, docs/bistability.md)",
}

#: The figures of a full reproduction, by the names figures.FIGURES gives them (written out
#: here so that planning does not import matplotlib; a test holds the two equal).
ALL_FIGURES = (
    "fig1",
    "fig2",
    "fig3",
    "fig4",
    "fig5",
    "fig6",
    "fig7",
    "fig8",
    "fig9",
    "fig10",
    "fig_ordered_fraction",
)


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
    fig8: bool = True  # the glass and the partially melted crystal of Fig. 8
    #: protocols ("i", "ii") whose MD variants' quench is finished by CG with the rattlers
    #: apart (QUENCH_FINISH_APART) instead of damped MD to ftol
    md_finish: tuple = ()
    #: time step (sqrt(m/k)) of the sedimented piles' damped MD (protocol (iii) and GA);
    #: None for the MD's default
    sediment_dt: float | None = None
    #: the piles (protocol (iii) labels, "GA" for the amorphous deposition) whose damped MD
    #: is finished by a minimiser under gravity (PILE_FINISH) instead of run until static
    pile_finish: tuple = ()

    @property
    def n(self) -> int:
        return 4 * self.cells**3

    @property
    def figures(self) -> tuple:
        """The figures (names in figures.FIGURES) this scale's jobs give the data for:
        all but Fig. 7 without sedimented packings and Fig. 8 without fig8."""
        skip = {"fig7"} if not (self.sediment_labels and self.sediment_seeds) else set()
        skip |= {"fig8"} if not self.fig8 else set()
        return tuple(f for f in ALL_FIGURES if f not in skip)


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
    # both protocols: protocol (ii)'s finished quench ends on the quench's own backbone at a
    # fraction of the cost; protocol (i)'s at strong disorder may end in a nearby minimum
    # but gives the quench's ensemble, and at N = 256,000 its damped tail is most of the run
    # (docs/performance.md, "Quenches finished by a minimiser")
    md_finish=("i", "ii"),
    # twice the MD's default step, at half the cost: the piles' phi, z and P(f) agree with
    # those at half the default step within the bounds measured in docs/performance.md
    # ("Sedimentation at twice the time step"), as closely as the default's own do
    sediment_dt=0.2,
    # GA's deposition finished by CG once its largest force is 1e-3 of the mean: often the
    # damped MD's own minimum, else a nearby one, with the damped MD's phi, z and P(f) within
    # the bounds measured in docs/performance.md ("The amorphous deposition finished by CG")
    pile_finish=("GA",),
)


#: The study's sizes for the figures of protocols (i) and (ii), A1, A2 and the low modes:
#: PAPER without protocol (iii), Fig. 8 and the MD variants.
STUDY = Scale(
    "study",
    cells=16,
    seeds=5,
    seeds_ii=5,
    amorphous_n=16384,
    modes_k=256,
    sediment_cells=(20, 20, 20),
    sediment_labels=(),
    sediment_seeds=0,
    glass_n=256000,
    melt_cells=40,
    md_variants=False,
    fig8=False,
)

#: The quenched-MD protocol finished by CG: the damped MD runs until max |F_i| <= 1e-3 <F>,
#: CG relaxes the rest. A damped MD approaches its minimum at the slowest mode's rate, so the
#: tail below 1e-3 can be most of its steps; docs/performance.md ("Quenches finished by a
#: minimiser") compares the two relaxations' packings record by record.
QUENCH_FINISH = {"finish": "cg", "settle_ftol": 1e-3}
#: The same with CG's rattlers apart from the backbone (forcehet.relax.rattlers_apart): the
#: same minimum, and at N = 256,000 the rattlers no longer hold CG's tail
#: (docs/performance.md, "Rattlers apart").
QUENCH_FINISH_APART = {**QUENCH_FINISH, "rattlers": "apart"}

#: A sedimentation finished by CG under gravity: the damped MD deposits the pile until its
#: largest force is 1e-3 of the mean contact force, CG relaxes the rest of the way to static.
PILE_FINISH = {"finish": "cg", "settle_ftol": 1e-3}

#: Relaxation paths of the bistability study: key segment -> (method, removal steps, further
#: protocol options). "md" is quenched (damped) molecular dynamics, "md-cg" the same finished
#: by CG (QUENCH_FINISH); "cg-x4" removes (or resizes) the particles in four equal random
#: batches, minimising with CG after each.
PATHS = {
    "cg": ("cg", 1, {}),
    "fire": ("fire", 1, {}),
    "lbfgs": ("lbfgs", 1, {}),
    "md": ("md", 1, {}),
    "cg-x4": ("cg", 4, {}),
    "md-cg": ("md", 1, QUENCH_FINISH),
}
#: The protocols of the bistability study: key segment -> job kind.
PATH_PROTOCOLS = {"i": "vacancies", "ii": "bidisperse"}


@dataclass(frozen=True)
class PathsScale:
    """The bistability study: for each protocol, label, relaxation path and seed, one job
    keyed "paths/<protocol>/<path>/<label>/seed<k>" (e.g. "paths/i/cg/C8/seed3").

    The jobs are listed in priority order: the fast paths of protocol (i) for every seed,
    then those of protocol (ii), then the slow paths for the first `slow_first_seeds` seeds,
    then for the rest; within each block seed by seed, so that a run cut short holds the
    same seeds for every path of the block.
    """

    name: str
    cells: int  # fcc cells per axis (N = 4 cells^3 before removal)
    seeds: int  # realisations per protocol, label and path (seeds 0..seeds-1)
    labels: tuple  # configuration labels (C1..C12)
    fast_paths: tuple  # keys of PATHS run first
    slow_paths: tuple  # keys of PATHS run after both protocols' fast paths
    slow_first_seeds: int  # seeds of the slow paths run before the rest
    protocols: tuple = ("i", "ii")
    #: Run the jobs in the plan's order (not longest first): a run cut short then holds
    #: the same seeds for every path of a block.
    priority_order: bool = True

    @property
    def n(self) -> int:
        return 4 * self.cells**3

    @property
    def paths(self) -> tuple:
        return self.fast_paths + self.slow_paths

    @property
    def figures(self) -> tuple:
        """The one figure of the bistability study: the ordered fraction per path."""
        return ("fig_ordered_fraction",)


PATHS_SCALE = PathsScale(
    "paths",
    cells=16,
    seeds=10,
    labels=("C6", "C7", "C8", "C9", "C10", "C11", "C12"),
    fast_paths=("cg", "fire", "lbfgs"),
    slow_paths=("md", "cg-x4", "md-cg"),
    slow_first_seeds=5,
)


def scale(name: str):
    """The scale called `name` (one of ALL_SCALES): a Scale, or the PathsScale "paths"."""
    if name not in ALL_SCALES:
        raise ValueError(f"scale must be one of {list(ALL_SCALES)}, got {name!r}")
    return {"tiny": TINY, "quick": QUICK, "paper": PAPER, "study": STUDY, "paths": PATHS_SCALE}[
        name
    ]


def path_job(s: PathsScale, proto: str, path: str, label: str, seed: int) -> Job:
    """The job of one protocol ("i" or "ii"), relaxation path (a key of PATHS), label and
    seed of the bistability study."""
    if proto not in PATH_PROTOCOLS:
        raise ValueError(f"proto must be one of {list(PATH_PROTOCOLS)}, got {proto!r}")
    if path not in PATHS:
        raise ValueError(f"path must be one of {list(PATHS)}, got {path!r}")
    method, steps, options = PATHS[path]
    return Job(
        f"paths/{proto}/{path}/{label}/seed{seed}",
        PATH_PROTOCOLS[proto],
        {
            "cells": s.cells,
            "label": label,
            "seed": seed,
            "method": method,
            "steps": steps,
            **options,
            "modes_k": 0,
        },
    )


def _path_jobs(s: PathsScale) -> list:
    blocks = [(proto, s.fast_paths, range(s.seeds)) for proto in s.protocols]
    first = range(min(s.slow_first_seeds, s.seeds))
    rest = range(len(first), s.seeds)
    blocks += [(s.protocols, s.slow_paths, first), (s.protocols, s.slow_paths, rest)]
    out = []
    for protos, paths, seeds in blocks:
        protos = (protos,) if isinstance(protos, str) else protos
        for seed in seeds:
            for proto in protos:
                for label in s.labels:
                    for path in paths:
                        out.append(path_job(s, proto, path, label, seed))
    return out


def key_matches(key: str, prefix: str) -> bool:
    """Whether a store key lies under a prefix of whole segments: "i/C1" (or "i/C1/") matches
    "i/C1/seed0" but not "i/C10/seed0"; a full key matches itself."""
    prefix = prefix.rstrip("/")
    return key == prefix or key.startswith(prefix + "/")


def select(plan: list, only) -> list:
    """The jobs of `plan` whose keys lie under one of the prefixes `only` (key_matches);
    ValueError naming the prefixes that match no job, or when `only` is empty."""
    only = [str(p) for p in only]
    if not only:
        raise ValueError("only: give at least one key prefix")
    unmatched = [p for p in only if not any(key_matches(j.key, p) for j in plan)]
    if unmatched:
        raise ValueError(f"only: no job has a key under {unmatched}")
    return [j for j in plan if any(key_matches(j.key, p) for p in only)]


def jobs(s) -> list:
    """Every job of scale s, in the order the figures need them (a PathsScale: in priority
    order)."""
    if isinstance(s, PathsScale):
        return _path_jobs(s)
    out = _figure_jobs(s)
    return out if s.fig8 else [j for j in out if not j.key.startswith("fig8/")]


def _figure_jobs(s: Scale) -> list:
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
    pile_dt = {} if s.sediment_dt is None else {"dt": s.sediment_dt}
    for label in s.sediment_labels:
        for seed in range(s.sediment_seeds):
            out.append(
                Job(
                    f"iii/{label}/seed{seed}",
                    "sediment",
                    {
                        "cells": s.sediment_cells,
                        "label": label,
                        "seed": seed,
                        **pile_dt,
                        **(PILE_FINISH if label in s.pile_finish else {}),
                    },
                )
            )
    for seed in range(s.sediment_seeds):
        out.append(
            Job(
                f"iii/GA/seed{seed}",
                "sediment_amorphous",
                {
                    "cells": s.sediment_cells,
                    "seed": seed,
                    **pile_dt,
                    **(PILE_FINISH if "GA" in s.pile_finish else {}),
                },
            )
        )
    out.append(Job("fig8/glass/seed0", "glass", {"n": s.glass_n, "seed": 0}))
    out.append(Job("fig8/melted/seed0", "melted_crystal", {"cells": s.melt_cells, "seed": 0}))
    if s.md_variants:
        for proto, kind in (("i", "vacancies"), ("ii", "bidisperse")):
            finish = QUENCH_FINISH_APART if proto in s.md_finish else {}
            for cells in (s.cells, 40):
                for label in LABELS:
                    out.append(
                        Job(
                            f"{proto}-md/N{4 * cells**3}/{label}/seed0",
                            kind,
                            {
                                "cells": cells,
                                "label": label,
                                "seed": 0,
                                "method": "md",
                                **finish,
                            },
                        )
                    )
    return out
