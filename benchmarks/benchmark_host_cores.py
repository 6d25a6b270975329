"""Do this machine's cores run independently? A probe of the host, not of forcehet.

A virtual machine's cores may be placed by the host on two separate physical cores or on the
two hardware threads (SMT siblings) of one, and may share a physical core with another
guest's work; the placement can change within seconds. Threads inside one forcehet call can
only gain where the two cores run independently, so the thread benchmarks
(benchmark_threads.py) are read against this probe.

Every --interval seconds for --seconds, a fixed interpreter loop (no memory traffic) is timed
on each core alone (the calling process pinned to it, the other core idle) and then on both
cores at once (two processes, each pinned to its core, released together). Per sample:

- solo[c]: the loop's time on core c alone;
- together[c]: its time on core c while core c' runs the same loop.

together / solo near 1 on both cores: the cores are independent (two jobs, or two threads,
can run at twice one's rate). Near 2: the two cores share one physical core's execution
units, and two threads can gain little over one, whatever the code does.

Run: python benchmarks/benchmark_host_cores.py [--seconds 60] [--interval 0.5]
Writes benchmarks/out/host_cores.json and prints the samples' classes.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time
from pathlib import Path

import numpy as np

LOOP = 200_000  # about 7 to 15 ms of interpreter work


def loop_seconds() -> float:
    t = time.perf_counter()
    sum(i * i for i in range(LOOP))
    return time.perf_counter() - t


def worker(core: int, go, done, out) -> None:
    os.sched_setaffinity(0, {core})
    while True:
        go.wait()
        if out.get("stop"):
            return
        out[core] = loop_seconds()
        done.wait()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--interval", type=float, default=0.5)
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "host_cores.json"))
    args = ap.parse_args()
    cores = sorted(os.sched_getaffinity(0))[:2]
    if len(cores) < 2:
        raise SystemExit("needs two cores")
    manager = mp.Manager()
    shared = manager.dict()
    go, done = mp.Barrier(3), mp.Barrier(3)
    procs = [mp.Process(target=worker, args=(c, go, done, shared)) for c in cores]
    for p in procs:
        p.start()
    samples = []
    end = time.monotonic() + args.seconds
    try:
        while time.monotonic() < end:
            solo = {}
            for c in cores:
                os.sched_setaffinity(0, {c})
                solo[c] = min(loop_seconds() for _ in range(2))
            os.sched_setaffinity(0, set(cores))
            go.wait()  # both workers run the loop at once
            done.wait()
            together = {c: shared[c] for c in cores}
            samples.append({"time": time.time(), "solo": solo, "together": together})
            time.sleep(args.interval)
    finally:
        shared["stop"] = True
        go.wait()
        for p in procs:
            p.join()
    ratio = np.array([[s["together"][c] / s["solo"][c] for c in cores] for s in samples])
    solo_ms = np.array([[s["solo"][c] * 1e3 for c in cores] for s in samples])
    shared_core = np.all(ratio > 1.5, axis=1)
    independent = np.all(ratio < 1.25, axis=1)
    summary = {
        "samples": len(samples),
        "independent": int(independent.sum()),
        "sharing_one_core": int(shared_core.sum()),
        "other": int(len(samples) - independent.sum() - shared_core.sum()),
        "solo_ms_quartiles": np.percentile(solo_ms, [25, 50, 75]).tolist(),
        "together_over_solo_quartiles": np.percentile(ratio, [25, 50, 75]).tolist(),
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps({"summary": summary, "samples": samples}, indent=1))
    print(json.dumps(summary, indent=1))
    print("\n| solo ms (core 0, 1) | together / solo (core 0, 1) | class |")
    print("| --- | --- | --- |")
    for s, r, sh, ind in zip(solo_ms, ratio, shared_core, independent, strict=True):
        cls = "sharing one core" if sh else "independent" if ind else "other"
        print(f"| {s[0]:.1f}, {s[1]:.1f} | {r[0]:.2f}, {r[1]:.2f} | {cls} |")


if __name__ == "__main__":
    main()
