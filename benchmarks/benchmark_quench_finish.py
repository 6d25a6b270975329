"""The quenched-MD protocol against the same quench finished by CG, record by record, from a
store of the bistability study (scale "paths": path "md" is damped MD to ftol, path "md-cg"
the same damped MD until max |F_i| <= 1e-3 <F> and CG after it, forcehet.study.plan's
QUENCH_FINISH).

Both relaxations start from the same packing and follow the same MD trajectory up to the
switch, so the question is whether the finished quench ends in the quench's own minimum. A
rattler (fewer than 4 contacts) has no restoring force and stops wherever the relaxation
leaves it, so the comparison is over the backbone: for each pair of records, the largest
displacement of a non-rattler between the two final packings (minimum image), whether the
rattlers and the backbone contacts are the same, the relative difference of energy and
pressure, and the processor seconds of each.

    PYTHONPATH=python python3 benchmarks/benchmark_quench_finish.py --store DIR/study.h5

Prints a markdown table per protocol and label (docs/performance.md, "Quenches finished by a
minimiser") and writes benchmarks/out/quench_finish.json (one row per pair).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from _compare import same_minimum
from forcehet.store.results import Store

OUT = Path(__file__).resolve().parent / "out"


def compare(quenched, finished) -> dict:
    """One pair of records (StoreRecord of path "md", of path "md-cg") compared."""
    ra, rb = quenched.relaxation, finished.relaxation
    return {
        "key": finished.key,
        "n": int(quenched.packing.n),
        **same_minimum(quenched.packing, finished.packing),
        "energy_rel_diff": abs(rb["energy"] - ra["energy"]) / abs(ra["energy"]),
        "pressure_rel_diff": abs(rb["pressure"] - ra["pressure"]) / abs(ra["pressure"]),
        "md_steps": int(ra["steps"]),
        "finished_md_steps": int(rb["md_steps"]),
        "finished_cg_steps": int(rb["finish_steps"]),
        "md_cpu": float(quenched.metadata["cpu_time"]),
        "finished_cpu": float(finished.metadata["cpu_time"]),
    }


def table(rows) -> str:
    """Markdown: one line per protocol and label, over its seeds."""
    groups = {}
    for r in rows:
        _, proto, _, label, _ = r["key"].split("/")
        groups.setdefault((proto, int(label[1:])), []).append(r)
    lines = [
        "| protocol | label | pairs | same rattlers and backbone contacts | max backbone "
        "displacement (d0) | max rel. energy diff. | MD steps (median) | finished: MD + CG "
        "steps (median) | processor s, MD / finished (sums) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (proto, k), rs in sorted(groups.items()):
        same = sum(r["same_rattlers"] and r["same_backbone_contacts"] for r in rs)
        md_cpu = sum(r["md_cpu"] for r in rs)
        fin_cpu = sum(r["finished_cpu"] for r in rs)
        lines.append(
            f"| ({proto}) | C{k} | {len(rs)} | {same} of {len(rs)} | "
            f"{max(r['backbone_max_displacement'] for r in rs):.1e} | "
            f"{max(r['energy_rel_diff'] for r in rs):.1e} | "
            f"{np.median([r['md_steps'] for r in rs]):,.0f} | "
            f"{np.median([r['finished_md_steps'] for r in rs]):,.0f} + "
            f"{np.median([r['finished_cg_steps'] for r in rs]):,.0f} | "
            f"{md_cpu:,.0f} / {fin_cpu:,.0f} = {md_cpu / fin_cpu:.1f}x |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", required=True, help="a store of the paths scale")
    args = ap.parse_args()
    store = Store(args.store, "r")
    rows = []
    for key in store.keys("paths/"):
        _, proto, path, label, seed = key.split("/")
        quenched_key = f"paths/{proto}/md/{label}/{seed}"
        if path == "md-cg" and store.has(quenched_key):
            rows.append(compare(store.read(quenched_key), store.read(key)))
    if not rows:
        raise SystemExit(f"{args.store}: no pair of 'md' and 'md-cg' records")
    OUT.mkdir(exist_ok=True)
    (OUT / "quench_finish.json").write_text(json.dumps(rows, indent=1))
    print(table(rows))
    worst = max(r["backbone_max_displacement"] for r in rows)
    same = sum(r["same_rattlers"] and r["same_backbone_contacts"] for r in rows)
    md_cpu, fin_cpu = sum(r["md_cpu"] for r in rows), sum(r["finished_cpu"] for r in rows)
    print(
        f"\n{len(rows)} pairs: {same} with the same rattlers and backbone contacts; largest "
        f"backbone displacement {worst:.1e} d0; processor time {md_cpu:,.0f} s by MD, "
        f"{fin_cpu:,.0f} s finished ({md_cpu / fin_cpu:.1f}x)"
    )


if __name__ == "__main__":
    main()
