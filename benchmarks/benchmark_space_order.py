"""Random centres numbered in space order against the order drawn: the cost of one step.

    PYTHONPATH=python python3 benchmarks/benchmark_space_order.py [--n 16384 65536 256000]
        [--threads 1 2] [--steps 400] [--repeats 3] [--methods fire lbfgs]

For each N, random_packing(N, 0.64, 0) in both orders (order="drawn" and the default
"space": the same centres), first relaxed by FIRE for 300 steps so that the big overlaps of
the random start are gone (the same for both: the list of pairs is what matters, not the
path), then each method run for exactly --steps steps (max_steps, no convergence test can
stop it at this distance from a minimum), once per order, thread count and repeat, the
orders and counts alternating. Per run: wall and process CPU seconds per evaluation, and the
positions' hash (the same on every thread count for one order, checked). The figure to read
is drawn over space per evaluation, at one thread and at each count, and the speed-up of
the space order's threads. With the benchmark timers built in (_configs.py says how), the
force loop alone is timed as well on the same two starts (time_force_loop: the best per
evaluation over 20 evaluations on a fixed list, of 5 calls per repeat), with one list
build's time. Writes benchmarks/out/space_order.json.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import time
import warnings
from pathlib import Path

import numpy as np

import forcehet as fh
from forcehet import _core

OUT = Path(__file__).resolve().parent / "out"


def run(p: fh.Packing, method: str, steps: int) -> dict:
    w0, c0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the step limit is the point
        r = fh.minimize(p, method, max_steps=steps)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    return {
        "wall_per_evaluation": wall / r.evaluations,
        "cpu_per_evaluation": cpu / r.evaluations,
        "evaluations": r.evaluations,
        "bits": hashlib.sha256(r.packing.positions.tobytes()).hexdigest(),
    }


def force_loop(p: fh.Packing, repeats: int) -> dict:
    """The force loop's seconds per evaluation and one list build's, best of 5 x repeats."""
    best = {"seconds_per_evaluation": np.inf, "build_seconds": np.inf}
    for _ in range(5 * repeats):
        t = _core.time_force_loop(p.positions, p.radii, p.box, p.periodic, fh.DEFAULT_SKIN, 20,
                                  False)  # fmt: skip
        best = {k: min(best[k], t[k]) for k in best}
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, nargs="+", default=[16384, 65536, 256000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--methods", nargs="+", default=["fire", "lbfgs"])
    ap.add_argument("--out", type=Path, default=OUT / "space_order.json")
    a = ap.parse_args()
    rows = []
    for n in a.n:
        fh.set_num_threads(None)
        start = {}
        for order in ("drawn", "space"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                p = fh.random_packing(n, 0.64, 0, order=order)
                start[order] = fh.minimize(p, "fire", max_steps=300).packing
        if hasattr(_core, "time_force_loop"):
            row = {"n": n, "method": "force_loop", "load": os.getloadavg()}
            for t in a.threads:
                fh.set_num_threads(t)
                for order, p in start.items():
                    loop = force_loop(p, a.repeats)
                    row[f"{order}_{t}"] = {
                        "wall_best": loop["seconds_per_evaluation"],
                        "build_best": loop["build_seconds"],
                    }
            fh.set_num_threads(None)
            rows.append(row)
            print(json.dumps(row), flush=True)
        for method in a.methods:
            runs = {(o, t): [] for o in start for t in a.threads}
            for _ in range(a.repeats):
                for t in a.threads:
                    fh.set_num_threads(t)
                    for order, p in start.items():
                        runs[order, t].append(run(p, method, a.steps))
            fh.set_num_threads(None)
            for order in start:
                bits = {r["bits"] for t in a.threads for r in runs[order, t]}
                if len(bits) != 1:
                    raise SystemExit(f"{method}, N = {n}, {order}: bits differ between threads")
            row = {"n": n, "method": method, "steps": a.steps, "load": os.getloadavg()}
            for (order, t), rs in runs.items():
                row[f"{order}_{t}"] = {
                    "wall_best": min(r["wall_per_evaluation"] for r in rs),
                    "wall_median": statistics.median(r["wall_per_evaluation"] for r in rs),
                    "cpu_best": min(r["cpu_per_evaluation"] for r in rs),
                    "walls": [r["wall_per_evaluation"] for r in rs],
                }
            rows.append(row)
            print(json.dumps(row), flush=True)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"rows": rows, "cores": len(os.sched_getaffinity(0))}, indent=1))
    print("\n| N | method | threads | drawn (ms / evaluation) | space | drawn / space |")
    print("| --- | --- | --- | --- | --- | --- |")
    for row in rows:
        for t in a.threads:
            d, s = row[f"drawn_{t}"]["wall_best"], row[f"space_{t}"]["wall_best"]
            print(
                f"| {row['n']:,} | {row['method']} | {t} | {d * 1e3:.3f} | {s * 1e3:.3f} "
                f"| {d / s:.2f} |"
            )


if __name__ == "__main__":
    main()
