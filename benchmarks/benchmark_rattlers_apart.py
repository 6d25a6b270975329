"""A minimiser with the rattlers apart against the same minimiser on all particles together,
from one settled packing each.

The start is the damped-MD quench of a crystal protocol stopped at max |F_i| <= 1e-3 <F>
(forcehet.study.plan's QUENCH_FINISH: where the paper scale's finished quenches hand over
to CG). From it the minimiser runs twice to ftol, with rattlers="together" and "apart"
(forcehet.relax.rattlers_apart), side by side in one process; the table gives whether both
end on the same backbone (benchmarks/_compare.same_minimum), their steps and processor
seconds, and the ratio.

    PYTHONPATH=python python3 benchmarks/benchmark_rattlers_apart.py --cells 16 \\
        --protocol ii --labels C6 C9 C11 C12 --seeds 0 1 2

Prints a markdown table per pair and one per label, and writes
benchmarks/out/rattlers_apart_<protocol>_<cells>.json.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import forcehet as fh
from _compare import same_minimum
from forcehet.study.plan import QUENCH_FINISH

OUT = Path(__file__).resolve().parent / "out"
PROTOCOLS = {"i": fh.vacancies, "ii": fh.bidisperse}


def one(protocol: str, cells: int, label: str, seed: int, method: str, ftol: float, max_steps):
    t = time.process_time()
    settled = PROTOCOLS[protocol](
        cells, label=label, seed=seed, method="md", ftol=QUENCH_FINISH["settle_ftol"]
    ).packing
    row = {"protocol": protocol, "label": label, "seed": seed, "n": settled.n}
    row["settle_cpu"] = time.process_time() - t
    results = {}
    for mode in ("together", "apart"):
        t = time.process_time()
        r = fh.minimize(settled, method=method, ftol=ftol, max_steps=max_steps, rattlers=mode)
        row[f"{mode}_cpu"] = time.process_time() - t
        row[f"{mode}_steps"] = r.steps
        row[f"{mode}_converged"] = r.converged
        row[f"{mode}_force_ratio"] = r.max_force / r.mean_contact_force
        results[mode] = r
    a = results["apart"].extra
    parts = ("rounds", "rattlers_out", "together_steps", "backbone_steps")
    row.update({f"apart_{k}": a.get(k) for k in parts})
    row.update(same_minimum(results["together"].packing, results["apart"].packing))
    row["energy_rel_diff"] = abs(results["apart"].energy - results["together"].energy) / abs(
        results["together"].energy
    )
    return row


def table(rows) -> str:
    lines = [
        "| protocol | label (N) | seed | rattlers | same rattlers and backbone contacts | "
        "backbone displacement (d0) | together: steps, s | apart: steps (together + backbone), "
        "s, rounds | ratio |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        same = "yes" if r["same_rattlers"] and r["same_backbone_contacts"] else "no"
        conv = {m: "" if r[f"{m}_converged"] else " (not converged)" for m in ("together", "apart")}
        lines.append(
            f"| ({r['protocol']}) | {r['label']} ({r['n']:,}) | {r['seed']} | {r['rattlers']:,} | "
            f"{same} | {r['backbone_max_displacement']:.1e} | {r['together_steps']:,}, "
            f"{r['together_cpu']:.1f}{conv['together']} | {r['apart_steps']:,} "
            f"({r['apart_together_steps']:,} + {r['apart_backbone_steps']:,}), "
            f"{r['apart_cpu']:.1f}, {r['apart_rounds']}{conv['apart']} | "
            f"{r['together_cpu'] / r['apart_cpu']:.1f}x |"
        )
    return "\n".join(lines)


def summary(rows) -> str:
    """Markdown: one line per label over its seeds (docs/performance.md, "Rattlers apart")."""
    by_label = {}
    for r in rows:
        by_label.setdefault((r["protocol"], r["label"]), []).append(r)
    lines = [
        "| label | pairs | rattlers (median) | same rattlers and backbone contacts | max "
        "backbone displacement (d0) | max rel. energy diff. | CG steps together (median) | "
        "apart: together to 1e-6 + backbone (median) | processor s, together / apart (sums) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (_, label), rs in by_label.items():
        same = sum(r["same_rattlers"] and r["same_backbone_contacts"] for r in rs)
        together = sum(r["together_cpu"] for r in rs)
        apart = sum(r["apart_cpu"] for r in rs)

        def median(key, rs=rs):
            return int(statistics.median(r[key] for r in rs))

        lines.append(
            f"| {label} | {len(rs)} | {median('rattlers'):,} | {same} of {len(rs)} | "
            f"{max(r['backbone_max_displacement'] for r in rs):.1e} | "
            f"{max(r['energy_rel_diff'] for r in rs):.1e} | {median('together_steps'):,} | "
            f"{median('apart_together_steps'):,} + {median('apart_backbone_steps'):,} | "
            f"{together:.1f} / {apart:.1f} = {together / apart:.1f}x |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--protocol", choices=sorted(PROTOCOLS), default="ii")
    ap.add_argument("--cells", type=int, default=16)
    ap.add_argument("--labels", nargs="+", default=["C6", "C9", "C11", "C12"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--method", choices=["cg", "fire", "lbfgs"], default="cg")
    ap.add_argument("--ftol", type=float, default=fh.DEFAULT_FTOL)
    ap.add_argument("--max-steps", type=int, default=1_000_000)
    args = ap.parse_args()
    rows = []
    for label in args.labels:
        for seed in args.seeds:
            rows.append(
                one(args.protocol, args.cells, label, seed, args.method, args.ftol, args.max_steps)
            )
            print(table(rows[-1:]).splitlines()[-1], flush=True)
    print(table(rows))
    print()
    print(summary(rows))
    OUT.mkdir(exist_ok=True)
    path = OUT / f"rattlers_apart_{args.protocol}_{args.cells}.json"
    path.write_text(json.dumps(rows, indent=1, default=float))


if __name__ == "__main__":
    main()
