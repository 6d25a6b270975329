"""The tables and the figure of docs/bistability.md, from a store of the bistability study
(scale "paths" of forcehet.study.plan).

Run the study itself with the command line (it skips what the store holds and runs in the
plan's priority order, so a run cut short keeps the same seeds on every path):

  forcehet reproduce --scale paths --out DIR --workers 2

Then (PYTHONPATH=python, from the repository root):

  python3 benchmarks/bistability.py table --store DIR/study.h5 [--figures DIR]

prints the ordered count per protocol, label and path; each state's mean and spread of delta
z and of the collinear fraction; each path against CG; the mean processor seconds per job;
and with --figures draws fig_ordered_fraction from the store.

The classification is forcehet.analysis.order.ordered (crystal-like fraction >= 0.5).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from forcehet.analysis.order import ordered
from forcehet.store.results import Store
from forcehet.study.plan import PATH_PROTOCOLS, PATHS, PATHS_SCALE


def _path_of(key: str) -> tuple:
    """(protocol, path, label, seed) of a key "paths/<proto>/<path>/<label>/seed<k>"."""
    _, proto, path, label, seed = key.split("/")
    return proto, path, label, int(seed.removeprefix("seed"))


def collect(store: Store) -> dict:
    """(protocol, path, label) -> list of (seed, ordered, delta z, collinear fraction,
    crystal-like fraction, converged, processor seconds)."""
    out = {}
    for key in store.keys("paths/"):
        proto, path, label, seed = _path_of(key)
        rec = store.read(key)
        o = rec.observables
        out.setdefault((proto, path, label), []).append(
            (
                seed,
                bool(ordered(o)),
                float(o["delta_z"]),
                float(o["collinear_fraction"]),
                float(o["crystalline_fraction"]),
                bool(rec.relaxation.get("converged", False)),
                float(rec.metadata.get("cpu_time", np.nan)),
            )
        )
    return {k: sorted(v) for k, v in out.items()}


def _stat(values) -> str:
    v = np.asarray(values, float)
    if v.size == 0:
        return "-"
    if v.size == 1:
        return f"{v[0]:.3g}"
    return f"{v.mean():.3g} ± {v.std(ddof=1):.2g}"


def _range(values) -> str:
    v = np.asarray(values, float)
    return "-" if v.size == 0 else f"{v.min():.3g}-{v.max():.3g}"


def markdown(table: dict) -> str:
    """The tables of docs/bistability.md: per protocol, one row per label and path."""
    from forcehet.protocols.labels import LABELS

    lines = []
    for proto in PATH_PROTOCOLS:
        keys = [k for k in table if k[0] == proto]
        if not keys:
            continue
        lines += [
            f"### Protocol ({proto})",
            "",
            "| label | path | ordered / n | seeds ordered | delta z ordered | delta z amorphous "
            "| collinear ordered | collinear amorphous | crystal-like range | not converged |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for label in sorted({k[2] for k in keys}, key=lambda lab: LABELS[lab]):
            for path in PATHS:
                rows = table.get((proto, path, label))
                if not rows:
                    continue
                ords = [r for r in rows if r[1]]
                amor = [r for r in rows if not r[1]]
                bad = [r[0] for r in rows if not r[5]]
                lines.append(
                    f"| {label} | {path} | {len(ords)} / {len(rows)} "
                    f"| {','.join(str(r[0]) for r in ords) or '-'} "
                    f"| {_stat([r[2] for r in ords])} | {_stat([r[2] for r in amor])} "
                    f"| {_stat([r[3] for r in ords])} | {_stat([r[3] for r in amor])} "
                    f"| {_range([r[4] for r in rows])} "
                    f"| {','.join(map(str, bad)) or '-'} |"
                )
        lines.append("")
    return "\n".join(lines)


def summary(table: dict) -> str:
    """Ordered realisations / realisations: one row per protocol and label, one column per
    path."""
    from forcehet.protocols.labels import LABELS

    lines = ["| protocol | label | delta N / N | " + " | ".join(PATHS) + " |"]
    lines.append("|---|---|---|" + "---|" * len(PATHS))
    for proto in PATH_PROTOCOLS:
        labels = sorted({k[2] for k in table if k[0] == proto}, key=lambda lab: LABELS[lab])
        for label in labels:
            cells = []
            for path in PATHS:
                rows = table.get((proto, path, label), [])
                cells.append(f"{sum(r[1] for r in rows)}/{len(rows)}" if rows else "-")
            lines.append(f"| ({proto}) | {label} | {LABELS[label]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def compare(table: dict, reference: str = "cg") -> str:
    """Each path against the reference path, per protocol and label where the ordered
    fractions are not all 0 or all 1: Fisher's exact test (two-sided) of the two ordered
    counts, and on the seeds both paths ran, how many end in the same state."""
    from scipy.stats import fisher_exact

    lines = ["| protocol | label | path | ordered / n | cg ordered / n | Fisher p | same state |"]
    lines.append("|---|---|---|---|---|---|---|")
    for (proto, path, label), rows in sorted(table.items()):
        ref = table.get((proto, reference, label))
        if path == reference or not ref:
            continue
        states = [r[1] for r in rows] + [r[1] for r in ref]
        if all(states) or not any(states):
            continue
        k, n = sum(r[1] for r in rows), len(rows)
        kr, nr = sum(r[1] for r in ref), len(ref)
        p = fisher_exact([[k, n - k], [kr, nr - kr]])[1]
        mine, theirs = {r[0]: r[1] for r in rows}, {r[0]: r[1] for r in ref}
        common = sorted(set(mine) & set(theirs))
        same = sum(mine[s] == theirs[s] for s in common)
        lines.append(
            f"| ({proto}) | {label} | {path} | {k}/{n} | {kr}/{nr} | {p:.2f} "
            f"| {same} of {len(common)} |"
        )
    return "\n".join(lines)


def cost_table(table: dict) -> str:
    """Mean stored processor seconds per job, per protocol, path and label."""
    lines = ["| protocol | path | " + " | ".join(PATHS_SCALE.labels) + " |"]
    lines.append("|---|---|" + "---|" * len(PATHS_SCALE.labels))
    for proto in PATH_PROTOCOLS:
        for path in PATHS:
            cells = []
            for label in PATHS_SCALE.labels:
                rows = table.get((proto, path, label), [])
                cells.append(f"{np.mean([r[6] for r in rows]):.0f}" if rows else "-")
            if any(c != "-" for c in cells):
                lines.append(f"| ({proto}) | {path} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def draw(store_path: Path, out: Path) -> list:
    from forcehet.figures import StudyData, fig_ordered_fraction
    from forcehet.figures.style import style

    with Store(store_path, mode="r") as store, style():
        return fig_ordered_fraction(StudyData(store), out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("command", choices=("table",))
    ap.add_argument("--store", required=True, type=Path)
    ap.add_argument("--figures", type=Path, default=None, help="folder for the figure")
    args = ap.parse_args()
    with Store(args.store, mode="r") as store:
        table = collect(store)
    print(summary(table), end="\n\n")
    print(markdown(table))
    print(compare(table), end="\n\n")
    print(cost_table(table))
    if args.figures is not None:
        print(draw(args.store, args.figures))


if __name__ == "__main__":
    main()
