"""The time of `forcehet reproduce --scale study` (Figs. 1-3, 5, 6, 9, 10 at N = 16,384, five
realisations): the low modes of one configuration timed, and an estimate of the whole scale
from measured per-configuration costs.

Usage (PYTHONPATH=python, from the repository root):

  python3 benchmarks/study_scale.py modes --store PATHS_STORE [--key paths/i/cg/C8/seed0]
      [--k 256]
      forcehet.vibrations.modes(packing, k) of a stored configuration, process and wall
      seconds (BLAS pinned to one thread, as in a worker).
  python3 benchmarks/study_scale.py estimate --store PATHS_STORE --cg-cpu JSON
      [--modes-cpu S] [--a1-cpu S] [--a2-cpu S] [--workers 2]
      processor seconds per job of the "study" scale and the wall time on `workers` idle
      cores (longest first, as forcehet reproduce hands them out).

The estimate's model: a CG quench of protocol (i) or (ii) costs c * evaluations * N processor
seconds, c fitted to the CG jobs timed by `bistability.py cost` (JSON rows with
cpu_seconds), evaluations and N taken per label from the CG records of the paths store (its
protocol (i) records for protocol (ii) labels it does not hold; for C1..C5, absent there,
from --weak-evaluations); A1, A2 and the modes are given in processor seconds.
"""

from __future__ import annotations

import argparse
import heapq
import json
import time
from pathlib import Path

import numpy as np

from forcehet.store.results import Store
from forcehet.study.plan import STUDY, jobs


def time_modes(store_path: Path, key: str, k: int) -> dict:
    from threadpoolctl import threadpool_limits

    from forcehet.vibrations.normal_modes import modes

    with Store(store_path, mode="r") as store:
        packing = store.read(key).packing
    with threadpool_limits(limits=1):
        t0, c0 = time.perf_counter(), time.process_time()
        m = modes(packing, k)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return dict(key=key, k=k, n=packing.n, returned=len(m), cpu_seconds=cpu, wall_seconds=wall)


def _cg_work(store: Store, proto: str) -> dict:
    """label -> mean of evaluations * N over the paths store's CG records of a protocol."""
    out = {}
    for key in store.keys(f"paths/{proto}/cg/"):
        rec = store.read(key)
        label = key.split("/")[3]
        out.setdefault(label, []).append(rec.relaxation["evaluations"] * rec.packing.n)
    return {lab: float(np.mean(v)) for lab, v in out.items()}


def estimate(args) -> dict:
    rows = json.loads(Path(args.cg_cpu).read_text())["rows"]
    with Store(args.store, mode="r") as store:
        timed = [r for r in rows if "/cg/" in r["key"]]
        work = [
            store.read(r["key"]).relaxation["evaluations"] * r["n"]
            for r in timed
            if r["key"] in store
        ]
        c = sum(r["cpu_seconds"] for r in timed) / sum(work)
        cg = {"i": _cg_work(store, "i"), "ii": _cg_work(store, "ii")}
    weak = dict(zip(("C1", "C2", "C3", "C4", "C5"), args.weak_evaluations))
    costs = {}
    for j in jobs(STUDY):
        if j.kind == "fcc":
            cpu = 0.0
        elif j.kind == "amorphous":
            cpu = args.a1_cpu if j.params["phi"] > 0.7 else args.a2_cpu
        else:
            proto = "i" if j.kind == "vacancies" else "ii"
            label = j.params["label"]
            w = cg[proto].get(label, cg["i"].get(label))
            if w is None:
                w = weak[label] * STUDY.n
            cpu = c * w
        if j.params.get("modes_k", 0) > 0 and j.kind != "fcc":
            cpu += args.modes_cpu
        costs[j.key] = cpu
    # longest first onto the least loaded worker
    load = [0.0] * args.workers
    for cpu in sorted(costs.values(), reverse=True):
        heapq.heapreplace(load, load[0] + cpu)
    groups = {}
    for key, cpu in costs.items():
        g = key.split("/")[0] + ("/" + key.split("/")[1] if key.startswith("amorphous") else "")
        groups[g] = groups.get(g, 0.0) + cpu
    return dict(
        c_seconds_per_particle_evaluation=c,
        jobs=len(costs),
        total_cpu_seconds=sum(costs.values()),
        by_group_cpu_seconds=groups,
        wall_seconds_idle=max(load),
        workers=args.workers,
        inputs=dict(modes_cpu=args.modes_cpu, a1_cpu=args.a1_cpu, a2_cpu=args.a2_cpu),
        missing_ii_labels=sorted(
            {j.params["label"] for j in jobs(STUDY) if j.kind == "bidisperse"} - set(cg["ii"])
        ),
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("command", choices=("modes", "estimate"))
    ap.add_argument("--store", required=True, type=Path)
    ap.add_argument("--key", default="paths/i/cg/C8/seed0")
    ap.add_argument("--k", type=int, default=STUDY.modes_k)
    ap.add_argument("--cg-cpu", default="benchmarks/out/bistability_cost.json")
    ap.add_argument("--modes-cpu", type=float, default=0.0)
    ap.add_argument("--a1-cpu", type=float, default=0.0)
    ap.add_argument("--a2-cpu", type=float, default=0.0)
    ap.add_argument("--weak-evaluations", type=float, nargs=5, default=(205, 202, 220, 258, 268))
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    if args.command == "modes":
        print(json.dumps(time_modes(args.store, args.key, args.k)))
    else:
        print(json.dumps(estimate(args), indent=1))


if __name__ == "__main__":
    main()
