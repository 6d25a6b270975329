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

  python3 benchmarks/bistability.py doc --store DIR/study.h5 --out docs/bistability.md
      [--figures docs/figures]

writes docs/bistability.md: those tables with the account of the run (commits, dates, how
many jobs of the plan the store holds) read from the store's records, and the figure as
FIGURES/ordered_fraction.png.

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


def run_account(store: Store) -> dict:
    """What the store's records say about the run: the code revisions and the first and
    last record times."""
    revs, times = set(), []
    for key in store.keys("paths/"):
        m = store.metadata_of(key)
        rev = str(m.get("git_revision", "unknown"))
        revs.add(rev[:7] + ("-dirty" if rev.endswith("-dirty") else ""))
        times.append(str(m.get("time_utc", ""))[:16].replace("T", " "))
    return {"revisions": sorted(revs), "first": min(times), "last": max(times)}


def _seed_counts(table: dict, proto: str, path: str) -> str:
    counts = [len(rows) for (p, pa, _), rows in table.items() if p == proto and pa == path]
    if not counts:
        return f"({proto}) {path}: none"
    lo, hi = min(counts), max(counts)
    return f"({proto}) {path}: {lo}" + (f"-{hi}" if hi > lo else "") + " seeds per label"


def document(table: dict, account: dict, planned: int, note: str = "") -> str:
    """docs/bistability.md from the collected table and the run's account (note: a remark
    on the run appended to its account, e.g. what a "-dirty" revision held)."""
    recs = [r for rows in table.values() for r in rows]
    cf = np.array([r[4] for r in recs])
    hi, lo = int((cf > 0.9).sum()), int((cf < 0.2).sum())
    mid = [(k, r) for k, rows in table.items() for r in rows if 0.2 <= r[4] <= 0.9]
    mid_text = "none"
    if mid:
        labels = ", ".join(sorted({k[2] for k, _ in mid}))
        values = [r[4] for _, r in mid]
        close = sum(0.45 <= v <= 0.55 for v in values)
        mid_text = (
            f"{len(mid)}, all at {labels}, lie between ({min(values):.2f} to "
            f"{max(values):.2f}: partly crystalline), and {close} of them lie within 0.05 of "
            'the threshold (column "crystal-like range")'
        )
    slow = ", ".join(
        _seed_counts(table, proto, path)
        for proto in PATH_PROTOCOLS
        for path in PATHS_SCALE.slow_paths
    )
    state = (
        f"all {planned} jobs of the plan"
        if len(recs) >= planned
        else f"{len(recs)} of the plan's {planned} jobs (the slow paths: {slow}); the same "
        "command completes the run (it skips what the store holds) and this page is remade"
    )
    revisions = ", ".join(account["revisions"])
    remark = " " + note if note else ""
    return f"""# Strong disorder: ordered or amorphous, per relaxation path

At strong disorder a realisation of protocol (i) or (ii) ends either ordered (crystal-like)
or amorphous, and which one depends on the seed and on how the packing is relaxed. This page
measures, at the study's size, the fraction of realisations that stay ordered for each
relaxation path, with each state's delta z and collinear fraction. docs/physics.md ("Strong
disorder: two states, and the reproduction's relaxation path") draws the conclusion.

This page is generated: `python3 benchmarks/bistability.py doc --store DIR/study.h5 --out
docs/bistability.md --figures docs/figures`.

## What was run

- Jobs: the scale "paths" of `forcehet.study.plan` (`PATHS_SCALE`): protocols (i) and (ii),
  C6..C12, fcc with cells = 16 (N = 16,384 before removal), phi = 0.742, default ftol 1e-10,
  seeds 0..9, one job per relaxation path, keyed "paths/<protocol>/<path>/<label>/seed<k>";
  {planned} jobs. The same seed removes (or resizes) the same particles on every path, so
  paths can be compared seed by seed.
- Paths (`plan.PATHS`): `cg`, `fire`, `lbfgs` (the minimisers at their defaults), `md`
  (quenched MD: viscous damping 0.3 sqrt(k/m), dt = 0.1 sqrt(m/k), until static), `cg-x4`
  (the particles removed or resized in 4 equal random batches, CG after each) and `md-cg`
  (the same quenched MD until max |F_i| <= 1e-3 <F>, then CG; `plan.QUENCH_FINISH`).
- Classifier: `analysis.order.ordered`, crystal-like fraction >= 0.5. Of the {len(recs)} records
  below, {hi} have a crystal-like fraction above 0.9 and {lo} below 0.2; {mid_text}.
- How: `forcehet reproduce --scale paths --out DIR --workers 2`, which runs the jobs in the
  plan's priority order: the fast paths (CG, FIRE, L-BFGS) of both protocols for every seed,
  then the slow paths for seeds 0..4, then for seeds 5..9. Records written from
  {account["first"]} to {account["last"]} UTC by the code of commit(s) {revisions}, niced, on
  the 2 cores shared with other runs. The tables are `python3 benchmarks/bistability.py table
  --store DIR/study.h5`, the figure `forcehet figures DIR/study.h5` (or `table --figures
  DIR`).{remark}
- The store holds {state}.

## Ordered realisations / realisations

Each cell: realisations classified ordered / realisations run ("-": not run).

{summary(table)}

![ordered fraction](figures/ordered_fraction.png)

The figure is `figures.fig_ordered_fraction` drawn from the store (`forcehet figures STORE`
writes it as figures/fig_ordered_fraction.png): one panel per protocol, one curve per path,
error bars the binomial standard error with (k + 1) / (n + 2) as the estimate.

## Per label and path: each state's delta z and collinear fraction

Mean ± sample standard deviation over the realisations in that state (one value: a single
realisation); "seeds ordered" lists them; "crystal-like range" is over all realisations of
the row; "not converged" lists seeds whose relaxation stopped without meeting its test.

{markdown(table)}
## Each path against CG

Rows where the states differ between paths. Fisher's exact test (two-sided) of the two
ordered counts; "same state": of the seeds run on both paths, how many end in the same
state.

{compare(table)}

## Cost per job

Mean processor seconds per job (the `cpu_time` each record keeps: the protocol and
`analysis.observe`, BLAS pinned to one thread), on the 2 shared cores:

{cost_table(table)}
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("command", choices=("table", "doc"))
    ap.add_argument("--store", required=True, type=Path)
    ap.add_argument("--figures", type=Path, default=None, help="folder for the figure")
    ap.add_argument("--out", type=Path, default=None, help="doc: the page to write")
    ap.add_argument("--note", default="", help="doc: a remark on the run for its account")
    args = ap.parse_args()
    with Store(args.store, mode="r") as store:
        table = collect(store)
        account = run_account(store)
    if args.command == "doc":
        from forcehet.study.plan import jobs

        if args.out is None:
            raise SystemExit("doc needs --out PAGE")
        args.out.write_text(document(table, account, len(jobs(PATHS_SCALE)), args.note))
        if args.figures is not None:
            import shutil
            import tempfile

            with tempfile.TemporaryDirectory() as tmp:
                drawn = draw(args.store, Path(tmp))
                shutil.copy(Path(drawn[0]), args.figures / "ordered_fraction.png")
        print(f"wrote {args.out} ({sum(map(len, table.values()))} records)")
        return
    print(summary(table), end="\n\n")
    print(markdown(table))
    print(compare(table), end="\n\n")
    print(cost_table(table))
    if args.figures is not None:
        print(draw(args.store, args.figures))


if __name__ == "__main__":
    main()
