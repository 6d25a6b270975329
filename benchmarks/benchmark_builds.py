"""Two builds of forcehet side by side on the same minimisations: this checkout's and a
baseline's (another revision built in place), each run in its own process, the two builds
alternating, so that a slow spell of a shared machine falls on both alike. Every pair of runs
must end in the same bits (the script checks the positions' hash); what differs is the time.

Cases (one thread and the run's processor time, unless they say otherwise):
  a2-window  L-BFGS on A2 (phi = 0.64, N = 16,384, seed 0) for 3,000 steps from the state
             after its first 30,000 (the near-jamming descent, past the early list rebuilds)
  a2-full    L-BFGS on A2, seeds --seeds, to the default max |F| <= 1e-10 <F> (minutes each)
  cg-c16     CG on protocol (i)'s C6 start, fcc 16^3 cells (N = 15,401), to 1e-13
  cg-c24     the same with 24^3 cells (N = 51,978)
  fire-c24, fire-c40
             FIRE on the C6 start with 24^3 and 40^3 cells (N = 51,978 and 240,640) to
             1e-13, as benchmark_threads.py runs it
  fire-c24-2t, fire-c40-2t
             the same on two threads; compared by wall time

A baseline build, e.g. of commit d419573:
  git worktree add /tmp/baseline d419573 && cd /tmp/baseline && \\
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DFORCEHET_INPLACE=ON \\
    -Dpybind11_DIR=$(python3 -m pybind11 --cmakedir) && cmake --build build

Run: python benchmarks/benchmark_builds.py --baseline /tmp/baseline/python [--cases ...]
[--repeats 3]. Writes benchmarks/out/builds.json.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
THIS_BUILD = HERE.parent / "python"
CASES = ["a2-window", "cg-c16", "cg-c24"]


def run_case(case: str, seed: int) -> dict:
    """One minimisation of `case` in this process, with its processor and wall time and
    bits."""
    import numpy as np

    import forcehet as fh
    from _configs import jamming_config, vacancy_config

    fh.set_num_threads(2 if case.endswith("-2t") else 1)
    if case == "a2-window":
        p = jamming_config(16384, seed=seed)
        # The start of the window, made once by the first build that runs and read by both.
        start = HERE / "out" / f"a2_after_30000_lbfgs_steps_seed{seed}.npy"
        if not start.exists():
            start.parent.mkdir(parents=True, exist_ok=True)
            np.save(start, fh.minimize(p, "lbfgs", max_steps=30_000).packing.positions)
        p = p.with_positions(np.load(start))
        method, options = "lbfgs", {"max_steps": 3_000}
    elif case == "a2-full":
        p, method, options = jamming_config(16384, seed=seed), "lbfgs", {}
    elif case in ("cg-c16", "cg-c24"):
        p = vacancy_config(int(case[-2:]), 0.06, seed=seed)
        method, options = "cg", {"force_tol": 1e-13}
    elif case in ("fire-c24", "fire-c40", "fire-c24-2t", "fire-c40-2t"):
        p = vacancy_config(int(case[6:8]), 0.06, seed=seed)
        method, options = "fire", {"force_tol": 1e-13}
    else:
        raise SystemExit(f"unknown case {case!r}")
    t, w = time.process_time(), time.perf_counter()
    r = fh.minimize(p, method, **options)
    cpu, wall = time.process_time() - t, time.perf_counter() - w
    return {
        "cpu": cpu,
        "wall": wall,
        "steps": int(r.steps),
        "evaluations": int(r.evaluations),
        "energy": float(r.energy),
        "bits": hashlib.sha256(r.packing.positions.tobytes()).hexdigest(),
        "forcehet": fh.__file__,
    }


def in_process(pythonpath: Path, case: str, seed: int) -> dict:
    env = dict(os.environ, PYTHONPATH=f"{pythonpath}{os.pathsep}{HERE}", OMP_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, __file__, "--worker", case, "--seed", str(seed)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--baseline", type=Path, help="PYTHONPATH of the baseline build")
    ap.add_argument("--cases", nargs="+", default=CASES)
    ap.add_argument("--seeds", nargs="+", type=int, default=[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(HERE / "out" / "builds.json"))
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--seed", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(run_case(args.worker, args.seed)))
        return
    if args.baseline is None:
        ap.error("--baseline is required: the PYTHONPATH of a build of the baseline revision")
    builds = {"baseline": args.baseline.resolve(), "this": THIS_BUILD}
    rows = []
    for case in args.cases:
        for seed in args.seeds:
            runs = {name: [] for name in builds}
            repeats = 1 if case == "a2-full" else args.repeats
            for _ in range(repeats):
                for name, path in builds.items():
                    runs[name].append(in_process(path, case, seed))
            # One thread: processor time; two threads: the wall time they share.
            clock = "wall" if case.endswith("-2t") else "cpu"
            best = {name: min(r, key=lambda x: x[clock]) for name, r in runs.items()}
            row = {
                "case": case,
                "seed": seed,
                "same_bits": len({r["bits"] for rs in runs.values() for r in rs}) == 1,
                "evaluations": best["this"]["evaluations"],
                "clock": clock,
                "cpu": {name: [r["cpu"] for r in rs] for name, rs in runs.items()},
                "wall": {name: [r["wall"] for r in rs] for name, rs in runs.items()},
                "ratio": best["baseline"][clock] / best["this"][clock],
                "load_average": os.getloadavg(),
            }
            rows.append(row)
            print(json.dumps(row), flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(
        json.dumps({"baseline": str(builds["baseline"]), "rows": rows}, indent=1)
    )
    print(
        "\n| case | seed | evaluations | clock | baseline s (best) | this s (best) | ratio "
        "| same bits |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        b, t = min(r[r["clock"]]["baseline"]), min(r[r["clock"]]["this"])
        print(
            f"| {r['case']} | {r['seed']} | {r['evaluations']:,} | {r['clock']} | {b:.3f} | "
            f"{t:.3f} | "
            f"{r['ratio']:.3f}x | {r['same_bits']} |"
        )


if __name__ == "__main__":
    main()
