"""Calibrate the study's cost model (forcehet.study.costs): CPU seconds per job class against
the particle number, written to python/forcehet/study/costs.json.

Sources of (N, CPU s) points, each kept with its origin in the file:
- the records of finished stores given with --stores (every record keeps its CPU time):
  typically `forcehet reproduce --scale tiny` and `--scale quick`;
- extra jobs this script runs and times itself at small sizes, for the classes the tiny and
  quick scales do not hold (the quenched-MD variants of protocols i and ii);
- single measurements at the study's size documented in docs/performance.md and
  docs/tradeoffs.md (ANCHORS below), which pin the extrapolation where the small sizes alone
  would have to guess.

Usage: python benchmarks/benchmark_costs.py --stores TINY/study.h5 QUICK/study.h5

With --add-to CALIBRATION the points of an earlier calibration are kept (its stores need not
exist any more) and the new stores' records are added to them; its anchors are replaced by
ANCHORS, and its own MD runs by new ones unless --no-md.

The speed probe (forcehet.study.speed_probe) lets the estimate scale to another machine; the
calibration keeps the probe's time on its own machine. A new calibration (no --add-to) runs
the probe itself: its stores must have been made on this machine. With --add-to the earlier
reference is kept, unless --probe-reference-from STORE ... names stores made here, now, with
jobs the calibration already holds (for example `forcehet reproduce --scale quick --only i ii
amorphous`): then this machine's speed against the calibration's is the median, over the
classes and sizes both hold, of the ratio of their median CPU times, and the reference is the
probe's time here divided by it. The file's points are in the calibration machine's seconds:
with a reference, what this run measures (its stores' records, its own MD runs) is divided
by this machine's factor, and the sources say so. --speed-factor X gives that factor instead
of the probe, for stores made while the machine's speed was measured otherwise (the same
work timed here and in the calibration): the probe measures the moment it runs, not the
hours a store took.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from forcehet.study.costs import CALIBRATION, calibrate, job_class, job_size, matched_times
from forcehet.study.jobs import run_job
from forcehet.study.plan import QUENCH_FINISH_APART, Job
from forcehet.study.speed_probe import PROBE_REPEATS, probe_seconds, speed_factor

TWICE = "docs/performance.md, sedimentation at twice the time step"
#: (class, N, CPU s, source): measurements at the study's size from the docs.
ANCHORS = [
    ("i-min-weak", 16384, 0.4, "docs/performance.md, protocols at the study's size: C2, CG"),
    ("i-min-weak", 16384, 0.7, "docs/performance.md, protocols at the study's size: C6, CG"),
    ("i-min-strong", 16384, 17.1, "docs/performance.md, protocols at the study's size: C8, CG"),
    ("i-min-strong", 16384, 23.8, "docs/performance.md, protocols at the study's size: C10, CG"),
    ("i-min-strong", 16384, 10.8, "docs/performance.md, protocols at the study's size: C11, CG"),
    ("A1", 16384, 7.3, "docs/tradeoffs.md, which minimiser in which regime: A1, CG"),
    ("A2", 16384, 214.0, "docs/tradeoffs.md, which minimiser in which regime: A2, L-BFGS"),
    ("sediment-weak", 32000, 199.0, "docs/performance.md, dynamics: protocol (iii) C6 (core time)"),
    ("sediment-weak", 32000, 152.0, "docs/performance.md, dynamics: protocol (iii) C2 (core time)"),
    (
        "sediment-strong",
        32000,
        1783.0,
        "docs/performance.md, the paper scale: protocol (iii) C9, 1.29e6 MD steps to static",
    ),
    ("sediment_amorphous", 4000, 420.0, "docs/performance.md, dynamics: GA N = 4,000 (wall)"),
    # the paper scale's piles at twice the default time step (plan.PAPER.sediment_dt)
    ("sediment-weak-dt0.2", 32000, 64.0, f"{TWICE}: C6 at N = 32,000"),
    ("sediment-strong-dt0.2", 32000, 599.0, f"{TWICE}: C9 at N = 32,000"),
    (
        "sediment-strong-dt0.2@C12",
        32000,
        984.0,
        "docs/performance.md, the paper scale estimated before it runs: C12, seed 0, N = 32,000",
    ),
    ("sediment_amorphous-dt0.2", 32000, 2776.0, f"{TWICE}: GA at N = 32,000"),
    ("i-md-weak", 256000, 157.0, "docs/performance.md, dynamics: quenched MD, C2, 40^3 cells"),
]


def md_calibration_jobs() -> list:
    """Quenched-MD variants of protocols (i) and (ii) at three small sizes, weak and strong,
    by damped MD alone, and for protocol (ii) also finished by CG (plan.QUENCH_FINISH_APART,
    as the paper scale runs them)."""
    jobs = []
    for kind in ("vacancies", "bidisperse"):
        finished = ("/finished", QUENCH_FINISH_APART)
        finishes = (("", {}), finished) if kind == "bidisperse" else (("", {}),)
        for cells in (3, 5, 8):
            for label in ("C2", "C11"):
                for name, finish in finishes:
                    params = {"cells": cells, "label": label, "seed": 0, "method": "md"}
                    params.update(finish)
                    jobs.append(Job(f"calibration/{kind}/{cells}/{label}{name}", kind, params))
    return jobs


def probe_reference(stores, calibration: dict) -> tuple:
    """(this machine's time over the calibration's, the probe's record {"seconds", "how"}):
    its time on the calibration's machine, from stores made here of jobs the calibration
    holds and the probe run here (module docstring)."""
    rows = matched_times(calibrate(stores), calibration)
    if not rows:
        raise SystemExit("--probe-reference-from: no class and size in common with the calibration")
    ratios = np.array([mine / there for _, _, there, mine in rows])
    for (cls, n, there, mine), r in zip(rows, ratios):
        print(f"  {cls} N={n}: calibration {there:.3g} s, here {mine:.3g} s, x{r:.2f}")
    here = probe_seconds()
    factor = float(np.median(ratios))
    q25, q75 = np.percentile(ratios, [25, 75])
    print(
        f"this machine takes x{factor:.2f} (quartiles {q25:.2f}-{q75:.2f}, {ratios.size} class "
        f"sizes) the calibration's time; the probe {here:.3f} s here"
    )
    return factor, {
        "seconds": here / factor,
        "how": (
            f"probe {here:.4f} s (least of {PROBE_REPEATS}) on a machine that ran "
            f"{ratios.size} of the calibration's class sizes x{factor:.3f} (median; quartiles "
            f"{q25:.2f}-{q75:.2f}) as long, measured "
            f"{datetime.now(timezone.utc).isoformat(timespec='minutes')}"
        ),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stores", nargs="*", default=[], help="finished stores to read")
    ap.add_argument("--out", default=str(CALIBRATION))
    ap.add_argument("--no-md", action="store_true", help="skip the MD calibration runs")
    ap.add_argument(
        "--add-to", default=None, help="an earlier calibration whose points are kept (see above)"
    )
    ap.add_argument(
        "--probe-reference-from",
        nargs="+",
        default=None,
        help="stores made here of jobs the calibration holds: derive the probe's reference",
    )
    ap.add_argument(
        "--speed-factor",
        type=float,
        default=None,
        help="with --add-to: this machine's time over the calibration's, measured otherwise "
        "(e.g. the same job's steps here and in the calibration), instead of the speed probe",
    )
    args = ap.parse_args()
    if args.speed_factor is not None and not (args.add_to and 0 < args.speed_factor < np.inf):
        raise SystemExit("--speed-factor: a factor in (0, inf), with --add-to")

    points: dict = {}
    sources: dict = {}
    made_by = "python benchmarks/benchmark_costs.py"
    probe = None
    if args.add_to:
        earlier = json.loads(Path(args.add_to).read_text())
        probe = earlier.get("probe")
        replaced = {a[3] for a in ANCHORS}
        for cls, pts in earlier["classes"].items():
            for point, source in zip(pts, earlier["sources"][cls]):
                own_run = source.startswith("benchmark_costs.py run")
                if source not in replaced and not (own_run and not args.no_md):
                    points.setdefault(cls, []).append(tuple(point))
                    sources.setdefault(cls, []).append(source)
        made_by = f"{earlier['made_by']}; then {made_by} --add-to {args.add_to}"
    # Points are kept in the calibration machine's seconds: with an earlier calibration that
    # has the probe's reference, what this machine measures is divided by its speed factor.
    factor, how = None, "speed probe"
    if args.speed_factor is not None:
        factor, how = args.speed_factor, "given"
    elif args.probe_reference_from:
        factor, probe = probe_reference(args.probe_reference_from, points)
    elif args.add_to and probe:
        factor = speed_factor(float(probe["seconds"]))
        print(f"this machine: the speed probe takes x{factor:.2f} the calibration's time")
    elif not args.add_to:
        probe = {
            "seconds": probe_seconds(),
            "how": f"probe (least of {PROBE_REPEATS}) beside the calibration's stores",
        }
    here = "" if factor is None else f", scaled by 1/{factor:.3f} ({how})"
    for cls, pts in calibrate(args.stores).items():
        points.setdefault(cls, []).extend((n, t / (factor or 1.0)) for n, t in pts)
        sources.setdefault(cls, []).extend([f"store{here}"] * len(pts))
    if not args.no_md:
        for job in md_calibration_jobs():
            t0 = time.process_time()
            run_job(job)
            seconds = time.process_time() - t0
            cls = job_class(job)
            points.setdefault(cls, []).append((job_size(job), seconds / (factor or 1.0)))
            sources.setdefault(cls, []).append(f"benchmark_costs.py run{here}")
            print(f"{job.key}: {seconds:.2f} CPU s ({cls})", flush=True)
    for cls, n, seconds, source in ANCHORS:
        points.setdefault(cls, []).append((n, seconds))
        sources.setdefault(cls, []).append(source)
    out = {
        "made_by": " ".join(
            [made_by, *(["--stores", *args.stores] if args.stores else [])]
            + (["--no-md"] if args.no_md else [])
            + (
                ["--probe-reference-from", *args.probe_reference_from]
                if args.probe_reference_from
                else []
            )
            + ([f"--speed-factor {args.speed_factor:g}"] if args.speed_factor is not None else [])
        ),
        "time_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "load_average": os.getloadavg()[0],
        "classes": {k: [list(p) for p in v] for k, v in sorted(points.items())},
        "sources": {k: v for k, v in sorted(sources.items())},
        **({"probe": probe} if probe else {}),
    }
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"calibration of {len(points)} classes in {args.out}")


if __name__ == "__main__":
    main()
