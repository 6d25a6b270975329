"""The cost model's predictions against a reproduction's measured jobs.

`forcehet reproduce --estimate` predicts each job's processor seconds from the calibration
(forcehet.study.costs); a store that a reproduction wrote keeps each job's measured processor
time. This script sets the two side by side, job by job and class by class, and says how
far the estimate is to be trusted at the sizes the run held.

Usage:
    python benchmarks/benchmark_estimate.py --store RUN/study.h5 --speed-factor 0.96 \
        [--jsonl docs/data/estimate_check.jsonl]

--speed-factor is this machine's time over the calibration machine's (the speed probe's
factor, which `forcehet reproduce --estimate` prints); without it the probe runs now, which
is only right on the machine the store was made on, and with nothing else running. The
predictions are multiplied by it, so a ratio of 1 means the model was right on this machine.
Each row of --jsonl is one job: key, class, N, predicted (calibration s), predicted here,
measured CPU s, wall s, and the record's provenance time.

--workers W [W ...] also schedules the measured jobs on W workers each, handed out longest
predicted first as `forcehet reproduce` hands them to its pool (reproduce.run_order), each
job taking its measured processor seconds: the wall time of one run of the store's jobs on
W single-threaded workers that do not slow each other down, for a store assembled from
several runs.
"""

from __future__ import annotations

import argparse
import heapq
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from forcehet.store.results import Store
from forcehet.study.costs import CostModel, job_class, job_size, load_probe_reference
from forcehet.study.plan import Job
from forcehet.study.speed_probe import speed_factor


def measured_jobs(path) -> list:
    """One dict per record of the store at `path`: key, kind, params, cpu and wall seconds,
    the time it was stored (UTC ISO string or None) and how its relaxation stopped."""
    rows = []
    with Store(path, mode="r") as store:
        for key in store.keys():
            meta = store.metadata_of(key)
            if meta.get("cpu_time") is None:
                continue
            relaxation = store.relaxation_of(key) or {}
            rows.append(
                {
                    "key": key,
                    "kind": str(meta["kind"]),
                    "params": dict(meta.get("params") or {}),
                    "cpu_s": float(meta["cpu_time"]),
                    "wall_s": float(meta.get("wall_time", np.nan)),
                    "time_utc": meta.get("time_utc"),
                    "stopped_by": relaxation.get("stopped_by"),
                }
            )
    return rows


def compare(rows: list, factor: float, model: CostModel | None = None) -> tuple:
    """(per-job rows with the prediction added, per-class summary {class: dict}) for the
    measured jobs `rows` (measured_jobs) and this machine's speed `factor` (> 0)."""
    if not 0 < factor < np.inf:
        raise ValueError(f"factor must be in (0, inf), got {factor}")
    model = CostModel() if model is None else model
    jobs, classes = [], defaultdict(lambda: {"jobs": 0, "n": set(), "predicted": 0.0, "cpu": 0.0})
    for r in rows:
        job = Job(r["key"], r["kind"], r["params"])
        cls, n = job_class(job), job_size(job)
        predicted = model.predict(job)
        jobs.append(
            {
                "key": r["key"],
                "class": cls,
                "n": n,
                "predicted_calibration_s": predicted,
                "predicted_here_s": predicted * factor,
                "cpu_s": r["cpu_s"],
                "wall_s": r["wall_s"],
                "ratio": r["cpu_s"] / (predicted * factor) if predicted > 0 else np.nan,
                "stopped_by": r["stopped_by"],
                "time_utc": r["time_utc"],
            }
        )
        c = classes[cls]
        c["jobs"] += 1
        c["n"].add(n)
        c["predicted"] += predicted * factor
        c["cpu"] += r["cpu_s"]
    summary = {}
    for cls, c in sorted(classes.items()):
        ratios = [j["ratio"] for j in jobs if j["class"] == cls]
        summary[cls] = {
            "jobs": c["jobs"],
            "n": sorted(c["n"]),
            "predicted_here_s": c["predicted"],
            "cpu_s": c["cpu"],
            "ratio_of_sums": c["cpu"] / c["predicted"] if c["predicted"] > 0 else np.nan,
            "ratio_min": float(np.min(ratios)),
            "ratio_max": float(np.max(ratios)),
        }
    return jobs, summary


def schedule(jobs: list, workers: int) -> float:
    """The makespan (s) of `jobs` (compare's rows) on `workers` workers, each job taking its
    measured cpu_s, handed out in order of decreasing prediction, each to the worker that
    is free first."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    free = [0.0] * workers
    for j in sorted(jobs, key=lambda j: j["predicted_calibration_s"], reverse=True):
        heapq.heappush(free, heapq.heappop(free) + j["cpu_s"])
    return max(free)


def format_summary(summary: dict, factor: float) -> str:
    """The class table for the terminal, with the totals."""
    lines = [
        f"predictions at this machine's speed: the calibration's x {factor:.3f}",
        f"{'class':<36} {'jobs':>4} {'N':>13} {'predicted':>10} {'measured':>10} "
        f"{'ratio':>6}  per job",
    ]
    for cls, s in summary.items():
        ns = "/".join(str(n) for n in s["n"])
        lines.append(
            f"{cls:<36} {s['jobs']:>4} {ns:>13} {s['predicted_here_s']:>10.0f} "
            f"{s['cpu_s']:>10.0f} {s['ratio_of_sums']:>6.2f}  "
            f"{s['ratio_min']:.2f}-{s['ratio_max']:.2f}"
        )
    predicted = sum(s["predicted_here_s"] for s in summary.values())
    cpu = sum(s["cpu_s"] for s in summary.values())
    jobs = sum(s["jobs"] for s in summary.values())
    lines.append(
        f"{'total':<36} {jobs:>4} {'':>13} {predicted:>10.0f} {cpu:>10.0f} "
        f"{cpu / predicted if predicted else float('nan'):>6.2f}"
    )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", required=True, help="a reproduction's study.h5")
    ap.add_argument(
        "--speed-factor",
        type=float,
        default=None,
        help="this machine's time over the calibration's (default: run the speed probe now)",
    )
    ap.add_argument("--jsonl", default=None, help="write one row per job here")
    ap.add_argument("--workers", type=int, nargs="*", default=[], help="schedule on W workers")
    args = ap.parse_args()
    if args.speed_factor is None:
        reference = load_probe_reference()
        if reference is None:
            raise SystemExit("the calibration holds no probe reference: give --speed-factor")
        factor = speed_factor(reference["seconds"])
    else:
        factor = float(args.speed_factor)
    jobs, summary = compare(measured_jobs(args.store), factor)
    print(format_summary(summary, factor))
    cpu = sum(j["cpu_s"] for j in jobs)
    for w in args.workers:
        span = schedule(jobs, w)
        print(
            f"on {w} worker(s), longest predicted first: {span:.0f} s ({span / 3600:.2f} h; "
            f"processor time / {w} = {cpu / w / 3600:.2f} h, longest job "
            f"{max(j['cpu_s'] for j in jobs):.0f} s)"
        )
    if args.jsonl:
        with Path(args.jsonl).open("w") as fh:
            for j in jobs:
                fh.write(json.dumps(j) + "\n")


if __name__ == "__main__":
    main()
