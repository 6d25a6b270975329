"""Protocol (i) at the study's size: one configuration per label at cells = 16 (N = 16,384
before removal), FIRE and CG, timed on one core; plus the time of analysis.observe.

Usage: PYTHONPATH=python python3 benchmarks/benchmark_protocols.py [--labels C1 C6 ...]
Writes benchmarks/out/protocols.json. protocol_cpu_seconds (process time) is what one
dedicated core would take; wall seconds include waiting on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

from forcehet import analysis, protocols
from forcehet.protocols.labels import LABELS


def run(labels, methods, cells, seed):
    rows = []
    for label in labels:
        for method in methods:
            t0, c0 = time.perf_counter(), time.process_time()
            r = protocols.vacancies(cells, label=label, seed=seed, method=method)
            t_protocol, c_protocol = time.perf_counter() - t0, time.process_time() - c0
            t0 = time.perf_counter()
            obs = analysis.observe(r.packing)
            t_observe = time.perf_counter() - t0
            m = r.minimization
            row = dict(
                label=label,
                method=method,
                cells=cells,
                seed=seed,
                n_initial=r.params["n_initial"],
                n=r.packing.n,
                protocol_seconds=t_protocol,
                protocol_cpu_seconds=c_protocol,
                minimize_seconds=m.wall_time,
                observe_seconds=t_observe,
                steps=m.steps,
                evaluations=m.evaluations,
                converged=m.converged,
                stopped_by=m.stopped_by,
                max_force=m.max_force,
                pressure=m.pressure,
                delta_z=obs["delta_z"],
                rattler_fraction=obs["rattler_fraction"],
                jammed=r.jammed,
            )
            rows.append(row)
            print(json.dumps(row), flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--labels", nargs="*", default=list(LABELS))
    ap.add_argument("--methods", nargs="*", default=["fire", "cg"])
    ap.add_argument("--cells", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "protocols.json"))
    args = ap.parse_args()
    rows = run(args.labels, args.methods, args.cells, args.seed)
    out = Path(args.out)
    out.parent.mkdir(exist_ok=True)
    meta = dict(
        machine=platform.machine(),
        python=platform.python_version(),
        load_average=os.getloadavg(),
        date=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
    )
    out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
