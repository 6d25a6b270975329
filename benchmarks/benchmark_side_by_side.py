"""Do the machine's cores slow each other on the force loop? The one-thread force loop over a
fixed list (protocol (i) C6 starts, as in benchmark_threads.py: fcc c^3 cells, 6 % vacancies,
c = 24 and 40, N = 51,978 and 240,640) timed alone and with a second process running the same
loop on the other core at the same moment. If the two slowed each other (a memory bus or a
shared cache that one core's loop already fills), two threads could not double one thread's
speed whatever the threaded loop does; if they do not, what two threads lose is the threaded
loop's own.

    PYTHONPATH=python python3 benchmarks/benchmark_side_by_side.py [--cells 24 40]
        [--calls 30] [--alternations 3]

Each process builds its packing, waits at a barrier, then times --calls calls of 20
evaluations each; the median call is kept (the best could come from a moment the other
process was not running). "Alone" and "side by side" alternate --alternations times. One JSON
line a size goes to --out (default benchmarks/out/side_by_side.jsonl). Needs the benchmark
timers (_configs.py).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import statistics
import time
from pathlib import Path

import forcehet as fh
from _configs import require_timers, vacancy_config
from forcehet import _core

OUT = Path(__file__).resolve().parent / "out"
EVALUATIONS = 20


def timed_calls(cells: int, calls: int, barrier, results) -> None:
    """One process: its packing, the barrier, then the calls' seconds per evaluation."""
    fh.set_num_threads(1)
    p = vacancy_config(cells, 0.06, seed=0)
    _core.time_force_loop(p.positions, p.radii, p.box, p.periodic, fh.DEFAULT_SKIN, 2, False)
    barrier.wait()
    seconds = []
    for _ in range(calls):
        t = _core.time_force_loop(
            p.positions, p.radii, p.box, p.periodic, fh.DEFAULT_SKIN, EVALUATIONS, False
        )
        seconds.append(t["seconds_per_evaluation"])
    results.put((p.n, statistics.median(seconds)))


def run(cells: int, calls: int, processes: int) -> tuple[int, list[float]]:
    """N, and the median seconds per evaluation of each of `processes` loops started
    together."""
    ctx = mp.get_context("spawn")
    barrier, results = ctx.Barrier(processes), ctx.Queue()
    workers = [
        ctx.Process(target=timed_calls, args=(cells, calls, barrier, results))
        for _ in range(processes)
    ]
    for w in workers:
        w.start()
    out = [results.get() for _ in workers]
    for w in workers:
        w.join()
    return out[0][0], [seconds for _, seconds in out]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[24, 40])
    ap.add_argument("--calls", type=int, default=30)
    ap.add_argument("--alternations", type=int, default=3)
    ap.add_argument("--out", type=Path, default=OUT / "side_by_side.jsonl")
    args = ap.parse_args()
    require_timers()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    print("| N | alone (ms / evaluation) | side by side (ms, each) | slow-down |")
    print("| --- | --- | --- | --- |")
    for cells in args.cells:
        alone, paired = [], []
        load = [os.getloadavg()]
        for _ in range(args.alternations):
            n, seconds = run(cells, args.calls, 1)
            alone += seconds
            paired += run(cells, args.calls, 2)[1]
        load.append(os.getloadavg())
        ratio = statistics.median(paired) / statistics.median(alone)
        row = {
            "time_utc": time.strftime("%Y-%m-%dT%H:%MZ", time.gmtime()),
            "cells": cells,
            "n": n,
            "alone_seconds": alone,
            "side_by_side_seconds": paired,
            "slow_down": ratio,
            "load_average": load,
        }
        with args.out.open("a") as f:
            f.write(json.dumps(row) + "\n")
        print(
            f"| {row['n']:,} | {', '.join(f'{1e3 * s:.3f}' for s in alone)} | "
            f"{', '.join(f'{1e3 * s:.3f}' for s in paired)} | {ratio:.3f}x |",
            flush=True,
        )


if __name__ == "__main__":
    main()
