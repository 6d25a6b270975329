"""Dynamics benchmarks: the cost of an MD step against the bare force loop, protocol (iii) at
N = 32,000 and one quenched-MD protocol (i) run at N = 256,000.

    PYTHONPATH=python python3 benchmarks/benchmark_dynamics.py [--part step|sediment|quench]
        [--cells-sediment 20 20 20] [--cells-quench 40] [--fraction 0.06]

The step part needs the benchmark timers: build _core with -DFORCEHET_BENCHMARK_TIMERS=ON
(_configs.py). Writes benchmarks/out/benchmark_dynamics_<part>.json. Times are wall-clock
seconds inside the core (the results' wall_time), on whatever else the machine runs at the time.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
import warnings
from pathlib import Path

import numpy as np

import forcehet as fh
from _configs import require_timers
from forcehet import _core
from forcehet.protocols.sedimentation import sediment
from forcehet.relax.md import maxwell_boltzmann, run_md

OUT = Path(__file__).resolve().parent / "out"


def c2_start(cells: int, seed: int = 0) -> fh.Packing:
    """C2 of protocol (i): fcc, round(0.012 N) removed with default_rng(seed), phi = 0.742."""
    p = fh.fcc(cells)
    keep = np.ones(p.n, dtype=bool)
    rng = np.random.default_rng(seed)
    keep[rng.choice(p.n, size=round(0.012 * p.n), replace=False)] = False
    return p.subset(keep).with_phi(0.742)


def bench_step(cells: int, steps: int) -> dict:
    """Seconds per MD step for several scenes and per bare ForceField::compute call.

    A run's wall time includes the first neighbour-list build (~40 ms at N = 16,384); the
    per-step cost is (wall(steps) - wall(0 steps)) / steps, each scene measured the same way.
    """
    p = fh.fcc(cells)
    v = maxwell_boltzmann(p.n, 1e-8, seed=1)  # the crystal stays a crystal: few list builds
    x = p.positions.copy()
    x[:, 2] -= x[:, 2].min() - 0.5
    q = fh.Packing(x, p.radii, p.box, (True, True, False))  # open z, on a base
    scenes = {
        "md_nve": (p, {}),
        "md_langevin": (p, {"damping": 1.0, "temperature": 1e-8, "seed": 2}),
        "md_gravity_base": (q, {"damping": 0.05, "gravity": 1e-4, "base_z": 0.0}),
    }
    require_timers()
    out = {"n": p.n, "steps": steps}
    out["force_call"] = _core.time_force_calls(
        p.positions, p.radii, p.box, p.periodic, "harmonic", 1.0, 0.1, steps
    )
    for name, (packing, kw) in scenes.items():
        zero = run_md(packing, 0, velocities=v, **kw).wall_time
        run = run_md(packing, steps, velocities=v, **kw)
        out[name] = (run.wall_time - zero) / steps
        out[name + "_list_builds"] = run.list_builds
    c2 = c2_start(cells)
    with warnings.catch_warnings():  # a fixed number of FIRE steps, not a converged run
        warnings.simplefilter("ignore", fh.ConvergenceWarning)
        one = fh.minimize(c2, max_steps=1, ftol=1e-10)
        fire = fh.minimize(c2, max_steps=steps + 1, ftol=1e-10)
    out["fire_step"] = (fire.wall_time - one.wall_time) / steps
    out["ratio_md_nve_to_force_call"] = out["md_nve"] / out["force_call"]
    out["ratio_md_nve_to_fire_step"] = out["md_nve"] / out["fire_step"]
    return out


def bench_sediment(cells, fraction: float, seed: int) -> dict:
    t0 = time.perf_counter()
    r = sediment(tuple(cells), fraction, seed=seed)
    total = time.perf_counter() - t0
    m = r.minimization
    return {
        "cells": list(cells),
        "n": r.packing.n,
        "fraction": fraction,
        "seed": seed,
        "core_wall_time": m.wall_time,
        "total_wall_time": total,
        "steps": m.steps,
        "stopped_by": m.stopped_by,
        "phi_window": r.phi,
        "window": list(r.window),
        "z_mean": r.contacts.z_mean,
        "rattler_fraction": r.contacts.rattler_fraction,
        "base_force_over_weight": r.base_force / (r.packing.n * r.params["gravity"]),
    }


def bench_quench(cells: int, seed: int, fire: bool) -> dict:
    p = c2_start(cells, seed)
    out = {"cells": cells, "n": p.n, "seed": seed}
    t0 = time.perf_counter()
    r = fh.minimize(p, method="md")
    out.update(
        md_core_wall_time=r.wall_time,
        md_total_wall_time=time.perf_counter() - t0,
        md_steps=r.steps,
        md_stopped_by=r.stopped_by,
        md_energy=r.energy,
        md_contacts=r.contacts,
        md_max_force=r.max_force,
    )
    if fire:
        f = fh.minimize(p)
        out.update(
            fire_core_wall_time=f.wall_time,
            fire_steps=f.steps,
            fire_energy=f.energy,
            fire_contacts=f.contacts,
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--part", choices=("step", "sediment", "quench"), required=True)
    ap.add_argument("--cells-step", type=int, default=16)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--cells-sediment", type=int, nargs=3, default=(20, 20, 20))
    ap.add_argument("--fraction", type=float, default=0.06)
    ap.add_argument("--cells-quench", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-fire", action="store_true")
    a = ap.parse_args()
    if a.part == "step":
        res = bench_step(a.cells_step, a.steps)
    elif a.part == "sediment":
        res = bench_sediment(a.cells_sediment, a.fraction, a.seed)
    else:
        res = bench_quench(a.cells_quench, a.seed, not a.no_fire)
    res["machine"] = {
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
        "load_average": os.getloadavg(),
    }
    OUT.mkdir(exist_ok=True)
    path = OUT / f"benchmark_dynamics_{a.part}.json"
    path.write_text(json.dumps(res, indent=2, default=float))
    print(json.dumps(res, indent=2, default=float))


if __name__ == "__main__":
    main()
