"""Where does a damped quench of an unjammed packing come to rest? Random centres a little
below jamming (random_packing(n, phi, seed), phi 0.60-0.63) run by damped MD (the quench's
damping and time step, no static stop) for a fixed number of steps; max |F_i| is sampled
every 100 steps and compared with the minimisers' force round-off 2 k eps X (X the box's
longest side or the largest coordinate), the floor the quench's round-off stop is a
multiple of (kQuenchRoundoffFactor in cpp/include/forcehet/integrate.hpp). Each start is
then quenched with fh.minimize(method="md") to see which test ends it and when.

    PYTHONPATH=python python3 benchmarks/benchmark_quench_roundoff.py
        [--sizes 128 512 2000] [--phis 0.60 0.62 0.63] [--seeds 1 2] [--steps 60000]

A start counts as resting at round-off when the last half of its samples all lie within
a factor 100 of the floor and not all at zero (the others are still relaxing or have opened
every contact). Jammed packings rest there too, since the plateau comes from rounding the
positions, not from the forces' size; their pressure tells them apart, and their quench ends
on the static test long before. For the resting ones it prints the smallest, median and
largest max |F_i| / floor over the last half and the final K / (N floor^2 / k), and for
every start the final pressure; one JSON line a start goes to --out (default
benchmarks/out/quench_roundoff.jsonl). One thread (forcehet.set_num_threads(1)).
"""

from __future__ import annotations

import argparse
import json
import statistics
import warnings
from pathlib import Path

import numpy as np

import forcehet as fh

OUT = Path(__file__).resolve().parent / "out"
EPS = np.finfo(float).eps
SAMPLE_EVERY = 100


def floor_of(p: fh.Packing) -> float:
    """The minimisers' force round-off 2 k eps X (k = 1, the study's model)."""
    return 2.0 * EPS * max(float(p.box.max()), float(np.abs(p.positions).max()))


def measure(n: int, phi: float, seed: int, steps: int) -> dict:
    start = fh.random_packing(n, phi, seed=seed)
    floor = floor_of(start)
    samples: list[tuple[int, float]] = []
    run = fh.run_md(
        start,
        steps,
        damping=fh.relax.md.DEFAULT_DAMPING,
        progress=lambda d: samples.append((d["step"], d["max_force"] / floor)),
        progress_every=SAMPLE_EVERY,
    )
    late = [float(f) for s, f in samples if s > steps // 2]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fh.ConvergenceWarning)
        quench = fh.minimize(start, "md", max_steps=10 * steps)
    return {
        "n": n,
        "phi": phi,
        "seed": seed,
        "steps": steps,
        "floor": floor,
        "late_min": min(late),
        "late_median": statistics.median(late),
        "late_max": max(late),
        "kinetic_over_floor": run.kinetic / n / floor**2,
        "pressure": fh.pressure(run.packing),
        "resting": bool(0.0 < max(late) < 100.0),
        "quench_stopped_by": quench.stopped_by,
        "quench_steps": quench.steps,
        "quench_max_force_over_floor": quench.max_force / floor,
        "version": fh.__version__,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[128, 512, 2000])
    ap.add_argument("--phis", type=float, nargs="+", default=[0.60, 0.62, 0.63])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=60_000)
    ap.add_argument("--out", type=Path, default=OUT / "quench_roundoff.jsonl")
    args = ap.parse_args()
    fh.set_num_threads(1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    print(
        f"{'n':>6} {'phi':>5} {'seed':>4}  max|F|/floor over the last half: min median max"
        "  K/(N floor^2)  pressure  quench ends by (steps)"
    )
    for n in args.sizes:
        for phi in args.phis:
            for seed in args.seeds:
                row = measure(n, phi, seed, args.steps)
                with args.out.open("a") as out:
                    out.write(json.dumps(row) + "\n")
                if row["late_max"] == 0.0:
                    rest = "no contacts left"
                elif row["resting"]:
                    rest = (
                        f"{row['late_min']:6.2f} {row['late_median']:6.2f} {row['late_max']:6.2f}"
                    )
                else:
                    rest = "still relaxing"
                print(
                    f"{n:6d} {phi:5.2f} {seed:4d}  {rest:>33}  "
                    f"{row['kinetic_over_floor']:12.3g}  {row['pressure']:8.2g}  "
                    f"{row['quench_stopped_by']} ({row['quench_steps']})",
                    flush=True,
                )


if __name__ == "__main__":
    main()
