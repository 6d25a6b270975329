"""The minimisers that can finish a sedimented pile, from one and the same settled state: the
pile's damped MD runs once until max |F_i| <= settle <F>, and each finisher (CG, L-BFGS,
FIRE under gravity) takes that state to the piles' ftol. Iterations, force evaluations,
processor seconds, the packing each ends in (phi in the depth window, z and the std of
f = F / <F> over the bulk) and whether it is the first finisher's minimum.

    PYTHONPATH=python python3 benchmarks/benchmark_pile_finishers.py [--label GA]
        [--cells 20 20 20] [--seed 0] [--dt 0.2] [--settle 1e-3] [--ftol 1e-8]
        [--finishers cg lbfgs fire] [--state FILE] [--log-every 20000]
    PYTHONPATH=python python3 benchmarks/benchmark_pile_finishers.py --summarise FILE ...

The settled state is written to --state (default
benchmarks/out/pile_settled_<label>_<cells>_seed<seed>_settle<settle>.npz) with the MD's
steps and processor seconds, and read back when the file exists, so finishers can run in
separate processes from the same state (side by side on two cores). Each finisher adds one
JSON row to benchmarks/out/pile_finishers.jsonl; its final positions go to
<state>.<finisher>.npy, against which later finishers are compared. --summarise reads such
rows and benchmark_sediment_finish.py's rows of the same seeds (the damped MD alone and its
finished relaxations) and prints benchmark_sediment_finish.py's summary over all of them,
each finished row's processor time the MD's and the finisher's.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from _compare import same_minimum
from benchmark_sediment_finish import pile_statistics, read_rows, summary
from forcehet.protocols.sedimentation import _relax, sediment, sediment_amorphous
from forcehet.system import Packing
from forcehet.system.model import as_model

OUT = Path(__file__).resolve().parent / "out"


def settle(label: str, cells, seed: int, dt: float, settle_ftol: float, path: Path) -> dict:
    """The pile's damped MD to max |F_i| <= settle_ftol <F>, written to path (npz)."""
    c0 = time.process_time()
    kw = {"cells": tuple(cells), "seed": seed, "dt": dt, "ftol": settle_ftol}
    r = sediment_amorphous(**kw) if label == "GA" else sediment(label=label, **kw)
    cpu = time.process_time() - c0
    p = r.packing
    np.savez(
        path,
        positions=p.positions,
        radii=p.radii,
        box=p.box,
        periodic=np.asarray(p.periodic),
        md_steps=r.minimization.steps,
        md_cpu=cpu,
        gravity=r.params["gravity"],
        window=np.asarray(r.params["window"]),
        bin_width=r.params["bin_width"],
        protocol=r.protocol,
    )
    return {"md_steps": int(r.minimization.steps), "md_cpu": cpu}


def finish(state: Path, method: str, ftol: float, log_every: int) -> tuple:
    """(row, packing): the settled pile in `state` relaxed by `method` under gravity."""
    s = np.load(state)
    p = Packing(s["positions"], s["radii"], s["box"], tuple(bool(b) for b in s["periodic"]))
    scene = as_model(None).replace(gravity=float(s["gravity"]), base_z=0.0)

    def report(d):
        if d["step"] % log_every == 0:
            print(
                json.dumps(
                    {
                        "finisher": method,
                        "step": int(d["step"]),
                        "max_force": float(d["max_force"]),
                        "cpu": time.process_time() - c0,
                    }
                ),
                flush=True,
            )

    c0 = time.process_time()
    # the protocol's own relaxation step (minimiser under gravity from a given pile), so the
    # packing statistics are computed exactly as the protocol computes them
    r = _relax(
        p,
        str(s["protocol"]),
        {},
        model=scene,
        damping=None,
        dt=None,
        ftol=ftol,
        max_steps=10**8,
        window=tuple(s["window"]),
        bin_width=float(s["bin_width"]),
        progress=report,
        finish=None,
        settle_ftol=None,
        method=method,
    )
    cpu = time.process_time() - c0
    row = {
        "finisher": method,
        "n": int(p.n),
        "md_steps": int(s["md_steps"]),
        "md_cpu": float(s["md_cpu"]),
        "iterations": int(r.minimization.steps),
        "evaluations": int(r.minimization.evaluations),
        "cpu_seconds": cpu,
        **pile_statistics(r),
    }
    return row, r.packing


