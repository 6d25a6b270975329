"""Scaling with N: time per force evaluation, per minimisation, and peak memory
per particle, for N from 500 to 256,000.

Configurations: protocol (i) C6 (fcc c^3 cells, 6% vacancies with default_rng(0), back to
phi = 0.742) for c = 5, 8, 10, 16, 25, 40 (N = 470 .. 240,640); the work per particle of a
minimisation is then about the same at every N, so time / N must stay flat if the engine is
linear. Each size runs in its own subprocess, so that the peak resident memory
(ru_maxrss) is that size's alone; the memory per particle is (peak - baseline) / N with the
baseline the same process before building the packing.

Run: python benchmarks/benchmark_scaling.py [--quick] [--method cg]. Writes
benchmarks/out/scaling.json. Needs the benchmark timers: build _core with
-DFORCEHET_BENCHMARK_TIMERS=ON (_configs.py).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from _configs import require_timers

CELLS = [5, 8, 10, 16, 25, 40]

CHILD = r"""
import json, resource, sys, time
import numpy as np
sys.path.insert(0, {bench!r})
import forcehet as fh
from forcehet import _core
from _configs import vacancy_config
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
p = vacancy_config({cells}, 0.06, seed=0)
loop = _core.time_force_loop(p.positions, p.radii, p.box, p.periodic, fh.DEFAULT_SKIN,
                             {repeats}, False)
t0 = time.perf_counter()
res = fh.minimize(p, {method!r}, force_tol=1e-13)
wall = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps(dict(n=p.n, cells={cells}, pairs=loop["pairs"],
    seconds_per_evaluation=loop["seconds_per_evaluation"], ns_per_pair=loop["ns_per_pair"],
    minimize_wall=res.wall_time, python_wall=wall, steps=res.steps,
    evaluations=res.evaluations, list_builds=res.list_builds, converged=res.converged,
    peak_bytes=peak, baseline_bytes=base, bytes_per_particle=(peak - base) / p.n)))
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="up to N = 16,384")
    ap.add_argument("--method", default="cg")
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "scaling.json"))
    args = ap.parse_args()
    require_timers()
    bench = str(Path(__file__).resolve().parent)
    rows = []
    for cells in CELLS[:4] if args.quick else CELLS:
        repeats = max(5, int(2e6 / (4 * cells**3)))
        code = CHILD.format(bench=bench, cells=cells, repeats=repeats, method=args.method)
        done = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            check=True,
            env=os.environ.copy(),
        )
        row = json.loads(done.stdout.strip().splitlines()[-1])
        row["minimize_per_particle_us"] = 1e6 * row["minimize_wall"] / row["n"]
        row["evaluation_per_particle_ns"] = 1e9 * row["seconds_per_evaluation"] / row["n"]
        rows.append(row)
        print(json.dumps(row), flush=True)
    out = {"method": args.method, "load_average": os.getloadavg(), "rows": rows}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1))
    print(
        "\n| N | pairs | ns/pair | eval (ms) | eval/N (ns) | min (s) | steps | evals "
        "| min/N (us) | peak MB | bytes/particle |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['n']} | {r['pairs']} | {r['ns_per_pair']:.2f} "
            f"| {1e3 * r['seconds_per_evaluation']:.3f} | {r['evaluation_per_particle_ns']:.1f} "
            f"| {r['minimize_wall']:.2f} | {r['steps']} | {r['evaluations']} "
            f"| {r['minimize_per_particle_us']:.2f} | {r['peak_bytes'] / 2**20:.0f} "
            f"| {r['bytes_per_particle']:.0f} |"
        )


if __name__ == "__main__":
    main()
