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
Writes benchmarks/out/host_cores.json and prints each sample's state (STATES).
benchmark_threads.py takes one sample (CoreProbe) before each of its short pairs.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time
from pathlib import Path

import numpy as np

LOOP = 200_000  # iterations: short enough to sample the cores every half second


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


class CoreProbe:
    """Two worker processes pinned one to each core; sample() times the loop on each core
    alone and then on both at once. Use as a context manager."""

    def __init__(self):
        self.cores = sorted(os.sched_getaffinity(0))[:2]
        if len(self.cores) < 2:
            raise SystemExit("needs two cores")

    def __enter__(self):
        self._manager = mp.Manager()
        self._shared = self._manager.dict()
        self._go, self._done = mp.Barrier(3), mp.Barrier(3)
        self._procs = [
            mp.Process(target=worker, args=(c, self._go, self._done, self._shared))
            for c in self.cores
        ]
        for p in self._procs:
            p.start()
        return self

    def sample(self) -> dict:
        """{"solo": {core: s}, "together": {core: s}, "state": one of STATES}."""
        mine = os.sched_getaffinity(0)
        solo = {}
        try:
            for c in self.cores:
                os.sched_setaffinity(0, {c})
                solo[c] = min(loop_seconds() for _ in range(2))
        finally:
            os.sched_setaffinity(0, mine)
        self._go.wait()  # both workers run the loop at once
        self._done.wait()
        together = {c: self._shared[c] for c in self.cores}
        return {"solo": solo, "together": together, "state": state(solo, together)}

    def __exit__(self, *exc):
        self._shared["stop"] = True
        self._go.wait()
        for p in self._procs:
            p.join()
        self._manager.shutdown()


#: How the two cores ran in a sample: independent and of one speed (two jobs run at twice
#: one's rate), sharing one physical core (two jobs slow each other by about 2x), or
#: otherwise (independent but of different speeds, or partly sharing).
STATES = ("independent, one speed", "sharing one core", "other")


def state(solo: dict, together: dict) -> str:
    ratio = [together[c] / solo[c] for c in solo]
    speeds = sorted(solo.values())
    if all(r > 1.5 for r in ratio):
        return STATES[1]
    if all(r < 1.25 for r in ratio) and speeds[1] / speeds[0] < 1.25:
        return STATES[0]
    return STATES[2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--interval", type=float, default=0.5)
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "host_cores.json"))
    args = ap.parse_args()
    samples = []
    end = time.monotonic() + args.seconds
    with CoreProbe() as probe:
        while time.monotonic() < end:
            samples.append(dict(time=time.time(), **probe.sample()))
            time.sleep(args.interval)
        cores = probe.cores
    ratio = np.array([[s["together"][c] / s["solo"][c] for c in cores] for s in samples])
    solo_ms = np.array([[s["solo"][c] * 1e3 for c in cores] for s in samples])
    summary = {"samples": len(samples)}
    summary.update({name: sum(s["state"] == name for s in samples) for name in STATES})
    summary["solo_ms_quartiles"] = np.percentile(solo_ms, [25, 50, 75]).tolist()
    summary["together_over_solo_quartiles"] = np.percentile(ratio, [25, 50, 75]).tolist()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps({"summary": summary, "samples": samples}, indent=1))
    print(json.dumps(summary, indent=1))
    print("\n| solo ms (core 0, 1) | together / solo (core 0, 1) | state |")
    print("| --- | --- | --- |")
    for sm, r, smp in zip(solo_ms, ratio, samples, strict=True):
        print(f"| {sm[0]:.1f}, {sm[1]:.1f} | {r[0]:.2f}, {r[1]:.2f} | {smp['state']} |")


if __name__ == "__main__":
    main()