def as_relaxation_row(row: dict) -> dict:
    """A finisher's row as benchmark_sediment_finish.py's row of the same relaxation."""
    return {
        **row,
        "relaxation": f"md (dt {row['dt']:g}) to {row['settle']:g} <F>, then {row['finisher']}",
        "finish_steps": row["iterations"],
        "cpu_seconds": row["md_cpu"] + row["cpu_seconds"],
    }


def summarise(files) -> str:
    """benchmark_sediment_finish.py's summary over its rows and this script's in files."""
    first: dict = {}  # a relaxation of a seed in two files (CG rerun from a state): once
    for name in files:
        lines = Path(name).read_text().splitlines()
        mine = [
            as_relaxation_row(json.loads(line))
            for line in lines
            if line.startswith('{"finisher"') and '"iterations"' in line
        ]
        for r in mine or read_rows([name]):
            first.setdefault((r["label"], r["seed"], r["relaxation"]), r)
    rows = list(first.values())
    return summary(rows) + "\n\n" + "\n".join(same_statistics(rows))


def same_statistics(rows) -> list:
    """Per label and relaxation, the seeds whose pile has the damped MD alone's bulk z and
    rattler fraction exactly and its phi to 1e-7: the same minimum, short of positions."""
    reference = {(r["label"], r["seed"]): r for r in rows if r["relaxation"].startswith("md, ")}
    out = []
    for relaxation in dict.fromkeys(r["relaxation"] for r in rows):
        mine = [r for r in rows if r["relaxation"] == relaxation]
        pairs = [(r, reference.get((r["label"], r["seed"]))) for r in mine]
        pairs = [(r, m) for r, m in pairs if m is not None and m is not r]
        if not pairs:
            continue
        same = [
            r["seed"]
            for r, m in pairs
            if r["z_mean"] == m["z_mean"]
            and r["rattler_fraction"] == m["rattler_fraction"]
            and abs(r["phi_bulk"] - m["phi_bulk"]) < 1e-7
        ]
        out.append(
            f"{relaxation}: the damped MD's z, rattlers and phi in {len(same)} of "
            f"{len(pairs)} seeds ({' '.join(map(str, same))})"
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--label", default="GA", help="GA or a protocol (iii) label")
    ap.add_argument("--cells", nargs=3, type=int, default=[20, 20, 20])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--dt", type=float, default=0.2, help="the damped MD's step, sqrt(m/k)")
    ap.add_argument("--settle", type=float, default=1e-3, help="the MD's stop, in <F>")
    ap.add_argument("--ftol", type=float, default=1e-8, help="the finishers' stop, in <F>")
    ap.add_argument("--finishers", nargs="+", default=["cg", "lbfgs", "fire"])
    ap.add_argument("--state", type=Path, default=None)
    ap.add_argument("--log-every", type=int, default=20000)
    ap.add_argument("--summarise", nargs="+", metavar="FILE", help="summarise rows; no run")
    a = ap.parse_args()
    if a.summarise:
        print(summarise(a.summarise))
        return
    OUT.mkdir(exist_ok=True)
    cells = "x".join(map(str, a.cells))
    state = a.state or OUT / f"pile_settled_{a.label}_{cells}_seed{a.seed}_settle{a.settle:g}.npz"
    if not state.exists():
        print(
            json.dumps(
                {"settled": str(state), **settle(a.label, a.cells, a.seed, a.dt, a.settle, state)}
            ),
            flush=True,
        )
    for method in a.finishers:
        row, packing = finish(state, method, a.ftol, a.log_every)
        row.update(label=a.label, cells=a.cells, seed=a.seed, dt=a.dt, settle=a.settle)
        earlier = sorted(state.parent.glob(state.name + ".*.npy"))
        for other in earlier:
            name = other.name.split(".")[-2]
            if name != method:
                row[f"against_{name}"] = same_minimum(
                    packing.with_positions(np.load(other)), packing
                )
        np.save(state.parent / f"{state.name}.{method}.npy", packing.positions)
        print(json.dumps(row), flush=True)
        with open(OUT / "pile_finishers.jsonl", "a") as f:
            f.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
