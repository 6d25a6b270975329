"""Threads inside one call: the force loop and a FIRE minimisation on 1 and 2 threads (or
--threads), at N = 15,401, 51,978 and 240,640 (protocol (i) C6 starts: fcc c^3 cells, 6%
vacancies with default_rng(0), back to phi = 0.742, c = 16, 24, 40; --quick: c = 16 only).

The thread counts alternate, each configuration measured --repeats times, best kept, and
each alternation's speed-up over its neighbouring runs kept too (their median beside the
best's ratio). On a machine shared with other jobs a wall-clock speed-up is depressed, so
each run also records the CPU seconds of the calling thread and of the whole process (the
pool's helpers are the difference), the load average and the seconds the hypervisor ran
other work on the machine's cores (steal, /proc/stat); a short pair with little of it is
"calm", and the calm pairs' median is reported apart. Before each short pair the host's cores
are sampled (benchmark_host_cores.CoreProbe: each alone, then both at once), and the pairs'
speed-ups are reported by the state the cores were in. Results must be bitwise the same on
every count; the script checks it.

Run: python benchmarks/benchmark_threads.py [--quick | --cells 24,40] [--threads 1,2]
[--repeats 3] [--pairs 0].

--pairs P adds short runs alternated P times: the force loop (a tenth of the evaluations
above) and FIRE for --chunk-steps steps from the state after --warm-steps, each pair of
runs seconds apart, so that a host whose speed drifts over minutes (or per core) slows both
runs of a pair alike; the median and quartiles of the pairs' speed-ups are reported.
Also records one neighbour-list build's time (best of 5) per thread count and FIRE's list
builds. Writes benchmarks/out/threads.json. Needs the benchmark timers: build _core with
-DFORCEHET_BENCHMARK_TIMERS=ON (_configs.py).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import time
from pathlib import Path

import numpy as np

import forcehet as fh
from _configs import require_timers, vacancy_config
from benchmark_host_cores import STATES, CoreProbe
from forcehet import _core

CELLS = [16, 24, 40]
# A pair of short runs counts as calm when the host took at most this share of a core from
# the machine during each of its two runs (stolen seconds per second of the run).
STEAL_CALM = 0.02


def stolen_seconds() -> float:
    """Seconds the hypervisor has run other work on this machine's virtual cores (the steal
    column of /proc/stat, summed over the cores, in clock ticks of 1 / SC_CLK_TCK s; 0 where
    the kernel does not report it)."""
    try:
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()
    except OSError:
        return 0.0
    steal = int(fields[8]) if len(fields) > 8 else 0
    return steal / os.sysconf("SC_CLK_TCK")


def timed(fn):
    """fn() with its wall, calling-thread CPU, process CPU and stolen seconds."""
    s0 = stolen_seconds()
    w0, t0, p0 = time.perf_counter(), time.thread_time(), time.process_time()
    out = fn()
    return out, {
        "wall": time.perf_counter() - w0,
        "thread_cpu": time.thread_time() - t0,
        "process_cpu": time.process_time() - p0,
        "stolen": stolen_seconds() - s0,
    }


def force_loop(p, repeats: int) -> dict:
    """Per evaluation: the wall and calling-thread CPU seconds the core times around its loop
    (after its list builds); the process's CPU seconds (the pool's helpers too) as the
    difference of two timed calls (repeats + 1 and 1 evaluations), so that the builds cancel
    out (on a busy host that difference scatters more than the core's own timer)."""

    def call(r):
        return _core.time_force_loop(
            p.positions, p.radii, p.box, p.periodic, fh.DEFAULT_SKIN, r, False
        )

    one, t1 = timed(lambda: call(1))
    many, tn = timed(lambda: call(repeats + 1))
    per = {
        "wall": many["seconds_per_evaluation"],
        "thread_cpu": many["cpu_ns_per_pair"] * many["pairs"] * 1e-9,
        "process_cpu": (tn["process_cpu"] - t1["process_cpu"]) / repeats,
    }
    per["pairs"] = many["pairs"]
    per["energy"] = many["energy"]
    # One neighbour-list build: the best of the 5 each call times before its loop.
    per["build_seconds"] = min(one["build_seconds"], many["build_seconds"])
    return per


def minimisation(p, method: str) -> dict:
    r, t = timed(lambda: fh.minimize(p, method, force_tol=1e-13))
    t.update(
        steps=r.steps,
        evaluations=r.evaluations,
        list_builds=r.list_builds,
        energy=r.energy,
        positions_sum=float(np.abs(r.packing.positions).sum()),
        bits=hashlib.sha256(r.packing.positions.tobytes()).hexdigest(),
    )
    return t


def short_pairs(p, counts: list[int], pairs: int, evals: int, warm: int, steps: int) -> dict:
    """Speed-ups of counts[1:] over counts[0] from `pairs` alternations of short runs."""
    start = fh.minimize(p, "fire", force_tol=1e-13, max_steps=warm).packing
    loop = {t: [] for t in counts}
    fire = {t: [] for t in counts}
    stolen = {name: {t: [] for t in counts} for name in ("force_loop", "fire")}
    bits = set()
    cores = []
    with CoreProbe() as probe:
        for _ in range(pairs):
            cores.append(probe.sample())
            for t in counts:
                fh.set_num_threads(t)
                o, tm = timed(
                    lambda: _core.time_force_loop(
                        p.positions, p.radii, p.box, p.periodic, fh.DEFAULT_SKIN, evals, False
                    )
                )
                loop[t].append(o["seconds_per_evaluation"])
                stolen["force_loop"][t].append(tm["stolen"] / tm["wall"])
                r, tm = timed(lambda: fh.minimize(start, "fire", force_tol=1e-13, max_steps=steps))
                fire[t].append(tm["wall"] / max(1, r.evaluations))
                stolen["fire"][t].append(tm["stolen"] / tm["wall"])
                bits.add(hashlib.sha256(r.packing.positions.tobytes()).hexdigest())
    fh.set_num_threads(None)
    out = {"pairs": pairs, "warm_steps": warm, "chunk_steps": steps, "same_bits": len(bits) == 1}
    # How the host ran the two cores just before each pair (benchmark_host_cores.py).
    out["cores"] = cores
    states = [c["state"] for c in cores]
    base = counts[0]
    for name, runs in (("force_loop", loop), ("fire", fire)):
        out[name] = {}
        for t in counts[1:]:
            ratio = np.array(runs[base]) / np.array(runs[t])
            q1, med, q3 = np.percentile(ratio, [25, 50, 75])
            # Cores' time the hypervisor gave to other work, per second of each run (0 to
            # the number of cores): a slow run with a high share was slowed by the host.
            share = {c: stolen[name][c] for c in (base, t)}
            calm = [i for i in range(pairs) if max(share[base][i], share[t][i]) <= STEAL_CALM]
            out[name][t] = {
                "seconds_per_evaluation": {c: runs[c] for c in (base, t)},
                "stolen_per_second": share,
                "speedups": ratio.tolist(),
                "median": float(med),
                "quartiles": [float(q1), float(q3)],
                "calm_pairs": len(calm),
                "calm_median": float(np.median(ratio[calm])) if calm else None,
                # The speed-ups of the pairs in each state of the cores.
                "by_cores": {
                    st: {
                        "pairs": int(sum(x == st for x in states)),
                        "median": float(np.median([v for v, x in zip(ratio, states) if x == st]))
                        if st in states
                        else None,
                    }
                    for st in STATES
                },
            }
    return out


def best(runs: list[dict]) -> dict:
    return min(runs, key=lambda r: r["wall"])


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="N = 15,401 only")
    ap.add_argument("--cells", default=",".join(map(str, CELLS)), help="fcc cells per side")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--method", default="fire")
    ap.add_argument("--pairs", type=int, default=0, help="alternations of short runs (0: none)")
    ap.add_argument("--warm-steps", type=int, default=500)
    ap.add_argument("--chunk-steps", type=int, default=200)
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "threads.json"))
    args = ap.parse_args()
    require_timers()
    counts = [int(t) for t in args.threads.split(",")]
    rows = []
    sizes = [int(c) for c in args.cells.split(",")]
    for cells in CELLS[:1] if args.quick else sizes:
        p = vacancy_config(cells, 0.06, seed=0)
        evals = max(10, int(4e6 / (4 * cells**3)))
        loop = {t: [] for t in counts}
        mini = {t: [] for t in counts}
        load = [os.getloadavg()]
        for _ in range(args.repeats):
            for t in counts:
                fh.set_num_threads(t)
                loop[t].append(force_loop(p, evals))
        for _ in range(args.repeats):
            for t in counts:
                fh.set_num_threads(t)
                mini[t].append(minimisation(p, args.method))
        load.append(os.getloadavg())
        fh.set_num_threads(None)
        bits = {r["bits"] for t in counts for r in mini[t]}
        energies = {r["energy"] for t in counts for r in loop[t]}
        row = {
            "n": p.n,
            "cells": cells,
            "load_average": load,
            "same_bits": len(bits) == 1 and len(energies) == 1,
            "force_loop": {t: best(loop[t]) for t in counts},
            "minimize": {t: best(mini[t]) for t in counts},
        }
        if args.pairs > 0:
            row["short_pairs"] = short_pairs(
                p, counts, args.pairs, max(5, evals // 10), args.warm_steps, args.chunk_steps
            )
            load.append(os.getloadavg())
        base = counts[0]
        for part, runs in (("force_loop", loop), ("minimize", mini)):
            b = row[part][base]
            for t in counts:
                r = row[part][t]
                r["speedup"] = b["wall"] / r["wall"]
                # CPU of all threads against one thread's: the work threads add.
                r["cpu_ratio"] = r["process_cpu"] / b["process_cpu"]
                r["helper_cpu"] = r["process_cpu"] - r["thread_cpu"]
                # Each alternation's base run over its neighbouring run on t threads: on a
                # machine whose speed drifts over minutes, neighbours share the drift, where
                # the best of each count may come from different moments.
                r["paired_speedups"] = [
                    x["wall"] / y["wall"] for x, y in zip(runs[base], runs[t], strict=True)
                ]
                r["paired_median"] = float(np.median(r["paired_speedups"]))
        rows.append(row)
        print(json.dumps(row), flush=True)
    out = {"method": args.method, "threads": counts, "cores": len(os.sched_getaffinity(0))}
    out["rows"] = rows
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1))
    print(
        "\n| N | part | threads | wall (s) | speed-up | paired median | main CPU | helper CPU "
        "| CPU ratio | list build (ms) |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for row in rows:
        for part in ("force_loop", "minimize"):
            for t in counts:
                r = row[part][t]
                build = row["force_loop"][t]["build_seconds"] * 1e3
                print(
                    f"| {row['n']:,} | {part} | {t} | {r['wall']:.4g} | {r['speedup']:.2f} | "
                    f"{r['paired_median']:.2f} | {r['thread_cpu']:.4g} | {r['helper_cpu']:.4g} "
                    f"| {r['cpu_ratio']:.2f} | {build:.3g} |"
                )
    if args.pairs > 0:
        print(
            "\n| N | short runs | threads | pairs | median speed-up | quartiles | same bits "
            "| calm pairs | their median | "
            + " | ".join(f"{st}: pairs, median" for st in STATES)
            + " |"
        )
        print("| --- " * (9 + len(STATES)) + "|")
        for row in rows:
            sp = row["short_pairs"]
            for name in ("force_loop", "fire"):
                for t, r in sp[name].items():
                    q1, q3 = r["quartiles"]
                    calm = "-" if r["calm_median"] is None else f"{r['calm_median']:.2f}"
                    by = " | ".join(
                        f"{b['pairs']}, " + ("-" if b["median"] is None else f"{b['median']:.2f}")
                        for b in r["by_cores"].values()
                    )
                    print(
                        f"| {row['n']:,} | {name} | {t} | {sp['pairs']} | {r['median']:.2f} | "
                        f"{q1:.2f} to {q3:.2f} | {sp['same_bits']} | {r['calm_pairs']} "
                        f"| {calm} | {by} |"
                    )


if __name__ == "__main__":
    main()
